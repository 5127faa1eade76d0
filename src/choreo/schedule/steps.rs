//! Laying steps: the step rules of a mapping ([`crate::choreo::mapping::StepRule`]) become the
//! timeline's steps on the song's beats, with the grid they land on and the phrase starts.
//!
//! Touch this to change where steps start. Steps are laid back to back from the first beat at
//! least [`FIRST_STEP_S`] into the song (a foot needs time to lift before its first landing):
//! where one ends the next begins, from the first rule matching the bar it starts in; a beat no
//! rule matches is danced in place. A step that would run past the last beat is not laid. With
//! `[repeats] copy`, a bar repeating an earlier bar repeats the step that started on its
//! original's first beat (mirrored where the repeats mirror). With `half_time_steps` the grid is
//! every other beat from the first downbeat.

use std::collections::HashMap;

use crate::choreo::grid::{Grid, phrases};
use crate::choreo::mapping::MappingRules;
use crate::choreo::timeline::StepKey;
use crate::midi::Score;
use crate::model::file::Model;

/// No step starts before this time, seconds: its first foot must lift and swing before it lands.
pub const FIRST_STEP_S: f64 = 0.4;

/// A song's steps and the grid they are laid on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaidSteps {
    /// The steps, in time order.
    pub steps: Vec<StepKey>,
    /// Their beat grid, seconds.
    pub beats_s: Vec<f64>,
    /// Phrase starts, seconds.
    pub phrases_s: Vec<f64>,
}

/// Lays `rules`' steps on `score` for `model` (nothing for a model without footwork or rules
/// without steps).
pub fn lay_steps(score: &Score, model: &Model, rules: &MappingRules) -> LaidSteps {
    let Some(footwork) = &model.footwork else {
        return LaidSteps::default();
    };
    if rules.steps.is_empty() {
        return LaidSteps::default();
    }
    let grid = Grid::new(score);
    let every = if rules.half_time_steps { 2 } else { 1 };
    let first = grid.bars.first().map_or(0, |b| b.first_beat);
    let song_beats: Vec<usize> = (first..grid.beats_s.len()).step_by(every).collect();
    let beats_s: Vec<f64> = song_beats.iter().map(|&b| grid.beats_s[b]).collect();
    let energy = score.bar_energy();
    let repeated = score.repeated_bars();
    let phrases_s: Vec<f64> = phrases(score)
        .iter()
        .filter_map(|p| grid.bars.get(p.first_bar).map(|b| b.start_s))
        .collect();

    let mut steps = Vec::new();
    let mut next_name = vec![0usize; rules.steps.len()];
    let mut mirrored: HashMap<(usize, String), bool> = HashMap::new();
    let mut on_downbeat: HashMap<usize, (String, bool, String)> = HashMap::new();
    let mut g = beats_s.partition_point(|&t| t < FIRST_STEP_S);
    while g < beats_s.len() {
        let song_beat = song_beats[g];
        let bar = grid.bar_of_beat[song_beat];
        let downbeat = grid.bars[bar].first_beat == song_beat;
        let copied = (rules.repeats.copy && downbeat)
            .then(|| repeated.get(bar).copied().flatten())
            .flatten()
            .and_then(|orig| on_downbeat.get(&orig).cloned())
            .map(|(step, mirror, source)| (step, mirror ^ rules.repeats.mirror_alternate, source));
        let chosen = copied.or_else(|| {
            let bar_energy = energy.get(bar).copied().unwrap_or(0.0);
            let r = rules
                .steps
                .iter()
                .position(|rule| rule.matches(bar + 1, bar_energy))?;
            let rule = &rules.steps[r];
            let name = rule.steps[next_name[r] % rule.steps.len()].clone();
            next_name[r] += 1;
            let flip = mirrored.entry((r, name.clone())).or_insert(false);
            let mirror = *flip;
            if rule.mirror_alternate {
                *flip = !*flip;
            }
            Some((name, mirror, rule.label(r)))
        });
        let Some((name, mirror, source)) = chosen else {
            g += 1;
            continue;
        };
        let Some(step) = footwork.step(&name) else {
            g += 1;
            continue;
        };
        let beats = step.beats.max(1) as usize;
        if g + beats >= beats_s.len() {
            break;
        }
        if downbeat {
            on_downbeat.insert(bar, (name.clone(), mirror, source.clone()));
        }
        steps.push(StepKey {
            time_s: beats_s[g],
            step: name,
            mirror,
            source,
        });
        g += beats;
    }
    LaidSteps {
        steps,
        beats_s,
        phrases_s,
    }
}

#[cfg(test)]
mod tests;
