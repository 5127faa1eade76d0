//! The song as sound, for `pirouette export … -o SONG.wav` and the sound track of a video: the
//! playback synth renders a stretch of the song, and it is written as a 16-bit stereo WAV at one
//! loudness, so every song (and every preview of one) plays equally loud.
//!
//! **The target:** [`TARGET_LUFS`] (−16 LUFS) integrated loudness, EBU R128 / ITU-R BS.1770
//! (K-weighted, gated), with the true peak at most [`CEILING_DBTP`] (−1 dBTP, 4× oversampled):
//! one gain for the whole stretch, the smaller of the two that meet them, so a song with loud
//! peaks ends up quieter than −16 LUFS rather than compressed or clipped. A silent stretch is
//! written as it is. Loudness is measured with the `ebur128` crate.
//!
//! Touch this to change the target or the sound's format. Two passes: the first renders and
//! measures, keeping the samples while they fit in [`HELD_SAMPLES_BYTES`]; the second writes
//! them with the gain, or, for a longer song, renders them again with a fresh synth (the synth is
//! deterministic, so the two renderings are the same). Memory stays bounded at any length. A
//! recording's own sound ([`write_recording_wav`]) is written the same way, decoded twice.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::audio::clock::seconds_to_frames;
use crate::audio::player::Player;
use crate::audio::sequence::Sequence;
use crate::audio::synth::{self, Synth, SynthError};
use crate::recording::AudioReader;

/// Integrated loudness every written song is brought to, LUFS.
pub const TARGET_LUFS: f64 = -16.0;

/// Highest true peak a written song may have, dBTP.
pub const CEILING_DBTP: f64 = -1.0;

/// Most bytes of rendered samples kept between the two passes; a longer stretch is rendered
/// twice instead (about six minutes of 44.1 kHz stereo).
pub const HELD_SAMPLES_BYTES: usize = 128 << 20;

/// Frames rendered at a time.
const CHUNK_FRAMES: usize = 4096;

/// Makes the playback synth as often as asked, reading a SoundFont once.
#[derive(Clone)]
pub struct SynthSource {
    font: Option<(Arc<rustysynth::SoundFont>, PathBuf)>,
    rate_hz: u32,
}

impl SynthSource {
    /// The SoundFont [`synth::find_soundfont`] finds (or `explicit`), else the built-in synth,
    /// as [`Synth::best`] chooses; the second value says which, for the user.
    pub fn best(explicit: Option<&Path>, rate_hz: u32) -> (Self, String) {
        if let Some(path) = synth::find_soundfont(explicit) {
            let loaded = synth::load_soundfont(&path).and_then(|font| {
                Synth::with_soundfont(&font, rate_hz, &path)?;
                Ok(font)
            });
            match loaded {
                Ok(font) => {
                    let which = format!("SoundFont {}", path.display());
                    let font = Some((font, path));
                    return (Self { font, rate_hz }, which);
                }
                Err(e) if explicit.is_some() => {
                    let which = format!("{e}; using the built-in synth");
                    return (Self::builtin(rate_hz), which);
                }
                Err(_) => {}
            }
        }
        (
            Self::builtin(rate_hz),
            "built-in synth (no SoundFont found)".into(),
        )
    }

    /// The built-in synth.
    pub fn builtin(rate_hz: u32) -> Self {
        Self {
            font: None,
            rate_hz,
        }
    }

    /// Sample rate, Hz.
    pub fn rate_hz(&self) -> u32 {
        self.rate_hz
    }

    /// A fresh synth, as the first one was.
    pub fn make(&self) -> Result<Synth, SynthError> {
        match &self.font {
            Some((font, path)) => Synth::with_soundfont(font, self.rate_hz, path),
            None => Ok(Synth::builtin(self.rate_hz)),
        }
    }
}

/// Loudness of a stretch of sound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loudness {
    /// Integrated loudness, LUFS (−∞ for silence).
    pub integrated_lufs: f64,
    /// Highest true peak over both channels, dBTP (−∞ for silence).
    pub true_peak_dbtp: f64,
}

/// What [`write_wav`] wrote.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WavReport {
    /// Frames (samples per channel) written.
    pub frames: u64,
    /// The sound as the synth rendered it.
    pub rendered: Loudness,
    /// The gain applied, dB.
    pub gain_db: f64,
}

impl WavReport {
    /// The loudness written: the rendered loudness moved by the gain.
    pub fn written(&self) -> Loudness {
        Loudness {
            integrated_lufs: self.rendered.integrated_lufs + self.gain_db,
            true_peak_dbtp: self.rendered.true_peak_dbtp + self.gain_db,
        }
    }
}

/// The gain that brings `loudness` to [`TARGET_LUFS`] without its true peak passing
/// [`CEILING_DBTP`], dB; 0 for silence.
pub fn normalising_gain_db(loudness: Loudness) -> f64 {
    let to_ceiling = CEILING_DBTP - loudness.true_peak_dbtp;
    if !to_ceiling.is_finite() {
        return 0.0;
    }
    if loudness.integrated_lufs.is_finite() && loudness.integrated_lufs > -70.0 {
        (TARGET_LUFS - loudness.integrated_lufs).min(to_ceiling)
    } else {
        to_ceiling.min(0.0)
    }
}

/// Renders `sequence` from `start_s` to `end_s` through synths from `synths` and writes it to
/// `path` as a 16-bit stereo WAV normalised as the module says, atomically. The song is entered
/// at `start_s` as a seek enters it (programs and controllers set before it restored; notes
/// struck before it not heard).
pub fn write_wav(
    path: &Path,
    synths: &SynthSource,
    sequence: &Arc<Sequence>,
    start_s: f64,
    end_s: f64,
) -> std::io::Result<WavReport> {
    write_wav_holding(path, synths, sequence, start_s, end_s, HELD_SAMPLES_BYTES)
}

/// [`write_wav`], keeping at most `held_bytes` of samples between the passes.
pub fn write_wav_holding(
    path: &Path,
    synths: &SynthSource,
    sequence: &Arc<Sequence>,
    start_s: f64,
    end_s: f64,
    held_bytes: usize,
) -> std::io::Result<WavReport> {
    let rate_hz = synths.rate_hz();
    let first = seconds_to_frames(start_s, rate_hz);
    let frames = seconds_to_frames(end_s, rate_hz).saturating_sub(first);
    let synth_error = |e: SynthError| std::io::Error::other(e.to_string());
    write_normalised(path, rate_hz, frames, held_bytes, || {
        let mut player = start(
            synths.make().map_err(synth_error)?,
            sequence,
            start_s,
            rate_hz,
        );
        Ok(move |chunk: &mut [f32]| {
            player.render_interleaved(chunk, 2);
            Ok(())
        })
    })
}

/// Writes the recording at `recording` from `start_s` to `end_s` (silence past its end) to
/// `path` as a 16-bit stereo WAV at the recording's own rate, normalised as the module says,
/// atomically: the sound of a video made to a recording. Mono is written to both channels;
/// of more than two channels the first two are kept.
pub fn write_recording_wav(
    path: &Path,
    recording: &Path,
    start_s: f64,
    end_s: f64,
) -> std::io::Result<WavReport> {
    let open = || AudioReader::open(recording).map_err(|e| std::io::Error::other(e.to_string()));
    let rate_hz = open()?.info().sample_rate_hz;
    let first = seconds_to_frames(start_s, rate_hz);
    let frames = seconds_to_frames(end_s, rate_hz).saturating_sub(first);
    write_normalised(path, rate_hz, frames, HELD_SAMPLES_BYTES, || {
        let mut stream = RecordingStream {
            reader: open()?,
            skip_frames: first,
            pending: Vec::new(),
            taken: 0,
        };
        Ok(move |chunk: &mut [f32]| stream.fill(chunk))
    })
}

/// A recording's frames as stereo, from a given frame on.
struct RecordingStream {
    reader: AudioReader,
    skip_frames: u64,
    /// Stereo samples decoded and not yet handed on.
    pending: Vec<f32>,
    /// How many of `pending` were handed on.
    taken: usize,
}

impl RecordingStream {
    /// Fills `chunk` (stereo) with the next frames, silence past the end.
    fn fill(&mut self, chunk: &mut [f32]) -> std::io::Result<()> {
        let mut done = 0;
        while done < chunk.len() {
            if self.taken == self.pending.len() {
                self.pending.clear();
                self.taken = 0;
                let block = self
                    .reader
                    .next_block()
                    .map_err(|e| std::io::Error::other(e.to_string()))?;
                let Some(block) = block else {
                    chunk[done..].fill(0.0);
                    return Ok(());
                };
                let skip = (self.skip_frames as usize).min(block.frames());
                self.skip_frames -= skip as u64;
                for frame in block.stereo_frames(skip) {
                    self.pending.extend_from_slice(&frame);
                }
                continue;
            }
            let n = (chunk.len() - done).min(self.pending.len() - self.taken);
            chunk[done..done + n].copy_from_slice(&self.pending[self.taken..self.taken + n]);
            done += n;
            self.taken += n;
        }
        Ok(())
    }
}

/// Measures `frames` stereo frames from a stream `open` makes (a closure filling a chunk), then
/// writes them with the normalising gain: held in memory when they fit in `held_bytes`, else
/// read again from a second stream (which must give the same samples).
fn write_normalised<F>(
    path: &Path,
    rate_hz: u32,
    frames: u64,
    held_bytes: usize,
    mut open: impl FnMut() -> std::io::Result<F>,
) -> std::io::Result<WavReport>
where
    F: FnMut(&mut [f32]) -> std::io::Result<()>,
{
    let samples = frames as usize * 2;
    let hold = samples * std::mem::size_of::<f32>() <= held_bytes;

    let mut meter = ebur128::EbuR128::new(2, rate_hz, ebur128::Mode::I | ebur128::Mode::TRUE_PEAK)
        .map_err(std::io::Error::other)?;
    let mut held = Vec::with_capacity(if hold { samples } else { 0 });
    let mut chunk = vec![0.0f32; 2 * CHUNK_FRAMES];
    render(open()?, frames, &mut chunk, |block| {
        meter.add_frames_f32(block).map_err(std::io::Error::other)?;
        if hold {
            held.extend_from_slice(block);
        }
        Ok(())
    })?;
    let peak = (0..2)
        .map(|c| meter.true_peak(c).unwrap_or(0.0))
        .fold(0.0f64, f64::max);
    let rendered = Loudness {
        integrated_lufs: meter.loudness_global().unwrap_or(f64::NEG_INFINITY),
        true_peak_dbtp: 20.0 * peak.log10(),
    };
    let gain_db = normalising_gain_db(rendered);
    let gain = 10f64.powf(gain_db / 20.0) as f32;

    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: rate_hz,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut file = crate::fsutil::AtomicFile::create(path)?;
    {
        let mut wav = hound::WavWriter::new(&mut file, spec).map_err(std::io::Error::other)?;
        let mut write = |block: &[f32]| {
            let mut out = wav.get_i16_writer(block.len() as u32);
            for s in block {
                out.write_sample(((s * gain).clamp(-1.0, 1.0) * 32767.0).round() as i16);
            }
            out.flush().map_err(std::io::Error::other)
        };
        if hold {
            for block in held.chunks(2 * CHUNK_FRAMES) {
                write(block)?;
            }
        } else {
            render(open()?, frames, &mut chunk, write)?;
        }
        wav.finalize().map_err(std::io::Error::other)?;
    }
    file.commit()?;
    Ok(WavReport {
        frames,
        rendered,
        gain_db,
    })
}

/// A player of `sequence` at `start_s`, playing.
fn start(synth: Synth, sequence: &Arc<Sequence>, start_s: f64, rate_hz: u32) -> Player {
    let mut player = Player::new(synth, Arc::clone(sequence), rate_hz);
    if start_s > 0.0 {
        player.seek(start_s, 0);
    }
    player.set_playing(true);
    player
}

/// Takes `frames` stereo frames from `stream` through `chunk`, handing each block to `take`.
fn render(
    mut stream: impl FnMut(&mut [f32]) -> std::io::Result<()>,
    frames: u64,
    chunk: &mut [f32],
    mut take: impl FnMut(&[f32]) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut done = 0u64;
    while done < frames {
        let n = ((frames - done) as usize).min(chunk.len() / 2);
        stream(&mut chunk[..2 * n])?;
        take(&chunk[..2 * n])?;
        done += n as u64;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
