//! Standard MIDI files → an owned, tempo-resolved [`Score`], and the features the choreographer
//! reads from it (beats, bars, onsets, drums, per-beat energy, repeated bars, the analysis JSON).
//!
//! Touch this when a real-world file reads wrongly or the analysis needs a new feature. The reading
//! is lenient the way midly's default (non-`strict`) mode is, and exact about what it did: this file
//! walks the chunks itself (so that a RIFF `.rmi` container, a chunk whose length lies or a missing
//! track can be reported), reads channel messages (the bulk of a file) itself exactly as midly
//! would and lets midly decode every other event, and lists everything that was read leniently in
//! [`Score::warnings`]. Malformed data ends its track where midly stops; a time signature with only
//! 2 data bytes (as some sequencers write) is read from those 2 bytes. Track indices are 0-based
//! everywhere (notes, warnings, errors).
//!
//! Speed: `benches/analysis.rs` and `benches/compare_midi.py` time this on a 30-minute song. The
//! notes of all tracks go into one flat vector, are ordered by a radix sort of their starts (the
//! tracks are sorted runs already) and resolved to seconds with a cursor over the tempo map; the
//! working memory is freed before the beat grid is built, which keeps the peak small (with glibc,
//! a peak over about 2 MiB is handed back to the system when freed and faulted in again by the
//! next file; the caller's own allocations count too).

use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};

use midly::{MetaMessage, MidiMessage, TrackEventKind};
use serde_json::{Value, json};

use super::tempo::{self, Division, GridBeat, MAX_GRID_BEATS, TempoMap, TimeSignature};
use super::{Channel, DrumKind, Key, Velocity};

/// Why a MIDI file could not be read. Every message is one line that starts with the file's path.
#[derive(Debug, thiserror::Error)]
pub enum LoadScoreError {
    /// The file could not be read from disk.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: io::Error,
    },
    /// The bytes are not a Standard MIDI File (nor a RIFF `.rmi` holding one).
    #[error("{}: not a MIDI file ({reason})", path.display())]
    NotMidi {
        /// The file.
        path: PathBuf,
        /// What was found instead, e.g. `no MThd header`.
        reason: String,
    },
    /// The header chunk is there but cannot be used.
    #[error("{}: bad MIDI header: {reason}", path.display())]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The file stops before any track could be read.
    #[error("{}: truncated: {reason}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where it stops.
        reason: String,
    },
    /// The timing is so large that the beat grid would not fit in memory: corrupt deltas or meter.
    #[error(
        "{}: implausible timing: the beat grid would hold {beats} beats (at most {} are allowed); the file's deltas or time signatures look corrupt",
        path.display(),
        MAX_GRID_BEATS
    )]
    ImplausibleTiming {
        /// The file.
        path: PathBuf,
        /// How many beats the grid would hold.
        beats: u64,
    },
}

/// The layout of a Standard MIDI File (the header's format field).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Format 0: one track holding every channel.
    SingleTrack,
    /// Format 1: several tracks played together (usually the first holds tempo and meter).
    Parallel,
    /// Format 2: several independent sequences. Pirouette reads them like format 1 (one shared
    /// tempo map and timeline), which is what nearly every player does.
    Sequential,
}

impl Format {
    /// The header's number: 0, 1 or 2.
    pub fn number(self) -> u8 {
        match self {
            Format::SingleTrack => 0,
            Format::Parallel => 1,
            Format::Sequential => 2,
        }
    }
}

/// One note: a note-on (velocity > 0) and the note-off (or note-on with velocity 0) of the same key
/// on the same channel in the same track that ends it. Of several sounding notes of one key the
/// earliest is ended first; a note never ended ends with its track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Note {
    /// Index of the track (chunk) it is in, 0-based.
    pub track: usize,
    /// Its channel.
    pub channel: Channel,
    /// Its key.
    pub key: Key,
    /// Its note-on velocity, 1–127.
    pub velocity: Velocity,
    /// Absolute tick of the note-on.
    pub start_ticks: u64,
    /// Absolute tick of the note-off.
    pub end_ticks: u64,
    /// Note-on time, seconds.
    pub start_s: f64,
    /// Note-off time, seconds.
    pub end_s: f64,
}

impl Note {
    /// Whether it is on the General MIDI drum channel (channel 10).
    pub fn is_drum(&self) -> bool {
        self.channel.is_drums()
    }

    /// What it plays, where it is a drum note.
    pub fn drum_kind(&self) -> Option<DrumKind> {
        self.is_drum().then(|| DrumKind::from_key(self.key))
    }

    /// How long it sounds, seconds.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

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

/// One bar of the beat grid: from a downbeat to the next (a bar cut short by a time signature
/// change ends at the change; the last bar lasts its full length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// Bar number, counting from 1.
    pub number: usize,
    /// Index of its downbeat in [`Score::beats`].
    pub first_beat: usize,
    /// Number of grid beats in it.
    pub beat_count: usize,
    /// Its time signature.
    pub signature: TimeSignature,
    /// Start, ticks.
    pub start_ticks: f64,
    /// End, ticks.
    pub end_ticks: f64,
    /// Start (the downbeat), seconds.
    pub start_s: f64,
    /// End, seconds.
    pub end_s: f64,
}

/// A MIDI file read into owned, tempo-resolved data, with the analysis of DESIGN §4.
///
/// Times are seconds from the start of the file, ticks are absolute. See the definitions on each
/// accessor; [`Score::analysis_json`] gives them in the reference format.
#[derive(Clone, Debug)]
pub struct Score {
    format: Format,
    division: Division,
    tracks: Vec<TrackInfo>,
    tempo_map: TempoMap,
    time_signatures: Vec<TimeSignature>,
    grid: Vec<GridBeat>,
    beats_s: Vec<f64>,
    downbeats_s: Vec<f64>,
    end_ticks: u64,
    end_time_s: f64,
    notes: Vec<Note>,
    onsets_s: Vec<f64>,
    warnings: Vec<String>,
}

/// Reads and analyses the MIDI file at `path` (a `.mid`, or a RIFF `.rmi` holding one).
pub fn load_score(path: &Path) -> Result<Score, LoadScoreError> {
    let bytes = std::fs::read(path).map_err(|source| LoadScoreError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse_score(&bytes, path)
}

/// Reads and analyses a MIDI file from its bytes; `path` only names it in errors. Never panics, and
/// takes time proportional to the input (the beat grid is capped at [`MAX_GRID_BEATS`]).
pub fn parse_score(bytes: &[u8], path: &Path) -> Result<Score, LoadScoreError> {
    let mut warnings = Vec::new();
    let smf = unwrap_riff(bytes, path, &mut warnings)?;
    let (format, division, declared_tracks, header_len) = read_header(smf, path)?;

    let chunks = track_chunks(smf, header_len.saturating_add(8), &mut warnings);
    if chunks.is_empty() && declared_tracks > 0 {
        return Err(LoadScoreError::Truncated {
            path: path.to_owned(),
            reason: format!(
                "the header declares {declared_tracks} track(s) but the file ends before the first"
            ),
        });
    }
    if chunks.len() != usize::from(declared_tracks) {
        warnings.push(format!(
            "the header declares {declared_tracks} track(s), the file holds {}",
            chunks.len()
        ));
    }

    for (index, chunk) in chunks.iter().enumerate() {
        if let Some(declared) = chunk.declared_len {
            warnings.push(format!(
                "track {index} is cut short: it declares {declared} bytes, the file holds {}; read what is there",
                chunk.data.len()
            ));
        }
    }
    // One track after another, every note into one vector, in track order. (Reading the tracks
    // on several threads saved nothing measurable on a 2-core machine: the whole read takes a
    // few hundred microseconds, about what waking a thread pool and copying the parts costs.)
    let total_bytes: usize = chunks.iter().map(|c| c.data.len()).sum();
    let mut raw_notes = Vec::with_capacity(total_bytes / 6);
    let parts: Vec<TrackPart> = chunks
        .iter()
        .enumerate()
        .map(|(index, chunk)| read_track(index, chunk.data, &mut raw_notes))
        .collect();
    let mut tracks = Vec::with_capacity(parts.len());
    let mut tempos = Vec::new();
    let mut signatures = Vec::new();
    for part in parts {
        tracks.push(part.info);
        tempos.extend(part.tempos);
        signatures.extend(part.signatures);
        warnings.extend(part.warnings);
    }
    if division.is_timecode() && !tempos.is_empty() {
        warnings.push(format!(
            "SMPTE timing: {} tempo event(s) ignored (timecode runs at a fixed rate)",
            tempos.len()
        ));
    }

    let tempo_map = TempoMap::new(division, &tempos);
    let time_signatures = tempo::merge_time_signatures(&signatures);
    // Hand back the room reserved for notes that did not come: the order below fits in it.
    raw_notes.shrink_to_fit();
    let resolved = match start_order(&raw_notes) {
        Some(order) => resolve_notes(
            order.iter().map(|&i| &raw_notes[i as usize]),
            raw_notes.len(),
            &tempo_map,
        ),
        None => {
            // Over 2³² notes: a comparison sort, stable like the radix sort.
            raw_notes.sort_by_key(|n| n.start_ticks);
            resolve_notes(raw_notes.iter(), raw_notes.len(), &tempo_map)
        }
    };
    // Free the working copy before the grid is built, which keeps the peak of memory touched
    // small (and the allocator from handing pages back to the system after every file).
    drop(raw_notes);
    let notes = resolved.notes;
    let end_ticks = resolved.end_ticks;
    let end_time_s = tempo_map.seconds_at(end_ticks as f64);
    let grid = tempo::beat_grid(&time_signatures, &tempo_map, end_ticks).map_err(|beats| {
        LoadScoreError::ImplausibleTiming {
            path: path.to_owned(),
            beats,
        }
    })?;
    let beats_s = grid.iter().map(|b| b.time_s).collect();
    let downbeats_s = grid
        .iter()
        .filter(|b| b.is_downbeat())
        .map(|b| b.time_s)
        .collect();
    let onsets_s = resolved.onsets_s;

    Ok(Score {
        format,
        division,
        tracks,
        tempo_map,
        time_signatures,
        grid,
        beats_s,
        downbeats_s,
        end_ticks,
        end_time_s,
        notes,
        onsets_s,
        warnings,
    })
}

/// The Standard MIDI File inside `bytes`: the bytes themselves, or the `data` chunk of a RIFF RMID.
fn unwrap_riff<'a>(
    bytes: &'a [u8],
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<&'a [u8], LoadScoreError> {
    let not_midi = |reason: &str| LoadScoreError::NotMidi {
        path: path.to_owned(),
        reason: reason.to_owned(),
    };
    if bytes.is_empty() {
        return Err(not_midi("the file is empty"));
    }
    if bytes.starts_with(b"MThd") {
        return Ok(bytes);
    }
    if !bytes.starts_with(b"RIFF") {
        return Err(not_midi("no MThd header"));
    }
    // RIFF: "RIFF", length (little-endian), form type "RMID", then chunks, each padded to even size.
    if bytes.get(8..12) != Some(b"RMID".as_slice()) {
        return Err(not_midi("a RIFF file, but not RMID (MIDI)"));
    }
    let riff_len = le_u32(&bytes[4..8]) as usize;
    let body_end = 8usize.saturating_add(riff_len).min(bytes.len());
    let mut at = 12;
    while body_end.saturating_sub(at) >= 8 {
        let id = &bytes[at..at + 4];
        let len = le_u32(&bytes[at + 4..at + 8]) as usize;
        let start = at + 8;
        let end = start.saturating_add(len);
        if id == b"data" {
            if end > bytes.len() {
                warnings.push(format!(
                    "the RIFF data chunk declares {len} bytes, the file holds {}",
                    bytes.len() - start
                ));
            }
            let data = &bytes[start..end.min(bytes.len())];
            return if data.starts_with(b"MThd") {
                Ok(data)
            } else {
                Err(not_midi(
                    "a RIFF RMID file whose data chunk has no MThd header",
                ))
            };
        }
        at = end.saturating_add(len & 1);
    }
    Err(not_midi("a RIFF RMID file without a data chunk"))
}

/// Format, division, declared track count and header chunk length, from the `MThd` chunk.
fn read_header(smf: &[u8], path: &Path) -> Result<(Format, Division, u16, usize), LoadScoreError> {
    let bad = |reason: String| LoadScoreError::BadHeader {
        path: path.to_owned(),
        reason,
    };
    if smf.len() < 14 {
        return Err(LoadScoreError::Truncated {
            path: path.to_owned(),
            reason: format!(
                "the header needs 14 bytes, the file holds {} after its start",
                smf.len()
            ),
        });
    }
    let header_len = be_u32(&smf[4..8]) as usize;
    if header_len < 6 {
        return Err(bad(format!(
            "the header chunk is {header_len} bytes long, at least 6 are needed"
        )));
    }
    let format_number = u16::from_be_bytes([smf[8], smf[9]]);
    if format_number > 2 {
        return Err(bad(format!(
            "unknown format {format_number} (0, 1 or 2 expected)"
        )));
    }
    let [hi, lo] = [smf[12], smf[13]];
    if hi & 0x80 != 0 {
        let fps = (hi as i8).unsigned_abs();
        if ![24, 25, 29, 30].contains(&fps) {
            return Err(bad(format!(
                "unknown SMPTE frame rate {fps} (24, 25, 29 or 30 expected)"
            )));
        }
        if lo == 0 {
            return Err(bad("SMPTE timing with 0 ticks per frame".to_owned()));
        }
    } else if hi == 0 && lo == 0 {
        return Err(bad(
            "0 ticks per beat: the file's timing is undefined".to_owned()
        ));
    }
    // midly decodes the header; the checks above make sure it accepts it.
    let (header, _) =
        midly::parse(&smf[..8 + header_len.min(smf.len() - 8)]).map_err(|e| bad(e.to_string()))?;
    let format = match header.format {
        midly::Format::SingleTrack => Format::SingleTrack,
        midly::Format::Parallel => Format::Parallel,
        midly::Format::Sequential => Format::Sequential,
    };
    let division = match header.timing {
        midly::Timing::Metrical(ticks) => Division::TicksPerBeat(ticks.as_int()),
        midly::Timing::Timecode(fps, ticks_per_frame) => Division::Timecode {
            frames_per_second: match fps {
                midly::Fps::Fps24 => 24.0,
                midly::Fps::Fps25 => 25.0,
                midly::Fps::Fps29 => 30_000.0 / 1001.0,
                midly::Fps::Fps30 => 30.0,
            },
            ticks_per_frame,
        },
    };
    let declared_tracks = u16::from_be_bytes([smf[10], smf[11]]);
    Ok((format, division, declared_tracks, header_len))
}

/// One `MTrk` chunk's bytes; `declared_len` is set where the chunk claims more than the file holds.
struct TrackChunk<'a> {
    data: &'a [u8],
    declared_len: Option<usize>,
}

/// The track chunks after the header, in file order; unknown chunks are skipped.
fn track_chunks<'a>(
    smf: &'a [u8],
    start: usize,
    warnings: &mut Vec<String>,
) -> Vec<TrackChunk<'a>> {
    let mut chunks = Vec::new();
    let mut at = start.min(smf.len());
    while at < smf.len() {
        if smf.len() - at < 8 {
            warnings.push(format!(
                "{} byte(s) after the last chunk ignored",
                smf.len() - at
            ));
            break;
        }
        let id = &smf[at..at + 4];
        let len = be_u32(&smf[at + 4..at + 8]) as usize;
        let data_start = at + 8;
        let data_end = data_start.saturating_add(len).min(smf.len());
        let data = &smf[data_start..data_end];
        if id == b"MTrk" {
            chunks.push(TrackChunk {
                data,
                declared_len: (data.len() < len).then_some(len),
            });
        } else {
            warnings.push(format!(
                "skipped a chunk of unknown type {:?} ({len} bytes)",
                String::from_utf8_lossy(id)
            ));
        }
        at = data_end;
    }
    chunks
}

/// A note with ticks only, before the tempo map exists.
#[derive(Clone, Copy)]
struct RawNote {
    start_ticks: u64,
    end_ticks: u64,
    /// Index of its track; `u32` keeps the note at 24 bytes (a file cannot hold 2³² chunks).
    track: u32,
    channel: Channel,
    key: Key,
    velocity: Velocity,
}

/// What one track holds besides its notes, collected before times can be resolved.
struct TrackPart {
    info: TrackInfo,
    /// `(tick, µs per quarter)`, in track order.
    tempos: Vec<(u64, u32)>,
    signatures: Vec<TimeSignature>,
    warnings: Vec<String>,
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
fn read_track(index: usize, data: &[u8], notes: &mut Vec<RawNote>) -> TrackPart {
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
                        tempos.push((tick, us));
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

/// Every track's notes with their times, in (start, track, channel, key, end) order.
struct ResolvedNotes {
    notes: Vec<Note>,
    /// Sorted, distinct note-on times.
    onsets_s: Vec<f64>,
    /// Where the last note ends (0 without notes).
    end_ticks: u64,
}

/// The indices of the notes in order of start, ties in index order (which is track order, then
/// each track's order): a stable LSD radix sort of the starts, 11 bits at a time (two passes for a
/// 30-minute song). `None` where there are more than 2³² notes.
fn start_order(notes: &[RawNote]) -> Option<Vec<u32>> {
    const DIGIT_BITS: u32 = 11;
    const RADIX: usize = 1 << DIGIT_BITS;
    let count = u32::try_from(notes.len()).ok()?;
    let mut order: Vec<u32> = (0..count).collect();
    if notes.is_sorted_by_key(|n| n.start_ticks) {
        return Some(order); // one track, or tracks that follow each other
    }
    let max_start = notes.iter().map(|n| n.start_ticks).max().unwrap_or(0);
    let mut sorted = vec![0; order.len()];
    let passes = (u64::BITS - max_start.leading_zeros()).div_ceil(DIGIT_BITS);
    for pass in 0..passes {
        let shift = pass * DIGIT_BITS;
        let digit = |i: u32| (notes[i as usize].start_ticks >> shift) as usize & (RADIX - 1);
        let mut offsets = [0; RADIX];
        for &i in &order {
            offsets[digit(i)] += 1;
        }
        let mut sum = 0;
        for offset in &mut offsets {
            (*offset, sum) = (sum, sum + *offset);
        }
        for &i in &order {
            let slot = &mut offsets[digit(i)];
            sorted[*slot] = i;
            *slot += 1;
        }
        std::mem::swap(&mut order, &mut sorted);
    }
    Some(order)
}

/// Resolves the `len` notes of `sorted` (in start order) to seconds, with a tempo cursor that only
/// moves forward, and collects the onsets and the last end on the way.
fn resolve_notes<'a>(
    sorted: impl Iterator<Item = &'a RawNote>,
    len: usize,
    tempo_map: &TempoMap,
) -> ResolvedNotes {
    let mut notes = Vec::with_capacity(len);
    let mut onsets_s = Vec::new();
    let mut end_ticks = 0;
    let changes = tempo_map.changes();
    let tpq = tempo_map.ticks_per_quarter();
    let at = |c: &tempo::TempoChange, ticks: u64| c.seconds_at(ticks as f64, tpq);
    let mut cursor = 0;
    // The start of the notes struck last, and its time: computed once per onset.
    let mut last_start = None;
    let mut start_s = 0.0;
    for n in sorted {
        if last_start != Some(n.start_ticks) {
            while cursor + 1 < changes.len() && changes[cursor + 1].tick <= n.start_ticks {
                cursor += 1;
            }
            start_s = at(&changes[cursor], n.start_ticks);
            onsets_s.push(start_s);
            last_start = Some(n.start_ticks);
        }
        let mut end = cursor;
        while end + 1 < changes.len() && changes[end + 1].tick <= n.end_ticks {
            end += 1;
        }
        end_ticks = end_ticks.max(n.end_ticks);
        notes.push(Note {
            track: n.track as usize,
            channel: n.channel,
            key: n.key,
            velocity: n.velocity,
            start_ticks: n.start_ticks,
            end_ticks: n.end_ticks,
            start_s,
            end_s: at(&changes[end], n.end_ticks),
        });
    }
    ResolvedNotes {
        notes,
        onsets_s,
        end_ticks,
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

fn be_u32(b: &[u8]) -> u32 {
    u32::from_be_bytes([b[0], b[1], b[2], b[3]])
}

fn le_u32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

impl Score {
    /// The header's layout.
    pub fn format(&self) -> Format {
        self.format
    }

    /// The header's time division.
    pub fn division(&self) -> Division {
        self.division
    }

    /// Ticks per quarter note: the header's value, or for SMPTE timecode half the ticks per second
    /// (a nominal 120 BPM quarter, see [`Division::ticks_per_quarter`]).
    pub fn ticks_per_beat(&self) -> f64 {
        self.division.ticks_per_quarter()
    }

    /// The tracks read, in file order.
    pub fn tracks(&self) -> &[TrackInfo] {
        &self.tracks
    }

    /// Ticks ↔ seconds.
    pub fn tempo_map(&self) -> &TempoMap {
        &self.tempo_map
    }

    /// The meter map: every track's time signatures merged by tick, 4/4 at tick 0 unless the file
    /// puts one there, repeats of the meter in force dropped.
    pub fn time_signatures(&self) -> &[TimeSignature] {
        &self.time_signatures
    }

    /// Seconds at which `signature` starts.
    pub fn signature_time_s(&self, signature: &TimeSignature) -> f64 {
        self.tempo_map.seconds_at(signature.tick as f64)
    }

    /// The beat grid (see [`tempo::beat_grid`]): every beat strictly before [`Score::end_time_s`].
    pub fn beats(&self) -> &[GridBeat] {
        &self.grid
    }

    /// Beat times, seconds: one denominator note apart (three in compound meters), restarting at
    /// each time signature change, strictly before the end.
    pub fn beats_s(&self) -> &[f64] {
        &self.beats_s
    }

    /// Downbeat times, seconds: every bar's first beat (a bar is `numerator` beats, `numerator / 3`
    /// in compound meters, counted from each signature's start), strictly before the end.
    pub fn downbeats_s(&self) -> &[f64] {
        &self.downbeats_s
    }

    /// Tick where the last note ends (0 without notes).
    pub fn end_ticks(&self) -> u64 {
        self.end_ticks
    }

    /// When the last note ends, seconds (0 without notes).
    pub fn end_time_s(&self) -> f64 {
        self.end_time_s
    }

    /// Every note, sorted by start (then track, channel, key).
    pub fn notes(&self) -> &[Note] {
        &self.notes
    }

    /// The notes on the General MIDI drum channel (channel 10).
    pub fn drum_notes(&self) -> impl Iterator<Item = &Note> {
        self.notes.iter().filter(|n| n.is_drum())
    }

    /// How many drum notes of each kind, in [`DrumKind::ALL`] order (kinds with none included).
    pub fn drum_kind_counts(&self) -> Vec<(DrumKind, usize)> {
        let mut counts: Vec<(DrumKind, usize)> = DrumKind::ALL.iter().map(|&k| (k, 0)).collect();
        for kind in self.drum_notes().filter_map(Note::drum_kind) {
            if let Some(c) = counts.iter_mut().find(|(k, _)| *k == kind) {
                c.1 += 1;
            }
        }
        counts
    }

    /// Sorted, distinct note-on times, seconds.
    pub fn onsets_s(&self) -> &[f64] {
        &self.onsets_s
    }

    /// What was read leniently (a cut-short track, a short time signature, notes never ended…), one
    /// line each, in reading order. Empty for a well-formed file.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Length of one grid beat of `signature`, ticks.
    fn beat_ticks(&self, signature: &TimeSignature) -> f64 {
        signature.beat_quarters() * self.tempo_map.ticks_per_quarter()
    }

    /// The bars: one per downbeat, numbered from 1. A bar ends at the next downbeat; the last one
    /// lasts its full length (`beats_per_bar` beats), which may reach past [`Score::end_time_s`].
    pub fn bars(&self) -> Vec<Bar> {
        let downbeats: Vec<usize> = (0..self.grid.len())
            .filter(|&i| self.grid[i].is_downbeat())
            .collect();
        downbeats
            .iter()
            .enumerate()
            .map(|(n, &first)| {
                let beat = self.grid[first];
                let signature = self.time_signatures[beat.signature];
                let (end_ticks, next_beat) = match downbeats.get(n + 1) {
                    Some(&next) => (self.grid[next].ticks, next),
                    None => (
                        beat.ticks
                            + f64::from(signature.beats_per_bar()) * self.beat_ticks(&signature),
                        self.grid.len(),
                    ),
                };
                Bar {
                    number: n + 1,
                    first_beat: first,
                    beat_count: next_beat - first,
                    signature,
                    start_ticks: beat.ticks,
                    end_ticks,
                    start_s: beat.time_s,
                    end_s: self.tempo_map.seconds_at(end_ticks),
                }
            })
            .collect()
    }

    /// Per-beat energy, one value per grid beat: `Σ velocity / 127` over the notes whose note-on
    /// falls in `[this beat, next beat)` (the last beat spans one beat length). A beat with a full
    /// four-note chord at velocity 127 scores 4.0; silence scores 0.
    pub fn beat_energy(&self) -> Vec<f32> {
        let mut energy = vec![0.0f32; self.grid.len()];
        let mut note = 0;
        for (i, beat) in self.grid.iter().enumerate() {
            let stop = match self.grid.get(i + 1) {
                Some(next) => next.ticks,
                None => beat.ticks + self.beat_ticks(&self.time_signatures[beat.signature]),
            };
            while note < self.notes.len() && (self.notes[note].start_ticks as f64) < beat.ticks {
                note += 1;
            }
            while note < self.notes.len() && (self.notes[note].start_ticks as f64) < stop {
                energy[i] += self.notes[note].velocity.unit();
                note += 1;
            }
        }
        energy
    }

    /// For each bar of [`Score::bars`], the index (into that list) of the first earlier bar whose
    /// notes it repeats exactly, or `None`. A bar's notes are the set of `(key, channel, onset)`
    /// with the onset's offset from the downbeat quantized to 1/48 of the bar's full length;
    /// velocities and durations do not count. Bars without notes repeat nothing.
    pub fn repeated_bars(&self) -> Vec<Option<usize>> {
        let bars = self.bars();
        let mut seen: HashMap<Vec<(u8, u8, u32)>, usize> = HashMap::new();
        let mut note = 0;
        bars.iter()
            .enumerate()
            .map(|(b, bar)| {
                let length =
                    f64::from(bar.signature.beats_per_bar()) * self.beat_ticks(&bar.signature);
                while note < self.notes.len()
                    && (self.notes[note].start_ticks as f64) < bar.start_ticks
                {
                    note += 1;
                }
                let mut pattern = Vec::new();
                while note < self.notes.len()
                    && (self.notes[note].start_ticks as f64) < bar.end_ticks
                {
                    let n = &self.notes[note];
                    let offset = (n.start_ticks as f64 - bar.start_ticks) / length;
                    let slot = (offset * 48.0).round().max(0.0) as u32;
                    pattern.push((n.key.0, n.channel.0, slot));
                    note += 1;
                }
                if pattern.is_empty() {
                    return None;
                }
                pattern.sort_unstable();
                pattern.dedup();
                match seen.get(&pattern) {
                    Some(&first) => Some(first),
                    None => {
                        seen.insert(pattern, b);
                        None
                    }
                }
            })
            .collect()
    }

    /// The analysis in the reference format of DESIGN §4: `format, ticks_per_beat, end_time_s,
    /// tempo_changes[{time_s, bpm}], time_signatures[{time_s, numerator, denominator}], beats_s,
    /// downbeats_s, onsets_s, notes, drum_notes` (the last two are counts). `ticks_per_beat` is an
    /// integer, except for SMPTE files whose nominal quarter (see [`Score::ticks_per_beat`]) is
    /// fractional; SMPTE files list one 120 BPM tempo.
    pub fn analysis_json(&self) -> Value {
        let tpq = self.ticks_per_beat();
        let ticks_per_beat = if tpq.fract() == 0.0 {
            json!(tpq as u64)
        } else {
            json!(tpq)
        };
        let tempo_changes: Vec<Value> = self
            .tempo_map
            .changes()
            .iter()
            .map(|c| json!({ "time_s": c.time_s, "bpm": c.bpm() }))
            .collect();
        let time_signatures: Vec<Value> = self
            .time_signatures
            .iter()
            .map(|s| {
                json!({
                    "time_s": self.signature_time_s(s),
                    "numerator": s.numerator,
                    "denominator": s.denominator,
                })
            })
            .collect();
        json!({
            "format": self.format.number(),
            "ticks_per_beat": ticks_per_beat,
            "end_time_s": self.end_time_s,
            "tempo_changes": tempo_changes,
            "time_signatures": time_signatures,
            "beats_s": self.beats_s,
            "downbeats_s": self.downbeats_s,
            "onsets_s": self.onsets_s,
            "notes": self.notes.len(),
            "drum_notes": self.drum_notes().count(),
        })
    }
}
