//! Decoding: WAV, FLAC, OGG Vorbis and MP3 read with symphonia, one packet at a time, as
//! interleaved `f32` samples at the file's own rate.
//!
//! Touch this to accept another container or codec (a symphonia feature in `Cargo.toml` and the
//! list in [`LoadRecordingError::Unsupported`]'s message), or when a real-world file decodes
//! wrongly. Nothing here holds more than one packet of audio: the caller streams the blocks on
//! (see `resample.rs`). A file cut short is read up to where it stops, with a warning; one that
//! stops before its first packet, or whose packets keep failing to decode, is an error.

use std::fs::File;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use symphonia::core::audio::SampleBuffer;
use symphonia::core::codecs::{CODEC_TYPE_NULL, Decoder, DecoderOptions};
use symphonia::core::errors::Error as SymphoniaError;
use symphonia::core::formats::{FormatOptions, FormatReader};
use symphonia::core::io::MediaSourceStream;
use symphonia::core::meta::MetadataOptions;
use symphonia::core::probe::Hint;

use super::LoadRecordingError;

/// A run of this many packets in a row that fail to decode ends the read as damaged.
const MAX_BAD_PACKETS_IN_A_ROW: usize = 64;

/// What a file holds, as its header says.
#[derive(Clone, Debug, PartialEq)]
pub struct AudioInfo {
    /// Samples per second per channel.
    pub sample_rate_hz: u32,
    /// Interleaved channels in every block.
    pub channels: usize,
    /// Frames (samples per channel) the header promises, where it says.
    pub frames: Option<u64>,
    /// The codec, for messages (`pcm`, `flac`, `vorbis`, `mp3`).
    pub codec: String,
}

/// One decoded packet: interleaved samples at the file's rate.
#[derive(Clone, Copy, Debug)]
pub struct AudioBlock<'a> {
    /// `channels` samples a frame.
    pub samples: &'a [f32],
    /// Interleaved channels.
    pub channels: usize,
}

impl AudioBlock<'_> {
    /// Frames in the block.
    pub fn frames(&self) -> usize {
        self.samples.len() / self.channels.max(1)
    }

    /// The block's frames as stereo, from frame `first` on: mono on both sides, of more than two
    /// channels the first two.
    pub fn stereo_frames(&self, first: usize) -> impl Iterator<Item = [f32; 2]> + '_ {
        let channels = self.channels.max(1);
        self.samples
            .chunks_exact(channels)
            .skip(first)
            .map(move |frame| [frame[0], if channels > 1 { frame[1] } else { frame[0] }])
    }
}

/// An open audio file, decoded a packet at a time by [`AudioReader::next_block`].
pub struct AudioReader {
    path: PathBuf,
    format: Box<dyn FormatReader>,
    decoder: Box<dyn Decoder>,
    track_id: u32,
    info: AudioInfo,
    buffer: Option<SampleBuffer<f32>>,
    frames_read: u64,
    warnings: Vec<String>,
    finished: bool,
}

impl std::fmt::Debug for AudioReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AudioReader")
            .field("path", &self.path)
            .field("info", &self.info)
            .field("frames_read", &self.frames_read)
            .finish_non_exhaustive()
    }
}

fn unsupported(path: &Path, reason: impl Into<String>) -> LoadRecordingError {
    LoadRecordingError::Unsupported {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

fn damaged(path: &Path, reason: impl Into<String>) -> LoadRecordingError {
    LoadRecordingError::Damaged {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

/// The error for a symphonia failure while probing or setting up, before any audio was read.
fn setup_error(path: &Path, error: SymphoniaError) -> LoadRecordingError {
    match error {
        SymphoniaError::IoError(e) if e.kind() == ErrorKind::UnexpectedEof => {
            damaged(path, "the file ends inside its header (truncated?)")
        }
        SymphoniaError::IoError(source) => LoadRecordingError::Read {
            path: path.to_owned(),
            source,
        },
        SymphoniaError::Unsupported(what) => unsupported(path, what),
        SymphoniaError::DecodeError(what) => damaged(path, what),
        other => damaged(path, other.to_string()),
    }
}

/// A codec's short name for messages.
fn codec_name(codec: symphonia::core::codecs::CodecType) -> String {
    symphonia::default::get_codecs()
        .get_codec(codec)
        .map_or_else(|| format!("{codec}"), |d| d.short_name.to_owned())
}

impl AudioReader {
    /// Opens `path`, recognises its container (by content, with the extension as a hint) and
    /// sets up the decoder of its first audio track.
    pub fn open(path: &Path) -> Result<AudioReader, LoadRecordingError> {
        let file = File::open(path).map_err(|source| LoadRecordingError::Read {
            path: path.to_owned(),
            source,
        })?;
        if file.metadata().map(|m| m.is_dir()).unwrap_or(false) {
            return Err(LoadRecordingError::Read {
                path: path.to_owned(),
                source: std::io::Error::new(ErrorKind::InvalidInput, "is a directory"),
            });
        }
        let stream = MediaSourceStream::new(Box::new(file), Default::default());
        let mut hint = Hint::new();
        if let Some(ext) = path.extension().and_then(|e| e.to_str()) {
            hint.with_extension(ext);
        }
        let options = FormatOptions {
            enable_gapless: true,
            ..Default::default()
        };
        let probed = symphonia::default::get_probe()
            .format(&hint, stream, &options, &MetadataOptions::default())
            .map_err(|e| match e {
                SymphoniaError::Unsupported(_) => {
                    unsupported(path, "not a recognised audio container")
                }
                other => setup_error(path, other),
            })?;
        let format = probed.format;
        let track = format
            .tracks()
            .iter()
            .find(|t| t.codec_params.codec != CODEC_TYPE_NULL)
            .ok_or_else(|| unsupported(path, "no audio track"))?;
        let params = track.codec_params.clone();
        let codec = codec_name(params.codec);
        let decoder = symphonia::default::get_codecs()
            .make(&params, &DecoderOptions::default())
            .map_err(|e| match e {
                SymphoniaError::Unsupported(_) => unsupported(path, format!("codec {codec}")),
                other => setup_error(path, other),
            })?;
        let sample_rate_hz = params
            .sample_rate
            .filter(|&r| r > 0)
            .ok_or_else(|| damaged(path, "the header gives no sample rate"))?;
        let channels = params.channels.map_or(0, |c| c.count());
        Ok(AudioReader {
            path: path.to_owned(),
            track_id: track.id,
            format,
            decoder,
            info: AudioInfo {
                sample_rate_hz,
                channels,
                frames: params.n_frames,
                codec,
            },
            buffer: None,
            frames_read: 0,
            warnings: Vec::new(),
            finished: false,
        })
    }

    /// What the header says (the channel count is corrected by the first decoded block).
    pub fn info(&self) -> &AudioInfo {
        &self.info
    }

    /// The file this reads.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Frames decoded so far.
    pub fn frames_read(&self) -> u64 {
        self.frames_read
    }

    /// What was read leniently (a file cut short, packets skipped), one sentence each.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The next decoded block, or `None` at the end.
    pub fn next_block(&mut self) -> Result<Option<AudioBlock<'_>>, LoadRecordingError> {
        let mut bad_in_a_row = 0;
        let mut skipped = 0usize;
        while !self.finished {
            let packet = match self.format.next_packet() {
                Ok(packet) => packet,
                Err(SymphoniaError::IoError(e)) if e.kind() == ErrorKind::UnexpectedEof => {
                    self.finish_stream();
                    break;
                }
                Err(SymphoniaError::ResetRequired) => {
                    self.finish_stream();
                    break;
                }
                Err(SymphoniaError::IoError(source)) => {
                    return Err(LoadRecordingError::Read {
                        path: self.path.clone(),
                        source,
                    });
                }
                Err(SymphoniaError::DecodeError(what)) if self.frames_read > 0 => {
                    self.warnings.push(format!(
                        "the container is damaged after {:.2} s ({what}); analysed what comes before",
                        self.seconds_read()
                    ));
                    self.finished = true;
                    break;
                }
                Err(other) => return Err(setup_error(&self.path, other)),
            };
            if packet.track_id() != self.track_id {
                continue;
            }
            match self.decoder.decode(&packet) {
                Ok(decoded) => {
                    let frames = decoded.frames();
                    if frames == 0 {
                        continue;
                    }
                    let spec = *decoded.spec();
                    if skipped > 0 {
                        let at_s = self.frames_read as f64 / f64::from(self.info.sample_rate_hz);
                        self.warnings.push(format!(
                            "{skipped} damaged packet(s) skipped at {at_s:.2} s"
                        ));
                    }
                    if spec.rate != self.info.sample_rate_hz && spec.rate > 0 {
                        self.warnings.push(format!(
                            "the sample rate changes from {} Hz to {} Hz inside the file; read at the first",
                            self.info.sample_rate_hz, spec.rate
                        ));
                    }
                    let needed = decoded.capacity() as u64;
                    let fits = self
                        .buffer
                        .as_ref()
                        .is_some_and(|b| b.capacity() >= needed as usize * spec.channels.count());
                    if !fits {
                        self.buffer = None;
                    }
                    let buffer = self
                        .buffer
                        .get_or_insert_with(|| SampleBuffer::new(needed, spec));
                    buffer.copy_interleaved_ref(decoded);
                    let channels = spec.channels.count();
                    self.info.channels = channels;
                    self.frames_read += frames as u64;
                    return Ok(Some(AudioBlock {
                        samples: &buffer.samples()[..frames * channels],
                        channels,
                    }));
                }
                Err(SymphoniaError::DecodeError(_)) => {
                    bad_in_a_row += 1;
                    skipped += 1;
                    if bad_in_a_row >= MAX_BAD_PACKETS_IN_A_ROW {
                        return Err(damaged(
                            &self.path,
                            format!(
                                "{bad_in_a_row} packets in a row fail to decode after {:.2} s",
                                self.seconds_read()
                            ),
                        ));
                    }
                }
                Err(SymphoniaError::IoError(e)) if e.kind() == ErrorKind::UnexpectedEof => {
                    self.finish_stream();
                    break;
                }
                Err(other) => return Err(setup_error(&self.path, other)),
            }
        }
        if self.frames_read == 0 {
            return Err(LoadRecordingError::Empty {
                path: self.path.clone(),
            });
        }
        Ok(None)
    }

    fn seconds_read(&self) -> f64 {
        self.frames_read as f64 / f64::from(self.info.sample_rate_hz)
    }

    /// Marks the end of the stream and warns when it came before what the header promised.
    fn finish_stream(&mut self) {
        self.finished = true;
        if let Some(promised) = self.info.frames {
            // Codecs with frames of a fixed size (MP3, Vorbis) may stop up to a frame short.
            let slack = u64::from(self.info.sample_rate_hz) / 20;
            if self.frames_read > 0 && self.frames_read + slack < promised {
                let rate = f64::from(self.info.sample_rate_hz);
                self.warnings.push(format!(
                    "truncated: the file ends after {:.2} s of the {:.2} s its header promises; analysed what is there",
                    self.frames_read as f64 / rate,
                    promised as f64 / rate
                ));
            }
        }
    }
}

/// Decodes the whole of `path` into memory: interleaved samples at the file's rate, with its
/// info and warnings. For tests and small files; the analysis streams instead.
pub fn decode_all(path: &Path) -> Result<(AudioInfo, Vec<f32>, Vec<String>), LoadRecordingError> {
    let mut reader = AudioReader::open(path)?;
    let mut samples = Vec::new();
    while let Some(block) = reader.next_block()? {
        samples.extend_from_slice(block.samples);
    }
    Ok((reader.info.clone(), samples, reader.warnings))
}
