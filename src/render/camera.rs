//! The orbit camera: a perspective camera on a sphere around a target, framing a model, with the
//! `front`, `side` and `orbit` presets of `pirouette render`, and the rays the studio picks joints
//! with ([`pick`]).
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

impl Camera {
    /// A camera framing `skeleton` (its rest pose with room to dance: arms raised, a leg kicked,
    /// a stem bent) in a `viewport_px` image, from `yaw_rad`.
    pub fn framing(skeleton: &Skeleton, viewport_px: UVec2, yaw_rad: f32) -> Self {
        let (lo, hi) = dance_bounds(skeleton);
        let fov_y_rad = 32f32.to_radians();
        let pitch_rad = 12f32.to_radians();
        let centre = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo);
        let aspect = viewport_px.x.max(1) as f32 / viewport_px.y.max(1) as f32;
        let tan_y = (0.5 * fov_y_rad).tan();
        let tan_x = tan_y * aspect;
        // Fit the box's height and its widest horizontal extent (any yaw) in the view, plus the
        // depth of the box in front of the target.
        let horizontal = half.x.hypot(half.z);
        let distance_m = (half.y / tan_y).max(horizontal / tan_x) + 0.6 * horizontal;
        Self {
            target: centre,
            yaw_rad,
            pitch_rad,
            distance_m: distance_m.max(0.1),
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

    /// Pixels a metre at `depth_m` in front of the eye (`viewport height / (2·depth·tan(fov/2))`).
    pub fn px_per_m_at(&self, depth_m: f32) -> f32 {
        self.viewport_px.y as f32 / (2.0 * depth_m.max(1e-3) * (0.5 * self.fov_y_rad).tan())
    }

    /// The most pixels a metre anything of `skeleton` dancing shows in a `viewport_px` image framed
    /// by [`Camera::framing`] (from any side): at the dance bounds' nearest reach to the eye.
    pub fn framed_px_per_m(skeleton: &Skeleton, viewport_px: UVec2) -> f32 {
        let camera = Self::framing(skeleton, viewport_px, 0.0);
        let (lo, hi) = dance_bounds(skeleton);
        let reach_m = 0.5 * (hi - lo).length();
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

/// Bounds of what a dance may reach: the rest pose's box, with each joint's body radius, grown by
/// a fifth of its height upwards and an eighth of its size sideways (raised arms, kicks, a swaying stem), and
/// down to the floor.
pub fn dance_bounds(skeleton: &Skeleton) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for (p, j) in skeleton.rest_positions().iter().zip(skeleton.joints()) {
        lo = lo.min(*p - j.radius_m);
        hi = hi.max(*p + j.radius_m);
    }
    let size = hi - lo;
    let height = size.y.max(0.05);
    let grow_side = 0.12 * height.max(size.x).max(size.z);
    lo -= Vec3::new(grow_side, 0.0, grow_side);
    hi += Vec3::new(grow_side, 0.2 * height, grow_side);
    lo.y = lo.y.min(0.0);
    (lo, hi)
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
