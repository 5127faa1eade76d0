//! One foot's swing through the air, and the smooth profiles a floor plan is made of: where a
//! swinging foot is at each instant, so that it moves over the floor only while it is clear of it.
//!
//! Touch this to change the shape of a step. A swing from lift-off at `lift_s` to touchdown at
//! `land_s`, with `s` the fraction of it done:
//!
//! * **Height** of the foot's lowest point above the floor is `H sin²(π s)`: it leaves and meets
//!   the floor with no vertical speed (the touchdown is where the foot's speed dips, on the beat),
//!   its apex `H` at mid-swing.
//! * **Horizontal motion, yaw and pitch** happen only while that height is at least the clearance
//!   `c`, between `s_a = asin(√(c/H)) / π` (plus [`RISE_GUARD_S`]) and `1 − s_a`, eased by
//!   smootherstep (no speed or acceleration at either end). A foot near the floor therefore never
//!   slides: it rises straight for a frame's time after clearing the floor, then travels, and
//!   falls straight. With a `via` point the path is the quadratic Bézier through it at mid-swing (a kick).

use glam::Vec2;

/// A lifting foot rises straight this long after it clears the floor before it travels, seconds:
/// a motion sampled at 30 fps (PFC's rate) then never sees a foot still near the floor in one
/// frame and already travelling by the next.
pub const RISE_GUARD_S: f64 = 0.035;

/// Where a foot stands: its place on the floor, its yaw and its pitch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Place {
    /// Position on the floor (`x`, `z`), metres.
    pub xz: Vec2,
    /// Yaw about +Y, radians (unwrapped: a dancer turned twice round is at 4π).
    pub yaw_rad: f32,
    /// Pitch about the foot's own +X, radians (positive: toes down).
    pub pitch_rad: f32,
}

/// One foot's swing from one place to the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Swing {
    /// Lift-off, seconds.
    pub lift_s: f64,
    /// Touchdown, seconds.
    pub land_s: f64,
    /// Where it lifts from.
    pub from: Place,
    /// Where it lands.
    pub to: Place,
    /// Apex of the foot's lowest point above the floor, metres.
    pub height_m: f32,
    /// A point on the floor plan the path passes at mid-swing (a kick), metres.
    pub via: Option<Vec2>,
    /// The fraction of the swing at which horizontal motion starts.
    pub window_start: f32,
    /// The fraction at which it ends.
    pub window_end: f32,
}

impl Swing {
    /// A swing whose horizontal motion keeps the foot at least `clearance_m` above the floor; the
    /// apex is raised to `1.3 × clearance_m` where it is lower.
    pub fn new(
        lift_s: f64,
        land_s: f64,
        from: Place,
        to: Place,
        height_m: f32,
        via: Option<Vec2>,
        clearance_m: f32,
    ) -> Self {
        let height_m = height_m.max(1.3 * clearance_m);
        let clear = if clearance_m > 0.0 {
            (clearance_m / height_m).sqrt().asin() / std::f32::consts::PI
        } else {
            0.0
        };
        let span_s = land_s - lift_s;
        let guard = if span_s > 0.0 {
            (RISE_GUARD_S / span_s) as f32
        } else {
            0.0
        };
        let window_end = 1.0 - clear;
        // A swing too short for the guard still travels in the middle fifth of its window.
        let window_start = (clear + guard).min(window_end - 0.2 * (window_end - clear));
        Self {
            lift_s,
            land_s,
            from,
            to,
            height_m,
            via,
            window_start,
            window_end,
        }
    }

    /// The fraction of the swing done at `time_s`, `0…1`.
    pub fn fraction(&self, time_s: f64) -> f32 {
        let span = self.land_s - self.lift_s;
        if span <= 0.0 {
            return 1.0;
        }
        ((time_s - self.lift_s) / span).clamp(0.0, 1.0) as f32
    }

    /// Height of the foot's lowest point at fraction `s`, metres.
    pub fn height_at(&self, s: f32) -> f32 {
        let h = (std::f32::consts::PI * s).sin();
        self.height_m * h * h
    }

    /// Progress of the horizontal motion (and of the yaw and pitch) at fraction `s`, `0…1`.
    pub fn progress_at(&self, s: f32) -> f32 {
        let width = self.window_end - self.window_start;
        if width <= 0.0 {
            return if s < 0.5 { 0.0 } else { 1.0 };
        }
        smootherstep((s - self.window_start) / width)
    }

    /// Where the foot is at fraction `s`: its place and the height of its lowest point.
    pub fn at(&self, s: f32) -> (Place, f32) {
        let u = self.progress_at(s);
        let xz = match self.via {
            Some(via) => {
                // The quadratic Bézier through `via` at u = ½.
                let control = 2.0 * via - 0.5 * (self.from.xz + self.to.xz);
                let v = 1.0 - u;
                self.from.xz * (v * v) + control * (2.0 * u * v) + self.to.xz * (u * u)
            }
            None => self.from.xz.lerp(self.to.xz, u),
        };
        let place = Place {
            xz,
            yaw_rad: lerp(self.from.yaw_rad, self.to.yaw_rad, u),
            pitch_rad: lerp(self.from.pitch_rad, self.to.pitch_rad, u),
        };
        (place, self.height_at(s))
    }
}

/// `6x⁵ − 15x⁴ + 10x³` on `x` clamped to `0…1`: from 0 to 1 with no slope or curvature at either end.
pub fn smootherstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (x * (6.0 * x - 15.0) + 10.0)
}

/// Piecewise values joined by smootherstep at `time_s`: `keys` are `(time_s, value)` in time order
/// and `index` the last key at or before `time_s`; a key at `-∞` holds its value until the next.
pub fn eased(keys: &[(f64, f32)], index: usize, time_s: f64) -> f32 {
    let Some(&(t0, v0)) = keys.get(index) else {
        return keys.last().map_or(0.0, |k| k.1);
    };
    if time_s <= t0 {
        return v0;
    }
    match keys.get(index + 1) {
        Some(&(t1, v1)) if time_s >= t1 => v1,
        Some(&(t1, v1)) if (t1 - t0).is_finite() && t1 > t0 => {
            lerp(v0, v1, smootherstep(((time_s - t0) / (t1 - t0)) as f32))
        }
        _ => v0,
    }
}

/// A raised-cosine dip centred at `centre_s`, `depth_m` deep at its centre and 0 from
/// `half_width_s` away: bumps one beat apart with half a beat of half-width tile into a smooth
/// periodic bounce, and neighbours of different depths still meet smoothly at zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump {
    /// Its centre, seconds.
    pub centre_s: f64,
    /// Half its width, seconds.
    pub half_width_s: f64,
    /// Its depth at the centre, metres.
    pub depth_m: f32,
}

impl Bump {
    /// Its depth at `time_s`, metres (0 outside it).
    pub fn at(&self, time_s: f64) -> f32 {
        let d = (time_s - self.centre_s).abs();
        if d >= self.half_width_s || self.half_width_s <= 0.0 {
            return 0.0;
        }
        let c = (std::f64::consts::PI * d / self.half_width_s).cos() as f32;
        self.depth_m * 0.5 * (1.0 + c)
    }
}

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}
