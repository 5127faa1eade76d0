//! MIDI: files read with midly into an owned, tempo-resolved [`Score`] and analysed (tempo map,
//! meter, beats, downbeats, onsets, drums, bars, energy, repeated bars; the definitions are in
//! docs/design.md, *Analysis definitions*), MIDI in and out for live play, and the key map.
//!
//! Touch this when the choreographer needs a new musical feature, or when a real-world file reads
//! wrongly. Reading a file goes down these files, each using only those before it:
//!
//! - `error.rs`: [`LoadScoreError`], for every stage;
//! - `container.rs`: the RIFF wrapper, the `MThd` header and the `MTrk` chunks;
//! - `tempo.rs`: the [`TempoMap`] (ticks ↔ seconds) and the beat grid;
//! - `track.rs`: one track's events, channel messages read directly and the rest by midly, notes
//!   paired;
//! - `score.rs`: [`load_score`] / [`parse_score`] and the [`Score`] they build;
//! - `analysis.rs`: what the choreographer reads from a score (bars, energy, repeats, the JSON).
//!
//! Nothing borrowed from midly leaks out: notes carry the small newtypes below, so a key cannot be
//! passed as a velocity. `live.rs`, `out.rs` and `keymap.rs` are the live side (ports, the
//! scheduled output, note → posture).
//!
//! ```
//! use std::path::Path;
//! use pirouette::midi;
//!
//! let path = Path::new("tests/data/midi/music21_test01.mid");
//! let score = midi::load_score(path).unwrap();
//! assert_eq!(score.notes().len(), 18);
//! assert_eq!(score.downbeats_s(), &[0.0, 2.0]);
//! ```

mod analysis;
mod container;
mod error;
pub mod keymap;
pub mod live;
pub mod out;
mod score;
pub mod tempo;
#[cfg(test)]
mod tests;
mod track;

pub use analysis::{Bar, DrumCount};
pub use container::Format;
pub use error::LoadScoreError;
pub use score::{Note, Score, load_score, parse_score};
pub use tempo::{Division, GridBeat, TempoChange, TempoEvent, TempoMap, TimeSignature};
pub use track::TrackInfo;

use serde::{Deserialize, Serialize};

/// A MIDI channel, 0–15 as sent on the wire (users count 1–16: see [`Channel::number`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct Channel(u8);

impl Channel {
    /// Channel 10 (index 9): General MIDI percussion.
    pub const DRUMS: Channel = Channel(9);

    /// The channel with wire index `index` (0–15), or `None` beyond.
    pub fn new(index: u8) -> Option<Channel> {
        (index < 16).then_some(Channel(index))
    }

    /// Wire index, 0–15.
    pub fn index(self) -> u8 {
        self.0
    }

    /// The number users see, 1–16.
    pub fn number(self) -> u8 {
        self.0 + 1
    }

    /// Whether this is the General MIDI drum channel (channel 10).
    pub fn is_drums(self) -> bool {
        self == Channel::DRUMS
    }
}

impl TryFrom<u8> for Channel {
    type Error = String;
    fn try_from(index: u8) -> Result<Self, String> {
        Channel::new(index).ok_or_else(|| format!("MIDI channel index {index} is over 15"))
    }
}

impl From<Channel> for u8 {
    fn from(c: Channel) -> u8 {
        c.0
    }
}

/// A MIDI key (note number), 0–127; 60 is middle C.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct Key(u8);

impl Key {
    /// The key `number` (0–127), or `None` beyond.
    pub fn new(number: u8) -> Option<Key> {
        (number < 128).then_some(Key(number))
    }

    /// The note number, 0–127.
    pub fn number(self) -> u8 {
        self.0
    }

    /// Scientific pitch name with sharps, middle C = `C4` (key 60).
    pub fn name(self) -> String {
        const NAMES: [&str; 12] = [
            "C", "C#", "D", "D#", "E", "F", "F#", "G", "G#", "A", "A#", "B",
        ];
        let octave = i32::from(self.0 / 12) - 1;
        format!("{}{}", NAMES[usize::from(self.0 % 12)], octave)
    }
}

impl TryFrom<u8> for Key {
    type Error = String;
    fn try_from(number: u8) -> Result<Self, String> {
        Key::new(number).ok_or_else(|| format!("MIDI key {number} is over 127"))
    }
}

impl From<Key> for u8 {
    fn from(k: Key) -> u8 {
        k.0
    }
}

/// A note-on velocity, 0–127 (a note-on with velocity 0 is a note-off, so notes have 1–127).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct Velocity(u8);

impl Velocity {
    /// The velocity `value` (0–127), or `None` beyond.
    pub fn new(value: u8) -> Option<Velocity> {
        (value < 128).then_some(Velocity(value))
    }

    /// The raw value, 0–127.
    pub fn value(self) -> u8 {
        self.0
    }

    /// The velocity as a fraction of full scale, `value / 127` (0.0–1.0).
    pub fn unit(self) -> f32 {
        f32::from(self.0) / 127.0
    }
}

impl TryFrom<u8> for Velocity {
    type Error = String;
    fn try_from(value: u8) -> Result<Self, String> {
        Velocity::new(value).ok_or_else(|| format!("MIDI velocity {value} is over 127"))
    }
}

impl From<Velocity> for u8 {
    fn from(v: Velocity) -> u8 {
        v.0
    }
}

/// What a General MIDI drum key (channel 10) plays, coarsely, for mapping rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DrumKind {
    /// Bass drums: keys 35, 36.
    Kick,
    /// Snare-like hits: side stick 37, snares 38 and 40, hand clap 39.
    Snare,
    /// Hi-hats: closed 42, pedal 44, open 46.
    HiHat,
    /// Cymbals: crashes 49 and 57, rides 51 and 59, china 52, splash 55.
    Cymbal,
    /// Toms: 41, 43, 45, 47, 48, 50.
    Tom,
    /// Every other key (cowbell, congas, shakers, …).
    OtherPercussion,
}

impl DrumKind {
    /// Every kind, in declaration order.
    pub const ALL: [DrumKind; 6] = [
        DrumKind::Kick,
        DrumKind::Snare,
        DrumKind::HiHat,
        DrumKind::Cymbal,
        DrumKind::Tom,
        DrumKind::OtherPercussion,
    ];

    /// The kind of the General MIDI percussion key `key`.
    pub fn from_key(key: Key) -> DrumKind {
        match key.number() {
            35 | 36 => DrumKind::Kick,
            37..=40 => DrumKind::Snare,
            42 | 44 | 46 => DrumKind::HiHat,
            49 | 51 | 52 | 55 | 57 | 59 => DrumKind::Cymbal,
            41 | 43 | 45 | 47 | 48 | 50 => DrumKind::Tom,
            _ => DrumKind::OtherPercussion,
        }
    }

    /// Lower-case name, as in mapping files (`kick`, `hi_hat`, …).
    pub fn name(self) -> &'static str {
        match self {
            DrumKind::Kick => "kick",
            DrumKind::Snare => "snare",
            DrumKind::HiHat => "hi_hat",
            DrumKind::Cymbal => "cymbal",
            DrumKind::Tom => "tom",
            DrumKind::OtherPercussion => "other_percussion",
        }
    }
}
