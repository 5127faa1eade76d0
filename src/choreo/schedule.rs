//! The scheduler: `(score, model, mapping rules) → keyframe timeline`. [`super::plan`] finds the
//! rules for a song and calls it.
//!
//! Touch this when rules gain a new kind of event or keyframes a new way of being placed. The steps,
//! in order (the rule format and its definitions are in [`super::mapping`]):
//!
//! 1. every rule's events become *hits* on the beat grid ([`super::grid`]): each hit belongs to one
//!    beat, and lands on that beat (or on the note itself with `snap = false`);
//! 2. on each beat the hits compete: the highest priority wins; more than one keyframe per beat
//!    only where a rule asks (`per_beat`), and never two within [`MIN_GAP_S`];
//! 3. the winners take their rule's mixes in turn (mirrored on alternate passes where asked),
//!    scaled by the extent (constant or from velocity) and the bar's section, styled by the rule
//!    or the section;
//! 4. bars that repeat earlier bars copy their keyframes (mirrored on alternate repeats), runs
//!    longer than `max_run` are varied, and overrides replace whatever lands on their beat;
//! 5. each keyframe's target is sent ahead of its landing by the rise time of the slowest joint it
//!    moves, with its style applied ([`super::send`]), so that the pose *arrives* on the beat
//!    (docs/design.md, *Landing on the beat*).
//! 6. the step rules lay the footwork under the keyframes ([`steps`]).
//!
//! Its limits: stiffness is not chosen from the tempo here (the timeline carries a style, not
//! parameters), and a lead longer than the gap to the previous keyframe is clamped rather than
//! shortened by a stiffer style.

use std::ops::Range;

pub mod steps;

use super::auto;
use super::grid::{Grid, phrases_of};
use super::mapping::{
    Event, MappingRules, OVERRIDE_SOURCE, OverrideTime, Section, StyleChoice, UnknownPostureIn,
};
use super::send::assign_send_times;
use super::timeline::{Keyframe, Timeline};
use crate::midi::Score;
use crate::model::file::Model;
use crate::physics::elastic::Style;
use crate::pose::pool::MAX_EXTENT;
use crate::pose::{Layer, Pose};

/// Two keyframes closer than this (seconds) never both stay: the later-ranked one is dropped.
pub const MIN_GAP_S: f64 = 0.05;

/// Why rules could not be scheduled on a score.
#[derive(Debug, thiserror::Error)]
pub enum ScheduleError {
    /// A rule or override names a posture the model's pool does not hold.
    #[error(transparent)]
    UnknownPosture(#[from] UnknownPostureIn),
    /// An override's bar or beat is not in the song.
    #[error("override {index} lands at bar {bar}, beat {beat}, but {reason}")]
    OverrideOutOfRange {
        /// Which override, from 1.
        index: usize,
        /// Its bar.
        bar: usize,
        /// Its beat.
        beat: u32,
        /// What the song has instead.
        reason: String,
    },
}

/// Schedules `rules` on `score` for `model` (the steps are in the module docs). The timeline's
/// `model` is the skeleton's name and its `song` is empty; [`super::plan::plan`] fills the song in.
pub fn schedule(
    score: &Score,
    model: &Model,
    rules: &MappingRules,
) -> Result<Timeline, ScheduleError> {
    rules.check_postures(&model.pool)?;
    let ctx = Context::new(score, model, rules);
    let mut planned = ctx.rule_keyframes();
    if rules.repeats.copy {
        planned = ctx.copy_repeats(planned);
    }
    if let Some(max) = rules.max_run {
        ctx.limit_runs(&mut planned, max as usize);
    }
    ctx.apply_overrides(&mut planned)?;
    let mut keyframes: Vec<Keyframe> = planned.into_iter().map(Planned::into_keyframe).collect();
    let all = vec![true; keyframes.len()];
    assign_send_times(&mut keyframes, model, &all);
    let laid = steps::lay_steps(score, model, rules);
    Ok(Timeline {
        model: model.skeleton.name().to_owned(),
        song: None,
        keyframes,
        steps: laid.steps,
        beats_s: laid.beats_s,
        phrases_s: laid.phrases_s,
    })
}

/// Re-runs the choreography for the keyframes landing in `range_s` (seconds, end excluded) and
/// keeps everything else: keyframes outside the range, and overrides (`source = "override"`)
/// inside it, which also keep new keyframes off their beat. `rules` default to the
/// auto-choreographer's. Kept keyframes keep their send times (moved later only where a new
/// keyframe before them would otherwise overtake them).
pub fn regenerate(
    timeline: &Timeline,
    range_s: Range<f64>,
    score: &Score,
    model: &Model,
    rules: Option<&MappingRules>,
) -> Result<Timeline, ScheduleError> {
    let auto_rules;
    let rules = match rules {
        Some(r) => r,
        None => {
            auto_rules = auto::choreograph(score, model);
            &auto_rules
        }
    };
    let fresh = schedule(score, model, rules)?;
    let grid = Grid::new(score);
    let mut kept: Vec<Keyframe> = timeline
        .keyframes
        .iter()
        .filter(|k| !range_s.contains(&k.time_s) || k.source == OVERRIDE_SOURCE)
        .cloned()
        .collect();
    let blocked: Vec<(Option<usize>, f64)> = kept
        .iter()
        .filter(|k| range_s.contains(&k.time_s))
        .map(|k| (grid.slot_of(k.time_s), k.time_s))
        .collect();
    let new: Vec<Keyframe> = fresh
        .keyframes
        .into_iter()
        .filter(|k| range_s.contains(&k.time_s))
        .filter(|k| {
            let slot = grid.slot_of(k.time_s);
            blocked.iter().all(|&(s, t)| match (s, slot) {
                (Some(a), Some(b)) => a != b && (t - k.time_s).abs() >= MIN_GAP_S,
                _ => (t - k.time_s).abs() >= MIN_GAP_S,
            })
        })
        .collect();
    let mut recompute = vec![false; kept.len()];
    recompute.extend(std::iter::repeat_n(true, new.len()));
    kept.extend(new);
    let mut order: Vec<usize> = (0..kept.len()).collect();
    order.sort_by(|&a, &b| kept[a].time_s.total_cmp(&kept[b].time_s));
    let mut keyframes: Vec<Keyframe> = order.iter().map(|&i| kept[i].clone()).collect();
    let recompute: Vec<bool> = order.iter().map(|&i| recompute[i]).collect();
    assign_send_times(&mut keyframes, model, &recompute);
    // The steps stay as they were: they are laid back to back, so a range of them cannot be
    // re-laid without moving the rest.
    Ok(Timeline {
        model: timeline.model.clone(),
        song: timeline.song.clone(),
        keyframes,
        steps: timeline.steps.clone(),
        beats_s: timeline.beats_s.clone(),
        phrases_s: timeline.phrases_s.clone(),
    })
}

/// Total rotation of a mix, radians: `Σ |φ_j|` over every joint of the layered pose (postures the
/// pool does not hold count as nothing). How "big" a keyframe is.
pub fn total_rotation_rad(model: &Model, layers: &[Layer]) -> f32 {
    let mut pose = Pose::rest(model.skeleton.len());
    for layer in layers {
        if let Some(p) = model.pool.get(&layer.posture) {
            p.apply_layer(&mut pose, layer.extent);
        }
    }
    pose.rotations.iter().map(|r| r.length()).sum()
}

/// One event of one rule, placed on the grid.
#[derive(Clone, Copy, Debug)]
struct Hit {
    rule: usize,
    slot: usize,
    time_s: f64,
    velocity: u8,
}

/// A keyframe while it is being planned, remembering where it came from.
#[derive(Clone, Debug)]
struct Planned {
    time_s: f64,
    slot: Option<usize>,
    rule: Option<usize>,
    /// Which of its rule's keyframes this is (0-based), for cycles and mirroring.
    hit: usize,
    /// The extent factor its layers were scaled by.
    factor: f64,
    layers: Vec<Layer>,
    style: Option<Style>,
    source: String,
}

impl Planned {
    fn into_keyframe(self) -> Keyframe {
        Keyframe {
            time_s: self.time_s,
            send_s: self.time_s,
            layers: self.layers,
            style: self.style,
            source: self.source,
        }
    }
}

struct Context<'a> {
    score: &'a Score,
    model: &'a Model,
    rules: &'a MappingRules,
    grid: Grid,
    energy: Vec<f64>,
    repeated: Vec<Option<usize>>,
    /// Per bar: the first section it matches.
    section_of_bar: Vec<Option<&'a Section>>,
    /// Loudest note-on velocity per beat (0 in silence).
    beat_velocity: Vec<u8>,
}

impl<'a> Context<'a> {
    fn new(score: &'a Score, model: &'a Model, rules: &'a MappingRules) -> Self {
        let grid = Grid::new(score);
        let energy = score.bar_energy();
        let section_of_bar = energy
            .iter()
            .map(|&e| rules.sections.iter().find(|s| s.energy.contains(e)))
            .collect();
        let mut beat_velocity = vec![0u8; grid.beats_s.len()];
        for note in score.notes() {
            if let Some(slot) = grid.slot_of(note.start_s) {
                beat_velocity[slot] = beat_velocity[slot].max(note.velocity.value());
            }
        }
        Self {
            score,
            model,
            rules,
            grid,
            energy,
            repeated: score.repeated_bars(),
            section_of_bar,
            beat_velocity,
        }
    }

    fn section_at(&self, slot: Option<usize>) -> Option<&'a Section> {
        let bar = *self.grid.bar_of_beat.get(slot?)?;
        self.section_of_bar.get(bar).copied().flatten()
    }

    /// The style of a keyframe of `rule` (an override's: `own`) landing on `slot`.
    fn style_for(&self, own: Option<StyleChoice>, slot: Option<usize>) -> Option<Style> {
        own.or_else(|| self.section_at(slot).and_then(|s| s.style))
            .and_then(StyleChoice::style)
    }

    /// Every hit of every rule (step 1).
    fn hits(&self) -> Vec<Hit> {
        let g = &self.grid;
        let mut hits = Vec::new();
        for (ri, rule) in self.rules.rules.iter().enumerate() {
            let steps = |i: usize, every: u32, offset: u32| {
                i >= offset as usize && (i - offset as usize).is_multiple_of(every as usize)
            };
            // Events that land on a beat: the beats they land on.
            let mut slots: Vec<usize> = Vec::new();
            match rule.event {
                Event::Beat { every, offset } => {
                    slots.extend((0..g.beats_s.len()).filter(|&i| steps(i, every, offset)));
                }
                Event::Downbeat { every, offset } => {
                    for (b, bar) in g.bars.iter().enumerate() {
                        if steps(b, every, offset) {
                            slots.push(bar.first_beat);
                        }
                    }
                }
                Event::Bar {
                    every,
                    offset,
                    beat,
                } => {
                    for (b, bar) in g.bars.iter().enumerate() {
                        if steps(b, every, offset)
                            && (1..=bar.beat_count).contains(&(beat as usize))
                        {
                            slots.push(bar.first_beat + beat as usize - 1);
                        }
                    }
                }
                Event::Phrase { repeated } => {
                    for p in phrases_of(&self.repeated) {
                        if repeated.is_none_or(|r| r == p.repeated) {
                            slots.push(g.bars[p.first_bar].first_beat);
                        }
                    }
                }
                Event::Section { energy } => {
                    let inside = |b: usize| energy.contains(self.energy[b]);
                    for (b, bar) in g.bars.iter().enumerate() {
                        if inside(b) && (b == 0 || !inside(b - 1)) {
                            slots.push(bar.first_beat);
                        }
                    }
                }
                Event::Note { .. } | Event::Drum { .. } => {
                    for note in self.score.notes() {
                        let matches = match rule.event {
                            Event::Note {
                                channel,
                                pitch,
                                min_velocity,
                            } => {
                                channel.map_or(!note.is_drum(), |c| c == note.channel)
                                    && (pitch[0]..=pitch[1]).contains(&note.key.number())
                                    && note.velocity.value() >= min_velocity
                            }
                            Event::Drum { kind, min_velocity } => {
                                note.drum_kind() == Some(kind)
                                    && note.velocity.value() >= min_velocity
                            }
                            _ => false,
                        };
                        if let Some(slot) = g.slot_of(note.start_s).filter(|_| matches) {
                            hits.push(Hit {
                                rule: ri,
                                slot,
                                time_s: if rule.snap {
                                    g.beats_s[slot]
                                } else {
                                    note.start_s
                                },
                                velocity: note.velocity.value(),
                            });
                        }
                    }
                }
            }
            hits.extend(
                slots
                    .into_iter()
                    .filter(|&slot| slot < g.beats_s.len())
                    .map(|slot| Hit {
                        rule: ri,
                        slot,
                        time_s: g.beats_s[slot],
                        velocity: self.beat_velocity[slot],
                    }),
            );
        }
        hits.retain(|h| {
            self.rules.rules[h.rule].bars.is_none_or(|[lo, hi]| {
                let bar = g.bar_of_beat[h.slot] + 1;
                (lo..=hi).contains(&bar)
            })
        });
        hits
    }

    /// Steps 1–3: hits, collisions, mixes.
    fn rule_keyframes(&self) -> Vec<Planned> {
        let rules = &self.rules.rules;
        let mut hits = self.hits();
        hits.sort_by(|a, b| {
            a.slot
                .cmp(&b.slot)
                .then(rules[b.rule].priority.cmp(&rules[a.rule].priority))
                .then(a.rule.cmp(&b.rule))
                .then(b.velocity.cmp(&a.velocity))
                .then(a.time_s.total_cmp(&b.time_s))
        });
        let mut accepted: Vec<Hit> = Vec::new();
        let mut slot_start = 0;
        let mut previous_slot_start = 0;
        let mut current_slot = None;
        for h in hits {
            if current_slot != Some(h.slot) {
                previous_slot_start = if current_slot == Some(h.slot.wrapping_sub(1)) {
                    slot_start
                } else {
                    accepted.len()
                };
                slot_start = accepted.len();
                current_slot = Some(h.slot);
            }
            let in_slot = accepted.len() - slot_start;
            let clear = accepted[previous_slot_start..]
                .iter()
                .all(|a| (a.time_s - h.time_s).abs() >= MIN_GAP_S);
            if in_slot < rules[h.rule].per_beat as usize && clear {
                accepted.push(h);
            }
        }
        accepted.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let mut counts = vec![0usize; rules.len()];
        accepted
            .into_iter()
            .map(|h| {
                let rule = &rules[h.rule];
                let hit = counts[h.rule];
                counts[h.rule] += 1;
                let section = self.section_at(Some(h.slot));
                let factor =
                    rule.extent.factor(h.velocity) * section.map_or(1.0, |s| s.extent_scale);
                Planned {
                    time_s: h.time_s,
                    slot: Some(h.slot),
                    rule: Some(h.rule),
                    hit,
                    factor,
                    layers: self.mix_for(h.rule, hit, factor, false),
                    style: self.style_for(rule.style, Some(h.slot)),
                    source: rule.label(h.rule),
                }
            })
            .collect()
    }

    /// Hit `hit` of rule `rule`: its mix in the cycle, scaled by `factor`, mirrored on alternate
    /// passes (and once more where `flip`).
    fn mix_for(&self, rule: usize, hit: usize, factor: f64, flip: bool) -> Vec<Layer> {
        let rule = &self.rules.rules[rule];
        let len = rule.moves.len().max(1);
        let Some(mix) = rule.moves.get(hit % len) else {
            return Vec::new();
        };
        let mirrored = (rule.mirror_alternate && (hit / len) % 2 == 1) != flip;
        let scaled = mix.iter().map(|l| Layer {
            posture: l.posture.clone(),
            extent: scale_extent(l.extent, factor),
        });
        if mirrored {
            self.mirrored(&scaled.collect::<Vec<_>>())
        } else {
            scaled.collect()
        }
    }

    fn mirrored(&self, layers: &[Layer]) -> Vec<Layer> {
        layers
            .iter()
            .map(|l| Layer {
                posture: self
                    .model
                    .pool
                    .mirror_twin(&self.model.skeleton, &l.posture)
                    .unwrap_or_else(|| l.posture.clone()),
                extent: l.extent,
            })
            .collect()
    }

    /// Step 4a: a bar repeating an earlier bar takes that bar's keyframes, mirrored on every other
    /// repeat where asked.
    fn copy_repeats(&self, planned: Vec<Planned>) -> Vec<Planned> {
        let g = &self.grid;
        let mut by_bar: Vec<Vec<Planned>> = vec![Vec::new(); g.bars.len()];
        for p in planned {
            let bar = p.slot.map_or(0, |s| g.bar_of_beat[s]);
            by_bar[bar].push(p);
        }
        let mut repeats_of = vec![0usize; g.bars.len()];
        for b in 0..g.bars.len() {
            let Some(a) = self.repeated.get(b).copied().flatten() else {
                continue;
            };
            repeats_of[a] += 1;
            let mirror = self.rules.repeats.mirror_alternate && repeats_of[a] % 2 == 1;
            let (from, to) = (&g.bars[a], &g.bars[b]);
            let copies: Vec<Planned> = by_bar[a]
                .iter()
                .filter_map(|p| {
                    let offset = p.slot? - from.first_beat;
                    let slot = to.first_beat + offset;
                    if offset >= to.beat_count || slot >= g.beats_s.len() {
                        return None;
                    }
                    let old = p.slot?;
                    let within = (p.time_s - g.beats_s[old]) / g.beat_len_s(old);
                    let rule = p.rule.map(|r| &self.rules.rules[r]);
                    Some(Planned {
                        time_s: g.beats_s[slot] + within * g.beat_len_s(slot),
                        slot: Some(slot),
                        layers: if mirror {
                            self.mirrored(&p.layers)
                        } else {
                            p.layers.clone()
                        },
                        style: self.style_for(rule.and_then(|r| r.style), Some(slot)),
                        source: format!(
                            "{}, repeat of bar {}{}",
                            p.source,
                            a + 1,
                            if mirror { ", mirrored" } else { "" }
                        ),
                        ..p.clone()
                    })
                })
                .collect();
            by_bar[b] = copies;
        }
        let mut out: Vec<Planned> = by_bar.into_iter().flatten().collect();
        out.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        out
    }

    /// Step 4b: no mix more than `max` keyframes in a row; the one that would be takes another
    /// mix of its rule's cycle (or its mirror), preferring one unlike the next keyframe's, else
    /// the rest pose.
    fn limit_runs(&self, planned: &mut [Planned], max: usize) {
        let mut previous: Option<Vec<String>> = None;
        let mut run = 0;
        for i in 0..planned.len() {
            let mut key = mix_key(&planned[i].layers);
            run = if previous.as_ref() == Some(&key) {
                run + 1
            } else {
                1
            };
            if run > max {
                let next = planned.get(i + 1).map(|p| mix_key(&p.layers));
                let layers = self.alternative(&planned[i], &key, next.as_ref());
                planned[i].layers = layers;
                planned[i].source.push_str(", varied");
                key = mix_key(&planned[i].layers);
                run = 1;
            }
            previous = Some(key);
        }
    }

    fn alternative(&self, p: &Planned, avoid: &[String], next: Option<&Vec<String>>) -> Vec<Layer> {
        let Some(rule) = p.rule else {
            return Vec::new();
        };
        let len = self.rules.rules[rule].moves.len();
        let mut candidates = Vec::new();
        for step in 0..len {
            for flip in [false, true] {
                candidates.push(self.mix_for(rule, p.hit + step, p.factor, flip));
            }
        }
        let differs = |c: &Vec<Layer>| mix_key(c) != avoid;
        candidates
            .iter()
            .find(|c| differs(c) && next.is_none_or(|n| mix_key(c) != *n))
            .or_else(|| candidates.iter().find(|c| differs(c)))
            .cloned()
            .unwrap_or_default()
    }

    /// Step 4c: overrides replace whatever lands on their beat (a later override replaces an
    /// earlier one on the same beat).
    fn apply_overrides(&self, planned: &mut Vec<Planned>) -> Result<(), ScheduleError> {
        let g = &self.grid;
        for (i, o) in self.rules.overrides.iter().enumerate() {
            let (time_s, slot) = match o.at {
                OverrideTime::Beat { bar, beat } => {
                    let out_of_range = |reason: String| ScheduleError::OverrideOutOfRange {
                        index: i + 1,
                        bar,
                        beat,
                        reason,
                    };
                    let Some(b) = bar.checked_sub(1).and_then(|i| g.bars.get(i)) else {
                        return Err(out_of_range(format!("the song has {} bars", g.bars.len())));
                    };
                    let slot = (b.first_beat + beat as usize).saturating_sub(1);
                    if beat == 0 || beat as usize > b.beat_count || slot >= g.beats_s.len() {
                        return Err(out_of_range(format!(
                            "bar {bar} has {} beats",
                            b.beat_count.min(g.beats_s.len() - b.first_beat)
                        )));
                    }
                    (g.beats_s[slot], Some(slot))
                }
                OverrideTime::Time(t) => (t, g.slot_of(t)),
            };
            planned.retain(|p| match (slot, p.slot) {
                (Some(a), Some(b)) => a != b && (p.time_s - time_s).abs() >= MIN_GAP_S,
                _ => (p.time_s - time_s).abs() >= MIN_GAP_S,
            });
            planned.push(Planned {
                time_s,
                slot,
                rule: None,
                hit: 0,
                factor: 1.0,
                layers: o.layers.clone(),
                style: self.style_for(o.style, slot),
                source: OVERRIDE_SOURCE.to_owned(),
            });
        }
        planned.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        Ok(())
    }
}

/// What makes two keyframes "the same posture" for `max_run`: the sorted posture names.
fn mix_key(layers: &[Layer]) -> Vec<String> {
    let mut names: Vec<String> = layers.iter().map(|l| l.posture.clone()).collect();
    names.sort();
    names.dedup();
    names
}

/// A layer's extent times `factor`, within `0…MAX_EXTENT`, to 0.01.
fn scale_extent(extent: f32, factor: f64) -> f32 {
    let e = (f64::from(extent) * factor).clamp(0.0, f64::from(MAX_EXTENT));
    ((e * 100.0).round() / 100.0) as f32
}

#[cfg(test)]
mod tests;
