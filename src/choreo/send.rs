//! When each keyframe's target is sent: one lead ahead of its landing, the lead being the rise
//! time of the slowest joint it moves ([`super::lead_s`]), so that the pose *arrives* on its beat
//! (docs/design.md, *Landing on the beat*).
//!
//! Touch this to change how far ahead targets go. Rise times are computed once per joint and
//! style; send times never go below 0 nor before the previous keyframe's, so
//! keyframes keep their order.

use super::lead_s;
use super::perform::{DEFAULT_TEMPO_FIT, MAX_TEMPO_FIT_SCALE};
use super::timeline::Keyframe;
use crate::model::file::Model;
use crate::physics::elastic::{JointDynamics, Style};
use crate::pose::Layer;

/// Sets send times in time order. Where `recompute[i]`, a keyframe is sent when the previous one
/// lands (the first: at time 0), but never earlier than its slowest moved joint's rise time can be
/// stretched to fill ([`MAX_TEMPO_FIT_SCALE`] / [`DEFAULT_TEMPO_FIT`] rise times, so a pause does
/// not start a move seconds early). The performer then fits each response so that its rise time is
/// [`DEFAULT_TEMPO_FIT`] of that lead: the target is sent one (fitted) rise time ahead, the pose
/// arrives on its beat still moving into it, and the body's speed dips — where viewers and the Beat
/// Alignment Score see the beat — fall on the beats. A rest keyframe moves the joints of the one
/// before it. Every send time is then clamped to `[previous send time, time_s]` and to ≥ 0, and
/// rounded to the microsecond (so a saved timeline reads back identical). `keyframes` must be
/// sorted by `time_s`.
pub fn assign_send_times(keyframes: &mut [Keyframe], model: &Model, recompute: &[bool]) {
    let mut leads = Leads::new(model);
    let mut previous_send = 0.0f64;
    let mut previous_landing = 0.0f64;
    for i in 0..keyframes.len() {
        if recompute.get(i).copied().unwrap_or(true) {
            let moving = if keyframes[i].layers.is_empty() && i > 0 {
                keyframes[i - 1].layers.clone()
            } else {
                keyframes[i].layers.clone()
            };
            let longest =
                leads.lead_s(&moving, keyframes[i].style) * MAX_TEMPO_FIT_SCALE / DEFAULT_TEMPO_FIT;
            let gap = (keyframes[i].time_s - previous_landing).max(0.0);
            keyframes[i].send_s = round_us(keyframes[i].time_s - gap.min(longest));
        }
        let k = &mut keyframes[i];
        let send = k.send_s.max(previous_send).max(0.0).min(k.time_s);
        k.send_s = send;
        previous_send = send;
        previous_landing = k.time_s;
    }
}

/// A time rounded to the microsecond.
fn round_us(t: f64) -> f64 {
    (t * 1e6).round() / 1e6
}

/// How far ahead of its landing a keyframe with `layers` and `style` is sent: the largest
/// [`super::lead_s`] (rise time) over the joints its postures move, each joint's dynamics restyled
/// by `style`; for a mix that moves nothing, the model's default dynamics restyled.
pub fn keyframe_lead_s(model: &Model, layers: &[Layer], style: Option<Style>) -> f64 {
    Leads::new(model).lead_s(layers, style)
}

/// Rise times of every joint under every style, computed once each.
struct Leads<'m> {
    model: &'m Model,
    dynamics: Vec<JointDynamics>,
    /// Per joint: unstyled, then one per [`Style::ALL`]; NaN until computed.
    cache: Vec<[f64; 6]>,
}

impl<'m> Leads<'m> {
    fn new(model: &'m Model) -> Self {
        let dynamics = model.joint_dynamics();
        let cache = vec![[f64::NAN; 6]; dynamics.len()];
        Self {
            model,
            dynamics,
            cache,
        }
    }

    fn styled(d: &JointDynamics, style: Option<Style>) -> JointDynamics {
        style.map_or(*d, |s| d.styled(s))
    }

    fn joint(&mut self, joint: usize, style: Option<Style>) -> f64 {
        let slot = style.map_or(0, |s| {
            1 + Style::ALL.iter().position(|&x| x == s).unwrap_or(0)
        });
        let cached = self.cache[joint][slot];
        if !cached.is_nan() {
            return cached;
        }
        let lead = lead_s(&Self::styled(&self.dynamics[joint], style));
        self.cache[joint][slot] = lead;
        lead
    }

    fn lead_s(&mut self, layers: &[Layer], style: Option<Style>) -> f64 {
        let mut lead: Option<f64> = None;
        for layer in layers {
            let Some(posture) = self.model.pool.get(&layer.posture) else {
                continue;
            };
            for &(id, r) in &posture.rotations {
                if r.length() * layer.extent > 0.0 {
                    let l = self.joint(id.index(), style);
                    lead = Some(lead.map_or(l, |m| m.max(l)));
                }
            }
        }
        lead.unwrap_or_else(|| lead_s(&Self::styled(&self.model.dynamics, style)))
    }
}
