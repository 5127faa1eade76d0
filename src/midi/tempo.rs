//! Musical time: the tempo map (ticks ↔ seconds) and the meter grid (time signatures → beats and
//! downbeats), as docs/design.md (*Analysis definitions*) defines them.
//!
//! Touch this when the definition of a beat, a downbeat or a tempo change moves (the reference
//! analyses in `tests/data/midi/reference/` pin it down), or when a new timing source appears.
//! Everything is computed in ticks first (exact for every integer tick, `f64` for the fractional
//! beats that odd denominators give) and converted to seconds last. Limits: format 2 files are
//! treated like format 1 (one shared tempo map), and SMPTE files run at a fixed rate.

/// Microseconds per quarter note before the first tempo event: 120 BPM.
pub const DEFAULT_US_PER_QUARTER: u32 = 500_000;

/// The largest beat grid [`beat_grid`] builds. A real song has thousands of beats; a grid this large
/// only comes from corrupt timing (a huge delta, an absurd denominator), which must not exhaust memory.
pub const MAX_GRID_BEATS: usize = 1_000_000;

/// How a file's header divides time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Division {
    /// Metrical time: this many ticks per quarter note; tempo events turn quarters into seconds.
    TicksPerBeat(u16),
    /// SMPTE timecode: `frames_per_second × ticks_per_frame` ticks per second, a fixed rate on which
    /// tempo events have no effect. `frames_per_second` is 24, 25, 30000/1001 (29.97 drop-frame)
    /// or 30.
    Timecode {
        /// Frames per second (29.97 drop-frame is stored as exactly 30000/1001).
        frames_per_second: f64,
        /// Ticks (subframes) per frame.
        ticks_per_frame: u8,
    },
}

impl Division {
    /// Ticks per quarter note that the beat grid uses. Metrical: the header's value. SMPTE: half the
    /// ticks per second — the quarter note of a nominal 120 BPM, so that a timecode file still has a
    /// beat grid (its tempo map is the fixed rate, listed as one 120 BPM "tempo").
    pub fn ticks_per_quarter(&self) -> f64 {
        match *self {
            Division::TicksPerBeat(ticks) => f64::from(ticks),
            Division::Timecode {
                frames_per_second,
                ticks_per_frame,
            } => frames_per_second * f64::from(ticks_per_frame) / 2.0,
        }
    }

    /// Whether this is SMPTE timecode (tempo events ignored).
    pub fn is_timecode(&self) -> bool {
        matches!(self, Division::Timecode { .. })
    }
}

/// One tempo in force from `tick` on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TempoChange {
    /// Absolute tick where this tempo starts.
    pub tick: u64,
    /// The same instant in seconds from the start of the file.
    pub time_s: f64,
    /// Microseconds per quarter note (the MIDI set_tempo value), never zero.
    pub us_per_quarter: u32,
}

impl TempoChange {
    /// Seconds at `ticks` while this tempo is in force, at `ticks_per_quarter`:
    /// `time_s + (ticks − tick) · us_per_quarter / (10⁶ · ticks_per_quarter)`.
    pub fn seconds_at(&self, ticks: f64, ticks_per_quarter: f64) -> f64 {
        self.time_s
            + (ticks - self.tick as f64) * f64::from(self.us_per_quarter)
                / (1e6 * ticks_per_quarter)
    }
}

impl TempoChange {
    /// Beats (quarter notes) per minute: `60 000 000 / us_per_quarter`.
    pub fn bpm(&self) -> f64 {
        60_000_000.0 / f64::from(self.us_per_quarter)
    }
}

/// A set-tempo event as a track holds it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TempoEvent {
    /// Absolute tick.
    pub tick: u64,
    /// The new tempo, microseconds per quarter note.
    pub us_per_quarter: u32,
}

/// Converts ticks to seconds and back, for the whole file.
///
/// Built from the set_tempo events of every track merged by tick: 120 BPM until the first; of
/// several events at one tick the last (in track order) wins; an event that repeats the tempo
/// already in force is not a change. The first change is always at tick 0.
#[derive(Clone, Debug, PartialEq)]
pub struct TempoMap {
    ticks_per_quarter: f64,
    changes: Vec<TempoChange>,
}

impl TempoMap {
    /// Builds the map. `events` come from every track, in any order (ties keep their order, so
    /// pass them track by track); zero tempos are skipped. Under SMPTE timecode the events are
    /// ignored and the map runs at the fixed rate.
    ///
    /// `ticks_per_quarter` must be positive (see [`Division::ticks_per_quarter`]).
    pub fn new(division: Division, events: &[TempoEvent]) -> TempoMap {
        let ticks_per_quarter = division.ticks_per_quarter();
        let mut changes = vec![TempoChange {
            tick: 0,
            time_s: 0.0,
            us_per_quarter: DEFAULT_US_PER_QUARTER,
        }];
        if !division.is_timecode() {
            let mut sorted: Vec<TempoEvent> = events
                .iter()
                .copied()
                .filter(|e| e.us_per_quarter > 0)
                .collect();
            sorted.sort_by_key(|e| e.tick);
            for TempoEvent {
                tick,
                us_per_quarter: us,
            } in sorted
            {
                let last = changes[changes.len() - 1];
                if tick == last.tick {
                    let n = changes.len();
                    changes[n - 1].us_per_quarter = us;
                    // A replacement that brings back the previous tempo undoes the change.
                    if n > 1 && changes[n - 2].us_per_quarter == us {
                        changes.pop();
                    }
                } else if us != last.us_per_quarter {
                    let time_s = last.time_s
                        + (tick - last.tick) as f64 * f64::from(last.us_per_quarter)
                            / (1e6 * ticks_per_quarter);
                    changes.push(TempoChange {
                        tick,
                        time_s,
                        us_per_quarter: us,
                    });
                }
            }
        }
        TempoMap {
            ticks_per_quarter,
            changes,
        }
    }

    /// The tempo changes, the first at tick 0.
    pub fn changes(&self) -> &[TempoChange] {
        &self.changes
    }

    /// Ticks per quarter note this map converts with.
    pub fn ticks_per_quarter(&self) -> f64 {
        self.ticks_per_quarter
    }

    /// The tempo in force at `ticks`.
    pub fn tempo_at_ticks(&self, ticks: f64) -> &TempoChange {
        let i = self.changes.partition_point(|c| c.tick as f64 <= ticks);
        &self.changes[i.saturating_sub(1)]
    }

    /// The tempo in force at `time_s`.
    pub fn tempo_at_s(&self, time_s: f64) -> &TempoChange {
        let i = self.changes.partition_point(|c| c.time_s <= time_s);
        &self.changes[i.saturating_sub(1)]
    }

    /// Seconds from the start of the file at `ticks` (fractional ticks allowed; negative ticks
    /// extrapolate the first tempo).
    pub fn seconds_at(&self, ticks: f64) -> f64 {
        self.tempo_at_ticks(ticks)
            .seconds_at(ticks, self.ticks_per_quarter)
    }

    /// [`TempoMap::seconds_at`] for a walk through increasing ticks: `cursor` (0 at first) keeps the
    /// index of the tempo found last and moves forward from there instead of searching the whole
    /// map. The same result as `seconds_at` for any `ticks`, in any order (a step back searches).
    pub(crate) fn seconds_at_from(&self, cursor: &mut usize, ticks: f64) -> f64 {
        let changes = &self.changes;
        let behind = changes
            .get(*cursor)
            .is_none_or(|c| ticks.is_nan() || c.tick as f64 > ticks);
        if behind {
            *cursor = changes
                .partition_point(|c| c.tick as f64 <= ticks)
                .saturating_sub(1);
        } else {
            while *cursor + 1 < changes.len() && changes[*cursor + 1].tick as f64 <= ticks {
                *cursor += 1;
            }
        }
        changes[*cursor].seconds_at(ticks, self.ticks_per_quarter)
    }

    /// Ticks (fractional) at `time_s` seconds from the start; the inverse of [`TempoMap::seconds_at`].
    pub fn ticks_at(&self, time_s: f64) -> f64 {
        let c = self.tempo_at_s(time_s);
        c.tick as f64
            + (time_s - c.time_s) * 1e6 * self.ticks_per_quarter / f64::from(c.us_per_quarter)
    }
}

/// A time signature in force from `tick` on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimeSignature {
    /// Absolute tick where it starts.
    pub tick: u64,
    /// Beats per bar as written (the upper number), at least 1.
    pub numerator: u8,
    /// Note value of the written beat (the lower number): 1, 2, 4, … 128.
    pub denominator: u8,
}

impl TimeSignature {
    /// 4/4 at tick 0: the meter of a file that states none.
    pub const DEFAULT: TimeSignature = TimeSignature {
        tick: 0,
        numerator: 4,
        denominator: 4,
    };

    /// Compound meter: the numerator is divisible by 3 and greater than 3 (6/8, 9/8, 12/8), so a
    /// beat is three denominator notes.
    pub fn is_compound(&self) -> bool {
        self.numerator > 3 && self.numerator.is_multiple_of(3)
    }

    /// Length of one beat in quarter notes: one denominator note, three in compound meters.
    pub fn beat_quarters(&self) -> f64 {
        let note = 4.0 / f64::from(self.denominator.max(1));
        if self.is_compound() { 3.0 * note } else { note }
    }

    /// Beats per bar: the numerator, a third of it in compound meters.
    pub fn beats_per_bar(&self) -> u32 {
        let n = u32::from(self.numerator.max(1));
        if self.is_compound() { n / 3 } else { n }
    }

    /// Whether numerator and denominator are the same (the start tick aside).
    pub fn same_meter(&self, other: &TimeSignature) -> bool {
        self.numerator == other.numerator && self.denominator == other.denominator
    }
}

/// Merges time signature events of every track (in any order; ties keep their order) into the
/// meter map: 4/4 at tick 0 unless one is there; of several at one tick the last wins; one that
/// repeats the meter in force is not a change.
pub fn merge_time_signatures(events: &[TimeSignature]) -> Vec<TimeSignature> {
    let mut sorted = events.to_vec();
    sorted.sort_by_key(|s| s.tick);
    let mut out = vec![TimeSignature::DEFAULT];
    for sig in sorted {
        let n = out.len();
        if sig.tick == out[n - 1].tick {
            out[n - 1] = sig;
            if n > 1 && out[n - 2].same_meter(&sig) {
                out.pop();
            }
        } else if !out[n - 1].same_meter(&sig) {
            out.push(sig);
        }
    }
    out
}

/// One beat of the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridBeat {
    /// Position in ticks (fractional where a beat is not a whole number of ticks).
    pub ticks: f64,
    /// Position in seconds.
    pub time_s: f64,
    /// Index of the time signature (in the merged list) this beat belongs to.
    pub signature: usize,
    /// 0 on a downbeat, then 1, 2, … up to `beats_per_bar - 1`.
    pub beat_in_bar: u32,
}

impl GridBeat {
    /// Whether this beat starts a bar.
    pub fn is_downbeat(&self) -> bool {
        self.beat_in_bar == 0
    }
}

/// The beat grid strictly before `end_ticks`: from each signature's start, one beat every
/// [`TimeSignature::beat_quarters`], until the next signature starts (where the grid restarts); a
/// downbeat every [`TimeSignature::beats_per_bar`] beats from the signature's start.
///
/// Returns `Err(beats)` with the number of beats the grid would hold when that is over
/// [`MAX_GRID_BEATS`].
pub fn beat_grid(
    signatures: &[TimeSignature],
    tempo: &TempoMap,
    end_ticks: u64,
) -> Result<Vec<GridBeat>, u64> {
    let end = end_ticks as f64;
    let tpq = tempo.ticks_per_quarter();
    // Count first, so that a corrupt file cannot make us allocate without bound.
    let mut total: u64 = 0;
    let mut spans = Vec::with_capacity(signatures.len());
    for (i, sig) in signatures.iter().enumerate() {
        let start = sig.tick as f64;
        let stop = signatures
            .get(i + 1)
            .map_or(end, |next| (next.tick as f64).min(end));
        let beat_ticks = sig.beat_quarters() * tpq;
        let count = if stop > start && beat_ticks > 0.0 {
            ((stop - start) / beat_ticks).ceil()
        } else {
            0.0
        };
        if count > MAX_GRID_BEATS as f64 {
            return Err(count as u64);
        }
        total += count as u64;
        spans.push((start, stop, beat_ticks, count as u64));
    }
    if total > MAX_GRID_BEATS as u64 {
        return Err(total);
    }
    let mut beats = Vec::with_capacity(total as usize);
    let mut cursor = 0;
    for (i, (start, stop, beat_ticks, count)) in spans.into_iter().enumerate() {
        let per_bar = signatures[i].beats_per_bar().max(1);
        // `count` is a ceiling computed in floating point: check each beat against `stop` anyway.
        for k in 0..count + 1 {
            let ticks = start + k as f64 * beat_ticks;
            if ticks >= stop {
                break;
            }
            beats.push(GridBeat {
                ticks,
                time_s: tempo.seconds_at_from(&mut cursor, ticks),
                signature: i,
                beat_in_bar: (k % u64::from(per_bar)) as u32,
            });
        }
    }
    Ok(beats)
}
