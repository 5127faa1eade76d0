//! Tests of laying steps: back to back on the beats from the first beat 0.4 s in, by the rule of
//! each bar, mirrored every other time, repeats copying their original's step, half time, and
//! nothing for a model that does not step.

use std::path::Path;

use super::*;
use crate::choreo::mapping::{EnergyRange, StepRule};
use crate::midi::load_score;
use crate::model::builtin;

fn song(name: &str) -> Score {
    load_score(&Path::new("songs").join(name)).unwrap()
}

fn rules(steps: Vec<StepRule>) -> MappingRules {
    MappingRules {
        steps,
        ..MappingRules::default()
    }
}

/// Steps follow each other without a gap from the first beat at least 0.4 s in, every step on a
/// beat of the grid, none running past the grid's last beat.
#[test]
fn steps_are_laid_back_to_back_on_the_beats() {
    let human = builtin::load("human").unwrap();
    let footwork = human.footwork.clone().unwrap();
    let score = song("groove_44.mid");
    let laid = lay_steps(
        &score,
        &human,
        &rules(vec![StepRule::new(&["step_touch", "box_step"])]),
    );
    assert_eq!(laid.beats_s, score.beats_s());
    assert!(laid.steps.len() > 20, "{} steps", laid.steps.len());
    let first = laid.beats_s.partition_point(|&t| t < FIRST_STEP_S);
    let mut beat = first;
    for s in &laid.steps {
        assert_eq!(s.time_s, laid.beats_s[beat], "{s:?} not at beat {beat}");
        beat += footwork.step(&s.step).unwrap().beats as usize;
    }
    assert!(beat < laid.beats_s.len());
    assert_eq!(laid.steps[0].step, "step_touch");
    assert_eq!(laid.steps[1].step, "box_step");
}

/// Every other time a step comes it is mirrored, counted per step: the cycle step_touch,
/// box_step gives step_touch, box_step, step_touch (mirrored), box_step (mirrored), …
#[test]
fn each_step_is_mirrored_every_other_time() {
    let human = builtin::load("human").unwrap();
    let laid = lay_steps(
        &song("tempo_ramp.mid"),
        &human,
        &rules(vec![StepRule::new(&["step_touch", "box_step"])]),
    );
    let mirrors: Vec<bool> = laid.steps.iter().take(6).map(|s| s.mirror).collect();
    assert_eq!(mirrors, [false, false, true, true, false, false]);
    let held = lay_steps(
        &song("tempo_ramp.mid"),
        &human,
        &rules(vec![StepRule {
            mirror_alternate: false,
            ..StepRule::new(&["step_touch"])
        }]),
    );
    assert!(held.steps.iter().all(|s| !s.mirror));
}

/// A step starts with the first rule matching its bar: calm bars take the calm rule's steps,
/// the others the catch-all's, and each step carries its rule's name.
#[test]
fn each_bar_takes_the_first_rule_it_matches() {
    let human = builtin::load("human").unwrap();
    let score = song("calm_and_loud.mid");
    let energy = score.bar_energy();
    let calm_max = 2.0;
    let laid = lay_steps(
        &score,
        &human,
        &rules(vec![
            StepRule {
                name: Some("calm".into()),
                energy: EnergyRange {
                    min: None,
                    max: Some(calm_max),
                },
                ..StepRule::new(&["weight_shift"])
            },
            StepRule {
                name: Some("rest".into()),
                ..StepRule::new(&["side_step"])
            },
        ]),
    );
    let grid = crate::choreo::grid::Grid::new(&score);
    let (mut calm, mut rest) = (0, 0);
    for s in &laid.steps {
        let beat = grid.beats_s.iter().position(|&b| b == s.time_s).unwrap();
        let bar = grid.bar_of_beat[beat];
        if energy[bar] <= calm_max {
            assert_eq!(
                (s.step.as_str(), s.source.as_str()),
                ("weight_shift", "calm")
            );
            calm += 1;
        } else {
            assert_eq!((s.step.as_str(), s.source.as_str()), ("side_step", "rest"));
            rest += 1;
        }
    }
    assert!(calm > 0 && rest > 0, "{calm} calm steps, {rest} others");
}

/// With `[repeats] copy`, a bar repeating an earlier one repeats the step its original started
/// with on its first beat, mirrored where the repeats mirror (one-beat steps, so that a step
/// starts on every downbeat).
#[test]
fn repeated_bars_repeat_their_originals_step() {
    let human = builtin::load("human").unwrap();
    let score = song("waltz_34.mid");
    let mut r = rules(vec![StepRule::new(&["bounce", "bounce_offbeat"])]);
    r.repeats = crate::choreo::mapping::Repeats {
        copy: true,
        mirror_alternate: true,
    };
    let laid = lay_steps(&score, &human, &r);
    let grid = crate::choreo::grid::Grid::new(&score);
    let repeated = score.repeated_bars();
    let on_downbeat = |bar: usize| {
        let t = grid.beats_s[grid.bars[bar].first_beat];
        laid.steps.iter().find(|s| s.time_s == t)
    };
    let mut copies = 0;
    for (bar, original) in repeated.iter().enumerate() {
        let (Some(original), Some(copy)) = (original, on_downbeat(bar)) else {
            continue;
        };
        let Some(first) = on_downbeat(*original) else {
            continue;
        };
        assert_eq!(copy.step, first.step, "bar {bar} repeats bar {original}");
        assert_eq!(
            copy.mirror, !first.mirror,
            "bar {bar} mirrors bar {original}"
        );
        copies += 1;
    }
    assert!(copies > 0, "the waltz repeats bars");
}

/// Half time lays the steps on every other beat from the first downbeat.
#[test]
fn half_time_steps_count_every_other_beat() {
    let human = builtin::load("human").unwrap();
    let score = song("groove_44.mid");
    let mut r = rules(vec![StepRule::new(&["step_touch"])]);
    r.half_time_steps = true;
    let laid = lay_steps(&score, &human, &r);
    let first = score.bars()[0].first_beat;
    let every_other: Vec<f64> = score.beats_s()[first..]
        .iter()
        .step_by(2)
        .copied()
        .collect();
    assert_eq!(laid.beats_s, every_other);
    assert!(laid.steps.iter().all(|s| laid.beats_s.contains(&s.time_s)));
}

/// A model without steps (a plant) gets none, whatever the rules say.
#[test]
fn a_plant_stays_rooted() {
    let lily = builtin::load("lily").unwrap();
    let laid = lay_steps(
        &song("groove_44.mid"),
        &lily,
        &rules(vec![StepRule::new(&["step_touch"])]),
    );
    assert_eq!(laid, LaidSteps::default());
}
