//! The feeder of a recording played as the song: a thread that decodes the file (symphonia),
//! resamples it to the output rate (rubato) and keeps the ring of [`Backing`] filled ahead of the
//! player, refilling from wherever the player jumps. It ends when nobody else holds the ring.
//!
//! Touch this to change how far ahead it reads or how it finds a jump's frame. A jump reopens the
//! file and decodes up to the frame (symphonia's seeking is not exact for every format), which
//! for a jump into a long MP3 takes a fraction of a second; the player hears silence meanwhile.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use rubato::{FftFixedIn, Resampler};

use crate::audio::backing::{Backing, FeedRequest};
use crate::recording::{AudioReader, LoadRecordingError};

/// Input frames per resampler chunk.
const CHUNK_FRAMES: usize = 1024;
/// How long the feeder sleeps when the ring is full or the file has ended.
const IDLE: Duration = Duration::from_millis(3);

/// Opens the recording at `path` (`duration_s` long, as its analysis found) and starts its
/// feeder: the returned ring goes into [`crate::audio::sequence::Sequence::recording`].
pub fn spawn(path: &Path, duration_s: f64) -> Result<Arc<Backing>, LoadRecordingError> {
    AudioReader::open(path)?;
    let backing = Arc::new(Backing::new(path, duration_s));
    let ring = Arc::clone(&backing);
    std::thread::Builder::new()
        .name("pirouette-recording".into())
        .spawn(move || Feeder::new(ring).run())
        .map_err(|source| LoadRecordingError::Read {
            path: path.to_owned(),
            source,
        })?;
    Ok(backing)
}

/// The decoding side: where in the file it is, and the resampler to the output rate.
struct Feeder {
    ring: Arc<Backing>,
    served: Option<FeedRequest>,
    reader: Option<AudioReader>,
    /// File frames still to skip before frames go to the ring (to reach a jump's frame).
    skip_frames: u64,
    resampler: Option<FftFixedIn<f32>>,
    /// Output frames still to drop (the resampler's delay).
    delay_left: usize,
    /// Stereo frames decoded, per channel, waiting for the resampler.
    input: [Vec<f32>; 2],
    output: Vec<Vec<f32>>,
    /// Interleaved stereo frames ready for the ring.
    ready: Vec<f32>,
    ended: bool,
}

impl Feeder {
    fn new(ring: Arc<Backing>) -> Self {
        Self {
            ring,
            served: None,
            reader: None,
            skip_frames: 0,
            resampler: None,
            delay_left: 0,
            input: [Vec::new(), Vec::new()],
            output: Vec::new(),
            ready: Vec::new(),
            ended: false,
        }
    }

    fn run(mut self) {
        // The ring is also held by the sequences that play it; alone, the song is closed.
        while Arc::strong_count(&self.ring) > 1 {
            let request = self.ring.request();
            if request.rate_hz == 0 {
                std::thread::sleep(IDLE);
                continue;
            }
            if self.served != Some(request) {
                self.restart(request);
            }
            if !self.feed() {
                std::thread::sleep(IDLE);
            }
        }
    }

    /// Reopens the file for frames from `request.start_frame` at `request.rate_hz`.
    fn restart(&mut self, request: FeedRequest) {
        self.served = Some(request);
        self.ring.restart_at(request.start_frame, request.rate_hz);
        self.ready.clear();
        self.input.iter_mut().for_each(Vec::clear);
        self.ended = false;
        self.reader = AudioReader::open(self.ring.path()).ok();
        let Some(reader) = &self.reader else {
            self.ended = true;
            return;
        };
        let file_rate = reader.info().sample_rate_hz.max(1);
        self.skip_frames = (request.start_frame as f64 * f64::from(file_rate)
            / f64::from(request.rate_hz))
        .round() as u64;
        self.resampler = if file_rate == request.rate_hz {
            None
        } else {
            FftFixedIn::<f32>::new(
                file_rate as usize,
                request.rate_hz as usize,
                CHUNK_FRAMES,
                1,
                2,
            )
            .ok()
        };
        self.delay_left = self.resampler.as_ref().map_or(0, |r| r.output_delay());
        self.output = self
            .resampler
            .as_ref()
            .map_or_else(Vec::new, |r| r.output_buffer_allocate(true));
    }

    /// Moves frames towards the ring; whether it did any work.
    fn feed(&mut self) -> bool {
        if !self.ready.is_empty() {
            let room = self.ring.room();
            if room == 0 {
                return false;
            }
            let take = (self.ready.len() / 2).min(room);
            self.ring.push(&self.ready[..2 * take]);
            self.ready.drain(..2 * take);
            return true;
        }
        if self.ended {
            return false;
        }
        self.decode_some();
        true
    }

    /// Decodes one block, and resamples what is ready, into `ready`.
    fn decode_some(&mut self) {
        let Some(reader) = &mut self.reader else {
            self.ended = true;
            return;
        };
        match reader.next_block() {
            Ok(Some(block)) => {
                let skip = (self.skip_frames as usize).min(block.frames());
                self.skip_frames -= skip as u64;
                for [left, right] in block.stereo_frames(skip) {
                    self.input[0].push(left);
                    self.input[1].push(right);
                }
            }
            // The end (or a damage past which nothing plays): flush what is left.
            Ok(None) | Err(_) => {
                self.ended = true;
                if let Some(r) = &self.resampler {
                    let need = r.input_frames_next();
                    for channel in &mut self.input {
                        channel.resize(channel.len().max(need), 0.0);
                    }
                }
            }
        }
        self.resample();
    }

    fn resample(&mut self) {
        let Some(resampler) = &mut self.resampler else {
            for i in 0..self.input[0].len() {
                self.ready
                    .extend_from_slice(&[self.input[0][i], self.input[1][i]]);
            }
            self.input.iter_mut().for_each(Vec::clear);
            return;
        };
        while self.input[0].len() >= resampler.input_frames_next() {
            let need = resampler.input_frames_next();
            let chunk = [&self.input[0][..need], &self.input[1][..need]];
            let Ok((_, produced)) = resampler.process_into_buffer(&chunk, &mut self.output, None)
            else {
                self.ended = true;
                return;
            };
            for i in 0..produced {
                if self.delay_left > 0 {
                    self.delay_left -= 1;
                    continue;
                }
                self.ready
                    .extend_from_slice(&[self.output[0][i], self.output[1][i]]);
            }
            self.input.iter_mut().for_each(|c| {
                c.drain(..need);
            });
        }
    }
}

#[cfg(test)]
mod tests;
