//! The keyframe timeline (`DANCE.toml`): what the dancer does when, as the scheduler writes it and
//! as people edit it. Both the headless export and the real-time engine play it.
//!
//! Touch this when keyframes gain a field (keep old files loading: new fields get defaults). A
//! keyframe says *when the pose lands* (`time_s`, usually a beat) and *when its target is sent*
//! (`send_s`, earlier by the elastic response's rise time, so the body arrives on the beat). The
//! format, by example:
//!
//! ```toml
//! model = "human"
//! song = "songs/waltz.mid"       # optional, for people and the studio
//!
//! [[keyframes]]
//! time_s = 1.5                   # the pose lands here (seconds from the song's start)
//! send_s = 1.28                  # its target is sent here (≤ time_s)
//! postures = ["raise_arms:1.2", "bend_knees:0.5"]   # layered, bottom first; extent 0–2
//! style = "brisk"                # optional: clumsy, brisk, crazy, rigid, soft (or "normal")
//! source = "rule 3"              # optional: which rule or override made it
//!
//! # A model with footwork also steps (see `crate::model::footwork`): each step starts on a beat
//! # of `beats_s`, the grid its moves land on, and the dancer faces front at each of `phrases_s`.
//! beats_s = [0.5, 1.0, 1.5, 2.0, 2.5]
//! phrases_s = [0.5]
//!
//! [[steps]]
//! time_s = 0.5                   # its first beat (a time in beats_s)
//! step = "step_touch"            # a step of the model's vocabulary
//! mirror = true                  # optional: left and right swapped
//! source = "steps 1"             # optional: which rule made it
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::fsutil::{nearest, write_atomic};
use crate::model::file::ModelFileError;
use crate::physics::elastic::Style;
use crate::pose::pool::MAX_EXTENT;
use crate::pose::{Layer, PosturePool};

/// One keyframe: a posture mix that lands at `time_s`, its target sent at `send_s`.
#[derive(Clone, Debug, PartialEq)]
pub struct Keyframe {
    /// When the pose should land (peak on the beat), seconds.
    pub time_s: f64,
    /// When its target is sent to the elastic model, seconds (`≤ time_s`).
    pub send_s: f64,
    /// The posture mix, bottom layer first.
    pub layers: Vec<Layer>,
    /// Physics style from this keyframe on (`None`: the model's own parameters).
    pub style: Option<Style>,
    /// What made it (`rule 3`, `override`, `auto: downbeat`, `live`), for people.
    pub source: String,
}

/// One step of the model's footwork, danced from the beat at `time_s`.
#[derive(Clone, Debug, PartialEq)]
pub struct StepKey {
    /// Its first beat, seconds (a time of the timeline's `beats_s`).
    pub time_s: f64,
    /// The step's name in the model's vocabulary.
    pub step: String,
    /// Danced mirrored (left and right swapped).
    pub mirror: bool,
    /// What made it, for people.
    pub source: String,
}

/// A whole dance: keyframes sorted by `send_s`, and the steps under them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timeline {
    /// The model it was made for (a built-in name or a model file path).
    pub model: String,
    /// The song it dances to, if any.
    pub song: Option<PathBuf>,
    /// Keyframes, sorted by `send_s`.
    pub keyframes: Vec<Keyframe>,
    /// Steps, sorted by `time_s` (none: the dancer keeps its feet where they are).
    pub steps: Vec<StepKey>,
    /// The beat grid the steps are laid on, seconds, ascending.
    pub beats_s: Vec<f64>,
    /// Phrase starts, seconds: the dancer faces the front as each begins.
    pub phrases_s: Vec<f64>,
}

impl Timeline {
    /// Sorts keyframes by send time (stable, so equal times keep their order).
    pub fn sort(&mut self) {
        self.keyframes.sort_by(|a, b| a.send_s.total_cmp(&b.send_s));
        self.steps.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    }

    /// The index of the beat of `beats_s` nearest `time_s` (`None` without beats).
    pub fn beat_index(&self, time_s: f64) -> Option<usize> {
        let i = self.beats_s.partition_point(|&b| b < time_s);
        let before = i.checked_sub(1);
        match (before, self.beats_s.get(i)) {
            (Some(b), Some(&a)) if time_s - self.beats_s[b] <= a - time_s => Some(b),
            (_, Some(_)) => Some(i),
            (Some(b), None) => Some(b),
            (None, None) => None,
        }
    }

    /// Time of the last landing, seconds (0 for an empty timeline).
    pub fn end_s(&self) -> f64 {
        self.keyframes.iter().map(|k| k.time_s).fold(0.0, f64::max)
    }

    /// Checks every posture name against `pool`: the first unknown one, with a suggestion.
    pub fn check_postures(&self, pool: &PosturePool) -> Result<(), String> {
        for k in &self.keyframes {
            for l in &k.layers {
                if pool.get(&l.posture).is_none() {
                    let hint = nearest(&l.posture, pool.postures().iter().map(|p| p.name.as_str()))
                        .map(|s| format!(" (did you mean `{s}`?)"))
                        .unwrap_or_default();
                    return Err(format!(
                        "keyframe at {:.3} s uses unknown posture `{}`{hint}",
                        k.time_s, l.posture
                    ));
                }
            }
        }
        Ok(())
    }

    /// The timeline as TOML text.
    pub fn to_toml(&self) -> String {
        let file = TimelineToml {
            model: Spanned::new(0..0, self.model.clone()),
            song: self.song.as_ref().map(|p| p.display().to_string()),
            keyframes: self
                .keyframes
                .iter()
                .map(|k| {
                    Spanned::new(
                        0..0,
                        KeyframeToml {
                            time_s: k.time_s,
                            send_s: Some(k.send_s),
                            postures: k
                                .layers
                                .iter()
                                .map(|l| Spanned::new(0..0, format_layer(l)))
                                .collect(),
                            style: k.style.map(style_name).map(str::to_owned),
                            source: (!k.source.is_empty()).then(|| k.source.clone()),
                        },
                    )
                })
                .collect(),
            beats_s: self.beats_s.clone(),
            phrases_s: self.phrases_s.clone(),
            steps: self
                .steps
                .iter()
                .map(|k| {
                    Spanned::new(
                        0..0,
                        StepKeyToml {
                            time_s: k.time_s,
                            step: Spanned::new(0..0, k.step.clone()),
                            mirror: k.mirror,
                            source: (!k.source.is_empty()).then(|| k.source.clone()),
                        },
                    )
                })
                .collect(),
        };
        toml::to_string(&file).expect("a timeline always serialises")
    }

    /// Writes the timeline atomically.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.to_toml().as_bytes())
    }

    /// Reads a timeline file; errors name the file and line.
    pub fn load(path: &Path) -> Result<Self, ModelFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses timeline text; `path` is only for messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ModelFileError> {
        Self::parse_with(text, path, None)
    }

    /// Parses timeline text and checks every posture name against `pool`, so that an unknown one
    /// is reported at its line and column (with the nearest name as a suggestion).
    pub fn parse_checked(
        text: &str,
        path: &Path,
        pool: &PosturePool,
    ) -> Result<Self, ModelFileError> {
        Self::parse_with(text, path, Some(pool))
    }

    fn parse_with(
        text: &str,
        path: &Path,
        pool: Option<&PosturePool>,
    ) -> Result<Self, ModelFileError> {
        let file: TimelineToml =
            toml::from_str(text).map_err(|e| ModelFileError::from_toml(path, text, &e))?;
        let mut keyframes = Vec::with_capacity(file.keyframes.len());
        for spanned in file.keyframes {
            let at = spanned.span().start;
            let k = spanned.into_inner();
            let err = |offset: usize, m: String| ModelFileError::at(path, text, offset, m);
            if !k.time_s.is_finite() || k.time_s < 0.0 {
                return Err(err(
                    at,
                    format!("keyframe time_s {} must be a time ≥ 0", k.time_s),
                ));
            }
            let send_s = k.send_s.unwrap_or(k.time_s);
            if !send_s.is_finite() || send_s > k.time_s {
                return Err(err(
                    at,
                    format!(
                        "keyframe send_s {send_s} must be finite and ≤ time_s {}",
                        k.time_s
                    ),
                ));
            }
            let mut layers = Vec::with_capacity(k.postures.len());
            for p in &k.postures {
                let layer = parse_layer(p.get_ref()).map_err(|m| err(p.span().start, m))?;
                if let Some(pool) = pool.filter(|pool| pool.get(&layer.posture).is_none()) {
                    let hint = nearest(
                        &layer.posture,
                        pool.postures().iter().map(|p| p.name.as_str()),
                    )
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                    return Err(err(
                        p.span().start,
                        format!("unknown posture `{}`{hint}", layer.posture),
                    ));
                }
                layers.push(layer);
            }
            let style = match k.style.as_deref() {
                None | Some("normal") => None,
                Some(name) => Some(parse_style(name).map_err(|m| err(at, m))?),
            };
            keyframes.push(Keyframe {
                time_s: k.time_s,
                send_s,
                layers,
                style,
                source: k.source.unwrap_or_default(),
            });
        }
        let err = |offset: usize, m: String| ModelFileError::at(path, text, offset, m);
        for w in file.beats_s.windows(2) {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] < w[1]) {
                return Err(err(
                    0,
                    "beats_s must be finite times in ascending order".into(),
                ));
            }
        }
        let mut steps = Vec::with_capacity(file.steps.len());
        for spanned in file.steps {
            let at = spanned.span().start;
            let k = spanned.into_inner();
            let on_grid = file
                .beats_s
                .iter()
                .any(|&b| (b - k.time_s).abs() <= STEP_ON_BEAT_S);
            if !on_grid {
                return Err(err(
                    at,
                    format!(
                        "step `{}` at {} s is not on a beat of beats_s",
                        k.step.get_ref(),
                        k.time_s
                    ),
                ));
            }
            steps.push(StepKey {
                time_s: k.time_s,
                step: k.step.into_inner(),
                mirror: k.mirror,
                source: k.source.unwrap_or_default(),
            });
        }
        let mut timeline = Timeline {
            model: file.model.into_inner(),
            song: file.song.map(PathBuf::from),
            keyframes,
            steps,
            beats_s: file.beats_s,
            phrases_s: file.phrases_s,
        };
        timeline.sort();
        Ok(timeline)
    }
}

/// `name:extent` (extent omitted: 1).
pub fn format_layer(layer: &Layer) -> String {
    if layer.extent == 1.0 {
        layer.posture.clone()
    } else {
        format!("{}:{}", layer.posture, layer.extent)
    }
}

/// Parses `name` or `name:extent` (extent 0–2).
pub fn parse_layer(text: &str) -> Result<Layer, String> {
    let (name, extent) = match text.rsplit_once(':') {
        Some((name, e)) => (
            name,
            e.trim()
                .parse::<f32>()
                .map_err(|_| format!("`{text}`: extent `{e}` is not a number"))?,
        ),
        None => (text, 1.0),
    };
    if name.trim().is_empty() {
        return Err(format!("`{text}`: no posture name"));
    }
    if !(0.0..=MAX_EXTENT).contains(&extent) {
        return Err(format!(
            "`{text}`: extent must be between 0 and {MAX_EXTENT}"
        ));
    }
    Ok(Layer {
        posture: name.trim().to_owned(),
        extent,
    })
}

/// The file name of a style.
pub fn style_name(style: Style) -> &'static str {
    match style {
        Style::Clumsy => "clumsy",
        Style::Brisk => "brisk",
        Style::Crazy => "crazy",
        Style::Rigid => "rigid",
        Style::Soft => "soft",
    }
}

/// Parses a style name, with a suggestion for typos.
pub fn parse_style(name: &str) -> Result<Style, String> {
    Style::ALL
        .into_iter()
        .find(|s| style_name(*s) == name)
        .ok_or_else(|| {
            let names = Style::ALL.map(style_name);
            let hint = nearest(name, names)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            format!(
                "unknown style `{name}`{hint}; styles: normal, {}",
                names.join(", ")
            )
        })
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct TimelineToml {
    model: Spanned<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    song: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    beats_s: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    phrases_s: Vec<f64>,
    #[serde(default)]
    keyframes: Vec<Spanned<KeyframeToml>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    steps: Vec<Spanned<StepKeyToml>>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct StepKeyToml {
    time_s: f64,
    step: Spanned<String>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    mirror: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    source: Option<String>,
}

/// A step this near a beat of the grid (seconds) starts on it.
pub const STEP_ON_BEAT_S: f64 = 0.001;

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct KeyframeToml {
    time_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    send_s: Option<f64>,
    postures: Vec<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    style: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    source: Option<String>,
}

#[cfg(test)]
mod tests;
