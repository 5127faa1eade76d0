//! Grounding: dancers stand on the floor. After each step of a [`Body`], [`Ground::apply`] moves
//! the root translation so that the body rests on its contact joints (feet, paws, a plant's root)
//! and the contacts that carry weight do not slide.
//!
//! Touch this to change how bodies meet the floor. The rule, in two parts:
//!
//! * **Height.** The root's height follows the contacts: the lowest contact joint is put on the
//!   floor, so bending the knees lowers the hips instead of lifting the feet, and pointing a foot
//!   lifts the body onto its toes. The "lowest" is a soft minimum over
//!   [`GroundSettings::softness_m`] (1 mm), so weight rolling from heel to toe moves the hips
//!   smoothly; a flat foot sits exactly on the floor, and a contact never sinks more than about
//!   the softness. Only joints marked `contact` count (a kneeling model marks its knees); a plant's
//!   contact is its root joint, which rotations never move, so a plant stays rooted.
//! * **No sliding.** Each contact carries a share of the weight: full on the floor, fading to none
//!   [`GroundSettings::contact_threshold_m`] (5 mm) above the lowest contact, and shrinking as it
//!   slides relative to the body (half at [`GroundSettings::slide_speed_m_s`], 2 cm/s). Every step
//!   the root moves against the weighted mean of the contacts' motion relative to the body, so a
//!   foot that carries weight stays where it is, and when one foot slides out in a tendu while the
//!   other stands, the standing one keeps its place and the sliding one slides. A small
//!   [`GroundSettings::stay_weight`] stands for "the root keeps its place" when no contact stands
//!   firmly (a kick from the only foot on the floor), so the body is not flung along. A contact is
//!   *planted* while it carries at least half weight.
//!
//! Why a root shift and not the spring model's fixed joints (paper §4.1.2): fixing the feet in the
//! spring model would rewrite the leg rotations the elastic model and the choreography produced,
//! costs a relaxation of every spring (≈17 rounds on the human) per step at 1 kHz, and breaks the
//! exact, frame-rate independent integration. A root shift keeps every joint rotation as danced,
//! costs O(contacts) per step, and its weights change continuously, which keeps the root free of
//! the jerk a hard switch between supporting feet would cause. Its limit: with only the root to
//! move, two planted feet whose legs move them apart cannot both stay put — the one moving faster
//! relative to the body gives way and slides.
//!
//! Nothing here allocates after [`Ground::new`].

use glam::{Vec2, Vec3};

use super::Body;
use crate::pose::Pose;
use crate::skeleton::{JointId, Skeleton};

/// How grounding behaves. Defaults suit every built-in model (metres, seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundSettings {
    /// Height of the floor, metres.
    pub floor_y_m: f32,
    /// A contact this far above the lowest one (metres) no longer carries weight; below, its share
    /// rises smoothly to full at the floor.
    pub contact_threshold_m: f32,
    /// Length over which the support height blends between contacts at nearly the same height
    /// (metres): the soft minimum that keeps the hips from jerking when weight rolls from heel to
    /// toe. The lowest contact sinks at most about this far into the floor.
    pub softness_m: f32,
    /// A contact sliding over the floor (relative to the body) faster than this (m/s) gives up its
    /// weight to the contacts that stand still.
    pub slide_speed_m_s: f32,
    /// How strongly the root keeps its place when no contact stands firmly (a weight added to
    /// "the root does not move"); 0 pins the root to whatever the contacts do.
    pub stay_weight: f32,
}

impl Default for GroundSettings {
    /// Floor at `y = 0`; weight carried within 5 mm of the lowest contact; 1 mm softness; a contact
    /// moving 2 cm/s relative to the body carries half weight; the root's own stay weight 0.05,
    /// which keeps a kick from flinging the body along and barely moves a standing foot.
    fn default() -> Self {
        Self {
            floor_y_m: 0.0,
            contact_threshold_m: 0.005,
            softness_m: 0.001,
            slide_speed_m_s: 0.02,
            stay_weight: 0.05,
        }
    }
}

/// The grounding state of one body: each contact's share of the weight.
#[derive(Clone, Debug)]
pub struct Ground {
    settings: GroundSettings,
    contacts: Vec<JointId>,
    /// Each contact's weight after the last [`Ground::apply`], `0…1`.
    weights: Vec<f32>,
    /// Contact positions relative to the root translation, this step and the last.
    relative: Vec<Vec3>,
    relative_prev: Vec<Vec3>,
    started: bool,
}

impl Ground {
    /// Grounding for `skeleton`'s contact joints (none: the body is left where it is).
    pub fn new(skeleton: &Skeleton, settings: GroundSettings) -> Self {
        let contacts: Vec<JointId> = skeleton.contacts().collect();
        let n = contacts.len();
        Self {
            settings,
            contacts,
            weights: vec![0.0; n],
            relative: vec![Vec3::ZERO; n],
            relative_prev: vec![Vec3::ZERO; n],
            started: false,
        }
    }

    /// The settings in force.
    pub fn settings(&self) -> &GroundSettings {
        &self.settings
    }

    /// The contact joints, in joint order.
    pub fn contacts(&self) -> &[JointId] {
        &self.contacts
    }

    /// The `i`-th contact's share of the weight (an index into [`Ground::contacts`]), `0…1`:
    /// 1 on the floor and standing still, falling as it lifts or slides.
    pub fn weight(&self, i: usize) -> f32 {
        self.weights[i]
    }

    /// Whether the `i`-th contact is planted: it carries at least half weight.
    pub fn is_planted(&self, i: usize) -> bool {
        self.weights[i] >= 0.5
    }

    /// The planted contact joints.
    pub fn planted(&self) -> impl Iterator<Item = JointId> + '_ {
        self.contacts
            .iter()
            .zip(&self.weights)
            .filter(|(_, w)| **w >= 0.5)
            .map(|(c, _)| *c)
    }

    /// Forgets the motion history (the next [`Ground::apply`] starts afresh).
    pub fn reset(&mut self) {
        self.weights.fill(0.0);
        self.started = false;
    }

    /// Grounds `body` after a step of `dt_s` seconds: sets its root translation (support on the
    /// floor, weight-carrying contacts held in place) and recomputes its kinematics.
    /// Allocates nothing.
    pub fn apply(&mut self, body: &mut Body, dt_s: f64) {
        if self.contacts.is_empty() {
            return;
        }
        let s = self.settings;
        let mut root = body.root_translation;
        let positions = body.positions();
        let mut lowest_y = f32::INFINITY;
        for (i, c) in self.contacts.iter().enumerate() {
            self.relative[i] = positions[c.index()] - root;
            lowest_y = lowest_y.min(self.relative[i].y);
        }
        if !self.started {
            self.relative_prev.copy_from_slice(&self.relative);
        }

        root.y = root_height(&s, &self.relative, lowest_y);

        // Sliding: each contact's weight is its nearness to the floor times how still it stands
        // relative to the body; the root moves against the weighted mean of their motion, so the
        // contacts carrying weight stay where they are.
        let mut total = 0.0f32;
        let mut moved = Vec2::ZERO;
        for i in 0..self.contacts.len() {
            let h = (self.relative[i].y - lowest_y) / s.contact_threshold_m.max(1e-6);
            let near = if h >= 1.0 {
                0.0
            } else {
                let x = 1.0 - h.max(0.0);
                x * x * (3.0 - 2.0 * x)
            };
            let step = xz(self.relative[i] - self.relative_prev[i]);
            let speed = if dt_s > 0.0 {
                step.length() / dt_s as f32
            } else {
                0.0
            };
            let still = 1.0 / (1.0 + (speed / s.slide_speed_m_s.max(1e-6)).powi(2));
            let w = near * still;
            self.weights[i] = w;
            total += w;
            moved += w * step;
        }
        if total + s.stay_weight > 0.0 {
            let shift = moved / (total + s.stay_weight);
            root.x -= shift.x;
            root.z -= shift.y;
        }
        self.relative_prev.copy_from_slice(&self.relative);
        self.started = true;
        body.set_root_translation(root);
    }
}

/// The root height that puts the contacts, at `relative` to the root (lowest `lowest_y`), on the
/// floor: a soft minimum of their heights (a mean weighted by exp(−h/softness)), which equals the
/// minimum whenever one contact is clearly lowest.
fn root_height(s: &GroundSettings, relative: &[Vec3], lowest_y: f32) -> f32 {
    let softness = s.softness_m.max(1e-6);
    let (mut sum_w, mut sum_wy) = (0.0f32, 0.0f32);
    for r in relative {
        let w = (-(r.y - lowest_y) / softness).exp();
        sum_w += w;
        sum_wy += w * (r.y - lowest_y);
    }
    s.floor_y_m - (lowest_y + sum_wy / sum_w)
}

/// A still pose grounded as [`Ground::apply`] grounds a dancing body on its first step: the root
/// height that puts its contacts on the floor (the horizontal root is kept; nothing slides in a
/// still pose). `pirouette pose` uses it, so a preset stands as it does in the dance.
pub fn ground_pose(skeleton: &Skeleton, settings: &GroundSettings, pose: &mut Pose) {
    let contacts: Vec<JointId> = skeleton.contacts().collect();
    if contacts.is_empty() {
        return;
    }
    let positions = pose.positions(skeleton);
    let root = pose.root_translation;
    let relative: Vec<Vec3> = contacts
        .iter()
        .map(|c| positions[c.index()] - root)
        .collect();
    let lowest_y = relative.iter().map(|r| r.y).fold(f32::INFINITY, f32::min);
    pose.root_translation.y = root_height(settings, &relative, lowest_y);
}

fn xz(v: Vec3) -> Vec2 {
    Vec2::new(v.x, v.z)
}

#[cfg(test)]
mod tests;
