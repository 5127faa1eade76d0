//! [`Score`]: a MIDI file read into owned, tempo-resolved data — notes in seconds, the tempo map,
//! the meter, the beat grid and the onsets — and [`parse_score`], which builds it from the
//! container ([`super::container`]) and the tracks' events ([`super::track`]).
//!
//! Touch this when a score needs another field read from the file. What the choreographer
//! derives from a score (bars, energy, repeats, the analysis JSON) is in [`super::analysis`].
//! Track indices are 0-based everywhere (notes, warnings, errors).
//!
//! Speed: `benches/analysis.rs` and `benches/compare_midi.py` time this on a 30-minute song. The
//! notes of all tracks go into one flat vector, are ordered by a radix sort of their starts (the
//! tracks are sorted runs already) and resolved to seconds with a cursor over the tempo map; the
//! working memory is freed before the beat grid is built, which keeps the peak small (with glibc,
//! a peak over about 2 MiB is handed back to the system when freed and faulted in again by the
//! next file; the caller's own allocations count too).

use std::path::Path;

use super::container::{Format, read_container};
use super::error::LoadScoreError;
use super::tempo::{self, Division, GridBeat, TempoMap, TimeSignature};
use super::track::{RawNote, TrackInfo, TrackPart, read_track};
use super::{Channel, DrumKind, Key, Velocity};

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

/// A MIDI file read into owned, tempo-resolved data (the definitions are in docs/design.md,
/// *Analysis definitions*).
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
/// takes time proportional to the input (the beat grid is capped at [`tempo::MAX_GRID_BEATS`]).
pub fn parse_score(bytes: &[u8], path: &Path) -> Result<Score, LoadScoreError> {
    let mut warnings = Vec::new();
    let container = read_container(bytes, path, &mut warnings)?;
    let division = container.header.division;
    let chunks = container.tracks;
    // One track after another, every note into one vector, in track order.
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
        format: container.header.format,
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

impl Score {
    /// Adds what was read leniently elsewhere (a recording's analysis) to [`Score::warnings`].
    pub(crate) fn add_warnings(&mut self, warnings: Vec<String>) {
        self.warnings.extend(warnings);
    }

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

    /// Sorted, distinct note-on times, seconds.
    pub fn onsets_s(&self) -> &[f64] {
        &self.onsets_s
    }

    /// What was read leniently (a cut-short track, a short time signature, notes never ended…), one
    /// line each, in reading order. Empty for a well-formed file.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}
