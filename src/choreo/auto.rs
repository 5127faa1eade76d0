//! The auto-choreographer: writes [`MappingRules`] for a song and a model when no mapping exists —
//! the same rules a person could write (and save as a `.map.toml` to tune by hand).
//!
//! Touch this to change what an automatic dance looks like. It works for every model, because it
//! never looks at posture names: it sorts the pool by what each posture *does* ([`classify`]):
//!
//! - **size**: the total rotation `Σ |φ_j|` a posture applies (many joints or large angles); the
//!   biggest third are the *big* moves, kept for downbeats, phrase starts and cymbals;
//! - **height**: where on the body it moves, `0` lowest to `1` highest — the rest-pose height of
//!   the joints it rotates, weighted by angle × lever (the reach of the joint's subtree). A
//!   creature lying flat (less tall than a third of its length, like the myriapod) has no real up
//!   and down: there height is the distance along the tree from the joints that touch the floor;
//! - **side**: its mirror twin ([`crate::pose::PosturePool::mirror_twin`]), so that alternate
//!   repeats and alternate passes of a cycle can swap left and right.
//!
//! From the score it reads the drum kinds present, the register of the notes, the energy of each
//! bar and the repeated bars, and writes, from the highest priority down:
//!
//! | rule | postures | extent (velocity 0 → 127) |
//! |---|---|---|
//! | first bar of each loud section | the biggest upper move layered over the biggest lower one | 1.0 → 1.4 |
//! | first bar of each new phrase | big moves in turn | 1.0 → 1.4 |
//! | downbeats | big moves in turn, mirrored on alternate passes | 0.9 → 1.3 |
//! | cymbals, snares, kicks, toms (when the song has them) | big / upper / lower / sided moves | 0.7 → 1.1 |
//! | high notes, low notes | upper-body moves / lower-body moves | 0.6 → 1.0 |
//! | every other beat | the moderate moves in turn, mirrored on alternate passes | 0.45 → 0.85 |
//!
//! plus two sections — calm bars (energy ≤ 0.7 × the median bar's) dance `clumsy` (heavier, more
//! damping) and smaller, loud bars (≥ 1.3 × median) `brisk` and bigger — repeated bars copying
//! their original's moves, mirrored on alternate repeats, and `max_run = 4`, so no posture comes
//! more than 4 times in a row. A model with footwork also gets step rules ([`steps`]). Off-beat rules use moves that are not big where at least two such
//! remain, so that downbeats stand out. Hi-hats and other percussion make no rule: they are too
//! dense to dance every hit.

pub mod steps;

use glam::Vec3;

use super::mapping::{
    EnergyRange, Event, Extent, MappingRules, Repeats, Rule, Section, StyleChoice,
};
use crate::midi::{DrumKind, Score};
use crate::model::file::Model;
use crate::physics::elastic::Style;
use crate::pose::Layer;
use crate::skeleton::Skeleton;

/// Longest run of one posture the auto-choreographer allows.
pub const MAX_RUN: u32 = 4;

/// Bars at most this fraction of the median bar's energy are calm.
pub const CALM_ENERGY_RATIO: f64 = 0.7;

/// Bars at least this multiple of the median bar's energy are loud.
pub const LOUD_ENERGY_RATIO: f64 = 1.3;

/// Choices of the auto-choreographer beyond the song and the model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AutoSettings {
    /// Another take: every cycle starts this many moves later (0: the first take).
    pub variation: u32,
}

/// What a posture does, as the auto-choreographer sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct PostureProfile {
    /// Its name in the pool.
    pub name: String,
    /// `Σ |φ_j|` over the joints it moves, radians.
    pub total_rotation_rad: f32,
    /// How many joints it moves.
    pub joints: usize,
    /// Where on the body it moves: 0 lowest, 1 highest (see the module docs).
    pub height: f32,
    /// Its mirror twin in the pool, if it has one.
    pub twin: Option<String>,
}

/// A posture of the pool and its mirror twin.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MirrorPair {
    /// The posture met first in pool order.
    pub first: String,
    /// Its twin.
    pub twin: String,
}

/// A pool sorted into the groups the rules draw from. Every list holds posture names.
#[derive(Clone, Debug, PartialEq)]
pub struct PoolClasses {
    /// Every posture that moves something, in pool order.
    pub profiles: Vec<PostureProfile>,
    /// The biggest third by total rotation, biggest first.
    pub big: Vec<String>,
    /// The rest, biggest first (the big ones where nothing else is left).
    pub moderate: Vec<String>,
    /// The highest third by height, highest first.
    pub upper: Vec<String>,
    /// The lowest third by height, lowest first.
    pub lower: Vec<String>,
    /// Postures with a mirror twin, each pair once (in pool order of the first).
    pub sided: Vec<MirrorPair>,
}

impl PoolClasses {
    /// The profile of `name`.
    pub fn profile(&self, name: &str) -> Option<&PostureProfile> {
        self.profiles.iter().find(|p| p.name == name)
    }

    /// `names` without the big moves, where at least two remain (else `names` itself).
    fn not_big(&self, names: &[String]) -> Vec<String> {
        let rest: Vec<String> = names
            .iter()
            .filter(|n| !self.big.contains(n))
            .cloned()
            .collect();
        if rest.len() >= 2 {
            rest
        } else {
            names.to_vec()
        }
    }
}

/// The auto-choreographer's rules for `score` danced by `model` (the first take).
pub fn choreograph(score: &Score, model: &Model) -> MappingRules {
    choreograph_with(score, model, &AutoSettings::default())
}

/// The auto-choreographer's rules with `settings` (see the module docs for what it writes).
pub fn choreograph_with(score: &Score, model: &Model, settings: &AutoSettings) -> MappingRules {
    let classes = classify(model);
    let mut rules = MappingRules {
        model: Some(model.skeleton.name().to_owned()),
        max_run: Some(MAX_RUN),
        repeats: Repeats {
            copy: true,
            mirror_alternate: true,
        },
        ..MappingRules::default()
    };
    if classes.profiles.is_empty() {
        return rules;
    }
    let turn = settings.variation as usize;
    let cycle = |names: &[String], shift: usize| -> Vec<Vec<Layer>> {
        let n = names.len().max(1);
        (0..names.len())
            .map(|i| vec![layer(&names[(i + shift) % n], 1.0)])
            .collect()
    };
    let velocity = |lo: f64, hi: f64| Extent::Velocity { range: [lo, hi] };
    let rule =
        |name: &str, event: Event, moves: Vec<Vec<Layer>>, extent: Extent, priority: i32| Rule {
            name: Some(format!("auto: {name}")),
            extent,
            priority,
            ..Rule::new(event, moves)
        };

    // Sections by loudness, relative to the song's own median bar.
    let energy = score.bar_energy();
    let mut sorted = energy.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    let loud = (median > 0.0).then(|| round3(median * LOUD_ENERGY_RATIO));
    if median > 0.0 {
        rules.sections.push(Section {
            energy: EnergyRange {
                min: None,
                max: Some(round3(median * CALM_ENERGY_RATIO)),
            },
            style: Some(StyleChoice::Styled(Style::Clumsy)),
            extent_scale: 0.85,
        });
        rules.sections.push(Section {
            energy: EnergyRange {
                min: loud,
                max: None,
            },
            style: Some(StyleChoice::Styled(Style::Brisk)),
            extent_scale: 1.15,
        });
    }
    if let Some(loud) = loud
        && energy.iter().any(|&e| e >= loud)
    {
        rules.rules.push(rule(
            "loud section",
            Event::Section {
                energy: EnergyRange {
                    min: Some(loud),
                    max: None,
                },
            },
            vec![climax(&classes, model)],
            velocity(1.0, 1.4),
            70,
        ));
    }

    rules.rules.push(rule(
        "new phrase",
        Event::Phrase {
            repeated: Some(false),
        },
        cycle(&classes.big, turn + 1),
        velocity(1.0, 1.4),
        60,
    ));
    rules.rules.push(Rule {
        mirror_alternate: true,
        ..rule(
            "downbeat",
            Event::Downbeat {
                every: 1,
                offset: 0,
            },
            cycle(&classes.big, turn),
            velocity(0.9, 1.3),
            50,
        )
    });

    // Drum accents, for the kinds the song plays.
    let drums: Vec<DrumKind> = score.drum_notes().filter_map(|n| n.drum_kind()).collect();
    let has = |k: DrumKind| drums.contains(&k);
    let upper = classes.not_big(&classes.upper);
    let lower = classes.not_big(&classes.lower);
    let drum = |kind: DrumKind| Event::Drum {
        kind,
        min_velocity: 1,
    };
    if has(DrumKind::Cymbal) {
        rules.rules.push(rule(
            "cymbal",
            drum(DrumKind::Cymbal),
            cycle(&classes.big, turn + 2),
            velocity(0.9, 1.2),
            45,
        ));
    }
    if has(DrumKind::Snare) {
        rules.rules.push(Rule {
            mirror_alternate: true,
            ..rule(
                "snare",
                drum(DrumKind::Snare),
                cycle(&upper, turn),
                velocity(0.7, 1.1),
                40,
            )
        });
    }
    if has(DrumKind::Kick) {
        rules.rules.push(rule(
            "kick",
            drum(DrumKind::Kick),
            cycle(&lower, turn),
            velocity(0.7, 1.1),
            35,
        ));
    }
    if has(DrumKind::Tom) {
        let sided: Vec<String> = classes
            .sided
            .iter()
            .flat_map(|pair| [pair.first.clone(), pair.twin.clone()])
            .collect();
        let moves = if sided.len() >= 2 {
            sided
        } else {
            classes.moderate.clone()
        };
        rules.rules.push(rule(
            "tom",
            drum(DrumKind::Tom),
            cycle(&moves, turn),
            velocity(0.7, 1.1),
            30,
        ));
    }

    // Register: arms (or whatever is high on this body) for high notes, crouches for low ones.
    let mut keys: Vec<u8> = score
        .notes()
        .iter()
        .filter(|n| !n.is_drum())
        .map(|n| n.key.number())
        .collect();
    keys.sort_unstable();
    if !keys.is_empty() {
        let quantile = |q: f64| keys[((keys.len() - 1) as f64 * q).round() as usize];
        let high = quantile(0.75).clamp(67, 84);
        let low = quantile(0.25).clamp(43, 57);
        let note = |pitch: [u8; 2]| Event::Note {
            channel: None,
            pitch,
            min_velocity: 1,
        };
        if keys.last().is_some_and(|&k| k >= high) {
            rules.rules.push(Rule {
                mirror_alternate: true,
                ..rule(
                    "high notes",
                    note([high, 127]),
                    cycle(&upper, turn),
                    velocity(0.6, 1.0),
                    25,
                )
            });
        }
        if keys.first().is_some_and(|&k| k <= low) {
            rules.rules.push(rule(
                "low notes",
                note([0, low]),
                cycle(&lower, turn),
                velocity(0.6, 1.0),
                20,
            ));
        }
    }

    rules.rules.push(Rule {
        mirror_alternate: true,
        ..rule(
            "beat",
            Event::Beat {
                every: 1,
                offset: 0,
            },
            cycle(&classes.moderate, turn),
            velocity(0.45, 0.85),
            10,
        )
    });
    (rules.steps, rules.half_time_steps) = steps::step_rules(score, model, median);
    rules
}

/// The climax of a loud section: the biggest upper-body move layered over the biggest lower-body
/// move that shares no joint with it (at 0.6), else the biggest move alone.
fn climax(classes: &PoolClasses, model: &Model) -> Vec<Layer> {
    let by_size = |names: &[String]| -> Option<String> {
        names
            .iter()
            .filter_map(|n| classes.profile(n))
            .max_by(|a, b| a.total_rotation_rad.total_cmp(&b.total_rotation_rad))
            .map(|p| p.name.clone())
    };
    let biggest = classes.big[0].clone();
    let (Some(top), Some(bottom)) = (by_size(&classes.upper), by_size(&classes.lower)) else {
        return vec![layer(&biggest, 1.0)];
    };
    let joints = |name: &str| -> Vec<u16> {
        model
            .pool
            .get(name)
            .map(|p| p.rotations.iter().map(|(id, _)| id.0).collect())
            .unwrap_or_default()
    };
    let (a, b) = (joints(&top), joints(&bottom));
    if top == bottom || a.iter().any(|j| b.contains(j)) {
        vec![layer(&biggest, 1.0)]
    } else {
        vec![layer(&top, 1.0), layer(&bottom, 0.6)]
    }
}

fn layer(name: &str, extent: f32) -> Layer {
    Layer {
        posture: name.to_owned(),
        extent,
    }
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Profiles every posture of the model's pool that moves something, in pool order.
pub fn profile(model: &Model) -> Vec<PostureProfile> {
    let skeleton = &model.skeleton;
    let levels = vertical_levels(skeleton);
    let levers = levers_m(skeleton);
    let floor_m = 0.02 * skeleton.size_m().max(1e-3);
    model
        .pool
        .postures()
        .iter()
        .filter_map(|p| {
            let moved: Vec<(usize, Vec3)> = p
                .rotations
                .iter()
                .filter(|(_, r)| r.length() > 1e-6)
                .map(|(id, r)| (id.index(), *r))
                .collect();
            if moved.is_empty() {
                return None;
            }
            let total: f32 = moved.iter().map(|(_, r)| r.length()).sum();
            let (mut weighted, mut weights) = (0.0f32, 0.0f32);
            for &(j, r) in &moved {
                let w = r.length() * (levers[j] + floor_m);
                weighted += w * levels[j];
                weights += w;
            }
            Some(PostureProfile {
                name: p.name.clone(),
                total_rotation_rad: total,
                joints: moved.len(),
                height: if weights > 0.0 {
                    weighted / weights
                } else {
                    0.5
                },
                twin: model.pool.mirror_twin(skeleton, &p.name),
            })
        })
        .collect()
}

/// Sorts the model's pool into the groups the rules draw from (see the module docs).
pub fn classify(model: &Model) -> PoolClasses {
    let profiles = profile(model);
    let n = profiles.len();
    let third = n.div_ceil(3).max(1);
    let mut by_size: Vec<&PostureProfile> = profiles.iter().collect();
    by_size.sort_by(|a, b| b.total_rotation_rad.total_cmp(&a.total_rotation_rad));
    let mut by_height: Vec<&PostureProfile> = profiles.iter().collect();
    by_height.sort_by(|a, b| b.height.total_cmp(&a.height));
    let names =
        |ps: &[&PostureProfile]| -> Vec<String> { ps.iter().map(|p| p.name.clone()).collect() };
    let big = names(&by_size[..third.min(n)]);
    let mut moderate = names(&by_size[third.min(n)..]);
    if moderate.is_empty() {
        moderate = big.clone();
    }
    let upper = names(&by_height[..third.min(n)]);
    let mut lower = names(&by_height[n - third.min(n)..]);
    lower.reverse();
    let mut sided: Vec<MirrorPair> = Vec::new();
    for p in &profiles {
        if let Some(twin) = &p.twin
            && !sided
                .iter()
                .any(|pair| &pair.first == twin || &pair.twin == twin || pair.first == p.name)
        {
            sided.push(MirrorPair {
                first: p.name.clone(),
                twin: twin.clone(),
            });
        }
    }
    PoolClasses {
        profiles,
        big,
        moderate,
        upper,
        lower,
        sided,
    }
}

/// Each joint's vertical level, 0 lowest to 1 highest: its rest height over the skeleton's height
/// range, or — for a body less tall than a third of its length — its distance in bones from the
/// nearest joint that touches the floor (from the root where none does), over the largest.
pub fn vertical_levels(skeleton: &Skeleton) -> Vec<f32> {
    let rest = skeleton.rest_positions();
    let lo = rest
        .iter()
        .fold(Vec3::splat(f32::INFINITY), |a, p| a.min(*p));
    let hi = rest
        .iter()
        .fold(Vec3::splat(f32::NEG_INFINITY), |a, p| a.max(*p));
    let span = hi - lo;
    let horizontal = span.x.max(span.z);
    if span.y > 0.0 && span.y * 3.0 >= horizontal {
        return rest.iter().map(|p| (p.y - lo.y) / span.y).collect();
    }
    // Breadth-first over the tree from the floor contacts (or the root).
    let n = skeleton.len();
    let mut hops = vec![usize::MAX; n];
    let mut queue: std::collections::VecDeque<usize> =
        skeleton.contacts().map(|id| id.index()).collect();
    if queue.is_empty() {
        queue.push_back(skeleton.root().index());
    }
    for &j in &queue {
        hops[j] = 0;
    }
    while let Some(j) = queue.pop_front() {
        let id = crate::skeleton::JointId(j as u16);
        let neighbours = skeleton
            .parent(id)
            .into_iter()
            .chain(skeleton.children(id).iter().copied());
        for k in neighbours {
            if hops[k.index()] == usize::MAX {
                hops[k.index()] = hops[j] + 1;
                queue.push_back(k.index());
            }
        }
    }
    let max = hops
        .iter()
        .copied()
        .filter(|&h| h != usize::MAX)
        .max()
        .unwrap_or(0);
    if max == 0 {
        return vec![0.5; n];
    }
    hops.iter()
        .map(|&h| h.min(max) as f32 / max as f32)
        .collect()
}

/// Each joint's lever, metres: the farthest any joint below it lies from it at rest (0 for tips).
fn levers_m(skeleton: &Skeleton) -> Vec<f32> {
    let rest = skeleton.rest_positions();
    let mut lever = vec![0.0f32; skeleton.len()];
    for id in skeleton.ids() {
        let mut up = skeleton.parent(id);
        while let Some(a) = up {
            let d = rest[id.index()].distance(rest[a.index()]);
            lever[a.index()] = lever[a.index()].max(d);
            up = skeleton.parent(a);
        }
    }
    lever
}

#[cfg(test)]
mod tests;
