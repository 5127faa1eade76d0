//! A model's footwork as data: its legs, its footwork settings and its step vocabulary, read from
//! a model file's `[footwork]`, `[[legs]]` and `[[steps]]` sections with errors that name the line.
//!
//! Touch this when steps gain a field. [`parse_footwork`] reads a file holding only these sections;
//! the model-file reader deserialises [`FootworkToml`] alongside its own sections and calls
//! [`FootworkToml::resolve`]. The format, by example:
//!
//! ```toml
//! [footwork]
//! weight_shift = 0.6      # how far the hips go over the feet carrying the weight (0 … 1)
//! swing_height = 0.08     # a swinging foot's default apex above the floor, metres
//! hop_height = 0.06       # a hop's default apex, metres
//! max_turn = 90.0         # degrees one step may turn the dancer to stay on stage or face front
//!
//! [[legs]]                # optional: without legs, the skeleton's are found from its contacts
//! name = "left"           # what steps call it
//! foot = "left_ankle"     # the foot joint; the hip is found above it (or give `hip = "…"`)
//!
//! [[steps]]
//! name = "step_touch"
//! description = "step to the side, touch the other foot beside it"
//! beats = 2               # how many beats the step lasts
//! bounce = 0.02           # optional: the knees flex this deep (metres) on every beat…
//! bounce_on = "beat"      # …down on the beat, or "offbeat"
//! moves = [
//!   { foot = "left", land = 0, to = [0.3, 0.0] },
//!   { foot = "right", land = 1, to = [0.3, 0.0], weight = false },
//! ]
//! ```
//!
//! A move names its foot (`foot = "left"`, or `feet = [...]` for several at once) and **lands on
//! beat `land`** of the step (0 is its first beat, `beats` the next step's first; fractions land
//! between beats). Before landing
//! the foot swings for `swing` beats (default 0.6, kept between 0.15 and 0.5 s unless given). It
//! lands at `to` (metres, `[x, z]`: x to the dancer's left, z forward) from its *home* — where it
//! stands at rest — in the stance frame the step started in, turned by `turn` degrees (positive to
//! the left), pitched by `pitch` degrees (positive points the toes down: a toe tap; negative a heel
//! tap). `height` is the swing's apex (metres above the floor), `via = [x, y, z]` a point it passes
//! mid-swing, from home (a kick). `weight = false` lands without weight (a touch or a tap);
//! `hop = true` swings a foot that keeps the weight, so the body leaves the floor with it;
//! `shift = true` moves no foot: the weight goes onto the named feet by the beat. The step's end
//! stance is the mean of where its feet end, facing their mean yaw.
//!
//! Units in files: metres and degrees (people write degrees); the resolved [`Step`] holds radians.

use std::path::Path;

use glam::{Vec2, Vec3};
use serde::Deserialize;
use toml::Spanned;

use super::error::ModelFileError;
use crate::fsutil::nearest;
use crate::physics::legs::{Leg, LegSpec, detect, hip_above};
use crate::pose::mirror_name;
use crate::skeleton::Skeleton;

/// Default swing of a move, beats.
pub const DEFAULT_SWING_BEATS: f64 = 0.6;

/// A model's footwork settings (the `[footwork]` section).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootworkSettings {
    /// How far the hips shift over the feet carrying the weight: 0 stays centred between all the
    /// feet, 1 goes right over the carrying ones.
    pub weight_shift: f32,
    /// A swinging foot's apex above the floor when a move gives none, metres.
    pub swing_height_m: f32,
    /// A hop's apex when a move gives none, metres.
    pub hop_height_m: f32,
    /// Most a floor plan turns one step to keep the dancer on stage or face it front, radians.
    pub max_turn_rad: f32,
}

impl Default for FootworkSettings {
    /// Hips 60 % over the support, 8 cm swings, 6 cm hops, at most 90° of turn a step.
    fn default() -> Self {
        Self {
            weight_shift: 0.6,
            swing_height_m: 0.08,
            hop_height_m: 0.06,
            max_turn_rad: std::f32::consts::FRAC_PI_2,
        }
    }
}

/// Where the bounce of a step dips.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BounceOn {
    /// Lowest on each beat.
    #[default]
    Beat,
    /// Lowest halfway between beats.
    Offbeat,
}

/// What a move does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MoveKind {
    /// The feet swing to their targets; their weight leaves them before they lift.
    #[default]
    Step,
    /// The feet swing keeping their weight: with no other foot down, the body leaves the floor.
    Hop,
    /// No foot moves; the weight goes onto these feet by the landing beat.
    Shift,
}

/// One move of a step: feet that swing to a place and land on a beat.
#[derive(Clone, Debug, PartialEq)]
pub struct Move {
    /// The feet, as indices into [`Footwork::legs`].
    pub feet: Vec<usize>,
    /// Step, hop or weight shift.
    pub kind: MoveKind,
    /// When the feet land, beats from the step's first beat.
    pub land_beats: f64,
    /// How long they swing before landing, beats (`None`: the default, kept within bounds).
    pub swing_beats: Option<f64>,
    /// Where they land from their homes, metres (`x` to the left, `y` here is `z`, forward), in
    /// the stance frame the step started in.
    pub to: Vec2,
    /// Their yaw on landing relative to that frame, radians (positive to the left).
    pub turn_rad: f32,
    /// Their pitch on landing, radians (positive: toes down).
    pub pitch_rad: f32,
    /// The swing's apex above the floor, metres (`None`: the model's default).
    pub height_m: Option<f32>,
    /// A point the swing passes mid-way, from home (`x`, height, `z`), metres.
    pub via: Option<Vec3>,
    /// Whether the weight goes onto the feet when they land.
    pub weight: bool,
}

/// One step of the vocabulary.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Its name.
    pub name: String,
    /// One line for people.
    pub description: String,
    /// How many beats it lasts.
    pub beats: u32,
    /// How deep the knees flex on each beat, metres.
    pub bounce_m: f32,
    /// Where the flex dips.
    pub bounce_on: BounceOn,
    /// Its moves, by landing time.
    pub moves: Vec<Move>,
}

impl Step {
    /// The step mirrored across the dancer's sagittal plane: each foot swapped for its twin
    /// (`mirror_of[i]` is leg `i`'s), sideways distances and turns negated.
    pub fn mirrored(&self, mirror_of: &[usize]) -> Step {
        let moves = self
            .moves
            .iter()
            .map(|m| Move {
                feet: m.feet.iter().map(|&f| mirror_of[f]).collect(),
                to: Vec2::new(-m.to.x, m.to.y),
                turn_rad: -m.turn_rad,
                via: m.via.map(|v| Vec3::new(-v.x, v.y, v.z)),
                ..m.clone()
            })
            .collect();
        Step {
            moves,
            ..self.clone()
        }
    }
}

/// A model's footwork: settings, legs and steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Footwork {
    /// The `[footwork]` settings.
    pub settings: FootworkSettings,
    /// The legs, named; moves refer to them by index.
    pub legs: Vec<LegSpec>,
    /// Each leg's mirror twin (itself when it has none).
    pub mirror_of: Vec<usize>,
    /// The step vocabulary, in file order.
    pub steps: Vec<Step>,
}

impl Footwork {
    /// The skeleton's legs found from its contacts, with no steps and default settings.
    pub fn detected(skeleton: &Skeleton) -> Self {
        let legs = detect(skeleton);
        let mirror_of = mirrors(&legs);
        Self {
            settings: FootworkSettings::default(),
            legs,
            mirror_of,
            steps: Vec::new(),
        }
    }

    /// The step called `name`.
    pub fn step(&self, name: &str) -> Option<&Step> {
        self.steps.iter().find(|s| s.name == name)
    }

    /// Index of the step called `name`.
    pub fn step_index(&self, name: &str) -> Option<usize> {
        self.steps.iter().position(|s| s.name == name)
    }

    /// Index of the leg called `name`.
    pub fn leg_index(&self, name: &str) -> Option<usize> {
        self.legs.iter().position(|l| l.name == name)
    }

    /// The legs ready to solve, in order (the specs were checked when read).
    pub fn solver_legs(&self, skeleton: &Skeleton) -> Vec<Leg> {
        self.legs
            .iter()
            .map(|spec| Leg::new(skeleton, spec).expect("legs are checked when read"))
            .collect()
    }
}

fn mirrors(legs: &[LegSpec]) -> Vec<usize> {
    (0..legs.len())
        .map(|i| {
            mirror_name(&legs[i].name)
                .and_then(|twin| legs.iter().position(|l| l.name == twin))
                .unwrap_or(i)
        })
        .collect()
}

/// The footwork sections of a model file, as written.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FootworkToml {
    /// `[footwork]`.
    #[serde(default)]
    pub footwork: Option<Spanned<SettingsToml>>,
    /// `[[legs]]`.
    #[serde(default)]
    pub legs: Vec<Spanned<LegToml>>,
    /// `[[steps]]`.
    #[serde(default)]
    pub steps: Vec<Spanned<StepToml>>,
}

/// `[footwork]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettingsToml {
    weight_shift: Option<f32>,
    swing_height: Option<f32>,
    hop_height: Option<f32>,
    /// Degrees.
    max_turn: Option<f32>,
}

/// One `[[legs]]` entry as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegToml {
    name: Spanned<String>,
    foot: Spanned<String>,
    hip: Option<Spanned<String>>,
}

/// One `[[steps]]` entry as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepToml {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    beats: Spanned<i64>,
    bounce: Option<Spanned<f32>>,
    bounce_on: Option<Spanned<String>>,
    #[serde(default)]
    moves: Vec<Spanned<MoveToml>>,
}

/// One move as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveToml {
    foot: Option<Spanned<String>>,
    feet: Option<Vec<Spanned<String>>>,
    land: Spanned<f64>,
    swing: Option<Spanned<f64>>,
    to: Option<Spanned<[f32; 2]>>,
    /// Degrees.
    turn: Option<Spanned<f32>>,
    /// Degrees.
    pitch: Option<Spanned<f32>>,
    height: Option<Spanned<f32>>,
    via: Option<Spanned<[f32; 3]>>,
    weight: Option<bool>,
    #[serde(default)]
    hop: bool,
    #[serde(default)]
    shift: bool,
}

/// Parses a file holding only footwork sections (`[footwork]`, `[[legs]]`, `[[steps]]`) for
/// `skeleton`; `path` is only used in error messages.
pub fn parse_footwork(
    text: &str,
    path: &Path,
    skeleton: &Skeleton,
) -> Result<Footwork, ModelFileError> {
    let file: FootworkToml =
        toml::from_str(text).map_err(|e| ModelFileError::from_toml(path, text, &e))?;
    file.resolve(skeleton, path, text)
}

impl FootworkToml {
    /// Checks the sections against `skeleton` and resolves names; errors name the offending
    /// entry's line in `text` (the whole file the sections came from).
    pub fn resolve(
        self,
        skeleton: &Skeleton,
        path: &Path,
        text: &str,
    ) -> Result<Footwork, ModelFileError> {
        let at = |offset: usize, message: String| ModelFileError::at(path, text, offset, message);
        let mut settings = FootworkSettings::default();
        if let Some(s) = self.footwork {
            let span = s.span().start;
            let s = s.into_inner();
            let check = |v: Option<f32>, what: &str, lo: f32, hi: f32| match v {
                Some(v) if !(v.is_finite() && (lo..=hi).contains(&v)) => Err(at(
                    span,
                    format!("footwork {what} {v} must lie in [{lo}, {hi}]"),
                )),
                _ => Ok(v),
            };
            if let Some(v) = check(s.weight_shift, "weight_shift", 0.0, 1.0)? {
                settings.weight_shift = v;
            }
            if let Some(v) = check(s.swing_height, "swing_height", 0.04, 1.0)? {
                settings.swing_height_m = v;
            }
            if let Some(v) = check(s.hop_height, "hop_height", 0.0, 1.0)? {
                settings.hop_height_m = v;
            }
            if let Some(v) = check(s.max_turn, "max_turn", 0.0, 180.0)? {
                settings.max_turn_rad = v.to_radians();
            }
        }

        let joint = |name: &Spanned<String>| {
            skeleton.find(name.get_ref()).ok_or_else(|| {
                let hint = nearest(
                    name.get_ref(),
                    skeleton.joints().iter().map(|j| j.name.as_str()),
                )
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
                at(
                    name.span().start,
                    format!("unknown joint `{}`{hint}", name.get_ref()),
                )
            })
        };
        let mut legs = Vec::with_capacity(self.legs.len());
        for spanned in self.legs {
            let span = spanned.span().start;
            let l = spanned.into_inner();
            if legs.iter().any(|x: &LegSpec| x.name == *l.name.get_ref()) {
                return Err(at(
                    span,
                    format!("duplicate leg name `{}`", l.name.get_ref()),
                ));
            }
            let foot = joint(&l.foot)?;
            let hip = match &l.hip {
                Some(h) => joint(h)?,
                None => hip_above(skeleton, foot),
            };
            let spec = LegSpec {
                name: l.name.into_inner(),
                hip,
                foot,
            };
            Leg::new(skeleton, &spec).map_err(|e| at(span, e.to_string()))?;
            legs.push(spec);
        }
        if legs.is_empty() {
            legs = detect(skeleton);
        }
        let mirror_of = mirrors(&legs);

        let mut steps: Vec<Step> = Vec::with_capacity(self.steps.len());
        for spanned in self.steps {
            let span = spanned.span().start;
            let step = resolve_step(spanned.into_inner(), &legs, &at)?;
            if steps.iter().any(|s| s.name == step.name) {
                return Err(at(span, format!("duplicate step name `{}`", step.name)));
            }
            steps.push(step);
        }
        Ok(Footwork {
            settings,
            legs,
            mirror_of,
            steps,
        })
    }
}

fn resolve_step(
    s: StepToml,
    legs: &[LegSpec],
    at: &impl Fn(usize, String) -> ModelFileError,
) -> Result<Step, ModelFileError> {
    let name = s.name.get_ref().clone();
    let beats = *s.beats.get_ref();
    if !(1..=64).contains(&beats) {
        return Err(at(
            s.beats.span().start,
            format!("step `{name}`: beats {beats} must be a whole number from 1 to 64"),
        ));
    }
    let bounce_m = match &s.bounce {
        Some(b) if !(b.get_ref().is_finite() && (0.0..=0.2).contains(b.get_ref())) => {
            return Err(at(
                b.span().start,
                format!("step `{name}`: bounce must lie in [0, 0.2] metres"),
            ));
        }
        Some(b) => *b.get_ref(),
        None => 0.0,
    };
    let bounce_on = match &s.bounce_on {
        None => BounceOn::Beat,
        Some(b) => match b.get_ref().as_str() {
            "beat" => BounceOn::Beat,
            "offbeat" => BounceOn::Offbeat,
            other => {
                return Err(at(
                    b.span().start,
                    format!("step `{name}`: bounce_on `{other}` must be `beat` or `offbeat`"),
                ));
            }
        },
    };
    let mut moves = Vec::with_capacity(s.moves.len());
    for spanned in s.moves {
        let span = spanned.span().start;
        let m = resolve_move(spanned.into_inner(), span, &name, beats as f64, legs, at)?;
        moves.push((span, m));
    }
    moves.sort_by(|a, b| a.1.land_beats.total_cmp(&b.1.land_beats));
    // A foot's moves must not overlap: each lifts after its previous landing.
    for (i, (span, m)) in moves.iter().enumerate() {
        if m.kind == MoveKind::Shift {
            continue;
        }
        let lift = m.land_beats - m.swing_beats.unwrap_or(DEFAULT_SWING_BEATS);
        for (_, earlier) in &moves[..i] {
            if earlier.kind != MoveKind::Shift
                && earlier.land_beats > lift
                && let Some(&f) = m.feet.iter().find(|f| earlier.feet.contains(f))
            {
                return Err(at(
                    *span,
                    format!(
                        "step `{name}`: `{}` lifts at beat {lift} before its move landing at \
                         beat {} is done",
                        legs[f].name, earlier.land_beats
                    ),
                ));
            }
        }
    }
    let moves = moves.into_iter().map(|(_, m)| m).collect();
    Ok(Step {
        name,
        description: s.description,
        beats: beats as u32,
        bounce_m,
        bounce_on,
        moves,
    })
}

fn resolve_move(
    m: MoveToml,
    span: usize,
    step: &str,
    beats: f64,
    legs: &[LegSpec],
    at: &impl Fn(usize, String) -> ModelFileError,
) -> Result<Move, ModelFileError> {
    let fail =
        |offset: usize, message: String| Err(at(offset, format!("step `{step}`: {message}")));
    let names: Vec<Spanned<String>> = match (m.foot, m.feet) {
        (Some(f), None) => vec![f],
        (None, Some(f)) if !f.is_empty() => f,
        (None, Some(_)) => return fail(span, "a move's `feet` must name at least one".into()),
        (Some(_), Some(_)) => return fail(span, "a move gives `foot` or `feet`, not both".into()),
        (None, None) => return fail(span, "a move needs `foot` or `feet`".into()),
    };
    let mut feet = Vec::with_capacity(names.len());
    for n in &names {
        let Some(i) = legs.iter().position(|l| l.name == *n.get_ref()) else {
            let hint = nearest(n.get_ref(), legs.iter().map(|l| l.name.as_str()))
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            return fail(
                n.span().start,
                format!("unknown leg `{}`{hint}", n.get_ref()),
            );
        };
        if feet.contains(&i) {
            return fail(n.span().start, format!("`{}` named twice", n.get_ref()));
        }
        feet.push(i);
    }
    let land = *m.land.get_ref();
    if !(land.is_finite() && land >= 0.0 && land <= beats) {
        return fail(
            m.land.span().start,
            format!("land {land} must lie in [0, {beats}] beats"),
        );
    }
    let swing_beats = match &m.swing {
        Some(s) if !(s.get_ref().is_finite() && *s.get_ref() > 0.0 && *s.get_ref() <= 8.0) => {
            return fail(s.span().start, "swing must lie in (0, 8] beats".into());
        }
        s => s.as_ref().map(|s| *s.get_ref()),
    };
    let kind = match (m.hop, m.shift) {
        (true, true) => return fail(span, "a move is a hop or a shift, not both".into()),
        (true, false) => MoveKind::Hop,
        (false, true) => MoveKind::Shift,
        (false, false) => MoveKind::Step,
    };
    if kind == MoveKind::Shift
        && (m.to.is_some()
            || m.turn.is_some()
            || m.pitch.is_some()
            || m.height.is_some()
            || m.via.is_some())
    {
        return fail(
            span,
            "a shift moves no foot: it takes no to, turn, pitch, height or via".into(),
        );
    }
    let to = match &m.to {
        Some(t) if !t.get_ref().iter().all(|v| v.is_finite() && v.abs() <= 2.0) => {
            return fail(t.span().start, "to must be within 2 m of home".into());
        }
        t => t
            .as_ref()
            .map_or(Vec2::ZERO, |t| Vec2::from_array(*t.get_ref())),
    };
    let degrees = |v: &Option<Spanned<f32>>, what: &str, limit: f32| match v {
        Some(d) if !(d.get_ref().is_finite() && d.get_ref().abs() <= limit) => Err(at(
            d.span().start,
            format!("step `{step}`: {what} must lie within ±{limit} degrees"),
        )),
        d => Ok(d.as_ref().map_or(0.0, |d| d.get_ref().to_radians())),
    };
    let turn_rad = degrees(&m.turn, "turn", 360.0)?;
    let pitch_rad = degrees(&m.pitch, "pitch", 60.0)?;
    let height_m = match &m.height {
        Some(h) if !(h.get_ref().is_finite() && (0.04..=1.0).contains(h.get_ref())) => {
            return fail(h.span().start, "height must lie in [0.04, 1] metres".into());
        }
        h => h.as_ref().map(|h| *h.get_ref()),
    };
    let via = match &m.via {
        Some(v)
            if !(v.get_ref().iter().all(|c| c.is_finite() && c.abs() <= 2.0)
                && v.get_ref()[1] >= 0.04) =>
        {
            return fail(
                v.span().start,
                "via must be within 2 m of home and at least 4 cm up".into(),
            );
        }
        v => v.as_ref().map(|v| Vec3::from_array(*v.get_ref())),
    };
    Ok(Move {
        feet,
        kind,
        land_beats: land,
        swing_beats,
        to,
        turn_rad,
        pitch_rad,
        height_m,
        via,
        weight: m.weight.unwrap_or(true),
    })
}

#[cfg(test)]
mod tests;
