//! The mapping file's TOML format, by example (every key but `on` and the postures is optional;
//! what each means is in [`super`]), and its writer, [`MappingRules::to_toml`].
//!
//! Touch this when rules gain a key (keep old files loading: new keys get defaults). Unknown keys
//! are errors, and so are keys that do not apply to a rule's kind of event, so that a typo never
//! silently does nothing. The structs below are the file as serde sees it; values are
//! [`Spanned`] so that the reader (`read.rs`) can point at it.
//!
//! ```toml
//! model = "human"              # the model whose posture names these are (for people and hints)
//! max_run = 4                  # no posture mix more than 4 keyframes in a row (default: no limit)
//! half_time_steps = true       # steps count every other beat (fast songs; default false)
//!
//! [repeats]                    # a bar that repeats an earlier bar's notes repeats its moves
//! copy = true
//! mirror_alternate = true      # ... mirrored (left <-> right) on every other repeat
//!
//! [[sections]]                 # physics style by loudness, bar by bar (first match wins)
//! max_energy = 0.8             # bars whose energy is at most this ...
//! style = "clumsy"             # ... dance heavier (rules with their own style keep it)
//! extent_scale = 0.8           # ... and smaller: every extent in them is scaled by this
//!
//! [[sections]]
//! min_energy = 2.5
//! style = "brisk"
//!
//! [[rules]]
//! name = "downbeats"           # keyframes say `source = "downbeats"` (default: `rule 1`)
//! on = "downbeat"              # beat | downbeat | bar | note | drum | phrase | section
//! every = 1                    # beat, downbeat, bar: every Nth one (default 1) ...
//! offset = 0                   # ... from the (offset + 1)th on (default 0)
//! cycle = ["raise_arms", "star + bend_knees:0.5", "bow"]  # mixes used in turn, one per hit
//! extent = "velocity"          # or a number (default 1.0): scales every layer's extent
//! velocity_range = [0.8, 1.3]  # the extent at velocity 0 and at 127 (default [0.5, 1.5])
//! style = "brisk"              # clumsy, brisk, crazy, rigid, soft, or normal (default: the section's)
//! mirror_alternate = true      # every other pass through the cycle is mirrored
//! priority = 50                # the higher wins when rules hit the same beat (default 0)
//!
//! [[rules]]
//! on = "bar"
//! every = 4
//! beat = 3                     # bar: which beat of the bar, from 1 (default 1)
//! postures = ["twist_torso"]   # one layered mix, bottom layer first, `name:extent`
//!
//! [[rules]]
//! on = "note"
//! channel = 1                  # note: MIDI channel 1-16 (default: every channel but 10, the drums)
//! pitch = [72, 127]            # note: key range, inclusive, 60 = middle C (default: every key)
//! min_velocity = 40            # note, drum: quieter notes do not count (default 1)
//! cycle = ["raise_left_arm", "raise_right_arm"]
//! priority = 20
//! bars = [9, 16]               # any rule: only in bars 9 to 16 (from 1, inclusive)
//!
//! [[rules]]
//! on = "drum"
//! kind = "snare"               # drum: kick, snare, hihat, cymbal, tom, other
//! postures = ["clap"]
//! priority = 30
//!
//! [[rules]]
//! on = "phrase"                # the first bar of each phrase
//! repeated = false             # phrase: only new material (true: only repeats; default: both)
//! postures = ["jump_ready"]
//! priority = 60
//!
//! [[rules]]
//! on = "section"               # the first bar of each run of bars in an energy range
//! min_energy = 2.5
//! postures = ["star:1.4"]
//! priority = 70
//!
//! [[rules]]
//! on = "beat"                  # every other beat that nothing else claims
//! every = 2
//! offset = 1
//! cycle = ["hip_sway", "nod_head:0.6"]
//! extent = 0.8
//!
//! [[rules]]
//! on = "note"
//! pitch = [0, 47]
//! postures = ["bend_knees"]
//! snap = false                 # land on the note itself, not on its beat (default: the beat)
//! per_beat = 2                 # up to 2 keyframes in one beat (default 1)
//!
//! [[steps]]                    # footwork, for a model with steps: laid back to back on the beats
//! name = "verse steps"         # the steps say `source = "verse steps"` (default: `steps 1`)
//! steps = "step_touch | side_step | box_step"   # danced in turn
//! bars = [1, 16]               # optional: only steps starting in these bars ...
//! max_energy = 2.0             # ... and in bars of this energy (min_energy too)
//! mirror_alternate = true      # every other time a step comes, mirrored (default true)
//!
//! [[overrides]]                # explicit keyframes: they replace whatever lands on their beat
//! bar = 9                      # a bar and beat, both from 1 (beat default 1) ...
//! beat = 1
//! postures = ["raise_arms:1.3"]
//! style = "crazy"
//!
//! [[overrides]]
//! time_s = 12.5                # ... or a time in seconds
//! postures = []                # an empty mix: back to rest
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::{
    DEFAULT_VELOCITY_RANGE, Event, Extent, FilterKey, MappingRules, Override, OverrideTime,
    Repeats, Rule, Section, StepRule, drum_kind_name, format_mix,
};
use crate::choreo::timeline::format_layer;
use crate::fsutil::write_atomic;

impl MappingRules {
    /// The rules as TOML text, which [`MappingRules::parse`] reads back to an equal value.
    pub fn to_toml(&self) -> String {
        let file = MappingToml {
            model: self.model.clone(),
            max_run: self.max_run.map(|n| Spanned::new(0..0, n)),
            repeats: (self.repeats != Repeats::default()).then_some(RepeatsToml {
                copy: self.repeats.copy,
                mirror_alternate: self.repeats.mirror_alternate,
            }),
            sections: self.sections.iter().map(section_toml).collect(),
            rules: self.rules.iter().map(rule_toml).collect(),
            overrides: self.overrides.iter().map(override_toml).collect(),
            half_time_steps: self.half_time_steps,
            steps: self.steps.iter().map(step_rule_toml).collect(),
        };
        toml::to_string(&file).expect("mapping rules always serialise")
    }

    /// Writes the rules atomically.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.to_toml().as_bytes())
    }
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MappingToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) model: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_run: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) repeats: Option<RepeatsToml>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) sections: Vec<Spanned<SectionToml>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) rules: Vec<Spanned<RuleToml>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) overrides: Vec<Spanned<OverrideToml>>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub(super) half_time_steps: bool,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(super) steps: Vec<Spanned<StepRuleToml>>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RepeatsToml {
    #[serde(default)]
    pub(super) copy: bool,
    #[serde(default)]
    pub(super) mirror_alternate: bool,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SectionToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) min_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) style: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) extent_scale: Option<Spanned<f64>>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RuleToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) name: Option<Spanned<String>>,
    pub(super) on: Spanned<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) every: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) offset: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) beat: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) channel: Option<Spanned<u8>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) pitch: Option<Spanned<[u8; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) min_velocity: Option<Spanned<u8>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) kind: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) repeated: Option<Spanned<bool>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) min_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) bars: Option<Spanned<[usize; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) postures: Option<Vec<Spanned<String>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) cycle: Option<Vec<Spanned<String>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) extent: Option<Spanned<ExtentToml>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) velocity_range: Option<Spanned<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) style: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "is_false")]
    pub(super) mirror_alternate: bool,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub(super) priority: i32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) snap: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) per_beat: Option<Spanned<u32>>,
}

impl RuleToml {
    /// Where each filter key is set (its value's offset), in [`FilterKey`] order; `None` where it
    /// is not.
    pub(super) fn filter_keys(&self) -> [(FilterKey, Option<usize>); 10] {
        fn at<T>(value: &Option<Spanned<T>>) -> Option<usize> {
            value.as_ref().map(|s| s.span().start)
        }
        [
            (FilterKey::Every, at(&self.every)),
            (FilterKey::Offset, at(&self.offset)),
            (FilterKey::Beat, at(&self.beat)),
            (FilterKey::Channel, at(&self.channel)),
            (FilterKey::Pitch, at(&self.pitch)),
            (FilterKey::MinVelocity, at(&self.min_velocity)),
            (FilterKey::Kind, at(&self.kind)),
            (FilterKey::Repeated, at(&self.repeated)),
            (FilterKey::MinEnergy, at(&self.min_energy)),
            (FilterKey::MaxEnergy, at(&self.max_energy)),
        ]
    }

    /// A rule on `kind` with nothing else set (what serialising starts from).
    fn on(kind: &str) -> Self {
        Self {
            name: None,
            on: spanned(kind.to_owned()),
            every: None,
            offset: None,
            beat: None,
            channel: None,
            pitch: None,
            min_velocity: None,
            kind: None,
            repeated: None,
            min_energy: None,
            max_energy: None,
            bars: None,
            postures: None,
            cycle: None,
            extent: None,
            velocity_range: None,
            style: None,
            mirror_alternate: false,
            priority: 0,
            snap: None,
            per_beat: None,
        }
    }
}

#[derive(Deserialize, Serialize, Clone)]
#[serde(untagged)]
pub(super) enum ExtentToml {
    /// `extent = 0.8`.
    Number(f64),
    /// `extent = "velocity"` (or a mistake).
    Word(String),
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OverrideToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) bar: Option<Spanned<usize>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) beat: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) time_s: Option<Spanned<f64>>,
    pub(super) postures: Vec<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) style: Option<Spanned<String>>,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(n: &i32) -> bool {
    *n == 0
}

fn spanned<T>(value: T) -> Spanned<T> {
    Spanned::new(0..0, value)
}

fn section_toml(s: &Section) -> Spanned<SectionToml> {
    spanned(SectionToml {
        min_energy: s.energy.min.map(spanned),
        max_energy: s.energy.max.map(spanned),
        style: s.style.map(|c| spanned(c.name().to_owned())),
        extent_scale: (s.extent_scale != 1.0).then(|| spanned(s.extent_scale)),
    })
}

fn rule_toml(r: &Rule) -> Spanned<RuleToml> {
    let mut t = RuleToml {
        name: r.name.clone().map(spanned),
        bars: r.bars.map(spanned),
        style: r.style.map(|c| spanned(c.name().to_owned())),
        mirror_alternate: r.mirror_alternate,
        priority: r.priority,
        snap: (!r.snap).then_some(false),
        per_beat: (r.per_beat != 1).then(|| spanned(r.per_beat)),
        ..RuleToml::on(r.event.kind().name())
    };
    let step = |every: u32, offset: u32| {
        (
            (every != 1).then(|| spanned(every)),
            (offset != 0).then(|| spanned(offset)),
        )
    };
    match r.event {
        Event::Beat { every, offset } | Event::Downbeat { every, offset } => {
            (t.every, t.offset) = step(every, offset);
        }
        Event::Bar {
            every,
            offset,
            beat,
        } => {
            (t.every, t.offset) = step(every, offset);
            t.beat = (beat != 1).then(|| spanned(beat));
        }
        Event::Note {
            channel,
            pitch,
            min_velocity,
        } => {
            t.channel = channel.map(|c| spanned(c.number()));
            t.pitch = (pitch != [0, 127]).then(|| spanned(pitch));
            t.min_velocity = (min_velocity > 1).then(|| spanned(min_velocity));
        }
        Event::Drum { kind, min_velocity } => {
            t.kind = Some(spanned(drum_kind_name(kind).to_owned()));
            t.min_velocity = (min_velocity > 1).then(|| spanned(min_velocity));
        }
        Event::Phrase { repeated } => t.repeated = repeated.map(spanned),
        Event::Section { energy } => {
            t.min_energy = energy.min.map(spanned);
            t.max_energy = energy.max.map(spanned);
        }
    }
    let mixes = || {
        r.moves
            .iter()
            .map(|m| spanned(format_mix(m)))
            .collect::<Vec<_>>()
    };
    match r.moves.as_slice() {
        [single] => t.postures = Some(single.iter().map(|l| spanned(format_layer(l))).collect()),
        _ => t.cycle = Some(mixes()),
    }
    match r.extent {
        Extent::Constant(1.0) => {}
        Extent::Constant(c) => t.extent = Some(spanned(ExtentToml::Number(c))),
        Extent::Velocity { range } => {
            t.extent = Some(spanned(ExtentToml::Word("velocity".into())));
            t.velocity_range = (range != DEFAULT_VELOCITY_RANGE).then(|| spanned(range));
        }
    }
    spanned(t)
}

fn override_toml(o: &Override) -> Spanned<OverrideToml> {
    let (bar, beat, time_s) = match o.at {
        OverrideTime::Beat { bar, beat } => (Some(spanned(bar)), Some(spanned(beat)), None),
        OverrideTime::Time(t) => (None, None, Some(spanned(t))),
    };
    spanned(OverrideToml {
        bar,
        beat,
        time_s,
        postures: o.layers.iter().map(|l| spanned(format_layer(l))).collect(),
        style: o.style.map(|c| spanned(c.name().to_owned())),
    })
}

/// One `[[steps]]` entry as written.
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StepRuleToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) name: Option<String>,
    pub(super) steps: Spanned<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) bars: Option<Spanned<[usize; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) min_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) max_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) mirror_alternate: Option<bool>,
}

/// `rule` as the file writes it.
pub(super) fn step_rule_toml(rule: &StepRule) -> Spanned<StepRuleToml> {
    let at = |v: f64| Spanned::new(0..0, v);
    Spanned::new(
        0..0,
        StepRuleToml {
            name: rule.name.clone(),
            steps: Spanned::new(0..0, rule.steps.join(" | ")),
            bars: rule.bars.map(|b| Spanned::new(0..0, b)),
            min_energy: rule.energy.min.map(at),
            max_energy: rule.energy.max.map(at),
            mirror_alternate: (!rule.mirror_alternate).then_some(false),
        },
    )
}
