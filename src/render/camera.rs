//! The orbit camera: a perspective camera on a sphere around a target, framing a model, with the
//! `front`, `side` and `orbit` presets of `pirouette render`, the [`Follow`] that keeps a
//! travelling dancer in the picture, and the rays the studio picks joints with ([`pick`]).
//!
//! Touch this to add a preset or change how a model is framed. Conventions: Y up, characters face
//! +Z, so `front` looks from +Z towards −Z and `side` from the character's left (+X). Angles in
//! radians, distances in metres, cursor positions in pixels from the top-left corner.

use glam::{IVec2, Mat4, UVec2, Vec2, Vec3};

use crate::skeleton::{JointId, Skeleton};

/// A perspective camera looking at `target` from `yaw_rad`/`pitch_rad` at `distance_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The point looked at, metres.
    pub target: Vec3,
    /// Angle about +Y from +Z (0: in front of the character, π/2: at its left), radians.
    pub yaw_rad: f32,
    /// Elevation above the horizontal, radians (positive looks down).
    pub pitch_rad: f32,
    /// Distance from the target, metres.
    pub distance_m: f32,
    /// Vertical field of view, radians.
    pub fov_y_rad: f32,
    /// Size of the image, pixels.
    pub viewport_px: UVec2,
}

/// Where `pirouette render` puts the camera.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum CameraPreset {
    /// Slowly circling the model, once every [`ORBIT_PERIOD_S`], starting three-quarter front.
    #[default]
    Orbit,
    /// In front of the character.
    Front,
    /// At the character's left.
    Side,
}

/// Time for one turn of the `orbit` preset, seconds.
pub const ORBIT_PERIOD_S: f32 = 24.0;

/// Share of the picture's half-width or half-height the room a model dances in fills, from the
/// side that shows it widest (the rest is margin).
pub const FRAME_FILL: f32 = 0.95;
/// Sides the framing distance is fitted from, evenly spread round the model, so that one distance
/// holds all the way round an orbit.
const FIT_YAWS: usize = 16;
/// Vertical field of view of every framing, degrees.
const FOV_Y_DEG: f32 = 32.0;
/// Elevation of the framing camera for an upright model, degrees; a long, low one is seen from
/// up to [`LOW_PITCH_DEG`] more (a centipede, as much as it is longer than twice its height), so
/// that from its ends its length still shows.
const PITCH_DEG: f32 = 12.0;
/// See [`PITCH_DEG`].
const LOW_PITCH_DEG: f32 = 30.0;

impl Camera {
    /// A camera framing `skeleton` in a `viewport_px` image, from `yaw_rad`: fitted to the room it
    /// dances in ([`dance_balls`]: its rest silhouette with room for raised arms, kicks and a bent
    /// stem), so that from the side that shows it widest that room fills [`FRAME_FILL`] of the
    /// picture's width or height, and from every other side no more. The distance, the point
    /// looked at and the elevation depend on the model and the picture's shape, not on `yaw_rad`:
    /// an orbit stays as close all the way round. Long, low models are looked at from higher up.
    pub fn framing(skeleton: &Skeleton, viewport_px: UVec2, yaw_rad: f32) -> Self {
        let balls = dance_balls(skeleton);
        let fov_y_rad = FOV_Y_DEG.to_radians();
        let aspect = viewport_px.x.max(1) as f32 / viewport_px.y.max(1) as f32;
        let tan_y = (0.5 * fov_y_rad).tan();
        let tan = Vec2::new(tan_y * aspect, tan_y);
        let (lo, hi) = balls_bounds(&balls);
        let size = rest_size(skeleton);
        let lowness = (1.0 - 2.0 * size.y / size.x.max(size.z).max(1e-3)).clamp(0.0, 1.0);
        let pitch_rad = (PITCH_DEG + LOW_PITCH_DEG * lowness).to_radians();
        let yaws = (0..FIT_YAWS).map(|k| std::f32::consts::TAU * k as f32 / FIT_YAWS as f32);
        let mut target = 0.5 * (lo + hi);
        let mut distance_m = 0.1f32;
        // Fit the distance, then centre the silhouette vertically (on average over the sides) and
        // fit again; the second pass moves the target by millimetres.
        for pass in 0..3 {
            distance_m = yaws
                .clone()
                .map(|yaw| fit_distance_m(&balls, target, yaw, pitch_rad, tan))
                .fold(0.1, f32::max);
            if pass == 2 {
                break;
            }
            let middle = yaws
                .clone()
                .map(|yaw| vertical_middle(&balls, target, yaw, pitch_rad, distance_m, tan_y))
                .sum::<f32>()
                / FIT_YAWS as f32;
            target.y += middle * distance_m * tan_y / pitch_rad.cos();
        }
        Self {
            target,
            yaw_rad,
            pitch_rad,
            distance_m,
            fov_y_rad,
            viewport_px,
        }
    }

    /// The camera of `preset` at `time_s` for `skeleton`.
    pub fn preset(
        preset: CameraPreset,
        skeleton: &Skeleton,
        viewport_px: UVec2,
        time_s: f32,
    ) -> Self {
        let yaw_rad = match preset {
            CameraPreset::Front => 0.0,
            CameraPreset::Side => std::f32::consts::FRAC_PI_2,
            CameraPreset::Orbit => {
                30f32.to_radians() + std::f32::consts::TAU * time_s / ORBIT_PERIOD_S
            }
        };
        Self::framing(skeleton, viewport_px, yaw_rad)
    }

    /// The same camera moved along the floor by `offset_m` (`x`, `z`): framing a dancer who has
    /// travelled that far from where it stood at rest. Height, angles and distance stay, so the
    /// floor's horizon stays where it was in the picture.
    pub fn moved_by(mut self, offset_m: Vec2) -> Self {
        self.target += Vec3::new(offset_m.x, 0.0, offset_m.y);
        self
    }

    /// Pixels a metre at `depth_m` in front of the eye (`viewport height / (2·depth·tan(fov/2))`).
    pub fn px_per_m_at(&self, depth_m: f32) -> f32 {
        self.viewport_px.y as f32 / (2.0 * depth_m.max(1e-3) * (0.5 * self.fov_y_rad).tan())
    }

    /// The most pixels a metre anything of `skeleton` dancing shows in a `viewport_px` image framed
    /// by [`Camera::framing`] (from any side): at the dance bounds' nearest reach to the eye.
    pub fn framed_px_per_m(skeleton: &Skeleton, viewport_px: UVec2) -> f32 {
        let camera = Self::framing(skeleton, viewport_px, 0.0);
        let reach_m = dance_balls(skeleton)
            .iter()
            .map(|&(c, r)| (c - camera.target).length() + r)
            .fold(0.0, f32::max);
        camera.px_per_m_at(camera.distance_m - reach_m)
    }

    /// Eye position, metres.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        self.target + self.distance_m * Vec3::new(sy * cp, sp, cy * cp)
    }

    /// Near and far clip distances, metres.
    pub fn clip_m(&self) -> (f32, f32) {
        (0.02 * self.distance_m, 40.0 * self.distance_m)
    }

    /// World → clip matrix (depth 0..1).
    pub fn view_projection(&self) -> Mat4 {
        let (near, far) = self.clip_m();
        let aspect = self.viewport_px.x.max(1) as f32 / self.viewport_px.y.max(1) as f32;
        // WebGPU's clip space is DirectX's: depth 0..1, Y up.
        glam::camera::rh::proj::directx::perspective(self.fov_y_rad, aspect, near, far)
            * glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Y)
    }

    /// The ray through the pixel at `cursor_px`: origin (the eye) and unit direction.
    pub fn ray(&self, cursor_px: Vec2) -> (Vec3, Vec3) {
        let size = self.viewport_px.max(UVec2::ONE).as_vec2();
        let ndc = Vec2::new(
            2.0 * cursor_px.x / size.x - 1.0,
            1.0 - 2.0 * cursor_px.y / size.y,
        );
        let inverse = self.view_projection().inverse();
        let near = inverse.project_point3(ndc.extend(0.0));
        let far = inverse.project_point3(ndc.extend(1.0));
        let eye = self.eye();
        (eye, (far - near).normalize_or(self.target - eye))
    }

    /// Where `point` appears in the image, pixels from the top-left (`None` behind the camera).
    pub fn project(&self, point: Vec3) -> Option<Vec2> {
        let clip = self.view_projection() * point.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        let size = self.viewport_px.as_vec2();
        Some(Vec2::new(
            (ndc.x + 1.0) * 0.5 * size.x,
            (1.0 - ndc.y) * 0.5 * size.y,
        ))
    }
}

/// How quickly a [`Follow`] catches up with the dancer, radians a second: it lags a dancer walking
/// at `v` by `2v/ω` (0.3 m at a brisk 0.5 m/s) and passes a weight shift swaying at 2 Hz at a
/// twentieth of its size, so that steps do not shake the picture.
pub const FOLLOW_RATE_RAD_S: f32 = 3.0;

/// Longest gap between two [`Follow::update`]s that is followed smoothly, seconds; after a longer
/// one (a seek in the studio), or going back in time, the follow jumps to the dancer.
pub const FOLLOW_MAX_GAP_S: f64 = 0.5;

/// A critically damped follow of a point on the floor (the dancer's hips, `x`, `z`): it reaches
/// the point without overshoot, and a step's sway barely moves it. Stepped with the exact
/// solution of its spring, so the same times give the same path whatever the frame rate, and a
/// video's camera is the same on every run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Follow {
    /// Where the follow is, metres.
    xz: Vec2,
    /// How fast it moves, metres a second.
    velocity: Vec2,
    /// The time of the last update, seconds (`None` before the first).
    time_s: Option<f64>,
}

impl Follow {
    /// A follow that jumps to the first point it is given.
    pub fn new() -> Self {
        Self::default()
    }

    /// Moves the follow on to `time_s` chasing `goal_xz` (held over the interval since the last
    /// update) and returns where it is, metres. The first update, one going back in time and one
    /// after more than [`FOLLOW_MAX_GAP_S`] put it on the goal, at rest.
    pub fn update(&mut self, goal_xz: Vec2, time_s: f64) -> Vec2 {
        let dt_s = self.time_s.map_or(f64::INFINITY, |t| time_s - t);
        self.time_s = Some(time_s);
        if !(0.0..=FOLLOW_MAX_GAP_S).contains(&dt_s) {
            self.xz = goal_xz;
            self.velocity = Vec2::ZERO;
            return self.xz;
        }
        // x(t) = g + (e + (v + ωe)t)e^(−ωt), v(t) = (v − ω(v + ωe)t)e^(−ωt), with e = x₀ − g.
        let w = FOLLOW_RATE_RAD_S;
        let t = dt_s as f32;
        let e = self.xz - goal_xz;
        let c = self.velocity + w * e;
        let decay = (-w * t).exp();
        self.xz = goal_xz + (e + c * t) * decay;
        self.velocity = (self.velocity - w * c * t) * decay;
        self.xz
    }

    /// Where the follow is, metres.
    pub fn xz(&self) -> Vec2 {
        self.xz
    }
}

/// The camera a film or the studio's view uses on a dancer who travels: a preset's framing (which
/// fits the model at rest, round where it stands at rest), moved along the floor after the
/// dancer's hips by a [`Follow`].
#[derive(Clone, Debug, PartialEq)]
pub struct FollowingCamera {
    /// Where the camera is round the dancer.
    pub preset: CameraPreset,
    follow: Follow,
    /// The root joint (the hips), and where it stands at rest (`x`, `z`).
    root: usize,
    rest_xz: Vec2,
}

impl FollowingCamera {
    /// A camera of `preset` following `skeleton`'s root.
    pub fn new(preset: CameraPreset, skeleton: &Skeleton) -> Self {
        let root = skeleton.root().index();
        let rest = skeleton.rest_positions()[root];
        Self {
            preset,
            follow: Follow::new(),
            root,
            rest_xz: Vec2::new(rest.x, rest.z),
        }
    }

    /// Follows the hips of `positions`, the pose at `time_s`: call for every frame performed,
    /// filmed or not, so that the path is the same wherever a film starts.
    pub fn follow(&mut self, positions: &[Vec3], time_s: f64) {
        let hips = positions[self.root];
        self.follow
            .update(Vec2::new(hips.x, hips.z) - self.rest_xz, time_s);
    }

    /// How far the camera has moved from the rest framing, metres (`x`, `z`).
    pub fn offset_m(&self) -> Vec2 {
        self.follow.xz()
    }

    /// The camera at `time_s` for `skeleton` in a `viewport_px` picture.
    pub fn camera(&self, skeleton: &Skeleton, viewport_px: UVec2, time_s: f64) -> Camera {
        Camera::preset(self.preset, skeleton, viewport_px, time_s as f32).moved_by(self.offset_m())
    }
}

/// The pixels of a `camera` picture that balls at `centres` of `radii_m` may cover: top-left
/// corner and bottom-right corner (exclusive), each ball grown by a quarter and two pixels;
/// `None` if they all lie behind the camera, the whole picture if one reaches round the eye.
/// A solid within the convex hull of two of the balls (a bone between its joints) lies within it
/// too, so the bones need no balls of their own.
pub fn balls_rect_px(camera: &Camera, centres: &[Vec3], radii_m: &[f32]) -> Option<(IVec2, IVec2)> {
    let eye = camera.eye();
    let forward = (camera.target - eye).normalize_or(-Vec3::Z);
    let mut lo = Vec2::splat(f32::INFINITY);
    let mut hi = Vec2::splat(f32::NEG_INFINITY);
    for (&p, &r) in centres.iter().zip(radii_m) {
        let depth = (p - eye).dot(forward);
        if depth <= r {
            // Reaching round the eye: the whole picture, or nothing if it is all behind.
            return (depth > -r).then_some((IVec2::ZERO, camera.viewport_px.as_ivec2()));
        }
        let c = camera.project(p)?;
        // The ball's nearest point is the largest on screen.
        let reach = 1.25 * r * camera.px_per_m_at(depth - r) + 2.0;
        lo = lo.min(c - reach);
        hi = hi.max(c + reach);
    }
    Some((lo.floor().as_ivec2(), hi.ceil().as_ivec2()))
}

/// The room a dance of `skeleton` may take: a ball round every joint at rest, of the joint's
/// radius grown by [`DANCE_REACH`] of the model's largest size (raised arms, kicks, a swaying
/// stem), and the same balls raised by a quarter more than that: centres and radii, metres.
pub fn dance_balls(skeleton: &Skeleton) -> Vec<(Vec3, f32)> {
    let grow_m = DANCE_REACH * rest_size(skeleton).max_element().max(0.05);
    let balls = skeleton
        .rest_positions()
        .iter()
        .zip(skeleton.joints())
        .map(|(&p, j)| (p, j.radius_m + grow_m));
    // More room above (a jump, a dog rearing up).
    balls
        .clone()
        .chain(balls.map(|(p, r)| (p + Vec3::Y * 1.25 * grow_m, r)))
        .collect()
}

/// Size of the box holding the rest pose's joint balls, metres.
fn rest_size(skeleton: &Skeleton) -> Vec3 {
    let balls: Vec<(Vec3, f32)> = skeleton
        .rest_positions()
        .iter()
        .zip(skeleton.joints())
        .map(|(&p, j)| (p, j.radius_m))
        .collect();
    let (lo, hi) = balls_bounds(&balls);
    hi - lo
}

/// How far a dance reaches past the rest pose, as a share of the model's largest size.
pub const DANCE_REACH: f32 = 0.12;

/// The box holding `balls` (centre, radius), corners.
fn balls_bounds(balls: &[(Vec3, f32)]) -> (Vec3, Vec3) {
    balls.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &(c, r)| (lo.min(c - r), hi.max(c + r)),
    )
}

/// Unit vectors right, up and towards the eye of a camera at `yaw_rad`, `pitch_rad`.
fn view_axes(yaw_rad: f32, pitch_rad: f32) -> (Vec3, Vec3, Vec3) {
    let (sy, cy) = yaw_rad.sin_cos();
    let (sp, cp) = pitch_rad.sin_cos();
    let back = Vec3::new(sy * cp, sp, cy * cp);
    let right = Vec3::new(cy, 0.0, -sy);
    (right, back.cross(right), back)
}

/// The least distance from `target` at which a camera at `yaw_rad`, `pitch_rad` with half-view
/// tangents `tan` (x, y) sees every ball within [`FRAME_FILL`] of the picture's half-size: a ball
/// `ρ` across at `x` right of the axis and `z` nearer the eye needs `|x| + ρ ≤ fill·tan·(d − z)`.
fn fit_distance_m(
    balls: &[(Vec3, f32)],
    target: Vec3,
    yaw_rad: f32,
    pitch_rad: f32,
    tan: Vec2,
) -> f32 {
    let (right, up, back) = view_axes(yaw_rad, pitch_rad);
    balls
        .iter()
        .map(|&(c, r)| {
            let v = c - target;
            let across = Vec2::new(v.dot(right).abs(), v.dot(up).abs()) + r;
            (across / (FRAME_FILL * tan)).max_element() + v.dot(back)
        })
        .fold(0.0, f32::max)
}

/// Where the middle of the balls' vertical extent lies in a picture from `yaw_rad`, `pitch_rad`
/// at `distance_m` from `target`, as a share of the half-height (positive above the centre).
fn vertical_middle(
    balls: &[(Vec3, f32)],
    target: Vec3,
    yaw_rad: f32,
    pitch_rad: f32,
    distance_m: f32,
    tan_y: f32,
) -> f32 {
    let (_, up, back) = view_axes(yaw_rad, pitch_rad);
    let (top, bottom) = balls
        .iter()
        .fold((f32::NEG_INFINITY, f32::INFINITY), |(t, b), &(c, r)| {
            let v = c - target;
            let depth = (distance_m - v.dot(back)).max(1e-3);
            let y = v.dot(up);
            (
                t.max((y + r) / (depth * tan_y)),
                b.min((y - r) / (depth * tan_y)),
            )
        });
    0.5 * (top + bottom)
}

/// The pickable ball around a joint: at least 2 cm, or 2.5 % of the camera distance, so thin
/// joints stay easy to hit.
pub fn pick_radius_m(camera: &Camera, drawn_radius_m: f32) -> f32 {
    drawn_radius_m
        .max(0.02)
        .max(0.025 * camera.distance_m * camera.fov_y_rad)
}

/// The joint whose ball (`centres`, `radii_m`) the ray through `cursor_px` hits first, if any.
pub fn pick(
    camera: &Camera,
    cursor_px: Vec2,
    centres: &[Vec3],
    radii_m: &[f32],
) -> Option<JointId> {
    let (origin, dir) = camera.ray(cursor_px);
    let mut best: Option<(f32, usize)> = None;
    for (i, (&c, &r)) in centres.iter().zip(radii_m).enumerate() {
        if let Some(t) = ray_sphere(origin, dir, c, pick_radius_m(camera, r))
            && best.is_none_or(|(bt, _)| t < bt)
        {
            best = Some((t, i));
        }
    }
    best.map(|(_, i)| JointId(i as u16))
}

/// Distance along the unit ray `origin + t·dir` to its first hit of the sphere, if any (`t ≥ 0`;
/// 0 when the origin is inside).
pub fn ray_sphere(origin: Vec3, dir: Vec3, centre: Vec3, radius: f32) -> Option<f32> {
    let oc = origin - centre;
    let b = oc.dot(dir);
    let c = oc.length_squared() - radius * radius;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let t0 = -b - root;
    let t1 = -b + root;
    if t1 < 0.0 { None } else { Some(t0.max(0.0)) }
}
