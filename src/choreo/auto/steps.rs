//! The auto-choreographer's footwork: step rules chosen by the song's meter, tempo and energy
//! from the steps the model has.
//!
//! Touch this to change which steps an automatic dance takes. The choice:
//!
//! | the song | calm bars | most bars | loud bars |
//! |---|---|---|---|
//! | 3/4 | balance, box | box, waltz turns | waltz turns, box |
//! | 6/8, 9/8, 12/8 | bounce, jig hops | jig hops, hop-steps | hop-steps, jig hops, kicks |
//! | slower than 90 BPM | weight shifts, step-touch | step-touch, side steps, box | side steps, pivots |
//! | 90 BPM and up | step-touch, taps | step-touch, side, forward and back steps, pivots, march | side steps, kicks, hop-steps, half turns |
//!
//! Above [`HALF_TIME_BPM`] the steps count every other beat. Calm and loud bars are those the
//! posture rules call so (relative to the song's median bar). The dog trots and prances (and bows
//! in calm bars), the centipede runs its wave gait. A list whose steps the model lacks falls back
//! to every step the model has, so a model file with its own vocabulary still steps.

use super::{CALM_ENERGY_RATIO, LOUD_ENERGY_RATIO, round3};
use crate::choreo::mapping::{EnergyRange, StepRule};
use crate::midi::Score;
use crate::model::file::Model;

/// Songs faster than this (beats a minute) step on every other beat.
pub const HALF_TIME_BPM: f64 = 150.0;

/// The step lists for calm, most and loud bars.
struct Vocabulary {
    calm: &'static [&'static str],
    most: &'static [&'static str],
    loud: &'static [&'static str],
}

const WALTZ: Vocabulary = Vocabulary {
    calm: &["waltz_balance", "box_step"],
    most: &["box_step", "waltz_turn", "waltz_turn", "waltz_balance"],
    loud: &["waltz_turn", "waltz_turn", "box_step"],
};

const JIG: Vocabulary = Vocabulary {
    calm: &["bounce", "jig_hop", "bounce", "step_touch"],
    most: &["jig_hop", "jig_hop", "hop_step", "hop_step", "step_touch"],
    loud: &["hop_step", "jig_hop", "kick", "hop_step"],
};

const SLOW: Vocabulary = Vocabulary {
    calm: &["weight_shift", "step_touch", "toe_tap", "step_touch"],
    most: &[
        "step_touch",
        "side_step",
        "step_touch",
        "box_step",
        "forward_step",
        "back_step",
    ],
    loud: &["side_step", "pivot_quarter", "side_step", "walk"],
};

const GROOVE: Vocabulary = Vocabulary {
    calm: &[
        "step_touch",
        "heel_tap",
        "step_touch",
        "toe_tap",
        "weight_shift",
    ],
    most: &[
        "step_touch",
        "side_step",
        "forward_step",
        "back_step",
        "pivot_quarter",
        "walk",
        "march",
        "step_touch",
        "box_step",
    ],
    loud: &[
        "side_step",
        "kick",
        "hop_step",
        "pivot_half",
        "march",
        "side_step",
    ],
};

const DOG: Vocabulary = Vocabulary {
    calm: &["trot", "play_bow", "trot", "prance"],
    most: &["trot_forward", "trot", "prance_forward", "trot_forward"],
    loud: &["prance_forward", "trot_forward", "prance"],
};

const CENTIPEDE: Vocabulary = Vocabulary {
    calm: &["wave", "wave_forward"],
    most: &["wave_forward", "wave_forward", "wave"],
    loud: &["wave_forward"],
};

/// The step rules for `score` on `model`, and whether they count half time; none for a model
/// without steps. Calm and loud bars are judged against `median_energy`, the song's median bar
/// energy the posture rules' sections use.
pub fn step_rules(score: &Score, model: &Model, median_energy: f64) -> (Vec<StepRule>, bool) {
    let Some(footwork) = &model.footwork else {
        return (Vec::new(), false);
    };
    let has = |name: &str| footwork.step_index(name).is_some();
    let bars = score.bars();
    let numerator = bars
        .get(bars.len() / 2)
        .map_or(4, |b| b.signature.numerator);
    let beats = score.beats_s();
    let mut gaps: Vec<f64> = beats.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_by(f64::total_cmp);
    let bpm = gaps
        .get(gaps.len() / 2)
        .filter(|&&g| g > 0.0)
        .map_or(120.0, |g| 60.0 / g);
    let vocabulary = if has("trot") {
        &DOG
    } else if has("wave") {
        &CENTIPEDE
    } else if numerator == 3 {
        &WALTZ
    } else if numerator.is_multiple_of(3) {
        &JIG
    } else if bpm < 90.0 {
        &SLOW
    } else {
        &GROOVE
    };
    let half_time = bpm > HALF_TIME_BPM && !numerator.is_multiple_of(3);
    let pick = |names: &[&str]| -> Vec<String> {
        let known: Vec<String> = names
            .iter()
            .filter(|n| has(n))
            .map(|n| (*n).to_owned())
            .collect();
        if known.is_empty() {
            footwork.steps.iter().map(|s| s.name.clone()).collect()
        } else {
            known
        }
    };
    let median = median_energy;
    let rule = |name: &str, steps: Vec<String>, energy: EnergyRange| StepRule {
        name: Some(name.to_owned()),
        steps,
        bars: None,
        energy,
        mirror_alternate: true,
    };
    let mut rules = Vec::new();
    if median > 0.0 {
        rules.push(rule(
            "calm steps",
            pick(vocabulary.calm),
            EnergyRange {
                min: None,
                max: Some(round3(median * CALM_ENERGY_RATIO)),
            },
        ));
        rules.push(rule(
            "loud steps",
            pick(vocabulary.loud),
            EnergyRange {
                min: Some(round3(median * LOUD_ENERGY_RATIO)),
                max: None,
            },
        ));
    }
    rules.push(rule("steps", pick(vocabulary.most), EnergyRange::default()));
    (rules, half_time)
}
