//! Mapping rules (`songs/NAME.map.toml`, or `--mapping FILE`): which musical events become which
//! keyframes — postures, extent, physics style — as people write them and as the
//! auto-choreographer ([`super::auto`]) writes them. The scheduler ([`super::schedule`]) applies
//! them to a score.
//!
//! Touch this when rules gain a new kind of event or a new setting (keep old files loading: new
//! keys get defaults). Unknown keys are errors, and so are keys that do not apply to a rule's kind
//! of event, so that a typo never silently does nothing. Errors name the file, line and column,
//! and suggest the nearest name for a misspelt posture, style, event kind or drum kind. The format,
//! by example (every key but `on` and the postures is optional):
//!
//! ```toml
//! model = "human"              # the model whose posture names these are (for people and hints)
//! max_run = 4                  # no posture mix more than 4 keyframes in a row (default: no limit)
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
//!
//! Definitions the scheduler follows:
//! - **beats, downbeats, bars** are the score's ([`crate::midi::Score::beats`], `bars`): bars
//!   count from 1, beats within a bar from 1; `every`/`offset` count over the whole song.
//! - a **note** or **drum** event is a note-on; drums are channel 10 (kinds as
//!   [`DrumKind::from_key`]). Its **beat** is the beat it falls in, or the next beat when it falls
//!   in the last quarter of a beat (a note played early still belongs to its beat).
//! - **velocity** of a note event is the note's; of any other event, the loudest note-on in its
//!   beat (0 in silence). `extent = "velocity"` maps it linearly onto `velocity_range`.
//! - **energy** of a bar is the mean over its beats of Σ velocity/127 of the note-ons in each beat
//!   ([`crate::midi::Score::beat_energy`]): a four-note chord at full velocity on every beat is 4.
//! - a **phrase** is a stretch of bars between changes of repetition: it starts at bar 1, where a
//!   bar repeating an earlier bar follows one that does not (or one that repeats something else
//!   than the bar before its own original), and where new material follows repeats.
//! - **collisions**: every event belongs to a beat; by default a beat gets one keyframe, from
//!   the rule with the highest priority (ties: the rule listed first, then the louder event). A
//!   rule with `per_beat = N` may share a beat with up to N − 1 other keyframes, which only happens
//!   with `snap = false` (two keyframes closer than 50 ms never both stay).
//! - **cycles and mirroring** count the keyframes a rule actually made, in time order: hit `k`
//!   uses mix `k mod len`; with `mirror_alternate` every odd pass (`k / len` odd) uses each
//!   posture's mirror twin (`raise_left_arm` for `raise_right_arm`; a posture without a twin in the
//!   pool stays as it is).
//! - **repeats**, **max_run** and then **overrides** apply after the rules, in that order. With
//!   `copy`, a repeating bar takes its original's keyframes *instead of* the rules' (so a rule
//!   only ever acts on bars that repeat nothing: `phrase` with `repeated = true` is for mappings
//!   that do not copy). A run longer than `max_run` takes the next mix of its rule's cycle, or
//!   else the rest pose.
//! - **sections** never make keyframes: they restyle and rescale those landing in their bars.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::timeline::{format_layer, parse_layer, parse_style, style_name};
use crate::fsutil::{nearest, write_atomic};
use crate::midi::{Channel, DrumKind};
use crate::model::file::{Model, ModelFileError};
use crate::physics::elastic::Style;
use crate::pose::pool::MAX_EXTENT;
use crate::pose::pool::UnknownPosture;
use crate::pose::{Layer, PosturePool};

/// The extent at velocity 0 and 127 when a rule says `extent = "velocity"` without a range.
pub const DEFAULT_VELOCITY_RANGE: [f64; 2] = [0.5, 1.5];

/// The name every override's keyframes carry as their `source` (no rule may take it).
pub const OVERRIDE_SOURCE: &str = "override";

/// A whole mapping: rules, sections, repeat handling and overrides.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MappingRules {
    /// The model the posture names were written for, if the file says.
    pub model: Option<String>,
    /// No posture mix more than this many keyframes in a row (`None`: no limit).
    pub max_run: Option<u32>,
    /// What bars that repeat earlier bars do.
    pub repeats: Repeats,
    /// Physics style and extent by loudness, per bar; the first section a bar matches applies.
    pub sections: Vec<Section>,
    /// The rules, in file order (ties in priority go to the earlier rule).
    pub rules: Vec<Rule>,
    /// Explicit keyframes that win over every rule.
    pub overrides: Vec<Override>,
}

/// What a bar that repeats an earlier bar's notes (see [`crate::midi::Score::repeated_bars`]) does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Repeats {
    /// Repeat the earlier bar's keyframes (same beats, same mixes) instead of applying the rules.
    pub copy: bool,
    /// Mirror the copy on every other repeat of the same bar (the 1st, 3rd, … repeat).
    pub mirror_alternate: bool,
}

/// A range of bar energy (see the module docs), both ends inclusive and optional.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyRange {
    /// Lowest energy that matches.
    pub min: Option<f64>,
    /// Highest energy that matches.
    pub max: Option<f64>,
}

impl EnergyRange {
    /// Whether `energy` lies in the range.
    pub fn contains(&self, energy: f64) -> bool {
        self.min.is_none_or(|m| energy >= m) && self.max.is_none_or(|m| energy <= m)
    }
}

/// A physics style choice: the model's own parameters, or one of the paper's styles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StyleChoice {
    /// The model's own parameters (`style = "normal"`), whatever the section says.
    Normal,
    /// One of the styles.
    Styled(Style),
}

impl StyleChoice {
    /// The style a keyframe gets (`None` for the model's own parameters).
    pub fn style(self) -> Option<Style> {
        match self {
            StyleChoice::Normal => None,
            StyleChoice::Styled(s) => Some(s),
        }
    }

    /// The file name: `normal`, `clumsy`, `brisk`, …
    pub fn name(self) -> &'static str {
        match self {
            StyleChoice::Normal => "normal",
            StyleChoice::Styled(s) => style_name(s),
        }
    }

    /// Parses `normal` or a style name, suggesting the nearest for a typo.
    pub fn parse(name: &str) -> Result<Self, String> {
        if name == "normal" {
            Ok(StyleChoice::Normal)
        } else {
            parse_style(name).map(StyleChoice::Styled)
        }
    }
}

/// Physics style and extent for the bars in an energy range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Which bars.
    pub energy: EnergyRange,
    /// The style of keyframes landing in them whose rule sets none.
    pub style: Option<StyleChoice>,
    /// Scales the extent of every rule-made keyframe landing in them.
    pub extent_scale: f64,
}

/// The musical event a rule listens to, with its filters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// Every `every`-th beat from beat `offset` (0-based) on.
    Beat {
        /// Step, ≥ 1.
        every: u32,
        /// First beat, 0-based.
        offset: u32,
    },
    /// Every `every`-th bar's first beat from bar `offset` (0-based) on.
    Downbeat {
        /// Step, ≥ 1.
        every: u32,
        /// First bar, 0-based.
        offset: u32,
    },
    /// Beat `beat` (from 1) of every `every`-th bar from bar `offset` (0-based) on.
    Bar {
        /// Step, ≥ 1.
        every: u32,
        /// First bar, 0-based.
        offset: u32,
        /// Which beat of the bar, from 1.
        beat: u32,
    },
    /// A note-on in a key range.
    Note {
        /// Only this channel (`None`: every channel but the drums').
        channel: Option<Channel>,
        /// Lowest and highest key, inclusive.
        pitch: [u8; 2],
        /// Quieter notes do not count.
        min_velocity: u8,
    },
    /// A drum hit (channel 10) of one kind.
    Drum {
        /// Which drums.
        kind: DrumKind,
        /// Quieter hits do not count.
        min_velocity: u8,
    },
    /// The first bar of each phrase (see the module docs).
    Phrase {
        /// `Some(true)`: only phrases that repeat earlier bars; `Some(false)`: only new material.
        repeated: Option<bool>,
    },
    /// The first bar of each run of bars whose energy lies in the range.
    Section {
        /// Which bars.
        energy: EnergyRange,
    },
}

impl Event {
    /// The `on = "…"` name of this kind of event.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Event::Beat { .. } => "beat",
            Event::Downbeat { .. } => "downbeat",
            Event::Bar { .. } => "bar",
            Event::Note { .. } => "note",
            Event::Drum { .. } => "drum",
            Event::Phrase { .. } => "phrase",
            Event::Section { .. } => "section",
        }
    }
}

/// Every `on = "…"` name, in the order the docs list them.
pub const EVENT_KINDS: [&str; 7] = [
    "beat", "downbeat", "bar", "note", "drum", "phrase", "section",
];

/// How big a rule's moves are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Extent {
    /// Every layer's extent times this.
    Constant(f64),
    /// Every layer's extent times `lo + (hi − lo) · velocity / 127`.
    Velocity {
        /// The factor at velocity 0 and at velocity 127.
        range: [f64; 2],
    },
}

impl Extent {
    /// The factor for an event of `velocity` (0–127).
    pub fn factor(&self, velocity: u8) -> f64 {
        match *self {
            Extent::Constant(c) => c,
            Extent::Velocity { range: [lo, hi] } => lo + (hi - lo) * f64::from(velocity) / 127.0,
        }
    }
}

/// One rule: an event, what to do on it, and how it competes with other rules.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    /// A name for people; keyframes carry it as their source.
    pub name: Option<String>,
    /// What it listens to.
    pub event: Event,
    /// Only events in these bars (from 1, inclusive).
    pub bars: Option<[usize; 2]>,
    /// The mixes used in turn, one per keyframe made (a single mix: always that one).
    pub moves: Vec<Vec<Layer>>,
    /// How big the moves are.
    pub extent: Extent,
    /// Its physics style (`None`: the section's, else the model's own).
    pub style: Option<StyleChoice>,
    /// Every other pass through `moves` is mirrored.
    pub mirror_alternate: bool,
    /// The higher wins a beat.
    pub priority: i32,
    /// Land on the event's beat (`true`) or on the note itself.
    pub snap: bool,
    /// How many keyframes a beat may hold when this rule adds one.
    pub per_beat: u32,
}

impl Rule {
    /// A rule on `event` making `moves` in turn, with every other setting at its default.
    pub fn new(event: Event, moves: Vec<Vec<Layer>>) -> Self {
        Self {
            name: None,
            event,
            bars: None,
            moves,
            extent: Extent::Constant(1.0),
            style: None,
            mirror_alternate: false,
            priority: 0,
            snap: true,
            per_beat: 1,
        }
    }

    /// What its keyframes carry as `source`: its name, else `rule N` (`index` from 0).
    pub fn label(&self, index: usize) -> String {
        self.name
            .clone()
            .unwrap_or_else(|| format!("rule {}", index + 1))
    }
}

/// When an override lands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OverrideTime {
    /// Beat `beat` of bar `bar`, both from 1.
    Beat {
        /// Bar number, from 1.
        bar: usize,
        /// Beat in the bar, from 1.
        beat: u32,
    },
    /// A time in seconds.
    Time(f64),
}

/// An explicit keyframe that replaces whatever the rules put on its beat.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// When it lands.
    pub at: OverrideTime,
    /// The mix, bottom layer first (empty: the rest pose).
    pub layers: Vec<Layer>,
    /// Its physics style (`None`: the section's, else the model's own).
    pub style: Option<StyleChoice>,
}

/// A posture name in rules that the pool does not hold, and where it is used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{place}: {source}")]
pub struct UnknownPostureIn {
    /// `rule 3 (downbeats)` or `override 2`.
    pub place: String,
    /// The name and the nearest one the pool holds.
    pub source: UnknownPosture,
}

impl MappingRules {
    /// Reads a mapping file; with `model`, posture names are checked against its pool.
    pub fn load(path: &Path, model: Option<&Model>) -> Result<Self, ModelFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path, model)
    }

    /// Parses mapping text (`path` is only for messages); with `model`, posture names are checked
    /// against its pool.
    pub fn parse(text: &str, path: &Path, model: Option<&Model>) -> Result<Self, ModelFileError> {
        let file: MappingToml =
            toml::from_str(text).map_err(|e| ModelFileError::from_toml(path, text, &e))?;
        Reader {
            path,
            text,
            model,
            file_model: file.model.clone(),
        }
        .read(file)
    }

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
        };
        toml::to_string(&file).expect("mapping rules always serialise")
    }

    /// Writes the rules atomically.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.to_toml().as_bytes())
    }

    /// Every posture name the rules and overrides use, in order, with repeats.
    pub fn posture_names(&self) -> impl Iterator<Item = &str> {
        let rules = self.rules.iter().flat_map(|r| r.moves.iter().flatten());
        let overrides = self.overrides.iter().flat_map(|o| o.layers.iter());
        rules.chain(overrides).map(|l| l.posture.as_str())
    }

    /// Checks every posture name against `pool`: the first unknown one, where it is used and the
    /// nearest name the pool holds.
    pub fn check_postures(&self, pool: &PosturePool) -> Result<(), UnknownPostureIn> {
        for (i, rule) in self.rules.iter().enumerate() {
            for layer in rule.moves.iter().flatten() {
                pool.require(&layer.posture)
                    .map_err(|source| UnknownPostureIn {
                        place: match &rule.name {
                            Some(name) => format!("rule {} ({name})", i + 1),
                            None => format!("rule {}", i + 1),
                        },
                        source,
                    })?;
            }
        }
        for (i, o) in self.overrides.iter().enumerate() {
            for layer in &o.layers {
                pool.require(&layer.posture)
                    .map_err(|source| UnknownPostureIn {
                        place: format!("override {}", i + 1),
                        source,
                    })?;
            }
        }
        Ok(())
    }
}

/// The mapping file that goes with a song: `NAME.map.toml` beside `NAME.mid`.
pub fn mapping_path_for(song: &Path) -> PathBuf {
    let stem = song
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    song.with_file_name(format!("{stem}.map.toml"))
}

/// The song's mapping file (see [`mapping_path_for`]) if it exists.
pub fn find_mapping(song: &Path) -> Option<PathBuf> {
    let path = mapping_path_for(song);
    path.is_file().then_some(path)
}

/// Writes a mix as one string: layers joined by ` + ` (`star + bend_knees:0.5`).
pub fn format_mix(layers: &[Layer]) -> String {
    layers
        .iter()
        .map(format_layer)
        .collect::<Vec<_>>()
        .join(" + ")
}

/// Parses a mix written as [`format_mix`] does (an empty string is an error).
pub fn parse_mix(text: &str) -> Result<Vec<Layer>, String> {
    text.split('+')
        .map(|part| parse_layer(part.trim()))
        .collect()
}

/// The `kind = "…"` name of a drum kind.
pub fn drum_kind_name(kind: DrumKind) -> &'static str {
    match kind {
        DrumKind::Kick => "kick",
        DrumKind::Snare => "snare",
        DrumKind::HiHat => "hihat",
        DrumKind::Cymbal => "cymbal",
        DrumKind::Tom => "tom",
        DrumKind::OtherPercussion => "other",
    }
}

/// Parses a drum kind (`hi_hat` and `other_percussion`, [`DrumKind::name`]'s spellings, also do).
pub fn parse_drum_kind(name: &str) -> Result<DrumKind, String> {
    DrumKind::ALL
        .into_iter()
        .find(|&k| drum_kind_name(k) == name || k.name() == name)
        .ok_or_else(|| {
            let names = DrumKind::ALL.map(drum_kind_name);
            let hint = nearest(name, names)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            format!(
                "unknown drum kind `{name}`{hint}; kinds: {}",
                names.join(", ")
            )
        })
}

// ---------------------------------------------------------------------------------------------
// The file as serde sees it.

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct MappingToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    model: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_run: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    repeats: Option<RepeatsToml>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    sections: Vec<Spanned<SectionToml>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    rules: Vec<Spanned<RuleToml>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    overrides: Vec<Spanned<OverrideToml>>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RepeatsToml {
    #[serde(default)]
    copy: bool,
    #[serde(default)]
    mirror_alternate: bool,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct SectionToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    style: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    extent_scale: Option<Spanned<f64>>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RuleToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<Spanned<String>>,
    on: Spanned<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    every: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    offset: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    beat: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    channel: Option<Spanned<u8>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pitch: Option<Spanned<[u8; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_velocity: Option<Spanned<u8>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kind: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    repeated: Option<Spanned<bool>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bars: Option<Spanned<[usize; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    postures: Option<Vec<Spanned<String>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cycle: Option<Vec<Spanned<String>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    extent: Option<Spanned<ExtentToml>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    velocity_range: Option<Spanned<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    style: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "is_false")]
    mirror_alternate: bool,
    #[serde(default, skip_serializing_if = "is_zero")]
    priority: i32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    snap: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    per_beat: Option<Spanned<u32>>,
}

impl RuleToml {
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
enum ExtentToml {
    Number(f64),
    Word(String),
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct OverrideToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bar: Option<Spanned<usize>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    beat: Option<Spanned<u32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    time_s: Option<Spanned<f64>>,
    postures: Vec<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    style: Option<Spanned<String>>,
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
        ..RuleToml::on(r.event.kind_name())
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

// ---------------------------------------------------------------------------------------------
// Validation: from what serde read to [`MappingRules`], with errors at the offending value.

struct Reader<'a> {
    path: &'a Path,
    text: &'a str,
    model: Option<&'a Model>,
    file_model: Option<String>,
}

impl Reader<'_> {
    fn err(&self, offset: usize, message: impl Into<String>) -> ModelFileError {
        ModelFileError::at(self.path, self.text, offset, message)
    }

    fn read(&self, file: MappingToml) -> Result<MappingRules, ModelFileError> {
        if let Some(n) = &file.max_run
            && *n.get_ref() == 0
        {
            return Err(self.err(n.span().start, "max_run must be at least 1"));
        }
        let repeats = file.repeats.map_or(Repeats::default(), |r| Repeats {
            copy: r.copy,
            mirror_alternate: r.mirror_alternate,
        });
        let mut sections = Vec::with_capacity(file.sections.len());
        for s in file.sections {
            sections.push(self.section(s)?);
        }
        let mut rules = Vec::with_capacity(file.rules.len());
        for r in file.rules {
            rules.push(self.rule(r)?);
        }
        let mut overrides = Vec::with_capacity(file.overrides.len());
        for o in file.overrides {
            overrides.push(self.override_(o)?);
        }
        Ok(MappingRules {
            model: file.model,
            max_run: file.max_run.map(Spanned::into_inner),
            repeats,
            sections,
            rules,
            overrides,
        })
    }

    fn energy(
        &self,
        min: Option<Spanned<f64>>,
        max: Option<Spanned<f64>>,
        at: usize,
    ) -> Result<EnergyRange, ModelFileError> {
        for e in [&min, &max].into_iter().flatten() {
            if !e.get_ref().is_finite() || *e.get_ref() < 0.0 {
                return Err(self.err(e.span().start, "energy must be a number ≥ 0"));
            }
        }
        let range = EnergyRange {
            min: min.map(Spanned::into_inner),
            max: max.map(Spanned::into_inner),
        };
        if let (Some(lo), Some(hi)) = (range.min, range.max)
            && lo > hi
        {
            return Err(self.err(at, format!("min_energy {lo} is above max_energy {hi}")));
        }
        Ok(range)
    }

    fn style(&self, s: Option<Spanned<String>>) -> Result<Option<StyleChoice>, ModelFileError> {
        s.map(|s| StyleChoice::parse(s.get_ref()).map_err(|m| self.err(s.span().start, m)))
            .transpose()
    }

    fn section(&self, s: Spanned<SectionToml>) -> Result<Section, ModelFileError> {
        let at = s.span().start;
        let s = s.into_inner();
        let energy = self.energy(s.min_energy, s.max_energy, at)?;
        let extent_scale = match s.extent_scale {
            Some(e)
                if !(e.get_ref().is_finite()
                    && *e.get_ref() > 0.0
                    && *e.get_ref() <= f64::from(MAX_EXTENT)) =>
            {
                return Err(self.err(
                    e.span().start,
                    format!("extent_scale must be above 0 and at most {MAX_EXTENT}"),
                ));
            }
            Some(e) => e.into_inner(),
            None => 1.0,
        };
        Ok(Section {
            energy,
            style: self.style(s.style)?,
            extent_scale,
        })
    }

    /// Parses one layer string at `offset`, checking the name against the model's pool.
    fn layer(&self, text: &str, offset: usize) -> Result<Layer, ModelFileError> {
        let layer = parse_layer(text).map_err(|m| self.err(offset, m))?;
        self.check_name(&layer.posture, offset)?;
        Ok(layer)
    }

    fn mix(&self, s: &Spanned<String>) -> Result<Vec<Layer>, ModelFileError> {
        let at = s.span().start;
        let layers = parse_mix(s.get_ref()).map_err(|m| self.err(at, m))?;
        for l in &layers {
            self.check_name(&l.posture, at)?;
        }
        Ok(layers)
    }

    fn check_name(&self, name: &str, offset: usize) -> Result<(), ModelFileError> {
        let Some(model) = self.model else {
            return Ok(());
        };
        let Err(unknown) = model.pool.require(name) else {
            return Ok(());
        };
        let target = model.skeleton.name();
        let hint = match (&unknown.suggestion, &self.file_model) {
            (Some(s), _) => format!(" (did you mean `{s}`?)"),
            (None, Some(m)) if m != target => {
                format!(" (this mapping is for model `{m}`, not `{target}`)")
            }
            (None, _) => format!("; see `pirouette postures {target}`"),
        };
        Err(self.err(
            offset,
            format!("unknown posture `{name}` in the pool of `{target}`{hint}"),
        ))
    }

    fn rule(&self, r: Spanned<RuleToml>) -> Result<Rule, ModelFileError> {
        let at = r.span().start;
        let r = r.into_inner();
        let kind = r.on.get_ref().as_str();
        let on_at = r.on.span().start;
        if !EVENT_KINDS.contains(&kind) {
            let hint = nearest(kind, EVENT_KINDS)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            return Err(self.err(
                on_at,
                format!(
                    "unknown event `{kind}`{hint}; events: {}",
                    EVENT_KINDS.join(", ")
                ),
            ));
        }
        let present = [
            ("every", r.every.as_ref().map(|s| s.span().start)),
            ("offset", r.offset.as_ref().map(|s| s.span().start)),
            ("beat", r.beat.as_ref().map(|s| s.span().start)),
            ("channel", r.channel.as_ref().map(|s| s.span().start)),
            ("pitch", r.pitch.as_ref().map(|s| s.span().start)),
            (
                "min_velocity",
                r.min_velocity.as_ref().map(|s| s.span().start),
            ),
            ("kind", r.kind.as_ref().map(|s| s.span().start)),
            ("repeated", r.repeated.as_ref().map(|s| s.span().start)),
            ("min_energy", r.min_energy.as_ref().map(|s| s.span().start)),
            ("max_energy", r.max_energy.as_ref().map(|s| s.span().start)),
        ];
        let allowed: &[&str] = match kind {
            "beat" | "downbeat" => &["every", "offset"],
            "bar" => &["every", "offset", "beat"],
            "note" => &["channel", "pitch", "min_velocity"],
            "drum" => &["kind", "min_velocity"],
            "phrase" => &["repeated"],
            _ => &["min_energy", "max_energy"],
        };
        for (key, offset) in present {
            if let Some(offset) = offset
                && !allowed.contains(&key)
            {
                return Err(self.err(
                    offset,
                    format!(
                        "`{key}` does not apply to `on = \"{kind}\"` (it takes {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        let positive = |v: &Option<Spanned<u32>>, key: &str| -> Result<u32, ModelFileError> {
            match v {
                Some(s) if *s.get_ref() == 0 => {
                    Err(self.err(s.span().start, format!("{key} must be at least 1")))
                }
                Some(s) => Ok(*s.get_ref()),
                None => Ok(1),
            }
        };
        let every = positive(&r.every, "every")?;
        let offset = r.offset.as_ref().map_or(0, |s| *s.get_ref());
        let velocity = |v: &Option<Spanned<u8>>| -> Result<u8, ModelFileError> {
            match v {
                Some(s) if *s.get_ref() > 127 => {
                    Err(self.err(s.span().start, "min_velocity must be 0–127"))
                }
                Some(s) => Ok(*s.get_ref()),
                None => Ok(1),
            }
        };
        let event = match kind {
            "beat" => Event::Beat { every, offset },
            "downbeat" => Event::Downbeat { every, offset },
            "bar" => Event::Bar {
                every,
                offset,
                beat: positive(&r.beat, "beat")?,
            },
            "note" => {
                let channel = match &r.channel {
                    Some(c) if !(1..=16).contains(c.get_ref()) => {
                        return Err(self.err(c.span().start, "channel must be 1–16"));
                    }
                    Some(c) => Channel::new(*c.get_ref() - 1),
                    None => None,
                };
                let pitch = match &r.pitch {
                    Some(p) if p.get_ref()[0] > p.get_ref()[1] || p.get_ref()[1] > 127 => {
                        return Err(self.err(
                            p.span().start,
                            "pitch must be [lowest, highest] keys, 0–127, lowest first",
                        ));
                    }
                    Some(p) => *p.get_ref(),
                    None => [0, 127],
                };
                Event::Note {
                    channel,
                    pitch,
                    min_velocity: velocity(&r.min_velocity)?,
                }
            }
            "drum" => {
                let Some(k) = &r.kind else {
                    return Err(self.err(
                        at,
                        "a drum rule needs `kind` (kick, snare, hihat, cymbal, tom, other)",
                    ));
                };
                Event::Drum {
                    kind: parse_drum_kind(k.get_ref()).map_err(|m| self.err(k.span().start, m))?,
                    min_velocity: velocity(&r.min_velocity)?,
                }
            }
            "phrase" => Event::Phrase {
                repeated: r.repeated.map(Spanned::into_inner),
            },
            _ => Event::Section {
                energy: self.energy(r.min_energy, r.max_energy, at)?,
            },
        };
        if let Some(n) = &r.name
            && n.get_ref() == OVERRIDE_SOURCE
        {
            return Err(self.err(
                n.span().start,
                format!("`{OVERRIDE_SOURCE}` is reserved for overrides; name the rule otherwise"),
            ));
        }
        let bars = match &r.bars {
            Some(b) if b.get_ref()[0] == 0 || b.get_ref()[0] > b.get_ref()[1] => {
                return Err(self.err(
                    b.span().start,
                    "bars must be [first, last], counting from 1, first ≤ last",
                ));
            }
            Some(b) => Some(*b.get_ref()),
            None => None,
        };
        let moves = match (&r.postures, &r.cycle) {
            (Some(_), Some(c)) => {
                return Err(self.err(
                    c.first().map_or(at, |s| s.span().start),
                    "a rule takes `postures` (one mix) or `cycle` (mixes in turn), not both",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    at,
                    "a rule needs `postures` (one mix) or `cycle` (mixes in turn)",
                ));
            }
            (Some(p), None) => {
                let mut mix = Vec::with_capacity(p.len());
                for s in p {
                    mix.push(self.layer(s.get_ref(), s.span().start)?);
                }
                vec![mix]
            }
            (None, Some(c)) if c.is_empty() => {
                return Err(self.err(at, "`cycle` needs at least one mix"));
            }
            (None, Some(c)) => c.iter().map(|s| self.mix(s)).collect::<Result<_, _>>()?,
        };
        let extent = match (&r.extent, &r.velocity_range) {
            (Some(e), range) => {
                match e.get_ref() {
                    ExtentToml::Number(c) => {
                        if let Some(v) = range {
                            return Err(self.err(
                                v.span().start,
                                "`velocity_range` needs `extent = \"velocity\"`",
                            ));
                        }
                        if !(c.is_finite() && (0.0..=f64::from(MAX_EXTENT)).contains(c)) {
                            return Err(self.err(
                                e.span().start,
                                format!("extent must be between 0 and {MAX_EXTENT}"),
                            ));
                        }
                        Extent::Constant(*c)
                    }
                    ExtentToml::Word(w) if w == "velocity" => {
                        let range = match range {
                            Some(v) => {
                                let [lo, hi] = *v.get_ref();
                                let ok = |x: f64| {
                                    x.is_finite() && (0.0..=f64::from(MAX_EXTENT)).contains(&x)
                                };
                                if !(ok(lo) && ok(hi)) {
                                    return Err(self.err(
                                    v.span().start,
                                    format!("velocity_range extents must be between 0 and {MAX_EXTENT}"),
                                ));
                                }
                                [lo, hi]
                            }
                            None => DEFAULT_VELOCITY_RANGE,
                        };
                        Extent::Velocity { range }
                    }
                    ExtentToml::Word(w) => {
                        return Err(self.err(
                            e.span().start,
                            format!("extent must be a number or \"velocity\", not \"{w}\""),
                        ));
                    }
                }
            }
            (None, Some(v)) => {
                return Err(self.err(
                    v.span().start,
                    "`velocity_range` needs `extent = \"velocity\"`",
                ));
            }
            (None, None) => Extent::Constant(1.0),
        };
        Ok(Rule {
            name: r.name.map(Spanned::into_inner),
            event,
            bars,
            moves,
            extent,
            style: self.style(r.style)?,
            mirror_alternate: r.mirror_alternate,
            priority: r.priority,
            snap: r.snap.unwrap_or(true),
            per_beat: positive(&r.per_beat, "per_beat")?,
        })
    }

    fn override_(&self, o: Spanned<OverrideToml>) -> Result<Override, ModelFileError> {
        let at = o.span().start;
        let o = o.into_inner();
        let when = match (&o.bar, &o.beat, &o.time_s) {
            (Some(bar), beat, None) => {
                if *bar.get_ref() == 0 {
                    return Err(self.err(bar.span().start, "bar counts from 1"));
                }
                let beat = match beat {
                    Some(b) if *b.get_ref() == 0 => {
                        return Err(self.err(b.span().start, "beat counts from 1"));
                    }
                    Some(b) => *b.get_ref(),
                    None => 1,
                };
                OverrideTime::Beat {
                    bar: *bar.get_ref(),
                    beat,
                }
            }
            (None, None, Some(t)) => {
                if !(t.get_ref().is_finite() && *t.get_ref() >= 0.0) {
                    return Err(self.err(t.span().start, "time_s must be a time ≥ 0"));
                }
                OverrideTime::Time(*t.get_ref())
            }
            (None, Some(b), None) => {
                return Err(self.err(b.span().start, "an override with `beat` needs `bar`"));
            }
            (Some(_), _, Some(t)) | (None, Some(_), Some(t)) => {
                return Err(self.err(
                    t.span().start,
                    "an override lands at `bar`/`beat` or at `time_s`, not both",
                ));
            }
            (None, None, None) => {
                return Err(self.err(at, "an override needs `bar` (and `beat`) or `time_s`"));
            }
        };
        let mut layers = Vec::with_capacity(o.postures.len());
        for s in &o.postures {
            layers.push(self.layer(s.get_ref(), s.span().start)?);
        }
        Ok(Override {
            at: when,
            layers,
            style: self.style(o.style)?,
        })
    }
}

#[cfg(test)]
mod tests;
