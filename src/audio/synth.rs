//! The synthesizer: a SoundFont through rustysynth when one is found, else a small built-in
//! additive synth so playback is never silent. Touch this to change the sound or where SoundFonts
//! are looked for. Rendering allocates nothing (buffers are sized when the synth is made).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rustysynth::{SoundFont, Synthesizer, SynthesizerSettings};

/// Where SoundFonts are looked for when none is given: `$PIROUETTE_SOUNDFONT`, then the usual
/// Debian/Ubuntu places.
pub const SOUNDFONT_PLACES: &[&str] = &[
    "/usr/share/sounds/sf2/default-GM.sf2",
    "/usr/share/sounds/sf2/FluidR3_GM.sf2",
    "/usr/share/sounds/sf2/TimGM6mb.sf2",
    "/usr/share/soundfonts/default.sf2",
    "/usr/share/soundfonts/FluidR3_GM.sf2",
];

/// Finds a SoundFont: `explicit` if given, else `$PIROUETTE_SOUNDFONT`, else the first of
/// [`SOUNDFONT_PLACES`] that exists, else any `.sf2` in `/usr/share/sounds/sf2/`.
pub fn find_soundfont(explicit: Option<&Path>) -> Option<PathBuf> {
    if let Some(p) = explicit {
        return Some(p.to_owned());
    }
    if let Some(p) = std::env::var_os("PIROUETTE_SOUNDFONT") {
        return Some(PathBuf::from(p));
    }
    for p in SOUNDFONT_PLACES {
        if Path::new(p).is_file() {
            return Some(PathBuf::from(p));
        }
    }
    let dir = std::fs::read_dir("/usr/share/sounds/sf2").ok()?;
    let mut found: Vec<PathBuf> = dir
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("sf2")))
        .collect();
    found.sort();
    found.into_iter().next()
}

/// Why a SoundFont could not be used.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The SoundFont.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a usable SoundFont.
    #[error("{path}: not a usable SoundFont: {reason}")]
    Bad {
        /// The SoundFont.
        path: PathBuf,
        /// What rustysynth said.
        reason: String,
    },
}

/// Loads a SoundFont file.
pub fn load_soundfont(path: &Path) -> Result<Arc<SoundFont>, SynthError> {
    let mut file = std::fs::File::open(path).map_err(|source| SynthError::Read {
        path: path.to_owned(),
        source,
    })?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(SynthError::Read {
            path: path.to_owned(),
            source: std::io::Error::other("is a directory"),
        });
    }
    let font =
        SoundFont::new(&mut std::io::BufReader::new(&mut file)).map_err(|e| SynthError::Bad {
            path: path.to_owned(),
            reason: format!("{e:?}"),
        })?;
    Ok(Arc::new(font))
}

/// A synthesizer that takes MIDI channel messages and renders stereo `f32`.
pub enum Synth {
    /// A SoundFont (General MIDI instruments).
    SoundFont(Box<Synthesizer>),
    /// The built-in fallback.
    Builtin(Box<BuiltinSynth>),
}

impl std::fmt::Debug for Synth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Synth::SoundFont(_) => f.write_str("Synth::SoundFont"),
            Synth::Builtin(_) => f.write_str("Synth::Builtin"),
        }
    }
}

impl Synth {
    /// A SoundFont synth at `sample_rate_hz`.
    pub fn with_soundfont(
        font: &Arc<SoundFont>,
        sample_rate_hz: u32,
        path: &Path,
    ) -> Result<Self, SynthError> {
        let settings = SynthesizerSettings::new(sample_rate_hz as i32);
        let synth = Synthesizer::new(font, &settings).map_err(|e| SynthError::Bad {
            path: path.to_owned(),
            reason: format!("{e:?}"),
        })?;
        Ok(Synth::SoundFont(Box::new(synth)))
    }

    /// The built-in synth at `sample_rate_hz`.
    pub fn builtin(sample_rate_hz: u32) -> Self {
        Synth::Builtin(Box::new(BuiltinSynth::new(sample_rate_hz)))
    }

    /// The SoundFont found by [`find_soundfont`] (or `explicit`), else the built-in synth; the
    /// second value says which, for the user.
    pub fn best(explicit: Option<&Path>, sample_rate_hz: u32) -> (Self, String) {
        if let Some(path) = find_soundfont(explicit) {
            match load_soundfont(&path)
                .and_then(|f| Self::with_soundfont(&f, sample_rate_hz, &path))
            {
                Ok(s) => return (s, format!("SoundFont {}", path.display())),
                Err(e) if explicit.is_some() => {
                    return (
                        Self::builtin(sample_rate_hz),
                        format!("{e}; using the built-in synth"),
                    );
                }
                Err(_) => {}
            }
        }
        (
            Self::builtin(sample_rate_hz),
            "built-in synth (no SoundFont found)".into(),
        )
    }

    /// Sends one channel message.
    pub fn message(&mut self, status: u8, data1: u8, data2: u8) {
        match self {
            Synth::SoundFont(s) => s.process_midi_message(
                i32::from(status & 0x0F),
                i32::from(status & 0xF0),
                i32::from(data1),
                i32::from(data2),
            ),
            Synth::Builtin(s) => s.message(status, data1, data2),
        }
    }

    /// Silences every note (`immediate`: no release tail) and resets the controllers.
    pub fn all_off(&mut self, immediate: bool) {
        match self {
            Synth::SoundFont(s) => {
                s.note_off_all(immediate);
                s.reset_all_controllers();
            }
            Synth::Builtin(s) => s.all_off(immediate),
        }
    }

    /// Renders `left.len()` frames (both slices the same length).
    pub fn render(&mut self, left: &mut [f32], right: &mut [f32]) {
        match self {
            Synth::SoundFont(s) => s.render(left, right),
            Synth::Builtin(s) => s.render(left, right),
        }
    }
}

/// Voices the built-in synth plays at once.
pub const BUILTIN_VOICES: usize = 48;

#[derive(Clone, Copy, Debug, Default)]
struct Voice {
    active: bool,
    channel: u8,
    key: u8,
    held: bool,
    drum: bool,
    phase: f32,
    step: f32,
    gain: f32,
    env: f32,
    age_s: f32,
    noise: u32,
}

/// A small additive synth: two harmonics with an attack/decay/release envelope for pitched
/// channels, tuned noise and thumps for channel 10 drums. Fixed voice count, no allocation.
#[derive(Clone, Debug)]
pub struct BuiltinSynth {
    rate_hz: f32,
    voices: [Voice; BUILTIN_VOICES],
    volume: [f32; 16],
    bend: [f32; 16],
    sustain: [bool; 16],
}

impl BuiltinSynth {
    /// Silent, at `sample_rate_hz`.
    pub fn new(sample_rate_hz: u32) -> Self {
        Self {
            rate_hz: sample_rate_hz.max(1) as f32,
            voices: [Voice::default(); BUILTIN_VOICES],
            volume: [100.0 / 127.0; 16],
            bend: [1.0; 16],
            sustain: [false; 16],
        }
    }

    fn message(&mut self, status: u8, data1: u8, data2: u8) {
        let ch = status & 0x0F;
        let c = usize::from(ch);
        match status & 0xF0 {
            0x90 if data2 > 0 => self.note_on(ch, data1, data2),
            0x80 | 0x90 => {
                for v in self
                    .voices
                    .iter_mut()
                    .filter(|v| v.active && v.channel == ch && v.key == data1)
                {
                    v.held = false;
                }
            }
            0xB0 => match data1 {
                7 => self.volume[c] = f32::from(data2) / 127.0,
                64 => {
                    self.sustain[c] = data2 >= 64;
                }
                120 | 123 => {
                    for v in self.voices.iter_mut().filter(|v| v.channel == ch) {
                        v.held = false;
                    }
                }
                121 => {
                    self.volume[c] = 100.0 / 127.0;
                    self.bend[c] = 1.0;
                    self.sustain[c] = false;
                }
                _ => {}
            },
            0xE0 => {
                let raw = (i32::from(data2) << 7 | i32::from(data1)) - 8192;
                self.bend[c] = 2f32.powf(2.0 * raw as f32 / 8192.0 / 12.0);
            }
            _ => {}
        }
    }

    fn note_on(&mut self, ch: u8, key: u8, vel: u8) {
        // A free voice, else the oldest.
        let slot = self
            .voices
            .iter()
            .position(|v| !v.active)
            .unwrap_or_else(|| {
                let mut oldest = 0;
                for (i, v) in self.voices.iter().enumerate() {
                    if v.age_s > self.voices[oldest].age_s {
                        oldest = i;
                    }
                }
                oldest
            });
        let freq = 440.0 * 2f32.powf((f32::from(key) - 69.0) / 12.0);
        let drum = ch == 9;
        self.voices[slot] = Voice {
            active: true,
            channel: ch,
            key,
            held: true,
            drum,
            phase: 0.0,
            step: if drum { drum_pitch(key) } else { freq } / self.rate_hz,
            gain: (f32::from(vel) / 127.0).powi(2) * 0.18,
            env: 0.0,
            age_s: 0.0,
            noise: 0x1234_5678 ^ u32::from(key) << 8 ^ slot as u32,
        };
    }

    fn all_off(&mut self, immediate: bool) {
        for v in &mut self.voices {
            v.held = false;
            if immediate {
                v.active = false;
            }
        }
        self.sustain = [false; 16];
        self.bend = [1.0; 16];
    }

    fn render(&mut self, left: &mut [f32], right: &mut [f32]) {
        left.fill(0.0);
        right.fill(0.0);
        let dt = 1.0 / self.rate_hz;
        let attack = dt / 0.005;
        let release = (-dt / 0.12).exp();
        let decay = (-dt / 0.6).exp();
        for v in self.voices.iter_mut().filter(|v| v.active) {
            let c = usize::from(v.channel);
            let gain = v.gain * self.volume[c];
            let held = v.held || self.sustain[c];
            let step = v.step * self.bend[c];
            for (l, r) in left.iter_mut().zip(right.iter_mut()) {
                let s = if v.drum {
                    v.env = if v.age_s < 0.002 {
                        (v.env + attack * 2.5).min(1.0)
                    } else {
                        v.env * (-dt / drum_decay(v.key)).exp()
                    };
                    v.noise ^= v.noise << 13;
                    v.noise ^= v.noise >> 17;
                    v.noise ^= v.noise << 5;
                    let noise = (v.noise as f32 / u32::MAX as f32) * 2.0 - 1.0;
                    let thump = (v.phase * std::f32::consts::TAU).sin();
                    v.phase =
                        (v.phase + step * (1.0 - 0.5 * v.age_s.min(0.1) * 10.0 * 0.5)).fract();
                    let tone = drum_tone(v.key);
                    (thump * tone + noise * (1.0 - tone)) * v.env
                } else {
                    if held {
                        v.env = if v.age_s < 0.005 {
                            (v.env + attack).min(1.0)
                        } else {
                            0.35 + (v.env - 0.35) * decay
                        };
                    } else {
                        v.env *= release;
                    }
                    let p = v.phase * std::f32::consts::TAU;
                    v.phase = (v.phase + step).fract();
                    (p.sin() + 0.3 * (2.0 * p).sin() + 0.1 * (3.0 * p).sin()) * v.env
                };
                v.age_s += dt;
                let out = s * gain;
                *l += out;
                *r += out;
            }
            if v.env < 1e-4 && v.age_s > 0.01 {
                v.active = false;
            }
        }
    }
}

/// Pitch of a GM drum's body, Hz.
fn drum_pitch(key: u8) -> f32 {
    match key {
        35 | 36 => 55.0,
        38 | 40 => 180.0,
        41..=50 => 80.0 + f32::from(key - 41) * 15.0,
        _ => 400.0,
    }
}

/// How much of a GM drum is tone (the rest noise), 0–1.
fn drum_tone(key: u8) -> f32 {
    match key {
        35 | 36 => 0.95,
        41..=50 => 0.8,
        38 | 40 => 0.35,
        _ => 0.05,
    }
}

/// Decay time of a GM drum, seconds.
fn drum_decay(key: u8) -> f32 {
    match key {
        35 | 36 => 0.18,
        38 | 40 => 0.12,
        42 | 44 => 0.04,
        49 | 52 | 55 | 57 => 0.6,
        _ => 0.15,
    }
}
