//! Unit tests of the performer: keyframes played on the human, easing, the tempo fit, seeking
//! and the linear baseline.

use super::*;
use crate::choreo::timeline::Keyframe;
use crate::model::builtin;
use crate::pose::Layer;

fn keyframe(time_s: f64, send_s: f64, posture: &str, extent: f32) -> Keyframe {
    Keyframe {
        time_s,
        send_s,
        layers: vec![Layer {
            posture: posture.into(),
            extent,
        }],
        style: None,
        source: String::new(),
    }
}

fn dance() -> Timeline {
    Timeline {
        model: "human".into(),
        song: None,
        keyframes: vec![
            keyframe(0.5, 0.0, "raise_arms", 1.0),
            keyframe(1.0, 0.5, "bend_knees", 0.8),
            keyframe(1.5, 1.0, "star", 1.0),
            keyframe(2.0, 1.5, "bow", 0.6),
        ],
        ..Default::default()
    }
}

fn performer(interp: Interp) -> (Performer, Model) {
    let model = builtin::load("human").unwrap();
    let settings = PerformerSettings {
        interp,
        ..Default::default()
    };
    (Performer::new(&model, &dance(), settings).unwrap(), model)
}

/// The linear baseline hits each keyframe pose exactly at its landing time.
#[test]
fn linear_hits_keyframes() {
    let (mut p, model) = performer(Interp::Linear);
    for k in &dance().keyframes {
        p.step_to(k.time_s);
        let expected = model.pool.mix(&model.skeleton, &k.layers).unwrap();
        assert_eq!(p.pose().rotations, expected.rotations, "at {}", k.time_s);
    }
}

/// Seeking back replays: the same time gives bit-identical positions, however it was reached.
#[test]
fn seek_is_deterministic() {
    let (mut a, _) = performer(Interp::Elastic);
    a.step_to(1.7);
    let first: Vec<u32> = a
        .positions()
        .iter()
        .flat_map(|p| p.to_array())
        .map(f32::to_bits)
        .collect();
    a.seek(0.3);
    a.seek(1.7);
    let again: Vec<u32> = a
        .positions()
        .iter()
        .flat_map(|p| p.to_array())
        .map(f32::to_bits)
        .collect();
    assert_eq!(first, again);
    let (mut b, _) = performer(Interp::Elastic);
    for i in 0..=170 {
        b.step_to(i as f64 * 0.01);
    }
    let stepped: Vec<u32> = b
        .positions()
        .iter()
        .flat_map(|p| p.to_array())
        .map(f32::to_bits)
        .collect();
    assert_eq!(first, stepped);
}

/// The elastic body settles into the last keyframe's pose, within its joint limits.
#[test]
fn elastic_settles_on_the_last_pose() {
    let (mut p, model) = performer(Interp::Elastic);
    p.step_to(6.0);
    let last = model
        .pool
        .mix(&model.skeleton, &dance().keyframes[3].layers)
        .unwrap();
    assert!(p.pose().max_angle_to(&last) < 1e-3);
    assert_eq!(p.body().elastic.stats().nan_resets, 0);
}

/// A keyframe's style restyles each joint's own dynamics (plants keep their per-joint ratios).
#[test]
fn style_is_per_joint() {
    let model = builtin::load("lily").unwrap();
    let mut t = Timeline {
        model: "lily".into(),
        song: None,
        keyframes: vec![keyframe(0.5, 0.1, "bow", 1.0)],
        ..Default::default()
    };
    t.keyframes[0].style = Some(Style::Brisk);
    let settings = PerformerSettings {
        tempo_fit: None,
        ..PerformerSettings::default()
    };
    let mut p = Performer::new(&model, &t, settings).unwrap();
    p.step_to(0.2);
    for (j, base) in model.joint_dynamics().iter().enumerate() {
        assert_eq!(p.body().elastic.dynamics(j), base.styled(Style::Brisk));
    }
}

/// The tempo fit makes every joint's rise time 0.9 × the keyframe interval, damping ratio kept.
#[test]
fn tempo_fit_sets_the_rise_time() {
    let model = builtin::load("human").unwrap();
    let keyframes = (0..4)
        .map(|i| keyframe(0.8 * i as f64 + 0.8, 0.8 * i as f64, "raise_arms", 1.0))
        .collect();
    let t = Timeline {
        model: "human".into(),
        song: None,
        keyframes,
        ..Default::default()
    };
    let mut p = Performer::new(&model, &t, PerformerSettings::default()).unwrap();
    p.step_to(0.1);
    let d = p.body().elastic.dynamics(0);
    assert!(
        (d.rise_time_s() - DEFAULT_TEMPO_FIT * 0.8).abs() < 1e-3,
        "{}",
        d.rise_time_s()
    );
    let own = model.joint_dynamics()[0];
    assert!((d.damping_ratio() - own.damping_ratio()).abs() < 1e-9);
}

/// An unknown posture is an error naming the keyframe.
#[test]
fn unknown_posture_is_an_error() {
    let model = builtin::load("human").unwrap();
    let mut t = dance();
    t.keyframes[1].layers[0].posture = "bend_kness".into();
    let e = Performer::new(&model, &t, PerformerSettings::default()).unwrap_err();
    assert!(
        e.to_string().contains("1.000 s") && e.to_string().contains("bend_knees"),
        "{e}"
    );
}

/// A clone (what the engine keeps as a seek checkpoint every 2 s of song) shares the dance's
/// cues, rotations, landing order, skeleton and start with the original, so a 2-hour song's
/// 3,600 checkpoints cost their state only; and it plays on exactly as the original does.
#[test]
fn a_clone_shares_the_dance_and_copies_only_its_state() {
    let (mut p, _model) = performer(Interp::Elastic);
    p.step_to(0.7);
    let mut c = p.clone();
    assert!(Arc::ptr_eq(&p.cues, &c.cues));
    assert!(Arc::ptr_eq(&p.cue_rotations, &c.cue_rotations));
    assert!(Arc::ptr_eq(&p.by_time, &c.by_time));
    assert!(Arc::ptr_eq(&p.times_s, &c.times_s));
    assert!(Arc::ptr_eq(&p.start, &c.start));
    assert!(std::ptr::eq(p.body.skeleton(), c.body.skeleton()));
    p.step_to(2.5);
    c.step_to(2.5);
    assert_eq!(p.body.pose().rotations, c.body.pose().rotations);
}
