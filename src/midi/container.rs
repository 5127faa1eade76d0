//! The container of a MIDI file: a RIFF `.rmi` unwrapped to the Standard MIDI File inside, the
//! `MThd` header read, and the `MTrk` chunks found, each as the bytes the file really holds.
//!
//! Touch this when a real-world file's chunks read wrongly. It walks the chunks itself rather
//! than through midly so that a chunk whose length lies, an unknown chunk or a missing track can
//! be reported as a warning and the rest still read; the events inside the tracks are
//! [`super::track`]'s.

use std::path::Path;

use super::error::LoadScoreError;
use super::tempo::Division;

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

/// What the `MThd` chunk says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Header {
    /// The file's layout.
    pub format: Format,
    /// How it divides time.
    pub division: Division,
    /// How many tracks it declares (the file may hold another number).
    pub declared_tracks: u16,
    /// Length of the header chunk's data, bytes (6 in every file seen, more allowed).
    pub len: usize,
}

/// One `MTrk` chunk's bytes; `declared_len` is set where the chunk claims more than the file holds.
pub(super) struct TrackChunk<'a> {
    /// The bytes the file holds for it.
    pub data: &'a [u8],
    /// The length it declares, where that is more than `data` holds.
    pub declared_len: Option<usize>,
}

/// A MIDI file's header and its track chunks, in file order.
pub(super) struct Container<'a> {
    /// The header.
    pub header: Header,
    /// The `MTrk` chunks, in file order.
    pub tracks: Vec<TrackChunk<'a>>,
}

/// Reads the container of `bytes` (`path` only names it in errors): unwraps RIFF, reads the
/// header and finds the track chunks, adding to `warnings` what it read leniently (bytes left
/// over, unknown chunks, a track count that differs from the header's, chunks cut short).
pub(super) fn read_container<'a>(
    bytes: &'a [u8],
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Container<'a>, LoadScoreError> {
    let smf = unwrap_riff(bytes, path, warnings)?;
    let header = read_header(smf, path)?;
    let declared_tracks = header.declared_tracks;

    let chunks = track_chunks(smf, header.len.saturating_add(8), warnings);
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
    Ok(Container {
        header,
        tracks: chunks,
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

/// The header, from the `MThd` chunk.
fn read_header(smf: &[u8], path: &Path) -> Result<Header, LoadScoreError> {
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
    Ok(Header {
        format,
        division,
        declared_tracks,
        len: header_len,
    })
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

fn be_u32(b: &[u8]) -> u32 {
    u32::from_be_bytes([b[0], b[1], b[2], b[3]])
}

fn le_u32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}
