//! The song player: a [`Sequence`] fed to a [`Synth`] at exact sample positions, with play,
//! pause, seek, a sample-exact loop and live notes. The audio callback and the offline WAV
//! renderer drive the same struct, so what plays live is what renders offline. Touch this to
//! change transport behaviour on the audio side. Nothing here allocates after construction.

use std::sync::Arc;

use super::clock::{PlaybackClock, seconds_to_frames};
use super::sequence::Sequence;
use super::synth::Synth;

/// Frames rendered per synth call (rustysynth's block is 64; events land on block boundaries of
/// at most this size, 1.3 ms at 48 kHz).
pub const RENDER_BLOCK_FRAMES: usize = 64;

/// Plays a sequence through a synth.
#[derive(Debug)]
pub struct Player {
    synth: Synth,
    sequence: Arc<Sequence>,
    rate_hz: u32,
    /// Song position of the next frame rendered.
    frame: u64,
    cursor: usize,
    playing: bool,
    epoch: u64,
    /// Loop end frame: the song goes no further (it wraps, or holds until armed).
    loop_end: Option<u64>,
    /// The next wrap, `(start_s, epoch)`: used once.
    wrap: Option<(f64, u64)>,
    /// Song frame of the first frame of the last render (before any wrap in it).
    rendered_from: u64,
    volume: f32,
    left: Vec<f32>,
    right: Vec<f32>,
}

impl Player {
    /// A paused player of `sequence` at its start.
    pub fn new(synth: Synth, sequence: Arc<Sequence>, rate_hz: u32) -> Self {
        Self {
            synth,
            sequence,
            rate_hz: rate_hz.max(1),
            frame: 0,
            cursor: 0,
            playing: false,
            epoch: 0,
            loop_end: None,
            wrap: None,
            rendered_from: 0,
            volume: 1.0,
            left: vec![0.0; RENDER_BLOCK_FRAMES],
            right: vec![0.0; RENDER_BLOCK_FRAMES],
        }
    }

    /// Frames a second.
    pub fn rate_hz(&self) -> u32 {
        self.rate_hz
    }

    /// The song.
    pub fn sequence(&self) -> &Arc<Sequence> {
        &self.sequence
    }

    /// Song position of the next frame, seconds.
    pub fn position_s(&self) -> f64 {
        self.frame as f64 / f64::from(self.rate_hz)
    }

    /// Song position of the next frame, frames.
    pub fn position_frames(&self) -> u64 {
        self.frame
    }

    /// Song frame of the first frame the last [`Player::render_interleaved`] rendered (the
    /// position before it, unless a wrap came first).
    pub fn rendered_from_frames(&self) -> u64 {
        self.rendered_from
    }

    /// The seek count this position belongs to.
    pub fn epoch(&self) -> u64 {
        self.epoch
    }

    /// Whether the song is playing.
    pub fn is_playing(&self) -> bool {
        self.playing
    }

    /// Starts or pauses the song (notes sounding when paused stop at once, as a transport's do).
    pub fn set_playing(&mut self, playing: bool) {
        if self.playing && !playing {
            self.synth.all_off(true);
            // Keep program and controllers as the song set them.
            self.chase();
        }
        self.playing = playing;
    }

    /// Output gain, 0–2.
    pub fn set_volume(&mut self, volume: f32) {
        self.volume = if volume.is_finite() {
            volume.clamp(0.0, 2.0)
        } else {
            1.0
        };
    }

    /// Jumps to `time_s` as seek number `epoch`: sounding notes stop, the channel state the song
    /// set before `time_s` (programs, controllers, bends) is restored, and notes starting at or
    /// after it will play.
    pub fn seek(&mut self, time_s: f64, epoch: u64) {
        self.jump(time_s, epoch, true);
    }

    /// Goes to `time_s` as epoch `epoch`: sounding notes stop (`immediate`: at once, else with
    /// their release) and the channel state the song set before `time_s` is restored.
    fn jump(&mut self, time_s: f64, epoch: u64, immediate: bool) {
        self.frame = seconds_to_frames(time_s, self.rate_hz);
        self.cursor = self.sequence.index_at(self.position_s());
        self.epoch = epoch;
        self.synth.all_off(immediate);
        self.chase();
    }

    /// Sets the loop end (`None`: no loop). Playing reaches it and goes no further: it wraps
    /// there, sample-exactly, if a wrap is armed ([`Player::arm_wrap`]), and otherwise holds
    /// (sounding notes ring, the position stays) until one is. The armed wrap is kept.
    pub fn set_loop_end(&mut self, end_s: Option<f64>) {
        self.loop_end = end_s.map(|t| seconds_to_frames(t, self.rate_hz));
    }

    /// Arms the next wrap at the loop end: to `start_s` as seek number `epoch` (once; the engine
    /// arms each pass when it has the dance ready for it), or disarms (`None`).
    pub fn arm_wrap(&mut self, wrap: Option<(f64, u64)>) {
        self.wrap = wrap;
    }

    fn chase(&mut self) {
        let synth = &mut self.synth;
        self.sequence
            .chase(self.cursor, |m| synth.message(m.status, m.data1, m.data2));
    }

    /// A live message (a key played on a MIDI keyboard), heard at once.
    pub fn live_message(&mut self, status: u8, data1: u8, data2: u8) {
        if (0x80..0xF0).contains(&status) {
            self.synth.message(status, data1, data2);
        }
    }

    /// Renders `out.len() / channels` frames, interleaved, advancing the song while playing.
    pub fn render_interleaved(&mut self, out: &mut [f32], channels: usize) {
        let channels = channels.max(1);
        let frames = out.len() / channels;
        self.rendered_from = self.frame;
        let mut done = 0;
        while done < frames {
            let mut n = (frames - done).min(RENDER_BLOCK_FRAMES);
            let mut advance = self.playing;
            if self.playing
                && let Some(end) = self.loop_end
            {
                if self.frame >= end {
                    match self.wrap.take() {
                        // Notes sounding at the loop end are released: their tails ring into
                        // the loop's start, as a sequencer's loop sounds.
                        Some((start_s, epoch)) => self.jump(start_s, epoch, false),
                        None => advance = false,
                    }
                }
                if advance && self.frame < end {
                    n = n.min((end - self.frame) as usize);
                }
            }
            self.render_block(n, advance);
            for i in 0..n {
                let frame = &mut out[(done + i) * channels..(done + i + 1) * channels];
                match channels {
                    1 => frame[0] = 0.5 * (self.left[i] + self.right[i]),
                    _ => {
                        frame[0] = self.left[i];
                        frame[1] = self.right[i];
                        for s in &mut frame[2..] {
                            *s = 0.0;
                        }
                    }
                }
            }
            done += n;
        }
    }

    /// Renders `n ≤ RENDER_BLOCK_FRAMES` frames into the player's own left/right buffers, moving
    /// the song on if `advance`.
    fn render_block(&mut self, n: usize, advance: bool) {
        if advance {
            // Messages due before the block's end start with it.
            let end_s = (self.frame + n as u64) as f64 / f64::from(self.rate_hz);
            let messages = self.sequence.messages();
            while self.cursor < messages.len() && messages[self.cursor].time_s < end_s {
                let m = messages[self.cursor];
                self.synth.message(m.status, m.data1, m.data2);
                self.cursor += 1;
            }
            self.frame += n as u64;
        }
        let (l, r) = (&mut self.left[..n], &mut self.right[..n]);
        self.synth.render(l, r);
        if self.volume != 1.0 {
            for s in l.iter_mut().chain(r.iter_mut()) {
                *s *= self.volume;
            }
        }
    }

    /// Publishes to `clock` that the frame rendered next is heard at `heard_at_ns`.
    pub fn publish(&self, clock: &PlaybackClock, heard_at_ns: u64) {
        let end = self.loop_end.unwrap_or(u64::MAX);
        clock.publish_until(self.epoch, self.frame, heard_at_ns, self.playing, end);
    }
}

/// Renders the whole of `sequence` (plus `tail_s` for the last notes to ring out) through
/// `synth` and writes a 16-bit stereo WAV at `rate_hz` to `path`, atomically.
pub fn render_wav(
    sequence: Arc<Sequence>,
    synth: Synth,
    rate_hz: u32,
    tail_s: f64,
    path: &std::path::Path,
) -> std::io::Result<u64> {
    let mut player = Player::new(synth, sequence, rate_hz);
    let total = seconds_to_frames(player.sequence().end_s() + tail_s.max(0.0), rate_hz);
    player.set_playing(true);
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: rate_hz,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut bytes = Vec::with_capacity(44 + total as usize * 4);
    {
        let mut writer = hound::WavWriter::new(std::io::Cursor::new(&mut bytes), spec)
            .map_err(std::io::Error::other)?;
        let mut buf = vec![0.0f32; 2 * 1024];
        let mut written = 0u64;
        while written < total {
            let n = ((total - written) as usize).min(1024);
            player.render_interleaved(&mut buf[..2 * n], 2);
            for s in &buf[..2 * n] {
                let v = (s.clamp(-1.0, 1.0) * 32767.0).round() as i16;
                writer.write_sample(v).map_err(std::io::Error::other)?;
            }
            written += n as u64;
        }
        writer.finalize().map_err(std::io::Error::other)?;
    }
    crate::fsutil::write_atomic(path, &bytes)?;
    Ok(total)
}

#[cfg(test)]
mod tests;
