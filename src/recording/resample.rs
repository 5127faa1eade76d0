//! The analysis stream: decoded blocks of any channel count and rate, mixed to mono and resampled
//! (rubato) to [`ANALYSIS_RATE_HZ`], handed on a chunk at a time.
//!
//! Touch this to change the analysis rate or the resampler. The resampler's own delay is taken
//! off the start and its tail flushed at the end, so sample `i` of the output is at
//! `i / ANALYSIS_RATE_HZ` seconds of the recording, and the output has the recording's length.

use rubato::{FftFixedIn, Resampler};

/// The rate the analysis runs at: 24 kHz keeps everything up to 12 kHz (hi-hats included) and
/// gives 100 frames a second with a hop of 240 samples.
pub const ANALYSIS_RATE_HZ: u32 = 24_000;

/// Input frames per resampler chunk (rubato rounds it to its own block).
const CHUNK_FRAMES: usize = 1024;

/// Mono, resampled audio handed to a sink as it comes.
pub struct MonoStream {
    resampler: Option<FftFixedIn<f32>>,
    source_rate_hz: u32,
    /// Mono samples not yet resampled.
    pending: Vec<f32>,
    input: Vec<Vec<f32>>,
    output: Vec<Vec<f32>>,
    /// Output samples still to drop (the resampler's delay).
    delay_left: usize,
    frames_in: u64,
    frames_out: u64,
}

impl std::fmt::Debug for MonoStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MonoStream")
            .field("source_rate_hz", &self.source_rate_hz)
            .field("frames_in", &self.frames_in)
            .field("frames_out", &self.frames_out)
            .finish_non_exhaustive()
    }
}

impl MonoStream {
    /// A stream from `source_rate_hz` to [`ANALYSIS_RATE_HZ`]; `None` when rubato cannot make a
    /// resampler for that ratio (rates of zero).
    pub fn new(source_rate_hz: u32) -> Option<MonoStream> {
        let resampler = if source_rate_hz == ANALYSIS_RATE_HZ {
            None
        } else {
            Some(
                FftFixedIn::<f32>::new(
                    source_rate_hz as usize,
                    ANALYSIS_RATE_HZ as usize,
                    CHUNK_FRAMES,
                    1,
                    1,
                )
                .ok()?,
            )
        };
        let (input, output, delay_left) = match &resampler {
            Some(r) => (
                vec![Vec::with_capacity(r.input_frames_max())],
                r.output_buffer_allocate(true),
                r.output_delay(),
            ),
            None => (vec![Vec::new()], vec![Vec::new()], 0),
        };
        Some(MonoStream {
            resampler,
            source_rate_hz,
            pending: Vec::with_capacity(2 * CHUNK_FRAMES),
            input,
            output,
            delay_left,
            frames_in: 0,
            frames_out: 0,
        })
    }

    /// Mixes `interleaved` (of `channels` channels) to mono and hands what is ready to `sink`.
    pub fn push(&mut self, interleaved: &[f32], channels: usize, sink: &mut impl FnMut(&[f32])) {
        let channels = channels.max(1);
        let scale = 1.0 / channels as f32;
        let frames = interleaved.len() / channels;
        self.frames_in += frames as u64;
        if channels == 1 {
            self.pending.extend_from_slice(&interleaved[..frames]);
        } else {
            self.pending.extend(
                interleaved
                    .chunks_exact(channels)
                    .map(|frame| frame.iter().sum::<f32>() * scale),
            );
        }
        self.drain(false, sink);
    }

    /// Flushes what is left: the last partial chunk and the resampler's tail.
    pub fn finish(&mut self, sink: &mut impl FnMut(&[f32])) {
        self.drain(true, sink);
    }

    fn drain(&mut self, last: bool, sink: &mut impl FnMut(&[f32])) {
        let Some(resampler) = &mut self.resampler else {
            self.frames_out += self.pending.len() as u64;
            sink(&self.pending);
            self.pending.clear();
            return;
        };
        // Output samples the recording's length comes to at the analysis rate.
        let due = (self.frames_in as f64 * f64::from(ANALYSIS_RATE_HZ)
            / f64::from(self.source_rate_hz))
        .round() as u64;
        let mut start = 0;
        loop {
            let need = resampler.input_frames_next();
            let available = self.pending.len() - start;
            if available < need && !(last && self.frames_out < due) {
                break;
            }
            let take = available.min(need);
            self.input[0].clear();
            self.input[0].extend_from_slice(&self.pending[start..start + take]);
            self.input[0].resize(need, 0.0);
            start += take;
            let Ok((_, written)) =
                resampler.process_into_buffer(&self.input, &mut self.output, None)
            else {
                break;
            };
            let mut out = &self.output[0][..written];
            let skip = self.delay_left.min(out.len());
            self.delay_left -= skip;
            out = &out[skip..];
            if last {
                let room = due.saturating_sub(self.frames_out) as usize;
                out = &out[..out.len().min(room)];
            }
            self.frames_out += out.len() as u64;
            if !out.is_empty() {
                sink(out);
            }
            if last && take == 0 && self.frames_out >= due {
                break;
            }
        }
        self.pending.drain(..start);
    }
}
