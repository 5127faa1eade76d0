//! Unit tests of the auto-choreographer: the generic classification of posture pools, and the
//! rules it writes for a song.

use std::path::Path;

use super::*;
use crate::midi::load_score;
use crate::model::builtin;
use crate::pose::PosturePool;

fn song(name: &str) -> Score {
    load_score(&Path::new("tests/data/midi").join(name)).unwrap()
}

fn rule_names(rules: &MappingRules) -> Vec<String> {
    rules.rules.iter().filter_map(|r| r.name.clone()).collect()
}

/// On the human, the classification finds the arms high, the crouch low, the combinations big and
/// the one-sided postures paired — without reading a posture's name for any of it but the twins.
#[test]
fn human_pool_sorts_by_what_postures_do() {
    let m = builtin::load("human").unwrap();
    let c = classify(&m);
    assert_eq!(c.profiles.len(), m.pool.len());
    assert_eq!(c.big[0], "jump_ready");
    for arms in ["raise_arms", "raise_left_arm", "shrug", "nod_head"] {
        assert!(
            c.upper.contains(&arms.to_owned()),
            "{arms} not in {:?}",
            c.upper
        );
    }
    for legs in ["bend_knees", "bend_ankles", "raise_left_leg"] {
        assert!(
            c.lower.contains(&legs.to_owned()),
            "{legs} not in {:?}",
            c.lower
        );
    }
    assert_eq!(c.big.len() + c.moderate.len(), c.profiles.len());
    assert!(c.sided.contains(&MirrorPair {
        first: "raise_right_arm".into(),
        twin: "raise_left_arm".into(),
    }));
    let p = c.profile("raise_arms").unwrap();
    assert_eq!(p.joints, 2);
    assert!((p.total_rotation_rad - 5.2).abs() < 1e-4);
}

/// A body lying flat measures height along the tree from its feet: the myriapod's legs are low,
/// its antennae high.
#[test]
fn flat_bodies_measure_height_from_the_feet() {
    let m = builtin::load("myriapod").unwrap();
    let levels = vertical_levels(&m.skeleton);
    let level = |name: &str| levels[m.skeleton.find(name).unwrap().index()];
    assert_eq!(level("left_leg1_foot"), 0.0);
    assert!(level("left_antenna_tip") > level("seg5"));
    let c = classify(&m);
    assert!(
        c.lower.iter().all(|n| !n.contains("antenna")),
        "{:?}",
        c.lower
    );
    assert!(
        c.upper.iter().any(|n| n.contains("antenna")),
        "{:?}",
        c.upper
    );
    assert!(c.lower.contains(&"wave_phase_0".to_owned()));
    // An upright body uses its rest heights.
    let human = builtin::load("human").unwrap();
    let levels = vertical_levels(&human.skeleton);
    assert_eq!(
        levels[human.skeleton.find("head_top").unwrap().index()],
        1.0
    );
}

/// Every built-in model gets downbeat and beat rules whose postures all exist in its pool.
#[test]
fn every_model_gets_valid_rules() {
    let score = song("music21_test06.mid");
    for name in builtin::names() {
        let m = builtin::load(name).unwrap();
        let rules = choreograph(&score, &m);
        rules.check_postures(&m.pool).unwrap();
        let names = rule_names(&rules);
        assert!(
            names.contains(&"auto: downbeat".to_owned()),
            "{name}: {names:?}"
        );
        assert!(
            names.contains(&"auto: beat".to_owned()),
            "{name}: {names:?}"
        );
        assert_eq!(rules.max_run, Some(MAX_RUN));
        assert_eq!(rules.model.as_deref(), Some(name));
    }
}

/// Drum rules come only for the kinds a song plays; register rules split the song's own keys.
#[test]
fn rules_follow_the_song() {
    let m = builtin::load("human").unwrap();
    let drums = rule_names(&choreograph(&song("peer-midly/CrabRave.mid"), &m));
    for kind in ["auto: kick", "auto: snare", "auto: tom"] {
        assert!(drums.contains(&kind.to_owned()), "{drums:?}");
    }
    assert!(!drums.contains(&"auto: cymbal".to_owned()));
    let plain = choreograph(&song("music21_k525short.mid"), &m);
    assert!(rule_names(&plain).iter().all(|n| !n.contains("kick")));
    let pitch = |name: &str| {
        plain
            .rules
            .iter()
            .find(|r| r.name.as_deref() == Some(name))
            .map(|r| match r.event {
                Event::Note { pitch, .. } => pitch,
                _ => panic!("not a note rule"),
            })
            .unwrap()
    };
    assert!((67..=84).contains(&pitch("auto: high notes")[0]));
    assert!((43..=57).contains(&pitch("auto: low notes")[1]));
}

/// Another take starts every cycle later; the same take is always the same.
#[test]
fn variation_rotates_cycles() {
    let m = builtin::load("lily").unwrap();
    let score = song("music21_test06.mid");
    let first = choreograph(&score, &m);
    assert_eq!(first, choreograph(&score, &m));
    let second = choreograph_with(&score, &m, &AutoSettings { variation: 1 });
    let downbeat = |r: &MappingRules| {
        r.rules
            .iter()
            .find(|r| r.name.as_deref() == Some("auto: downbeat"))
            .unwrap()
            .moves
            .clone()
    };
    let (a, b) = (downbeat(&first), downbeat(&second));
    assert_eq!(a.len(), b.len());
    assert_eq!(a[1], b[0]);
}

/// A pool with nothing in it gets no rules; a pool of one posture still gets a dance.
#[test]
fn tiny_pools() {
    let score = song("music21_test06.mid");
    let mut m = builtin::load("human").unwrap();
    m.pool = PosturePool::default();
    assert!(choreograph(&score, &m).rules.is_empty());
    let bow = builtin::load("human")
        .unwrap()
        .pool
        .get("bow")
        .unwrap()
        .clone();
    m.pool = PosturePool::new(vec![bow]);
    let rules = choreograph(&score, &m);
    assert!(!rules.rules.is_empty());
    rules.check_postures(&m.pool).unwrap();
}

fn step_names(rules: &MappingRules) -> Vec<String> {
    rules.steps.iter().flat_map(|r| r.steps.clone()).collect()
}

/// The steps follow the meter and the tempo: the waltz box and turns in 3/4, jig hops in 6/8,
/// step-touch and travelling steps in 4/4, half time above 150 BPM; the dog trots, the centipede
/// runs its wave, a plant gets no steps.
#[test]
fn steps_follow_the_meter_and_the_tempo() {
    let human = builtin::load("human").unwrap();
    let bundled = |name: &str| load_score(&Path::new("songs").join(name)).unwrap();
    let waltz = choreograph(&bundled("waltz_34.mid"), &human);
    assert!(step_names(&waltz).contains(&"waltz_turn".to_owned()));
    assert!(
        step_names(&waltz)
            .iter()
            .all(|s| s.starts_with("waltz") || s == "box_step")
    );
    let jig = choreograph(&bundled("jig_68.mid"), &human);
    assert!(step_names(&jig).contains(&"jig_hop".to_owned()));
    assert!(
        !jig.half_time_steps,
        "the jig's dotted beats are 112 a minute"
    );
    let groove = choreograph(&bundled("groove_44.mid"), &human);
    assert!(step_names(&groove).contains(&"step_touch".to_owned()));
    assert!(!groove.half_time_steps);
    // music21_test03 is a 3/4 at 144 BPM; a fast 4/4 goes half time.
    let fast = song("peer-midly/Sandstorm.mid");
    let beats = fast.beats_s();
    let bpm = 60.0 / ((beats[beats.len() - 1] - beats[0]) / (beats.len() - 1) as f64);
    let fast_rules = choreograph(&fast, &human);
    assert_eq!(
        fast_rules.half_time_steps,
        bpm > steps::HALF_TIME_BPM,
        "{bpm:.0} BPM"
    );
    let dog = choreograph(
        &bundled("groove_44.mid"),
        &builtin::load("quadruped").unwrap(),
    );
    assert!(
        step_names(&dog)
            .iter()
            .all(|s| s.contains("trot") || s.contains("prance") || s == "play_bow")
    );
    let centipede = choreograph(
        &bundled("groove_44.mid"),
        &builtin::load("myriapod").unwrap(),
    );
    assert!(step_names(&centipede).iter().all(|s| s.starts_with("wave")));
    let lily = choreograph(&bundled("groove_44.mid"), &builtin::load("lily").unwrap());
    assert!(lily.steps.is_empty());
}

/// Calm bars and loud bars get their own steps, at the sections' thresholds.
#[test]
fn calm_and_loud_bars_get_their_own_steps() {
    let human = builtin::load("human").unwrap();
    let score = load_score(Path::new("songs/calm_and_loud.mid")).unwrap();
    let rules = choreograph(&score, &human);
    let calm = rules
        .steps
        .iter()
        .find(|r| r.name.as_deref() == Some("calm steps"))
        .unwrap();
    let loud = rules
        .steps
        .iter()
        .find(|r| r.name.as_deref() == Some("loud steps"))
        .unwrap();
    assert_eq!(calm.energy.max, rules.sections[0].energy.max);
    assert_eq!(loud.energy.min, rules.sections[1].energy.min);
    assert!(calm.steps.contains(&"step_touch".to_owned()));
    assert!(loud.steps.contains(&"kick".to_owned()));
}
