//! The engine's core: one dancer performing a timeline with live triggers layered on top, as a
//! plain struct the caller steps (no threads, no clock). The real-time thread ([`super::Engine`])
//! wraps it; tests and export drive it directly, so the same inputs give the same motion.
//!
//! Touch this to change what a live message does. Per message ([`EngineCore::midi`]): a bound key's
//! note-on layers its posture (extent from the velocity) over the dance; its note-off releases it
//! (held while the sustain pedal, CC 64, is down); the mod wheel (CC 1) scales stiffness and CC 74
//! damping by `4^((v − 64)/64)`; pitch bend blows wind along ±X up to the key map's
//! `wind_max_m_s`. Nothing here allocates after construction.

use std::sync::Arc;

use glam::Vec3;

use crate::choreo::perform::Performer;
use crate::midi::keymap::KeyMap;
use crate::model::file::Model;
use crate::physics::wind::Wind;
use crate::pose::Pose;

/// Postures that can be held live at once (more presses replace the oldest).
pub const MAX_LIVE_LAYERS: usize = 16;

/// Where a live layer came from: a MIDI key, or another trigger (the studio, the computer keyboard).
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
    stiffness_scale: f64,
    damping_scale: f64,
    base_wind: Wind,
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
            stiffness_scale: 1.0,
            damping_scale: 1.0,
            base_wind,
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

    /// Swaps in another performer (a seek, a loop wrap, a new timeline), keeping the live layers,
    /// controllers, wind and held pose; returns the old one (to be dropped elsewhere).
    pub fn replace_performer(&mut self, mut performer: Box<Performer>) -> Box<Performer> {
        // The wind is live, as the controllers are: it blows on through seeks and new dances
        // (whose settings may predate the last change).
        let wind = self.performer.body().wind;
        std::mem::swap(&mut self.performer, &mut performer);
        self.performer
            .set_live_dynamics(self.stiffness_scale, self.damping_scale);
        self.apply_wind(wind);
        self.refresh_overlay();
        performer
    }

    fn apply_wind(&mut self, wind: Wind) {
        self.performer.set_wind(wind);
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

    /// Live stiffness and damping scales (1: the dance's own).
    pub fn set_live_dynamics(&mut self, stiffness_scale: f64, damping_scale: f64) {
        self.stiffness_scale = stiffness_scale;
        self.damping_scale = damping_scale;
        self.performer
            .set_live_dynamics(stiffness_scale, damping_scale);
    }

    /// The wind from now on (also the base that pitch bend adds to).
    pub fn set_wind(&mut self, wind: Wind) {
        self.base_wind = wind;
        self.apply_wind(wind);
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
                    let k = controller_scale(d2);
                    self.set_live_dynamics(k, self.damping_scale);
                    LiveEffect::Control
                }
                74 => {
                    let c = controller_scale(d2);
                    self.set_live_dynamics(self.stiffness_scale, c);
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
                let bend = ((i32::from(d2) << 7 | i32::from(d1)) - 8192) as f32 / 8192.0;
                let mut wind = self.base_wind;
                let push = bend * self.keymap.wind_max_m_s;
                if push.abs() > 0.05 {
                    wind = Wind::new(
                        Vec3::X * push.signum(),
                        self.base_wind.strength_m_s + push.abs(),
                        wind.gustiness.max(0.3),
                    );
                }
                self.apply_wind(wind);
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
mod tests {
    use super::*;
    use crate::choreo::perform::PerformerSettings;
    use crate::choreo::timeline::Timeline;
    use crate::model::builtin;

    fn core() -> EngineCore {
        let model = Arc::new(builtin::load("human").unwrap());
        let timeline = Timeline {
            model: "human".into(),
            song: None,
            keyframes: Vec::new(),
        };
        let performer =
            Box::new(Performer::new(&model, &timeline, PerformerSettings::default()).unwrap());
        let keymap = KeyMap::default_for(&model.pool);
        EngineCore::new(model, performer, keymap)
    }

    fn run(core: &mut EngineCore, seconds: f64) {
        for _ in 0..(seconds * 1000.0) as usize {
            core.step();
        }
    }

    /// Largest angle between the body's joints and `pose`, radians.
    fn off_by(core: &EngineCore, target: &Pose) -> f32 {
        let mut now = Pose::rest(core.model().skeleton.len());
        core.write_pose(&mut now);
        now.max_angle_to(target)
    }

    #[test]
    fn a_key_layers_its_posture_and_note_off_releases_it() {
        let mut core = core();
        let model = Arc::clone(core.model());
        let rest = Pose::rest(model.skeleton.len());
        let b = core.keymap().binding(62).unwrap();
        let posture = &model.pool.postures()[b.posture];
        let extent = core.keymap().extent(b, 64);
        let target = posture.to_pose(&model.skeleton, extent);
        assert_eq!(core.midi([0x90, 62, 64]), LiveEffect::Triggered(b.posture));
        run(&mut core, 2.0);
        assert!(
            off_by(&core, &target) < 0.02,
            "reached the posture: {}",
            off_by(&core, &target)
        );
        assert_eq!(core.midi([0x80, 62, 0]), LiveEffect::Released(b.posture));
        run(&mut core, 2.0);
        assert!(
            off_by(&core, &rest) < 0.02,
            "back at rest: {}",
            off_by(&core, &rest)
        );
        // Unbound keys do nothing.
        assert_eq!(core.midi([0x90, 20, 100]), LiveEffect::None);
    }

    #[test]
    fn the_sustain_pedal_holds_released_keys_until_it_comes_up() {
        let mut core = core();
        let model = Arc::clone(core.model());
        let b = core.keymap().binding(60).unwrap();
        let target =
            model.pool.postures()[b.posture].to_pose(&model.skeleton, core.keymap().extent(b, 100));
        core.midi([0xB0, 64, 127]);
        core.midi([0x90, 60, 100]);
        run(&mut core, 0.1);
        assert_eq!(
            core.midi([0x80, 60, 0]),
            LiveEffect::None,
            "held by the pedal"
        );
        run(&mut core, 2.0);
        assert!(off_by(&core, &target) < 0.02);
        assert_eq!(core.live_postures().count(), 1);
        core.midi([0xB0, 64, 0]);
        assert_eq!(core.live_postures().count(), 0, "pedal up releases");
    }

    #[test]
    fn two_keys_layer_and_controllers_change_the_response() {
        let mut a = core();
        a.midi([0x90, 60, 100]);
        a.midi([0x90, 66, 100]);
        let layers: Vec<usize> = a.live_postures().map(|(p, _)| p).collect();
        assert_eq!(layers, vec![0, 6], "layers in press order");
        // Mod wheel up (stiffer) gets closer to the target sooner than mod wheel down.
        let target = {
            let m = Arc::clone(a.model());
            let mut p = Pose::rest(m.skeleton.len());
            for (posture, extent) in a.live_postures() {
                m.pool.postures()[posture].apply_layer(&mut p, extent);
            }
            p
        };
        let mut b = a.clone();
        a.midi([0xB0, 1, 127]);
        b.midi([0xB0, 1, 0]);
        run(&mut a, 0.15);
        run(&mut b, 0.15);
        assert!(
            off_by(&a, &target) < 0.5 * off_by(&b, &target),
            "{} vs {}",
            off_by(&a, &target),
            off_by(&b, &target)
        );
        assert!((controller_scale(64) - 1.0).abs() < 1e-12);
        assert!((controller_scale(0) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn pitch_bend_blows_wind() {
        let mut core = core();
        core.midi([0xE0, 0x7F, 0x7F]);
        let w = core.performer().body().wind;
        assert!(w.strength_m_s > 11.0 && w.direction.x > 0.0, "{w:?}");
        core.midi([0xE0, 0, 0x40]);
        assert!(core.performer().body().wind.is_calm());
    }

    #[test]
    fn the_wind_blows_on_through_a_seek() {
        let mut core = core();
        let wind = Wind::new(glam::Vec3::Z, 9.0, 0.2);
        core.set_wind(wind);
        let calm = Box::new(
            Performer::new(
                &Arc::clone(core.model()),
                &Timeline {
                    model: "human".into(),
                    song: None,
                    keyframes: Vec::new(),
                },
                PerformerSettings::default(),
            )
            .unwrap(),
        );
        assert!(calm.body().wind.is_calm());
        core.replace_performer(calm);
        assert_eq!(core.performer().body().wind, wind);
    }
}
