//! A song as the synth hears it: every channel message of a MIDI file (notes, program changes,
//! controllers, pitch bend) on one time line in seconds, with a cursor that seeks. Touch this to
//! change what reaches the synth or how seeking restores channel state.

use std::sync::Arc;

use super::backing::Backing;
use crate::midi::Score;
use crate::midi::tempo::TempoMap;

/// One channel message at a time in the song.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimedMessage {
    /// Seconds from the song's start.
    pub time_s: f64,
    /// Status byte (`0x80…0xEF`: kind and channel).
    pub status: u8,
    /// First data byte.
    pub data1: u8,
    /// Second data byte (0 for two-byte messages).
    pub data2: u8,
}

impl TimedMessage {
    /// The message kind (`0x80` note off … `0xE0` pitch bend).
    pub fn kind(&self) -> u8 {
        self.status & 0xF0
    }

    /// The channel, 0–15.
    pub fn channel(&self) -> u8 {
        self.status & 0x0F
    }
}

/// A song's channel messages in time order, or a recording played in their place.
#[derive(Clone, Debug, Default)]
pub struct Sequence {
    messages: Vec<TimedMessage>,
    end_s: f64,
    backing: Option<Arc<Backing>>,
}

impl PartialEq for Sequence {
    fn eq(&self, other: &Self) -> bool {
        let same_backing = match (&self.backing, &other.backing) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        };
        self.messages == other.messages && self.end_s == other.end_s && same_backing
    }
}

impl Sequence {
    /// No messages: live playing only (the engine's "no song").
    pub fn empty() -> Self {
        Self::default()
    }

    /// A recording as the song: no messages for the synth, the recording's frames from
    /// `backing` (which a feeder fills) instead.
    pub fn recording(backing: Arc<Backing>) -> Self {
        Self {
            messages: Vec::new(),
            end_s: backing.duration_s(),
            backing: Some(backing),
        }
    }

    /// The recording played in place of messages, if any.
    pub fn backing(&self) -> Option<&Arc<Backing>> {
        self.backing.as_ref()
    }

    /// The messages of the MIDI file `bytes` (already read into `score`, which supplies the tempo
    /// map). If midly cannot decode the whole file (a damaged file the analysis read around),
    /// the score's notes alone are played.
    pub fn from_midi(bytes: &[u8], score: &Score) -> Self {
        match midly::Smf::parse(bytes) {
            Ok(smf) => Self::from_smf(&smf, score.tempo_map(), score.end_time_s()),
            Err(_) => Self::from_notes(score),
        }
    }

    /// The score's notes as note-on/off pairs (no program changes: every channel plays piano,
    /// drums on channel 10).
    pub fn from_notes(score: &Score) -> Self {
        let mut messages = Vec::with_capacity(score.notes().len() * 2);
        for n in score.notes() {
            let ch = n.channel.index();
            messages.push(TimedMessage {
                time_s: n.start_s,
                status: 0x90 | ch,
                data1: n.key.number(),
                data2: n.velocity.value().max(1),
            });
            messages.push(TimedMessage {
                time_s: n.end_s,
                status: 0x80 | ch,
                data1: n.key.number(),
                data2: 0,
            });
        }
        Self::sorted(messages, score.end_time_s())
    }

    fn from_smf(smf: &midly::Smf, tempo: &TempoMap, end_s: f64) -> Self {
        let mut messages = Vec::new();
        for track in &smf.tracks {
            let mut ticks: u64 = 0;
            for event in track {
                ticks += u64::from(event.delta.as_int());
                if let midly::TrackEventKind::Midi { channel, message } = event.kind {
                    let ch = channel.as_int();
                    let (status, data1, data2) = match message {
                        midly::MidiMessage::NoteOff { key, vel } => {
                            (0x80, key.as_int(), vel.as_int())
                        }
                        midly::MidiMessage::NoteOn { key, vel } => {
                            (0x90, key.as_int(), vel.as_int())
                        }
                        midly::MidiMessage::Aftertouch { key, vel } => {
                            (0xA0, key.as_int(), vel.as_int())
                        }
                        midly::MidiMessage::Controller { controller, value } => {
                            (0xB0, controller.as_int(), value.as_int())
                        }
                        midly::MidiMessage::ProgramChange { program } => {
                            (0xC0, program.as_int(), 0)
                        }
                        midly::MidiMessage::ChannelAftertouch { vel } => (0xD0, vel.as_int(), 0),
                        midly::MidiMessage::PitchBend { bend } => {
                            let raw = bend.0.as_int();
                            (0xE0, (raw & 0x7F) as u8, (raw >> 7) as u8)
                        }
                    };
                    messages.push(TimedMessage {
                        time_s: tempo.seconds_at(ticks as f64),
                        status: status | ch,
                        data1,
                        data2,
                    });
                }
            }
        }
        Self::sorted(messages, end_s)
    }

    /// A sequence of `messages` (sorted here) lasting at least until `end_s`.
    pub fn from_messages(messages: Vec<TimedMessage>, end_s: f64) -> Self {
        Self::sorted(messages, end_s)
    }

    fn sorted(mut messages: Vec<TimedMessage>, end_s: f64) -> Self {
        // Stable: at equal times, file order (note-offs written before note-ons stay so).
        messages.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let last = messages.last().map_or(0.0, |m| m.time_s);
        Self {
            messages,
            end_s: end_s.max(last),
            backing: None,
        }
    }

    /// The messages in time order.
    pub fn messages(&self) -> &[TimedMessage] {
        &self.messages
    }

    /// When the last note ends, seconds.
    pub fn end_s(&self) -> f64 {
        self.end_s
    }

    /// Whether it holds no messages.
    pub fn is_empty(&self) -> bool {
        self.messages.is_empty()
    }

    /// Index of the first message at or after `time_s`.
    pub fn index_at(&self, time_s: f64) -> usize {
        self.messages.partition_point(|m| m.time_s < time_s)
    }

    /// Calls `f` with the messages before index `until` that set lasting channel state (program,
    /// controllers other than notes-off/sound-off, pitch bend): what a synth must hear again
    /// after a seek so the song sounds as it would had it played from the start. Allocates nothing.
    pub fn chase(&self, until: usize, mut f: impl FnMut(&TimedMessage)) {
        for m in &self.messages[..until.min(self.messages.len())] {
            match m.kind() {
                0xC0 | 0xE0 => f(m),
                0xB0 if !(120..=127).contains(&m.data1) => f(m),
                _ => {}
            }
        }
    }
}
