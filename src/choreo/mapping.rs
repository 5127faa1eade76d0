//! Mapping rules (`songs/NAME.map.toml`, or `--mapping FILE`): which musical events become which
//! keyframes — postures, extent, physics style — as people write them and as the
//! auto-choreographer ([`super::auto`]) writes them. The scheduler ([`super::schedule`]) applies
//! them to a score.
//!
//! Touch this when rules gain a new kind of event or a new setting. This file holds the rules as
//! the program sees them, and what they mean; [`format`] is the TOML file, by example, and its
//! writer; `read.rs` reads a file back with its checks (errors name the file, line and column,
//! and suggest the nearest name for a misspelt posture, style, event kind or drum kind).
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

use super::timeline::{format_layer, parse_layer, parse_style, style_name};
use crate::fsutil::nearest;
use crate::midi::{Channel, DrumKind};
use crate::physics::elastic::Style;
use crate::pose::pool::UnknownPosture;
use crate::pose::{Layer, PosturePool};

pub mod format;
mod read;
mod steps;
#[cfg(test)]
mod tests;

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
    /// The footwork under the postures (`[[steps]]`): which steps, where (see [`StepRule`]).
    pub steps: Vec<StepRule>,
    /// Steps count every other beat (`half_time_steps = true`): for fast songs.
    pub half_time_steps: bool,
}

/// Steps danced in turn over the bars it matches (`[[steps]]` in a mapping file). Steps are laid
/// back to back on the beats: where a step ends the next begins, taken from the first step rule
/// matching the bar it starts in (its `bars` and energy range); a beat no rule matches is
/// danced in place. Each step starts with the rule's next name in turn; with `mirror_alternate`
/// (the default) every other time a step comes it is danced mirrored, so the dancer's travel
/// evens out. A bar that repeats an earlier bar (with `[repeats] copy`) repeats the step that
/// started on its original's first beat, mirrored.
#[derive(Clone, Debug, PartialEq)]
pub struct StepRule {
    /// A name for people; the steps carry it as their source.
    pub name: Option<String>,
    /// The steps used in turn (`steps = "side_step | box_step"`).
    pub steps: Vec<String>,
    /// Only in these bars (from 1, inclusive).
    pub bars: Option<[usize; 2]>,
    /// Only in bars whose energy lies in this range.
    pub energy: EnergyRange,
    /// Every other time a step comes it is mirrored.
    pub mirror_alternate: bool,
}

impl StepRule {
    /// A rule dancing `steps` in turn everywhere, mirrored on alternate times.
    pub fn new(steps: &[&str]) -> Self {
        Self {
            name: None,
            steps: steps.iter().map(|s| (*s).to_owned()).collect(),
            bars: None,
            energy: EnergyRange::default(),
            mirror_alternate: true,
        }
    }

    /// What its steps carry as `source`: its name, else `steps N` (`index` from 0).
    pub fn label(&self, index: usize) -> String {
        self.name
            .clone()
            .unwrap_or_else(|| format!("steps {}", index + 1))
    }

    /// Whether it applies to bar `bar` (from 1) of energy `energy`.
    pub fn matches(&self, bar: usize, energy: f64) -> bool {
        self.bars.is_none_or(|[a, b]| (a..=b).contains(&bar)) && self.energy.contains(energy)
    }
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
    /// Its kind.
    pub fn kind(&self) -> EventKind {
        match self {
            Event::Beat { .. } => EventKind::Beat,
            Event::Downbeat { .. } => EventKind::Downbeat,
            Event::Bar { .. } => EventKind::Bar,
            Event::Note { .. } => EventKind::Note,
            Event::Drum { .. } => EventKind::Drum,
            Event::Phrase { .. } => EventKind::Phrase,
            Event::Section { .. } => EventKind::Section,
        }
    }

    /// The `on = "…"` name of its kind.
    pub fn kind_name(&self) -> &'static str {
        self.kind().name()
    }
}

/// The kinds of [`Event`] a rule listens to (`on = "…"`), each knowing its name and the filter
/// keys it takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// [`Event::Beat`].
    Beat,
    /// [`Event::Downbeat`].
    Downbeat,
    /// [`Event::Bar`].
    Bar,
    /// [`Event::Note`].
    Note,
    /// [`Event::Drum`].
    Drum,
    /// [`Event::Phrase`].
    Phrase,
    /// [`Event::Section`].
    Section,
}

impl EventKind {
    /// Every kind, in the order the docs list them.
    pub const ALL: [EventKind; 7] = [
        EventKind::Beat,
        EventKind::Downbeat,
        EventKind::Bar,
        EventKind::Note,
        EventKind::Drum,
        EventKind::Phrase,
        EventKind::Section,
    ];

    /// The `on = "…"` name.
    pub const fn name(self) -> &'static str {
        match self {
            EventKind::Beat => "beat",
            EventKind::Downbeat => "downbeat",
            EventKind::Bar => "bar",
            EventKind::Note => "note",
            EventKind::Drum => "drum",
            EventKind::Phrase => "phrase",
            EventKind::Section => "section",
        }
    }

    /// The kind called `name`.
    pub fn from_name(name: &str) -> Option<EventKind> {
        EventKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The filter keys a rule on this kind may set, in the order the docs list them.
    pub const fn keys(self) -> &'static [FilterKey] {
        use FilterKey::*;
        match self {
            EventKind::Beat | EventKind::Downbeat => &[Every, Offset],
            EventKind::Bar => &[Every, Offset, Beat],
            EventKind::Note => &[Channel, Pitch, MinVelocity],
            EventKind::Drum => &[Kind, MinVelocity],
            EventKind::Phrase => &[Repeated],
            EventKind::Section => &[MinEnergy, MaxEnergy],
        }
    }
}

/// Every `on = "…"` name, in the order the docs list them (the names of [`EventKind::ALL`]).
pub const EVENT_KINDS: [&str; 7] = {
    let mut names = [""; 7];
    let mut i = 0;
    while i < names.len() {
        names[i] = EventKind::ALL[i].name();
        i += 1;
    }
    names
};

/// A key of a rule that filters its event; each [`EventKind`] takes some of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FilterKey {
    /// `every`: beat, downbeat, bar.
    Every,
    /// `offset`: beat, downbeat, bar.
    Offset,
    /// `beat`: bar.
    Beat,
    /// `channel`: note.
    Channel,
    /// `pitch`: note.
    Pitch,
    /// `min_velocity`: note, drum.
    MinVelocity,
    /// `kind`: drum.
    Kind,
    /// `repeated`: phrase.
    Repeated,
    /// `min_energy`: section.
    MinEnergy,
    /// `max_energy`: section.
    MaxEnergy,
}

impl FilterKey {
    /// The key as the file spells it.
    pub const fn name(self) -> &'static str {
        match self {
            FilterKey::Every => "every",
            FilterKey::Offset => "offset",
            FilterKey::Beat => "beat",
            FilterKey::Channel => "channel",
            FilterKey::Pitch => "pitch",
            FilterKey::MinVelocity => "min_velocity",
            FilterKey::Kind => "kind",
            FilterKey::Repeated => "repeated",
            FilterKey::MinEnergy => "min_energy",
            FilterKey::MaxEnergy => "max_energy",
        }
    }
}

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
