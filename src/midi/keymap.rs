//! Key maps: which MIDI key plays which posture, live. Touch this to add a setting to the key-map
//! file. The default maps the keys from middle C (60) up across two octaves to the model's posture
//! pool in order; velocity sets the extent; a file changes any of it:
//!
//! ```toml
//! velocity_extent = [0.4, 1.6]   # extent at velocity 1 and at 127 (default [0.4, 1.6])
//! wind_max_m_s = 12.0            # pitch bend fully up or down: wind this strong along ±X
//! first_key = 48                 # where the default layout starts (default 60); 0 = no default
//! tempo_bpm = 120.0              # the live beat when no song plays (default 120)
//!
//! [[keys]]
//! key = 60                       # or a name: "C4" (middle C), "F#3", "Bb5"
//! posture = "raise_arms"
//! extent = 1.2                   # a fixed extent instead of the velocity's (optional)
//!
//! [[steps]]                      # a key that steps (models with footwork)
//! key = 48                       # or a name, as above; it no longer plays a posture
//! step = "side_step"             # a step of the model's vocabulary
//! ```
//!
//! A step key starts its step on the next beat its first swing can still lift for (the song's
//! beats, else `tempo_bpm` from time 0), after the live step before it; alternate presses of a
//! step dance it mirrored (see [`crate::choreo::live_steps`]).
//!
//! Live controllers, whatever the file: note-off releases the key's posture (the sustain pedal,
//! CC 64, holds every posture released while it is down); the mod wheel (CC 1) scales every
//! joint's stiffness by `4^((v − 64)/64)`; CC 74 scales damping the same way; pitch bend blows
//! wind.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::model::file::ModelFileError;
use crate::model::footwork::Footwork;
use crate::pose::PosturePool;

/// Keys the default layout covers (two octaves).
pub const DEFAULT_KEY_SPAN: usize = 24;

/// One key's binding, resolved against the model's pool.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyBinding {
    /// Index into the model's posture pool.
    pub posture: usize,
    /// A fixed extent, or `None` for the velocity's.
    pub extent: Option<f32>,
}

/// Live beat when no song plays, beats a minute (see [`KeyMap::tempo_bpm`]).
pub const DEFAULT_TEMPO_BPM: f64 = 120.0;

/// A resolved key map: fixed tables, looked up without allocating.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyMap {
    keys: [Option<KeyBinding>; 128],
    /// Step bindings: an index into the model's footwork steps.
    steps: [Option<usize>; 128],
    /// The footwork's step names when the map was read (for [`KeyMap::to_toml`]).
    step_names: Vec<String>,
    /// The live beat when no song plays, beats a minute.
    pub tempo_bpm: f64,
    /// Extent at velocity 1 and at velocity 127 (linear between).
    pub velocity_extent: [f32; 2],
    /// Wind speed at full pitch bend, m/s.
    pub wind_max_m_s: f32,
}

impl KeyMap {
    /// The default layout for `pool`: keys `first_key…` in pool order, across two octaves.
    pub fn default_for(pool: &PosturePool) -> Self {
        Self::layout(pool, 60)
    }

    fn layout(pool: &PosturePool, first_key: u8) -> Self {
        let mut keys = [None; 128];
        if first_key > 0 {
            for (i, slot) in keys[usize::from(first_key)..]
                .iter_mut()
                .take(DEFAULT_KEY_SPAN.min(pool.len()))
                .enumerate()
            {
                *slot = Some(KeyBinding {
                    posture: i,
                    extent: None,
                });
            }
        }
        Self {
            keys,
            steps: [None; 128],
            step_names: Vec::new(),
            tempo_bpm: DEFAULT_TEMPO_BPM,
            velocity_extent: [0.4, 1.6],
            wind_max_m_s: 12.0,
        }
    }

    /// The binding of `key` (0–127), if any.
    pub fn binding(&self, key: u8) -> Option<KeyBinding> {
        self.keys.get(usize::from(key)).copied().flatten()
    }

    /// Binds `key` (or unbinds it with `None`).
    pub fn bind(&mut self, key: u8, binding: Option<KeyBinding>) {
        if let Some(slot) = self.keys.get_mut(usize::from(key)) {
            *slot = binding;
        }
    }

    /// The step (an index into the model's footwork steps) `key` starts, if any.
    pub fn step_binding(&self, key: u8) -> Option<usize> {
        self.steps.get(usize::from(key)).copied().flatten()
    }

    /// Binds `key` to step `step` of the footwork with `step_names` (its posture binding goes), or
    /// unbinds its step with `None`.
    pub fn bind_step(&mut self, key: u8, step: Option<usize>, step_names: &[String]) {
        if usize::from(key) < 128 {
            if step.is_some() {
                self.keys[usize::from(key)] = None;
                if self.step_names.as_slice() != step_names {
                    self.step_names = step_names.to_vec();
                }
            }
            self.steps[usize::from(key)] = step;
        }
    }

    /// Every key bound to a step, with the step's index, in key order.
    pub fn step_bindings(&self) -> impl Iterator<Item = (u8, usize)> + '_ {
        self.steps
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.map(|s| (k as u8, s)))
    }

    /// Every bound key with its binding, in key order.
    pub fn bindings(&self) -> impl Iterator<Item = (u8, KeyBinding)> + '_ {
        self.keys
            .iter()
            .enumerate()
            .filter_map(|(k, b)| b.map(|b| (k as u8, b)))
    }

    /// The extent a key struck with `velocity` gives `binding`.
    pub fn extent(&self, binding: KeyBinding, velocity: u8) -> f32 {
        binding.extent.unwrap_or_else(|| {
            let [lo, hi] = self.velocity_extent;
            lo + (hi - lo) * (f32::from(velocity.clamp(1, 127)) - 1.0) / 126.0
        })
    }

    /// Reads a key-map file for `pool` (a model without footwork: a `[[steps]]` entry is an
    /// error); see [`KeyMap::load_with`].
    pub fn load(path: &Path, pool: &PosturePool) -> Result<Self, ModelFileError> {
        Self::load_with(path, pool, None)
    }

    /// Reads a key-map file for a model's `pool` and `footwork`; errors name the file, line and
    /// column (and suggest the nearest posture or step for a misspelt one).
    pub fn load_with(
        path: &Path,
        pool: &PosturePool,
        footwork: Option<&Footwork>,
    ) -> Result<Self, ModelFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse_with(&text, path, pool, footwork)
    }

    /// Parses key-map text for a model without footwork (`path` names it in errors).
    pub fn parse(text: &str, path: &Path, pool: &PosturePool) -> Result<Self, ModelFileError> {
        Self::parse_with(text, path, pool, None)
    }

    /// Parses key-map text for a model's `pool` and `footwork` (`path` names it in errors).
    pub fn parse_with(
        text: &str,
        path: &Path,
        pool: &PosturePool,
        footwork: Option<&Footwork>,
    ) -> Result<Self, ModelFileError> {
        let file: KeyMapToml =
            toml::from_str(text).map_err(|e| ModelFileError::from_toml(path, text, &e))?;
        let first = match &file.first_key {
            Some(k) if *k.get_ref() > 127 => {
                return Err(ModelFileError::at(
                    path,
                    text,
                    k.span().start,
                    "first_key must be 0–127",
                ));
            }
            Some(k) => *k.get_ref() as u8,
            None => 60,
        };
        let mut map = Self::layout(pool, first);
        if let Some(v) = &file.velocity_extent {
            let [lo, hi] = *v.get_ref();
            if !(lo.is_finite()
                && hi.is_finite()
                && (0.0..=2.0).contains(&lo)
                && (0.0..=2.0).contains(&hi))
            {
                return Err(ModelFileError::at(
                    path,
                    text,
                    v.span().start,
                    "velocity_extent must be two extents within 0–2",
                ));
            }
            map.velocity_extent = [lo, hi];
        }
        if let Some(w) = &file.wind_max_m_s {
            let w_val = *w.get_ref();
            if !(w_val.is_finite() && (0.0..=40.0).contains(&w_val)) {
                return Err(ModelFileError::at(
                    path,
                    text,
                    w.span().start,
                    "wind_max_m_s must be 0–40",
                ));
            }
            map.wind_max_m_s = w_val;
        }
        for key in &file.keys {
            let k = key.get_ref();
            let number = key_number(&k.key, path, text)?;
            let name = k.posture.get_ref();
            let posture = pool
                .postures()
                .iter()
                .position(|p| &p.name == name)
                .ok_or_else(|| {
                    let hint = crate::fsutil::nearest(
                        name,
                        pool.postures().iter().map(|p| p.name.as_str()),
                    )
                    .map(|n| format!(" (did you mean `{n}`?)"))
                    .unwrap_or_default();
                    ModelFileError::at(
                        path,
                        text,
                        k.posture.span().start,
                        format!("unknown posture `{name}`{hint}"),
                    )
                })?;
            let extent = match &k.extent {
                Some(e) if !(e.get_ref().is_finite() && (0.0..=2.0).contains(e.get_ref())) => {
                    return Err(ModelFileError::at(
                        path,
                        text,
                        e.span().start,
                        "extent must be within 0–2",
                    ));
                }
                Some(e) => Some(*e.get_ref()),
                None => None,
            };
            map.bind(number, Some(KeyBinding { posture, extent }));
            map.steps[usize::from(number)] = None;
        }
        if let Some(t) = &file.tempo_bpm {
            let bpm = *t.get_ref();
            if !(bpm.is_finite() && (20.0..=400.0).contains(&bpm)) {
                return Err(ModelFileError::at(
                    path,
                    text,
                    t.span().start,
                    "tempo_bpm must be 20–400",
                ));
            }
            map.tempo_bpm = bpm;
        }
        for entry in &file.steps {
            let e = entry.get_ref();
            let number = key_number(&e.key, path, text)?;
            let name = e.step.get_ref();
            let Some(footwork) = footwork.filter(|f| !f.steps.is_empty()) else {
                return Err(ModelFileError::at(
                    path,
                    text,
                    e.step.span().start,
                    format!("step `{name}`: this model has no steps"),
                ));
            };
            let step = footwork.step_index(name).ok_or_else(|| {
                let hint =
                    crate::fsutil::nearest(name, footwork.steps.iter().map(|s| s.name.as_str()))
                        .map(|n| format!(" (did you mean `{n}`?)"))
                        .unwrap_or_default();
                ModelFileError::at(
                    path,
                    text,
                    e.step.span().start,
                    format!("unknown step `{name}`{hint}"),
                )
            })?;
            let names: Vec<String> = footwork.steps.iter().map(|s| s.name.clone()).collect();
            map.bind_step(number, Some(step), &names);
        }
        Ok(map)
    }

    /// The key map as a file [`KeyMap::parse`] reads back (posture names from `pool`).
    pub fn to_toml(&self, pool: &PosturePool) -> String {
        let mut s = String::from(
            "# Pirouette key map: MIDI keys → postures (see `pirouette live --help`).\n",
        );
        s.push_str(&format!(
            "velocity_extent = [{:?}, {:?}]\nwind_max_m_s = {:?}\nfirst_key = 0\ntempo_bpm = {:?}\n",
            self.velocity_extent[0], self.velocity_extent[1], self.wind_max_m_s, self.tempo_bpm
        ));
        for (key, b) in self.bindings() {
            let Some(p) = pool.postures().get(b.posture) else {
                continue;
            };
            s.push_str(&format!(
                "\n[[keys]]\nkey = {key}  # {}\nposture = {:?}\n",
                key_name(key),
                p.name
            ));
            if let Some(e) = b.extent {
                s.push_str(&format!("extent = {e:?}\n"));
            }
        }
        for (key, step) in self.step_bindings() {
            let Some(name) = self.step_names.get(step) else {
                continue;
            };
            s.push_str(&format!(
                "\n[[steps]]\nkey = {key}  # {}\nstep = {name:?}\n",
                key_name(key)
            ));
        }
        s
    }

    /// Saves the key map atomically.
    pub fn save(&self, path: &Path, pool: &PosturePool) -> std::io::Result<()> {
        crate::fsutil::write_atomic(path, self.to_toml(pool).as_bytes())
    }
}

/// A file's key (a number or a name) as a key number; errors name where it is.
fn key_number(key: &Spanned<KeyToml>, path: &Path, text: &str) -> Result<u8, ModelFileError> {
    match key.get_ref() {
        KeyToml::Number(n) if (0..=127).contains(n) => Ok(*n as u8),
        KeyToml::Number(n) => Err(ModelFileError::at(
            path,
            text,
            key.span().start,
            format!("key {n} is not 0–127"),
        )),
        KeyToml::Name(s) => parse_key_name(s).ok_or_else(|| {
            ModelFileError::at(
                path,
                text,
                key.span().start,
                format!("{s:?} is not a key name (like \"C4\", \"F#3\", \"Bb5\")"),
            )
        }),
    }
}

/// `"C4"` (60), `"F#3"`, `"Bb5"`, `"C-1"` (0) → key number.
pub fn parse_key_name(name: &str) -> Option<u8> {
    let mut chars = name.trim().chars().peekable();
    let letter = chars.next()?.to_ascii_uppercase();
    let base: i32 = match letter {
        'C' => 0,
        'D' => 2,
        'E' => 4,
        'F' => 5,
        'G' => 7,
        'A' => 9,
        'B' => 11,
        _ => return None,
    };
    let mut shift = 0;
    while let Some(&c) = chars.peek() {
        match c {
            '#' => shift += 1,
            'b' => shift -= 1,
            _ => break,
        }
        chars.next();
    }
    let octave: i32 = chars.collect::<String>().parse().ok()?;
    let n = (octave + 1) * 12 + base + shift;
    u8::try_from(n).ok().filter(|n| *n <= 127)
}

/// Key number → name, `60` → `"C4"`.
pub fn key_name(key: u8) -> String {
    const NAMES: [&str; 12] = [
        "C", "C#", "D", "D#", "E", "F", "F#", "G", "G#", "A", "A#", "B",
    ];
    format!(
        "{}{}",
        NAMES[usize::from(key % 12)],
        i32::from(key / 12) - 1
    )
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyMapToml {
    velocity_extent: Option<Spanned<[f32; 2]>>,
    wind_max_m_s: Option<Spanned<f32>>,
    first_key: Option<Spanned<u32>>,
    tempo_bpm: Option<Spanned<f64>>,
    #[serde(default)]
    keys: Vec<Spanned<KeyEntryToml>>,
    #[serde(default)]
    steps: Vec<Spanned<StepEntryToml>>,
    /// For people: the model the file is for.
    #[allow(dead_code)]
    model: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyEntryToml {
    key: Spanned<KeyToml>,
    posture: Spanned<String>,
    extent: Option<Spanned<f32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StepEntryToml {
    key: Spanned<KeyToml>,
    step: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum KeyToml {
    Number(i64),
    Name(String),
}

/// Where a model's own key map is kept: `keymaps/<model>.toml` in the user folder (beside
/// `postures/`, see [`crate::model::user_pool::default_dir`]).
pub fn user_keymap_path(model: &str) -> PathBuf {
    let postures = crate::model::user_pool::default_dir();
    postures
        .parent()
        .map_or_else(|| PathBuf::from("keymaps"), |d| d.join("keymaps"))
        .join(format!("{model}.toml"))
}

#[cfg(test)]
mod tests;
