//! Tests of the engine core: what live MIDI (keys, the sustain pedal, controllers, pitch bend)
//! does to the dancer, stepped by hand with no thread or clock.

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
        ..Default::default()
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

/// A bound key's note-on brings the body to its posture and its note-off back to rest; an
/// unbound key does nothing.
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

/// A key released with the sustain pedal down keeps its posture until the pedal comes up.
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

/// Two keys layer in press order, and the mod wheel up reaches the target sooner than down.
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

/// Pitch bend fully up blows wind along +X at the key map's strength; centred, it is calm.
#[test]
fn pitch_bend_blows_wind() {
    let mut core = core();
    core.midi([0xE0, 0x7F, 0x7F]);
    let w = core.performer().body().wind;
    assert!(w.strength_m_s > 11.0 && w.direction.x > 0.0, "{w:?}");
    core.midi([0xE0, 0, 0x40]);
    assert!(core.performer().body().wind.is_calm());
}

/// A performer swapped in (a seek) keeps the live wind rather than its own calm settings.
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
                ..Default::default()
            },
            PerformerSettings::default(),
        )
        .unwrap(),
    );
    assert!(calm.body().wind.is_calm());
    core.replace_performer(calm);
    assert_eq!(core.performer().body().wind, wind);
}

/// The live controls say what each controller set and which one: the mod wheel's stiffness,
/// CC 74's damping and pitch bend's wind, each reported as it reaches the performer.
#[test]
fn the_live_controls_name_the_controller_that_set_them() {
    let mut core = core();
    assert_eq!(core.live_controls(), LiveControls::settled(Wind::default()));
    core.midi([0xB0, 1, 127]);
    core.midi([0xB0, 74, 0]);
    core.midi([0xE0, 0x7F, 0x7F]);
    let c = core.live_controls();
    assert!((c.stiffness_scale - controller_scale(127)).abs() < 1e-12);
    assert_eq!(c.stiffness_from, ControlSource::ModWheel);
    assert!((c.damping_scale - 0.25).abs() < 1e-12);
    assert_eq!(c.damping_from, ControlSource::Cc74);
    assert_eq!(c.wind, core.performer().body().wind);
    assert!(c.wind.strength_m_s > 11.0, "{:?}", c.wind);
    assert_eq!(c.wind_from, ControlSource::PitchBend);
    // The pitch wheel centred: the wind set, from the setting.
    core.midi([0xE0, 0, 0x40]);
    assert_eq!(core.live_controls().wind_from, ControlSource::Setting);
    assert!(core.live_controls().wind.is_calm());
}

/// A scale set by the caller holds until its controller moves, and reset all controllers
/// (CC 121) brings the caller's scales and wind back, with the pitch wheel centred and the
/// pedal up.
#[test]
fn reset_all_controllers_returns_to_the_settings() {
    let mut core = core();
    core.set_live_stiffness(2.0);
    core.set_live_damping(0.5);
    let set = Wind::new(glam::Vec3::Z, 3.0, 0.2);
    core.set_wind(set);
    let c = core.live_controls();
    assert_eq!(
        (c.stiffness_scale, c.damping_scale, c.wind),
        (2.0, 0.5, set)
    );
    core.midi([0xB0, 1, 0]);
    core.midi([0xB0, 74, 127]);
    core.midi([0xE0, 0, 0]);
    core.midi([0xB0, 64, 127]);
    core.midi([0x90, 60, 100]);
    core.midi([0x80, 60, 0]);
    assert_eq!(core.live_postures().count(), 1, "the pedal holds the key");
    let c = core.live_controls();
    assert!((c.stiffness_scale - 0.25).abs() < 1e-12);
    assert!(c.wind.direction.x < 0.0, "bent down: towards −X");

    assert_eq!(core.midi([0xB0, 121, 0]), LiveEffect::Control);
    let c = core.live_controls();
    assert_eq!(
        c,
        LiveControls {
            stiffness_scale: 2.0,
            damping_scale: 0.5,
            wind: set,
            ..LiveControls::default()
        }
    );
    assert_eq!(core.performer().body().wind, set);
    assert_eq!(core.live_postures().count(), 0, "the pedal came up");
}

/// The wind set while the pitch wheel is held stays bent: the bend blows on top of the new
/// setting, as it does on top of the old.
#[test]
fn a_held_bend_blows_on_top_of_a_new_wind() {
    let mut core = core();
    core.midi([0xE0, 0x7F, 0x7F]);
    let bent = core.live_controls().wind.strength_m_s;
    core.set_wind(Wind::new(glam::Vec3::Z, 4.0, 0.2));
    let c = core.live_controls();
    assert_eq!(c.wind_from, ControlSource::PitchBend);
    assert!(
        (c.wind.strength_m_s - (bent + 4.0)).abs() < 1e-4,
        "{:?}",
        c.wind
    );
    assert_eq!(core.performer().body().wind, c.wind);
}
