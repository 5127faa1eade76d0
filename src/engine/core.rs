//! The engine's core: one dancer performing a timeline with live triggers layered on top, as a
//! plain struct the caller steps (no threads, no clock). The real-time thread ([`super::Engine`])
//! wraps it; tests and export drive it directly, so the same inputs give the same motion.
//!
//! Touch this to change what a live message does. Per message ([`EngineCore::midi`]): a bound key's
//! note-on layers its posture (extent from the velocity) over the dance, or, for a key bound to a
//! step, asks for the step ([`LiveEffect::Step`]: the engine has its floor plan laid off the
//! real-time thread, see [`crate::choreo::live_steps`]); its note-off releases a posture
//! (held while the sustain pedal, CC 64, is down); the mod wheel (CC 1) scales stiffness and CC 74
//! damping by `4^((v − 64)/64)`; pitch bend blows wind along ±X up to the key map's
//! `wind_max_m_s`, on top of the wind set; reset all controllers (CC 121) brings stiffness,
//! damping and wind back to what the caller set and lifts the pedal. The values in effect, and
//! which controller set each, are [`EngineCore::live_controls`]. Nothing here allocates after
//! construction.

use std::sync::Arc;

use glam::Vec3;

use super::controls::{ControlSource, LiveControls};
use crate::choreo::perform::Performer;
use crate::midi::keymap::KeyMap;
use crate::model::file::Model;
use crate::physics::wind::Wind;
use crate::pose::Pose;

/// Postures that can be held live at once (more presses replace the oldest).
pub const MAX_LIVE_LAYERS: usize = 16;

/// Where a live layer came from: a MIDI key, or another trigger (the studio, the computer
/// keyboard).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TriggerId {
    /// MIDI key 0–127 (any channel).
    Key(u8),
    /// Any other source's own number.
    Other(u16),
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct LiveLayer {
    id: TriggerId,
    posture: usize,
    extent: f32,
    /// Released while the sustain pedal was down: goes when the pedal comes up.
    pedal_held: bool,
    order: u64,
}

/// What a live message did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LiveEffect {
    /// Nothing (an unbound key, a message the engine does not use).
    None,
    /// Layered a posture (pool index).
    Triggered(usize),
    /// Released a posture (pool index).
    Released(usize),
    /// Changed stiffness, damping, wind or the pedal.
    Control,
    /// Asked for a step (an index into the model's footwork steps).
    Step(usize),
}

/// A performer plus live layers, key map and controllers.
#[derive(Clone, Debug)]
pub struct EngineCore {
    model: Arc<Model>,
    performer: Box<Performer>,
    keymap: KeyMap,
    layers: [Option<LiveLayer>; MAX_LIVE_LAYERS],
    presses: u64,
    sustain: bool,
    /// The stiffness and damping scales the caller set (what reset all controllers returns to).
    setting_scales: (f64, f64),
    /// The wind the caller set (what pitch bend adds to).
    base_wind: Wind,
    /// The pitch wheel, −1 (down) to 1 (up).
    bend: f32,
    /// The scales and wind in effect.
    controls: LiveControls,
    scratch: Pose,
}

impl EngineCore {
    /// A core playing `performer` (built for `model`), keys mapped by `keymap`.
    pub fn new(model: Arc<Model>, performer: Box<Performer>, keymap: KeyMap) -> Self {
        let n = model.skeleton.len();
        let base_wind = performer.body().wind;
        Self {
            model,
            performer,
            keymap,
            layers: [None; MAX_LIVE_LAYERS],
            presses: 0,
            sustain: false,
            setting_scales: (1.0, 1.0),
            base_wind,
            bend: 0.0,
            controls: LiveControls::settled(base_wind),
            scratch: Pose::rest(n),
        }
    }

    /// The model danced.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The performer (time, body, pose).
    pub fn performer(&self) -> &Performer {
        &self.performer
    }

    /// The key map.
    pub fn keymap(&self) -> &KeyMap {
        &self.keymap
    }

    /// Swaps in another key map; returns the old one (to be dropped elsewhere).
    pub fn replace_keymap(&mut self, mut keymap: Box<KeyMap>) -> Box<KeyMap> {
        std::mem::swap(&mut self.keymap, &mut *keymap);
        keymap
    }

    /// Swaps in another floor plan and its cursor (live steps; see
    /// [`Performer::swap_floor_plan`]): the old ones come back in `plan` and `cursor`.
    pub fn swap_floor_plan(
        &mut self,
        plan: &mut Arc<crate::choreo::floor::FloorPlan>,
        cursor: &mut crate::choreo::floor::FloorCursor,
    ) -> bool {
        self.performer.swap_floor_plan(plan, cursor)
    }

    /// Swaps in another performer (a seek, a loop wrap, a new timeline), keeping the live layers,
    /// controllers, wind and held pose; returns the old one (to be dropped elsewhere).
    pub fn replace_performer(&mut self, mut performer: Box<Performer>) -> Box<Performer> {
        // The wind is live, as the controllers are: it blows on through seeks and new dances
        // (whose settings may predate the last change).
        std::mem::swap(&mut self.performer, &mut performer);
        self.apply_controls();
        self.refresh_overlay();
        performer
    }

    /// The stiffness and damping scales and the wind in effect, and who set each.
    pub fn live_controls(&self) -> LiveControls {
        self.controls
    }

    /// Hands the controls in effect to the performer.
    fn apply_controls(&mut self) {
        self.apply_dynamics();
        self.performer.set_wind(self.controls.wind);
    }

    /// The wind set, bent by the pitch wheel: along ±X, stronger by the bend's share of the key
    /// map's `wind_max_m_s` (a bend within 0.05 m/s of centre leaves the setting's wind).
    fn bend_wind(&mut self) {
        let push = self.bend * self.keymap.wind_max_m_s;
        let (wind, from) = if push.abs() > 0.05 {
            let bent = Wind::new(
                Vec3::X * push.signum(),
                self.base_wind.strength_m_s + push.abs(),
                self.base_wind.gustiness.max(0.3),
            );
            (bent, ControlSource::PitchBend)
        } else {
            (self.base_wind, ControlSource::Setting)
        };
        self.controls.wind = wind;
        self.controls.wind_from = from;
        self.performer.set_wind(wind);
    }

    /// Stiffness × `scale` from now on, as set by `from`.
    fn set_stiffness_scale(&mut self, scale: f64, from: ControlSource) {
        self.controls.stiffness_scale = scale;
        self.controls.stiffness_from = from;
        self.apply_dynamics();
    }

    /// Damping × `scale` from now on, as set by `from`.
    fn set_damping_scale(&mut self, scale: f64, from: ControlSource) {
        self.controls.damping_scale = scale;
        self.controls.damping_from = from;
        self.apply_dynamics();
    }

    /// Hands the scales in effect to the performer.
    fn apply_dynamics(&mut self) {
        self.performer
            .set_live_dynamics(self.controls.stiffness_scale, self.controls.damping_scale);
    }

    /// Performed time, seconds.
    pub fn time_s(&self) -> f64 {
        self.performer.time_s()
    }

    /// One internal step (1 ms at the default rate).
    pub fn step(&mut self) {
        self.performer.step();
    }

    /// Writes the pose now into `pose` (model's joint count).
    pub fn write_pose(&self, pose: &mut Pose) {
        self.performer.write_pose(pose);
    }

    /// Layers posture `posture` (pool index) at `extent` over the dance, as `id`.
    pub fn trigger(&mut self, id: TriggerId, posture: usize, extent: f32) -> LiveEffect {
        if posture >= self.model.pool.len() {
            return LiveEffect::None;
        }
        self.presses += 1;
        let layer = LiveLayer {
            id,
            posture,
            extent: if extent.is_finite() {
                extent.clamp(0.0, 2.0)
            } else {
                1.0
            },
            pedal_held: false,
            order: self.presses,
        };
        // The same id again replaces its layer; else a free slot; else the oldest.
        let slot = self
            .layers
            .iter()
            .position(|l| l.is_some_and(|l| l.id == id))
            .or_else(|| self.layers.iter().position(Option::is_none))
            .unwrap_or_else(|| {
                let mut oldest = 0;
                for (i, l) in self.layers.iter().enumerate() {
                    if l.is_some_and(|l| Some(l.order) < self.layers[oldest].map(|o| o.order)) {
                        oldest = i;
                    }
                }
                oldest
            });
        self.layers[slot] = Some(layer);
        self.refresh_overlay();
        LiveEffect::Triggered(posture)
    }

    /// Releases what `id` triggered (kept while the sustain pedal is down).
    pub fn release(&mut self, id: TriggerId) -> LiveEffect {
        let Some(slot) = self
            .layers
            .iter()
            .position(|l| l.is_some_and(|l| l.id == id && !l.pedal_held))
        else {
            return LiveEffect::None;
        };
        let posture = self.layers[slot].map_or(0, |l| l.posture);
        if self.sustain {
            if let Some(l) = &mut self.layers[slot] {
                l.pedal_held = true;
            }
            return LiveEffect::None;
        }
        self.layers[slot] = None;
        self.refresh_overlay();
        LiveEffect::Released(posture)
    }

    /// Sustain pedal down or up (up releases what it held).
    pub fn set_sustain(&mut self, down: bool) {
        self.sustain = down;
        if !down && self.layers.iter().any(|l| l.is_some_and(|l| l.pedal_held)) {
            for l in &mut self.layers {
                if l.is_some_and(|l| l.pedal_held) {
                    *l = None;
                }
            }
            self.refresh_overlay();
        }
    }

    /// The live stiffness scale the caller sets (1: the dance's own), in effect until the mod
    /// wheel moves.
    pub fn set_live_stiffness(&mut self, scale: f64) {
        self.setting_scales.0 = scale;
        self.set_stiffness_scale(scale, ControlSource::Setting);
    }

    /// The live damping scale the caller sets (1: the dance's own), in effect until CC 74 moves.
    pub fn set_live_damping(&mut self, scale: f64) {
        self.setting_scales.1 = scale;
        self.set_damping_scale(scale, ControlSource::Setting);
    }

    /// The wind from now on (also the base that pitch bend adds to: a bend held stays on it).
    pub fn set_wind(&mut self, wind: Wind) {
        self.base_wind = wind;
        self.bend_wind();
    }

    /// Holds the body at `pose` (posing) or lets it dance again (`None`).
    pub fn hold_pose(&mut self, pose: Option<&Pose>) {
        self.performer.hold_pose(pose);
    }

    /// The posture index of every live layer, oldest first (at most [`MAX_LIVE_LAYERS`]).
    pub fn live_postures(&self) -> impl Iterator<Item = (usize, f32)> + use<> {
        in_press_order(&self.layers)
    }

    fn refresh_overlay(&mut self) {
        if self.layers.iter().all(Option::is_none) {
            self.performer.set_overlay(None);
            return;
        }
        self.scratch.rotations.fill(Vec3::ZERO);
        for (posture, extent) in in_press_order(&self.layers) {
            self.model.pool.postures()[posture].apply_layer(&mut self.scratch, extent);
        }
        self.performer.set_overlay(Some(&self.scratch.rotations));
    }

    /// Applies one live MIDI channel message (see the module docs).
    pub fn midi(&mut self, bytes: [u8; 3]) -> LiveEffect {
        let [status, d1, d2] = bytes;
        match status & 0xF0 {
            0x90 if d2 > 0 => match self.keymap.binding(d1) {
                None if let Some(step) = self.keymap.step_binding(d1) => LiveEffect::Step(step),
                Some(b) => {
                    let extent = self.keymap.extent(b, d2);
                    self.trigger(TriggerId::Key(d1), b.posture, extent)
                }
                None => LiveEffect::None,
            },
            0x80 | 0x90 => self.release(TriggerId::Key(d1)),
            0xB0 => match d1 {
                64 => {
                    self.set_sustain(d2 >= 64);
                    LiveEffect::Control
                }
                1 => {
                    self.set_stiffness_scale(controller_scale(d2), ControlSource::ModWheel);
                    LiveEffect::Control
                }
                74 => {
                    self.set_damping_scale(controller_scale(d2), ControlSource::Cc74);
                    LiveEffect::Control
                }
                121 => {
                    let (k, c) = self.setting_scales;
                    self.set_stiffness_scale(k, ControlSource::Setting);
                    self.set_damping_scale(c, ControlSource::Setting);
                    self.bend = 0.0;
                    self.bend_wind();
                    self.set_sustain(false);
                    LiveEffect::Control
                }
                120 | 123 => {
                    self.layers = [None; MAX_LIVE_LAYERS];
                    self.sustain = false;
                    self.refresh_overlay();
                    LiveEffect::Control
                }
                _ => LiveEffect::None,
            },
            0xE0 => {
                self.bend = ((i32::from(d2) << 7 | i32::from(d1)) - 8192) as f32 / 8192.0;
                self.bend_wind();
                LiveEffect::Control
            }
            _ => LiveEffect::None,
        }
    }
}

/// The live layers' postures and extents, oldest press first (a fixed array sorted on the stack:
/// nothing allocates).
fn in_press_order(
    layers: &[Option<LiveLayer>; MAX_LIVE_LAYERS],
) -> impl Iterator<Item = (usize, f32)> + use<> {
    let mut order = [(u64::MAX, 0usize, 0.0f32); MAX_LIVE_LAYERS];
    for (slot, layer) in order.iter_mut().zip(layers) {
        if let Some(l) = layer {
            *slot = (l.order, l.posture, l.extent);
        }
    }
    order.sort_unstable_by_key(|o| o.0);
    order
        .into_iter()
        .take_while(|o| o.0 != u64::MAX)
        .map(|o| (o.1, o.2))
}

/// A controller value 0–127 as a scale `4^((v − 64)/64)`: ¼ at 0, 1 at 64, ≈ 4 at 127.
pub fn controller_scale(value: u8) -> f64 {
    4f64.powf((f64::from(value.min(127)) - 64.0) / 64.0)
}

#[cfg(test)]
mod tests;
