//! Joint limits: a swing cone (optionally a one-way hinge) and a twist range, measured against the
//! joint's rest bone direction.
//!
//! Touch this to add a kind of limit. A local rotation `q` is split as `q = swing · twist`, `twist`
//! about the bone axis `t` (see [`crate::skeleton::Skeleton::bone_axis`]) and `swing` about an axis
//! perpendicular to it; each part is clamped and the two recomposed. The spring model projects onto
//! the limits after each round; the elastic model pulls back with a stiff soft limit.

use glam::{Quat, Vec3};

/// A one-way hinge: the part of the swing about `axis` stays within `[bend_min_rad, bend_max_rad]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hinge {
    /// Unit hinge axis in the parent's frame (at rest, the world's). Knees bend about +X.
    pub axis: Vec3,
    /// Smallest bend about `axis`, radians.
    pub bend_min_rad: f32,
    /// Largest bend about `axis`, radians.
    pub bend_max_rad: f32,
}

/// Range of motion of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit {
    /// Largest swing of the bone away from its rest direction, radians (the cone's half-angle). With
    /// a [`Hinge`], the largest swing *off* the hinge axis (the hinge's slack).
    pub swing_max_rad: f32,
    /// Smallest twist about the bone, radians.
    pub twist_min_rad: f32,
    /// Largest twist about the bone, radians.
    pub twist_max_rad: f32,
    /// Optional one-way hinge.
    pub hinge: Option<Hinge>,
}

impl JointLimit {
    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        let hinge_ok = self.hinge.is_none_or(|h| {
            h.axis.is_finite() && h.bend_min_rad.is_finite() && h.bend_max_rad.is_finite()
        });
        self.swing_max_rad.is_finite()
            && self.twist_min_rad.is_finite()
            && self.twist_max_rad.is_finite()
            && hinge_ok
    }

    /// The limit with every range opened by `margin_rad` at each end (swing, twist and bend).
    pub fn widened(&self, margin_rad: f32) -> JointLimit {
        JointLimit {
            swing_max_rad: self.swing_max_rad + margin_rad,
            twist_min_rad: self.twist_min_rad - margin_rad,
            twist_max_rad: self.twist_max_rad + margin_rad,
            hinge: self.hinge.map(|h| Hinge {
                bend_min_rad: h.bend_min_rad - margin_rad,
                bend_max_rad: h.bend_max_rad + margin_rad,
                ..h
            }),
        }
    }

    /// The rotation vector nearest `rotation` (local, relative to rest) that the limit allows, with
    /// `bone_axis` the unit twist axis. Returns `rotation` unchanged when it is allowed.
    pub fn project(&self, bone_axis: Vec3, rotation: Vec3) -> Vec3 {
        let (swing, twist) = swing_twist(bone_axis, rotation);
        let twist_c = twist.clamp(self.twist_min_rad, self.twist_max_rad);
        let swing_c = match self.hinge {
            Some(h) => {
                // The hinge axis is made perpendicular to the bone, so the swing splits cleanly.
                let axis = (h.axis - bone_axis * h.axis.dot(bone_axis))
                    .try_normalize()
                    .unwrap_or(h.axis);
                let bend = swing.dot(axis);
                let off = swing - axis * bend;
                axis * bend.clamp(h.bend_min_rad, h.bend_max_rad)
                    + off.clamp_length_max(self.swing_max_rad)
            }
            None => swing.clamp_length_max(self.swing_max_rad),
        };
        if swing_c == swing && twist_c == twist {
            return rotation;
        }
        let q = Quat::from_scaled_axis(swing_c) * Quat::from_axis_angle(bone_axis, twist_c);
        rotation_vector(q)
    }

    /// Radius of a ball of rotation vectors around rest that the limit surely allows (0 when rest
    /// is on the boundary, as for a hinge that bends one way): a rotation by `θ` swings the bone by
    /// at most `θ` and twists it by at most `θ`, so `|r| ≤ min(swing, twist range)` is allowed.
    /// Lets the integrator skip the exact test for most joints most of the time.
    pub fn inner_radius_rad(&self) -> f32 {
        let twist = (-self.twist_min_rad).min(self.twist_max_rad).max(0.0);
        match self.hinge {
            Some(h) => {
                let bend = (-h.bend_min_rad).min(h.bend_max_rad).max(0.0);
                self.swing_max_rad.min(twist).min(bend)
            }
            None => self.swing_max_rad.min(twist),
        }
    }

    /// Whether `rotation` lies within the limit (to `tolerance_rad`).
    pub fn allows(&self, bone_axis: Vec3, rotation: Vec3, tolerance_rad: f32) -> bool {
        let projected = self.project(bone_axis, rotation);
        rotation_vector(
            Quat::from_scaled_axis(projected).inverse() * Quat::from_scaled_axis(rotation),
        )
        .length()
            <= tolerance_rad
    }
}

/// Relative slack on the bounds of a hinge's swing angle in [`LimitTest::contains_quat`], for the
/// rounding of the bounds and of the angle they stand for (a few ulps; this is about 80).
const HINGE_BOUND_EPS: f32 = 1e-5;
/// Radians a bend must lie inside its hinge's range, by its bounds, to be allowed without the arc
/// tangent: far above the rounding of `2 atan2(s, m)` times the bend's direction (≈ 1e-6 rad).
const HINGE_BOUND_MARGIN_RAD: f32 = 1e-5;

/// A limit prepared for testing many rotations fast: the same answer as
/// [`JointLimit::project`] leaving a rotation unchanged, without inverse trigonometry for cones and
/// twist ranges. With `q = (w, v)` the rotation, `a = v·t` its part along the bone `t`:
/// the twist half-angle is `atan2(a, w)`, compared through its sine and cosine, and the swing
/// half-angle `β/2` has `cos(β/2) = √(w² + a²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitTest {
    limit: JointLimit,
    axis: Vec3,
    inner_sq: f32,
    cos_half_swing_sq: f32,
    /// `(sin, cos)` of half the largest swing (at most a half turn).
    half_swing: (f32, f32),
    twist_lo: (f32, f32),
    twist_hi: (f32, f32),
    /// The hinge axis made perpendicular to the bone (as [`JointLimit::project`] does).
    hinge_axis: Vec3,
}

impl LimitTest {
    /// Prepares `limit` about the unit `bone_axis`.
    pub fn new(limit: JointLimit, bone_axis: Vec3) -> Self {
        let half = |a: f32| (0.5 * a.clamp(-std::f32::consts::PI, std::f32::consts::PI)).sin_cos();
        let inner = limit.inner_radius_rad();
        let swing_half = (0.5 * limit.swing_max_rad).min(std::f32::consts::FRAC_PI_2);
        Self {
            limit,
            axis: bone_axis,
            inner_sq: inner * inner,
            cos_half_swing_sq: swing_half.cos().powi(2),
            half_swing: swing_half.sin_cos(),
            twist_lo: half(limit.twist_min_rad),
            twist_hi: half(limit.twist_max_rad),
            hinge_axis: limit.hinge.map_or(Vec3::ZERO, |h| {
                (h.axis - bone_axis * h.axis.dot(bone_axis))
                    .try_normalize()
                    .unwrap_or(h.axis)
            }),
        }
    }

    /// The limit itself.
    pub fn limit(&self) -> &JointLimit {
        &self.limit
    }

    /// Whether `rotation` is allowed (exactly as [`JointLimit::project`] would leave it).
    #[inline]
    pub fn contains(&self, rotation: Vec3) -> bool {
        if rotation.length_squared() <= self.inner_sq {
            return true;
        }
        self.contains_quat(Quat::from_scaled_axis(rotation))
    }

    /// Squared radius of the ball of rotation vectors the limit surely allows
    /// ([`JointLimit::inner_radius_rad`]).
    #[inline]
    pub fn inner_radius_sq(&self) -> f32 {
        self.inner_sq
    }

    /// [`LimitTest::contains`] for a rotation already turned into a quaternion.
    #[inline]
    pub fn contains_quat(&self, mut q: Quat) -> bool {
        if q.w < 0.0 {
            q = -q;
        }
        let along = Vec3::new(q.x, q.y, q.z).dot(self.axis);
        // Twist half-angle α = atan2(along, w) ∈ (−π/2, π/2]; α ≤ hi ⇔ along·cos hi ≤ w·sin hi.
        let (sin_hi, cos_hi) = self.twist_hi;
        let (sin_lo, cos_lo) = self.twist_lo;
        let twist_ok = along * cos_hi <= q.w * sin_hi && along * cos_lo >= q.w * sin_lo;
        if !twist_ok {
            return false;
        }
        let Some(hinge) = self.limit.hinge else {
            // Swing β ≤ max ⇔ cos²(β/2) = w² + along² ≥ cos²(max/2).
            return q.w * q.w + along * along >= self.cos_half_swing_sq;
        };
        // The swing part q·twist⁻¹ = (m, (w (v − a t) − a (v × t)) / m), m = √(w² + a²).
        let v = Vec3::new(q.x, q.y, q.z);
        let m = (q.w * q.w + along * along).sqrt();
        let swing_v = (q.w * (v - along * self.axis) - along * v.cross(self.axis)) / m;
        let sin_half = swing_v.length();
        let (bend, off) = if sin_half < 1e-9 {
            (0.0, 0.0)
        } else {
            let dir = swing_v / sin_half;
            let along_hinge = dir.dot(self.hinge_axis);
            let across = (dir - along_hinge * self.hinge_axis).length();
            // The swing angle is `2 atan(τ)`, `τ = sin_half / m`, and `τ − τ³/3 ≤ atan τ ≤ τ`:
            // a bend and an off-plane part inside the range by more than rounding within those
            // bounds need no arc tangent (joints well inside their hinge, nearly every test).
            let tan_half = sin_half / m;
            let (low, high) = (
                2.0 * (tan_half - tan_half * tan_half * tan_half / 3.0) * (1.0 - HINGE_BOUND_EPS),
                2.0 * tan_half * (1.0 + HINGE_BOUND_EPS),
            );
            let (bend_low, bend_high) = if along_hinge >= 0.0 {
                (low * along_hinge, high * along_hinge)
            } else {
                (high * along_hinge, low * along_hinge)
            };
            if bend_low >= hinge.bend_min_rad + HINGE_BOUND_MARGIN_RAD
                && bend_high <= hinge.bend_max_rad - HINGE_BOUND_MARGIN_RAD
                && high * across <= self.limit.swing_max_rad - HINGE_BOUND_MARGIN_RAD
            {
                return true;
            }
            let angle = 2.0 * sin_half.atan2(m);
            (angle * along_hinge, angle * across)
        };
        bend >= hinge.bend_min_rad && bend <= hinge.bend_max_rad && off <= self.limit.swing_max_rad
    }

    /// [`JointLimit::project`] on quaternions: the allowed rotation nearest `q` (the same rotation
    /// to rounding), or `None` where the limit leaves `q` as it is. `q = swing · twist` is split as
    /// [`LimitTest::contains_quat`] does; a twist or cone swing out of range is replaced by the
    /// bound's half-angle sine and cosine, kept from [`LimitTest::new`], so a cone and a twist range
    /// cost no trigonometry. A hinge clamps its bend and off-plane parts of the swing's rotation
    /// vector as [`JointLimit::project`] does (one arc tangent, and one sine and cosine when it
    /// clamps). A swing within rounding of a half turn, where the twist has no direction, goes
    /// through [`JointLimit::project`].
    pub fn project_quat(&self, mut q: Quat) -> Option<Quat> {
        if q.w < 0.0 {
            q = -q;
        }
        let t = self.axis;
        let v = Vec3::new(q.x, q.y, q.z);
        let along = v.dot(t);
        let m_sq = q.w * q.w + along * along;
        if m_sq < 1e-12 {
            let r = rotation_vector(q);
            let allowed = self.limit.project(t, r);
            return (allowed != r).then(|| Quat::from_scaled_axis(allowed));
        }
        let m = m_sq.sqrt();
        // Twist half-angle α = atan2(along, w) ∈ [−π/2, π/2], compared through sines and cosines.
        let (sin_hi, cos_hi) = self.twist_hi;
        let (sin_lo, cos_lo) = self.twist_lo;
        let twist_bound = if along * cos_hi > q.w * sin_hi {
            Some((sin_hi, cos_hi))
        } else if along * cos_lo < q.w * sin_lo {
            Some((sin_lo, cos_lo))
        } else {
            None
        };
        let twist = match twist_bound {
            Some((sin, cos)) => Quat::from_xyzw(sin * t.x, sin * t.y, sin * t.z, cos),
            None => {
                let (c, s) = (q.w / m, along / m);
                Quat::from_xyzw(s * t.x, s * t.y, s * t.z, c)
            }
        };
        // The swing q·twist⁻¹ = (m, (w (v − a t) − a (v × t)) / m): half-angle cosine m.
        let swing_v = (q.w * (v - along * t) - along * v.cross(t)) / m;
        let sin_half = swing_v.length();
        let swing = match self.limit.hinge {
            None => {
                let (sin_max, cos_max) = self.half_swing;
                // β/2 > max/2 ⇔ sin(β/2) cos(max/2) > cos(β/2) sin(max/2), both in [0, π/2].
                (sin_half * cos_max > m * sin_max).then(|| {
                    let dir = swing_v / sin_half;
                    Quat::from_xyzw(sin_max * dir.x, sin_max * dir.y, sin_max * dir.z, cos_max)
                })
            }
            Some(hinge) => {
                let h = self.hinge_axis;
                let swing = if sin_half < 1e-9 {
                    Vec3::ZERO
                } else {
                    swing_v * (2.0 * sin_half.atan2(m) / sin_half)
                };
                let bend = swing.dot(h);
                let off = swing - h * bend;
                let bend_c = bend.clamp(hinge.bend_min_rad, hinge.bend_max_rad);
                let off_c = off.clamp_length_max(self.limit.swing_max_rad);
                (bend_c != bend || off_c != off).then(|| Quat::from_scaled_axis(h * bend_c + off_c))
            }
        };
        if swing.is_none() && twist_bound.is_none() {
            return None;
        }
        let swing = swing.unwrap_or_else(|| Quat::from_xyzw(swing_v.x, swing_v.y, swing_v.z, m));
        Some(swing * twist)
    }

    /// The nearest allowed rotation ([`JointLimit::project`]).
    #[inline]
    pub fn project(&self, rotation: Vec3) -> Vec3 {
        if self.contains(rotation) {
            rotation
        } else {
            self.limit.project(self.axis, rotation)
        }
    }
}

/// Splits a local rotation (rotation vector) into a swing rotation vector perpendicular to `axis`
/// and a twist angle about `axis` (radians, in `(-π, π]`), so that `q = swing · twist`.
pub fn swing_twist(axis: Vec3, rotation: Vec3) -> (Vec3, f32) {
    let mut q = Quat::from_scaled_axis(rotation);
    if q.w < 0.0 {
        q = -q;
    }
    let v = Vec3::new(q.x, q.y, q.z);
    let along = v.dot(axis);
    let twist_angle = 2.0 * along.atan2(q.w);
    let twist = Quat::from_axis_angle(axis, twist_angle);
    let swing = q * twist.inverse();
    (rotation_vector(swing), wrap_angle(twist_angle))
}

/// The shortest rotation vector (angle in `[0, π]`) of a unit quaternion.
pub fn rotation_vector(q: Quat) -> Vec3 {
    let q = if q.w < 0.0 { -q } else { q };
    q.to_scaled_axis()
}

fn wrap_angle(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let mut a = a % tau;
    if a > std::f32::consts::PI {
        a -= tau;
    } else if a <= -std::f32::consts::PI {
        a += tau;
    }
    a
}

#[cfg(test)]
mod tests;
