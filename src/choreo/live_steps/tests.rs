//! Tests of live steps: placed on the next beat they fit, mirrored in turn, back to back, with
//! the plan unchanged until their first change and their landings on beats.

use super::*;
use crate::model::builtin;
use crate::physics::footing::{FootState, Stance};
use crate::physics::legs::FootTarget;

fn live_alone(model: &Model) -> LiveSteps {
    LiveSteps::new(model, &Timeline::default(), Stage::default(), 120.0).unwrap()
}

fn step(model: &Model, name: &str) -> usize {
    model.footwork.as_ref().unwrap().step_index(name).unwrap()
}

/// Whether two plans give the same stance at `time_s`.
fn same_stance(a: &FloorPlan, b: &FloorPlan, time_s: f64, feet: usize) -> bool {
    let rest = || Stance {
        centre: glam::Vec2::ZERO,
        yaw_rad: 0.0,
        lift_m: 0.0,
        feet: vec![
            FootState {
                target: FootTarget {
                    position: glam::Vec3::ZERO,
                    rotation: glam::Quat::IDENTITY,
                },
                planted: true,
            };
            feet
        ],
    };
    let (mut sa, mut sb) = (rest(), rest());
    a.at(time_s, &mut a.cursor(), &mut sa);
    b.at(time_s, &mut b.cursor(), &mut sb);
    sa == sb
}

/// A press starts its step on the next beat its first swing can still lift for, its landings
/// fall on beats of the live tempo, and the plan is unchanged until the first change it makes.
#[test]
fn a_press_starts_on_the_next_beat_it_fits() {
    let model = builtin::load("human").unwrap();
    let mut live = live_alone(&model);
    let side = step(&model, "side_step");
    let before = Arc::clone(live.plan());
    assert!(before.landings().is_empty());
    // 120 BPM: beats every 0.5 s. Pressed at 0.95 s, the beat at 1.5 s leaves time for the
    // weight to leave the foot and the foot to swing (0.45 s).
    let cue = live.press(side, 0.95).unwrap();
    assert_eq!((cue.beat, cue.mirror), (3, false));
    let landings = live.plan().landings();
    assert_eq!(landings.len(), 2);
    for l in landings {
        let beats = l.time_s / 0.5;
        assert!(
            (beats - beats.round()).abs() < 1e-9,
            "landing at {} s",
            l.time_s
        );
    }
    assert!((landings[0].time_s - 1.5).abs() < 1e-9);
    let first_change_s = live.first_change_s(side, 3);
    assert!(first_change_s >= 0.95 + LIVE_STEP_GUARD_S);
    for i in 0..=100 {
        let t = first_change_s * f64::from(i) / 100.0;
        assert!(same_stance(&before, live.plan(), t, 2), "changed at {t} s");
    }
    assert!(!same_stance(&before, live.plan(), 1.6, 2));
    // Pressed later, the step waits for the beat after.
    let mut late = live_alone(&model);
    assert_eq!(late.press(side, 1.1).unwrap().beat, 4);
}

/// Presses of a step alternate mirrored and plain, and each waits for the live step before it.
#[test]
fn presses_mirror_in_turn_and_go_back_to_back() {
    let model = builtin::load("human").unwrap();
    let mut live = live_alone(&model);
    let side = step(&model, "side_step");
    let box_step = step(&model, "box_step");
    let a = live.press(side, 0.0).unwrap();
    let b = live.press(side, 0.1).unwrap();
    let c = live.press(box_step, 0.2).unwrap();
    let d = live.press(side, 0.3).unwrap();
    assert_eq!(
        (a.mirror, b.mirror, c.mirror, d.mirror),
        (false, true, false, false)
    );
    assert_eq!(b.beat, a.beat + 2);
    assert_eq!(c.beat, b.beat + 2);
    assert_eq!(d.beat, c.beat + 6);
    assert_eq!(live.plan().dropped(), 0);
    // The side steps went left, then back right: the feet end near where they started.
    let last = live.plan().landings().last().unwrap();
    assert!(last.xz.x.abs() < 0.6, "{last:?}");
}

/// Over a song's steps a live step waits for the one in progress and replaces those it covers;
/// the steps written to a timeline lay the same plan again.
#[test]
fn over_a_song_live_steps_replace_the_songs_and_write_back() {
    let model = builtin::load("human").unwrap();
    let beats_s: Vec<f64> = (0..40).map(|i| 0.25 + 0.5 * f64::from(i)).collect();
    let song = Timeline {
        steps: (0..10)
            .map(|i| StepKey {
                time_s: beats_s[2 * i],
                step: "step_touch".into(),
                mirror: i % 2 == 1,
                source: "song".into(),
            })
            .collect(),
        beats_s: beats_s.clone(),
        phrases_s: vec![0.25],
        ..Timeline::default()
    };
    let mut live = LiveSteps::new(&model, &song, Stage::default(), 120.0).unwrap();
    let walk = step(&model, "walk");
    // Pressed at 2.3 s: the song's step from beat 4 (2.25 s) runs until beat 6.
    let cue = live.press(walk, 2.3).unwrap();
    assert_eq!(cue.beat, 6);
    let mut timeline = song.clone();
    live.write_steps(&mut timeline);
    assert_eq!(timeline.steps.len(), 10);
    let at_6: Vec<&StepKey> = timeline
        .steps
        .iter()
        .filter(|k| (k.time_s - beats_s[6]).abs() < 1e-9)
        .collect();
    assert_eq!(at_6.len(), 1);
    assert_eq!(
        (at_6[0].step.as_str(), at_6[0].source.as_str()),
        ("walk", LIVE_SOURCE)
    );
    let again = LiveSteps::new(&model, &timeline, Stage::default(), 120.0).unwrap();
    assert_eq!(again.plan().landings(), live.plan().landings());
}

/// Past the grid the tempo runs on: the beat grid written out reaches past the last step.
#[test]
fn the_grid_runs_on_past_its_end() {
    let model = builtin::load("human").unwrap();
    let mut live = LiveSteps::new(&model, &Timeline::default(), Stage::default(), 100.0).unwrap();
    // 100 BPM: the beat at 30 s is too soon for the swing; the next, at 30.6 s, is not.
    let cue = live.press(step(&model, "march"), 30.0).unwrap();
    assert_eq!(cue.beat, 51);
    assert!((live.beat_time_s(cue.beat as f64) - 30.6).abs() < 1e-9);
    let mut timeline = Timeline::default();
    live.write_steps(&mut timeline);
    assert_eq!(timeline.beats_s.len(), cue.beat + 4);
    assert!((timeline.beats_s[cue.beat] - 30.6).abs() < 1e-9);
    assert_eq!(timeline.beat_index(30.6), Some(cue.beat));
}
