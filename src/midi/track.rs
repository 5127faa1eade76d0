//! One `MTrk` chunk's events: channel messages read here, every other event decoded by midly,
//! note-ons paired with their note-offs into [`RawNote`]s (ticks only), and the tempo and time
//! signature events collected for the tempo map.
//!
//! Touch this when a track's events read wrongly. The reading is lenient the way midly's default
//! (non-`strict`) mode is, and exact about what it did: malformed data ends the track where midly
//! stops, a time signature with only 2 data bytes (as some sequencers write) is read from those 2
//! bytes, and everything read leniently becomes a warning. Channel messages are the bulk of every
//! file, so [`channel_event`] reads them itself, exactly as midly would, and saves midly's general
//! event decoding.

use midly::{MetaMessage, MidiMessage, TrackEventKind};

use super::tempo::{TempoEvent, TimeSignature};
use super::{Channel, Key, Velocity};

/// What a track (MTrk chunk) holds, for summaries.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackInfo {
    /// Its first track-name meta event, if any (lossy UTF-8).
    pub name: Option<String>,
    /// Number of events read.
    pub events: usize,
    /// Number of notes in it.
    pub notes: usize,
    /// Tick of its End of Track event (or of its last event read).
    pub end_ticks: u64,
}

/// A note with ticks only, before the tempo map exists.
#[derive(Clone, Copy)]
pub(super) struct RawNote {
    /// Absolute tick of the note-on.
    pub start_ticks: u64,
    /// Absolute tick of the note-off.
    pub end_ticks: u64,
    /// Index of its track; `u32` keeps the note at 24 bytes (a file cannot hold 2³² chunks).
    pub track: u32,
    /// Its channel.
    pub channel: Channel,
    /// Its key.
    pub key: Key,
    /// Its note-on velocity, 1–127.
    pub velocity: Velocity,
}

/// What one track holds besides its notes, collected before times can be resolved.
pub(super) struct TrackPart {
    /// The summary of the track.
    pub info: TrackInfo,
    /// Its tempo events, in track order.
    pub tempos: Vec<TempoEvent>,
    /// Its time signature events, in track order.
    pub signatures: Vec<TimeSignature>,
    /// What it read leniently, in reading order.
    pub warnings: Vec<String>,
}

/// Data bytes of a channel message, by status nibble (0x8–0xE), as in the MIDI standard.
const CHANNEL_DATA_BYTES: [usize; 16] = [0, 0, 0, 0, 0, 0, 0, 0, 2, 2, 2, 2, 1, 1, 2, 0];

/// A channel message read by [`channel_event`]: delta time, status, data bytes (unused ones 0),
/// and its length in bytes.
struct ChannelEvent {
    delta_ticks: u32,
    status: u8,
    data: [u8; 2],
    len: usize,
}

/// Reads the event at the start of `bytes` where it is a well-formed channel message, exactly as
/// midly's lenient reader would; `None` for anything else (meta, sysex, a truncated or malformed
/// event), which is then left to midly. This is the bulk of every file, and reading it here saves
/// midly's general event decoding.
fn channel_event(bytes: &[u8], running_status: Option<u8>) -> Option<ChannelEvent> {
    // The delta is a variable-length quantity of at most 4 bytes; like midly, a 4th byte with its
    // top bit set ends it anyway. Running out of bytes inside it: midly fails on the status.
    let mut delta_ticks: u32 = 0;
    let mut at = 0;
    loop {
        let byte = *bytes.get(at)?;
        at += 1;
        delta_ticks = (delta_ticks << 7) | u32::from(byte & 0x7F);
        if byte & 0x80 == 0 || at == 4 {
            break;
        }
    }
    let first = *bytes.get(at)?;
    let status = match first {
        0x00..=0x7F => running_status?,
        0x80..=0xEF => {
            at += 1;
            first
        }
        0xF0..=0xFF => return None,
    };
    let len = CHANNEL_DATA_BYTES[usize::from(status >> 4)];
    let first_data = *bytes.get(at)?;
    let second_data = if len == 2 { *bytes.get(at + 1)? } else { 0 };
    if (first_data | second_data) > 0x7F {
        return None;
    }
    Some(ChannelEvent {
        delta_ticks,
        status,
        data: [first_data, second_data],
        len: at + len,
    })
}

/// Pairs note-ons with note-offs within one track: of several sounding notes of one key the
/// earliest is ended first.
struct NotePairing {
    /// Notes of earlier tracks, then this one's (taken from the caller's vector, so that the hot
    /// loop works on a vector of its own).
    notes: Vec<RawNote>,
    /// Index in `notes` of this track's first note.
    first: usize,
    track: u32,
    /// Per channel × 128 + key, the oldest and newest sounding note (indices from `first`), or
    /// [`NotePairing::NONE`]; the sounding notes of a key form a FIFO linked through `next`. Both
    /// ends of a key share a cache line.
    sounding: [(u32, u32); 16 * 128],
    next: Vec<u32>,
}

impl NotePairing {
    const NONE: u32 = u32::MAX;

    /// Pairing for track `track` of `track_bytes` bytes, its notes appended to `notes`.
    fn new(mut notes: Vec<RawNote>, track: usize, track_bytes: usize) -> NotePairing {
        notes.reserve(track_bytes / 6);
        NotePairing {
            first: notes.len(),
            notes,
            track: track as u32,
            sounding: [(Self::NONE, Self::NONE); 16 * 128],
            next: Vec::with_capacity(track_bytes / 6),
        }
    }

    /// A note-on with `velocity` > 0 starts a note, one with velocity 0 (or a note-off) ends one.
    #[inline(always)]
    fn key_event(&mut self, tick: u64, channel: u8, key: u8, velocity: u8) {
        let (head, tail) =
            &mut self.sounding[usize::from(channel & 0x0F) * 128 + usize::from(key & 0x7F)];
        if velocity > 0 {
            let i = (self.notes.len() - self.first) as u32;
            self.next.push(Self::NONE);
            if *tail == Self::NONE {
                *head = i;
            } else {
                self.next[*tail as usize] = i;
            }
            *tail = i;
            self.notes.push(RawNote {
                start_ticks: tick,
                end_ticks: tick,
                track: self.track,
                channel: Channel(channel),
                key: Key(key),
                velocity: Velocity(velocity),
            });
        } else if *head != Self::NONE {
            let i = *head;
            *head = self.next[i as usize];
            if *head == Self::NONE {
                *tail = Self::NONE;
            }
            self.notes[self.first + i as usize].end_ticks = tick;
        }
    }

    /// Ends every note still sounding at `tick`; how many there were.
    fn end_all(&mut self, tick: u64) -> usize {
        let mut unended = 0;
        for &(first, _) in &self.sounding {
            let mut i = first;
            while i != Self::NONE {
                self.notes[self.first + i as usize].end_ticks = tick;
                unended += 1;
                i = self.next[i as usize];
            }
        }
        unended
    }
}

/// Reads one track's events, its notes into `notes` (in start order, notes struck together ordered
/// by channel, key and end). Channel messages are read by [`channel_event`], everything else (and
/// anything malformed) by midly, which ends the track where it stops.
pub(super) fn read_track(index: usize, data: &[u8], notes: &mut Vec<RawNote>) -> TrackPart {
    let mut tempos = Vec::new();
    let mut signatures = Vec::new();
    let mut warnings = Vec::new();
    let mut tick: u64 = 0;
    let mut count = 0usize;
    let mut name = None;
    let mut pairing = NotePairing::new(std::mem::take(notes), index, data.len());
    let mut at = 0;
    let mut running_status = None;
    loop {
        let rest = &data[at..];
        if let Some(event) = channel_event(rest, running_status) {
            at += event.len;
            running_status = Some(event.status);
            count += 1;
            tick = tick.saturating_add(u64::from(event.delta_ticks));
            let [key, velocity] = event.data;
            match event.status >> 4 {
                0x9 => pairing.key_event(tick, event.status & 0x0F, key, velocity),
                0x8 => pairing.key_event(tick, event.status & 0x0F, key, 0),
                _ => {}
            }
            continue;
        }
        if rest.is_empty() {
            break;
        }
        let mut events = midly::EventIter::new(rest);
        *events.running_status_mut() = running_status;
        let Some(event) = events.next() else {
            // midly (not in strict mode) ends a track silently at malformed data.
            warnings.push(format!(
                "track {index}: unreadable data after event {count} (tick {tick}, {} bytes left); the rest of the track is skipped",
                rest.len()
            ));
            break;
        };
        let Ok(event) = event else {
            // Only midly's `strict` feature reports errors here; treat one like the silent stop.
            warnings.push(format!(
                "track {index}: unreadable data after event {count} (tick {tick}); the rest of the track is skipped"
            ));
            break;
        };
        at = data.len() - events.unread().len();
        running_status = events.running_status();
        count += 1;
        tick = tick.saturating_add(u64::from(event.delta.as_int()));
        match event.kind {
            TrackEventKind::Midi { channel, message } => match message {
                MidiMessage::NoteOn { key, vel } => {
                    pairing.key_event(tick, channel.as_int(), key.as_int(), vel.as_int());
                }
                MidiMessage::NoteOff { key, .. } => {
                    pairing.key_event(tick, channel.as_int(), key.as_int(), 0);
                }
                _ => {}
            },
            TrackEventKind::Meta(meta) => match meta {
                MetaMessage::EndOfTrack => break,
                MetaMessage::TrackName(bytes) if name.is_none() => {
                    name = Some(String::from_utf8_lossy(bytes).into_owned());
                }
                MetaMessage::Tempo(us) => {
                    let us = us.as_int();
                    if us == 0 {
                        warnings.push(format!(
                            "track {index}: a tempo of 0 µs per quarter at tick {tick} ignored"
                        ));
                    } else {
                        tempos.push(TempoEvent {
                            tick,
                            us_per_quarter: us,
                        });
                    }
                }
                MetaMessage::Unknown(0x51, bytes) => warnings.push(format!(
                    "track {index}: a tempo event with {} data bytes (3 expected) at tick {tick} ignored",
                    bytes.len()
                )),
                MetaMessage::TimeSignature(numerator, exponent, _, _) => {
                    push_signature(index, tick, numerator, exponent, &mut signatures, &mut warnings);
                }
                // Some sequencers write only numerator and denominator: midly leaves those as
                // unknown meta events; the 2 bytes say all the analysis needs.
                MetaMessage::Unknown(0x58, bytes) if bytes.len() >= 2 => {
                    let before = signatures.len();
                    push_signature(index, tick, bytes[0], bytes[1], &mut signatures, &mut warnings);
                    if let Some(sig) = signatures.get(before) {
                        warnings.push(format!(
                            "track {index}: a time signature with {} data bytes (4 expected) at tick {tick}, read as {}/{}",
                            bytes.len(),
                            sig.numerator,
                            sig.denominator
                        ));
                    }
                }
                MetaMessage::Unknown(0x58, bytes) => warnings.push(format!(
                    "track {index}: a time signature with {} data bytes (4 expected) at tick {tick} ignored",
                    bytes.len()
                )),
                _ => {}
            },
            TrackEventKind::SysEx(_) | TrackEventKind::Escape(_) => {}
        }
    }
    let unended = pairing.end_all(tick);
    if unended > 0 {
        warnings.push(format!(
            "track {index}: {unended} note(s) never ended; they end with the track at tick {tick}"
        ));
    }
    let first = pairing.first;
    *notes = pairing.notes;
    let notes = &mut notes[first..];
    // Notes come in start order; order those struck together (chords) by channel, key and end.
    let mut group = 0;
    while group < notes.len() {
        let start = notes[group].start_ticks;
        let mut stop = group + 1;
        while stop < notes.len() && notes[stop].start_ticks == start {
            stop += 1;
        }
        if stop - group > 1 {
            notes[group..stop].sort_by_key(|n| (n.channel, n.key, n.end_ticks));
        }
        group = stop;
    }
    TrackPart {
        info: TrackInfo {
            name,
            events: count,
            notes: notes.len(),
            end_ticks: tick,
        },
        tempos,
        signatures,
        warnings,
    }
}

/// Adds a time signature event (denominator as a power of two), skipping impossible ones.
fn push_signature(
    index: usize,
    tick: u64,
    numerator: u8,
    exponent: u8,
    signatures: &mut Vec<TimeSignature>,
    warnings: &mut Vec<String>,
) {
    if numerator == 0 || exponent > 7 {
        warnings.push(format!(
            "track {index}: an impossible time signature ({numerator} over 2^{exponent}) at tick {tick} ignored"
        ));
        return;
    }
    signatures.push(TimeSignature {
        tick,
        numerator,
        denominator: 1 << exponent,
    });
}
