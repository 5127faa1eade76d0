//! Step keys end to end without a device: a key bound to a step, pressed through the engine's
//! core, starts the step on the next beat of the live tempo, its feet land on the beats and stay
//! planted, and the take records the step so that it plays back stepping the same.

use std::path::Path;
use std::sync::Arc;

use pirouette::choreo::floor::Stage;
use pirouette::choreo::live_steps::{LIVE_SOURCE, LiveSteps};
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::take;
use pirouette::choreo::timeline::Timeline;
use pirouette::engine::{EngineCore, LiveEffect, LogRecord};
use pirouette::midi::keymap::KeyMap;
use pirouette::model::builtin;

const STEP_KEY: u8 = 48;

fn record(song_s: f64, bytes: [u8; 3]) -> LogRecord {
    LogRecord {
        t_recv_s: song_s,
        t_applied_s: song_s,
        song_s,
        bytes,
        posture: None,
    }
}

/// A step key pressed at 0.95 s (120 BPM) starts `side_step` on the beat at 1.5 s: the plan the
/// core swaps in lands both feet on beats, the feet stand still while planted and touch down on
/// the beats, and the take's timeline carries the step and lays the same plan.
#[test]
fn a_step_key_steps_on_the_next_beat_and_the_take_keeps_it() {
    let model = Arc::new(builtin::load("human").unwrap());
    let keymap = KeyMap::parse_with(
        "[[steps]]\nkey = 48\nstep = \"side_step\"\n",
        Path::new("steps.toml"),
        &model.pool,
        model.footwork.as_deref(),
    )
    .unwrap();
    let still = Timeline {
        model: "human".into(),
        ..Timeline::default()
    };
    let mut performer = Performer::new(&model, &still, PerformerSettings::default()).unwrap();
    assert!(performer.stand_on_feet(&model));
    let mut core = EngineCore::new(Arc::clone(&model), Box::new(performer), keymap.clone());
    let mut live = LiveSteps::new(&model, &still, Stage::default(), keymap.tempo_bpm).unwrap();

    while core.time_s() < 0.95 - 1e-9 {
        core.step();
    }
    let LiveEffect::Step(step) = core.midi([0x90, STEP_KEY, 100]) else {
        panic!("the key is bound to a step");
    };
    assert_eq!(core.midi([0x80, STEP_KEY, 0]), LiveEffect::None);
    let press_s = core.time_s();
    let cue = live.press(step, press_s).unwrap();
    assert_eq!(cue.beat, 3, "the next beat the swing can lift for");
    let mut plan = Arc::clone(live.plan());
    let mut cursor = plan.cursor();
    assert!(core.swap_floor_plan(&mut plan, &mut cursor));
    assert!(plan.landings().is_empty(), "the old plan came back");
    let landings = core.performer().floor_plan().unwrap().landings().to_vec();
    assert_eq!(landings.len(), 2);
    assert!((landings[0].time_s - 1.5).abs() < 1e-9);
    assert!((landings[1].time_s - 2.0).abs() < 1e-9);

    // Stepped on: each touchdown (unplanted → planted) on a beat; a planted ankle stays put.
    let ankles: Vec<usize> = ["left_ankle", "right_ankle"]
        .iter()
        .map(|n| usize::from(model.skeleton.find(n).unwrap().0))
        .collect();
    let mut was_planted = [true, true];
    let mut last: Vec<glam::Vec3> = ankles
        .iter()
        .map(|&a| core.performer().positions()[a])
        .collect();
    let start_x = last[0].x;
    let mut touchdowns = Vec::new();
    while core.time_s() < 3.0 - 1e-9 {
        core.step();
        let (stance, _) = core.performer().stance().unwrap();
        for f in 0..2 {
            let planted = stance.feet[f].planted;
            let p = core.performer().positions()[ankles[f]];
            if planted && was_planted[f] {
                let slide_m_s = glam::Vec2::new(p.x - last[f].x, p.z - last[f].z).length() * 1000.0;
                assert!(
                    slide_m_s < 0.05,
                    "foot {f} slides {slide_m_s} m/s at {} s",
                    core.time_s()
                );
            }
            if planted && !was_planted[f] {
                touchdowns.push(core.time_s());
            }
            was_planted[f] = planted;
            last[f] = p;
        }
    }
    assert_eq!(touchdowns.len(), 2, "{touchdowns:?}");
    for t in &touchdowns {
        let beats = t / 0.5;
        assert!(
            (beats - beats.round()).abs() * 0.5 < 0.0015,
            "touchdown at {t} s"
        );
    }
    assert!(
        last[0].x - start_x > 0.25,
        "the left foot stepped to the side"
    );

    // The take: the step at 1.5 s, from the live key, on a grid that has its beats.
    let dir = tempfile::tempdir().unwrap();
    let records = [
        record(press_s, [0x90, STEP_KEY, 100]),
        record(press_s + 0.2, [0x80, STEP_KEY, 0]),
    ];
    let files = take::write_take(&dir.path().join("take"), &records, &model, &keymap).unwrap();
    let taken = Timeline::load(&files.dance).unwrap();
    assert_eq!(taken.steps.len(), 1);
    assert_eq!(taken.steps[0].step, "side_step");
    assert_eq!(taken.steps[0].source, LIVE_SOURCE);
    assert!((taken.steps[0].time_s - 1.5).abs() < 1e-6);
    let replay = Performer::new(&model, &taken, PerformerSettings::default()).unwrap();
    let replayed = replay.floor_plan().unwrap().landings();
    assert_eq!(replayed.len(), landings.len());
    for (a, b) in replayed.iter().zip(&landings) {
        assert_eq!(a.foot, b.foot);
        assert!((a.time_s - b.time_s).abs() < 1e-5);
        assert!((a.xz - b.xz).length() < 1e-4);
    }
}
