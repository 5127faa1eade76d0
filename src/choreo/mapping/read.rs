//! Reading a mapping file: from what serde read ([`super::format`]) to [`MappingRules`], every
//! value checked, with errors at the offending value (file, line and column) and the nearest name
//! for a misspelt posture, style, event kind or drum kind.
//!
//! Touch this when a key gains a check or a rule a new key. Each check happens in the order the
//! keys are listed in the docs, so the first mistake in a rule is the one reported.

use std::path::Path;

use toml::Spanned;

use super::format::{ExtentToml, MappingToml, OverrideToml, RuleToml, SectionToml};
use super::{
    DEFAULT_VELOCITY_RANGE, EVENT_KINDS, EnergyRange, Event, EventKind, Extent, MappingRules,
    OVERRIDE_SOURCE, Override, OverrideTime, Repeats, Rule, Section, StyleChoice, parse_drum_kind,
    parse_mix,
};
use crate::choreo::timeline::parse_layer;
use crate::fsutil::nearest;
use crate::midi::Channel;
use crate::model::file::{Model, ModelFileError};
use crate::pose::Layer;
use crate::pose::pool::MAX_EXTENT;

impl MappingRules {
    /// Reads a mapping file; with `model`, posture names are checked against its pool.
    pub fn load(path: &Path, model: Option<&Model>) -> Result<Self, ModelFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path, model)
    }

    /// Parses mapping text (`path` is only for messages); with `model`, posture names are checked
    /// against its pool.
    pub fn parse(text: &str, path: &Path, model: Option<&Model>) -> Result<Self, ModelFileError> {
        let file: MappingToml =
            toml::from_str(text).map_err(|e| ModelFileError::from_toml(path, text, &e))?;
        Reader {
            path,
            text,
            model,
            file_model: file.model.clone(),
        }
        .read(file)
    }
}

/// One file being read: where errors point, and the pool names are checked against.
pub(super) struct Reader<'a> {
    /// The file, for messages.
    path: &'a Path,
    /// Its text, for line and column.
    text: &'a str,
    /// The model whose pool posture names must be in (`None`: unchecked).
    pub(super) model: Option<&'a Model>,
    /// The model the file says it is for, for hints.
    file_model: Option<String>,
}

impl Reader<'_> {
    pub(super) fn err(&self, offset: usize, message: impl Into<String>) -> ModelFileError {
        ModelFileError::at(self.path, self.text, offset, message)
    }

    fn read(&self, file: MappingToml) -> Result<MappingRules, ModelFileError> {
        if let Some(n) = &file.max_run
            && *n.get_ref() == 0
        {
            return Err(self.err(n.span().start, "max_run must be at least 1"));
        }
        let repeats = file.repeats.map_or(Repeats::default(), |r| Repeats {
            copy: r.copy,
            mirror_alternate: r.mirror_alternate,
        });
        let mut sections = Vec::with_capacity(file.sections.len());
        for s in file.sections {
            sections.push(self.section(s)?);
        }
        let mut rules = Vec::with_capacity(file.rules.len());
        for r in file.rules {
            rules.push(self.rule(r)?);
        }
        let mut overrides = Vec::with_capacity(file.overrides.len());
        for o in file.overrides {
            overrides.push(self.override_(o)?);
        }
        let mut steps = Vec::with_capacity(file.steps.len());
        for r in file.steps {
            steps.push(self.step_rule(r)?);
        }
        Ok(MappingRules {
            model: file.model,
            max_run: file.max_run.map(Spanned::into_inner),
            repeats,
            sections,
            rules,
            overrides,
            steps,
            half_time_steps: file.half_time_steps,
        })
    }

    pub(super) fn energy(
        &self,
        min: Option<Spanned<f64>>,
        max: Option<Spanned<f64>>,
        at: usize,
    ) -> Result<EnergyRange, ModelFileError> {
        for e in [&min, &max].into_iter().flatten() {
            if !e.get_ref().is_finite() || *e.get_ref() < 0.0 {
                return Err(self.err(e.span().start, "energy must be a number ≥ 0"));
            }
        }
        let range = EnergyRange {
            min: min.map(Spanned::into_inner),
            max: max.map(Spanned::into_inner),
        };
        if let (Some(lo), Some(hi)) = (range.min, range.max)
            && lo > hi
        {
            return Err(self.err(at, format!("min_energy {lo} is above max_energy {hi}")));
        }
        Ok(range)
    }

    fn style(&self, s: Option<Spanned<String>>) -> Result<Option<StyleChoice>, ModelFileError> {
        s.map(|s| StyleChoice::parse(s.get_ref()).map_err(|m| self.err(s.span().start, m)))
            .transpose()
    }

    fn section(&self, s: Spanned<SectionToml>) -> Result<Section, ModelFileError> {
        let at = s.span().start;
        let s = s.into_inner();
        let energy = self.energy(s.min_energy, s.max_energy, at)?;
        let extent_scale = match s.extent_scale {
            Some(e)
                if !(e.get_ref().is_finite()
                    && *e.get_ref() > 0.0
                    && *e.get_ref() <= f64::from(MAX_EXTENT)) =>
            {
                return Err(self.err(
                    e.span().start,
                    format!("extent_scale must be above 0 and at most {MAX_EXTENT}"),
                ));
            }
            Some(e) => e.into_inner(),
            None => 1.0,
        };
        Ok(Section {
            energy,
            style: self.style(s.style)?,
            extent_scale,
        })
    }

    /// Parses one layer string at `offset`, checking the name against the model's pool.
    fn layer(&self, text: &str, offset: usize) -> Result<Layer, ModelFileError> {
        let layer = parse_layer(text).map_err(|m| self.err(offset, m))?;
        self.check_name(&layer.posture, offset)?;
        Ok(layer)
    }

    fn mix(&self, s: &Spanned<String>) -> Result<Vec<Layer>, ModelFileError> {
        let at = s.span().start;
        let layers = parse_mix(s.get_ref()).map_err(|m| self.err(at, m))?;
        for l in &layers {
            self.check_name(&l.posture, at)?;
        }
        Ok(layers)
    }

    fn check_name(&self, name: &str, offset: usize) -> Result<(), ModelFileError> {
        let Some(model) = self.model else {
            return Ok(());
        };
        let Err(unknown) = model.pool.require(name) else {
            return Ok(());
        };
        let target = model.skeleton.name();
        let hint = match (&unknown.suggestion, &self.file_model) {
            (Some(s), _) => format!(" (did you mean `{s}`?)"),
            (None, Some(m)) if m != target => {
                format!(" (this mapping is for model `{m}`, not `{target}`)")
            }
            (None, _) => format!("; see `pirouette postures {target}`"),
        };
        Err(self.err(
            offset,
            format!("unknown posture `{name}` in the pool of `{target}`{hint}"),
        ))
    }

    fn rule(&self, r: Spanned<RuleToml>) -> Result<Rule, ModelFileError> {
        let at = r.span().start;
        let r = r.into_inner();
        let kind = self.event_kind(&r.on)?;
        self.check_filter_keys(kind, &r)?;
        let event = self.event(kind, &r, at)?;
        if let Some(n) = &r.name
            && n.get_ref() == OVERRIDE_SOURCE
        {
            return Err(self.err(
                n.span().start,
                format!("`{OVERRIDE_SOURCE}` is reserved for overrides; name the rule otherwise"),
            ));
        }
        let bars = self.bars(&r.bars)?;
        let moves = self.moves(&r, at)?;
        let extent = self.extent(&r)?;
        Ok(Rule {
            name: r.name.map(Spanned::into_inner),
            event,
            bars,
            moves,
            extent,
            style: self.style(r.style)?,
            mirror_alternate: r.mirror_alternate,
            priority: r.priority,
            snap: r.snap.unwrap_or(true),
            per_beat: self.positive(&r.per_beat, "per_beat")?,
        })
    }

    /// The kind `on = "…"` names, suggesting the nearest for a typo.
    fn event_kind(&self, on: &Spanned<String>) -> Result<EventKind, ModelFileError> {
        let name = on.get_ref().as_str();
        EventKind::from_name(name).ok_or_else(|| {
            let hint = nearest(name, EVENT_KINDS)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            self.err(
                on.span().start,
                format!(
                    "unknown event `{name}`{hint}; events: {}",
                    EVENT_KINDS.join(", ")
                ),
            )
        })
    }

    /// The first filter key set that `kind` does not take is an error at its value.
    fn check_filter_keys(&self, kind: EventKind, r: &RuleToml) -> Result<(), ModelFileError> {
        let allowed = kind.keys();
        for (key, offset) in r.filter_keys() {
            if let Some(offset) = offset
                && !allowed.contains(&key)
            {
                let names: Vec<&str> = allowed.iter().map(|k| k.name()).collect();
                return Err(self.err(
                    offset,
                    format!(
                        "`{}` does not apply to `on = \"{}\"` (it takes {})",
                        key.name(),
                        kind.name(),
                        names.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The event of a rule on `kind` (its filter keys already checked), filters at their defaults
    /// where unset.
    fn event(&self, kind: EventKind, r: &RuleToml, at: usize) -> Result<Event, ModelFileError> {
        let every = || self.positive(&r.every, "every");
        let offset = r.offset.as_ref().map_or(0, |s| *s.get_ref());
        Ok(match kind {
            EventKind::Beat => Event::Beat {
                every: every()?,
                offset,
            },
            EventKind::Downbeat => Event::Downbeat {
                every: every()?,
                offset,
            },
            EventKind::Bar => Event::Bar {
                every: every()?,
                offset,
                beat: self.positive(&r.beat, "beat")?,
            },
            EventKind::Note => {
                let channel = match &r.channel {
                    Some(c) if !(1..=16).contains(c.get_ref()) => {
                        return Err(self.err(c.span().start, "channel must be 1–16"));
                    }
                    Some(c) => Channel::new(*c.get_ref() - 1),
                    None => None,
                };
                let pitch = match &r.pitch {
                    Some(p) if p.get_ref()[0] > p.get_ref()[1] || p.get_ref()[1] > 127 => {
                        return Err(self.err(
                            p.span().start,
                            "pitch must be [lowest, highest] keys, 0–127, lowest first",
                        ));
                    }
                    Some(p) => *p.get_ref(),
                    None => [0, 127],
                };
                Event::Note {
                    channel,
                    pitch,
                    min_velocity: self.min_velocity(&r.min_velocity)?,
                }
            }
            EventKind::Drum => {
                let Some(k) = &r.kind else {
                    return Err(self.err(
                        at,
                        "a drum rule needs `kind` (kick, snare, hihat, cymbal, tom, other)",
                    ));
                };
                Event::Drum {
                    kind: parse_drum_kind(k.get_ref()).map_err(|m| self.err(k.span().start, m))?,
                    min_velocity: self.min_velocity(&r.min_velocity)?,
                }
            }
            EventKind::Phrase => Event::Phrase {
                repeated: r.repeated.as_ref().map(|s| *s.get_ref()),
            },
            EventKind::Section => Event::Section {
                energy: self.energy(r.min_energy.clone(), r.max_energy.clone(), at)?,
            },
        })
    }

    /// A count that must be at least 1 (1 where unset).
    fn positive(&self, v: &Option<Spanned<u32>>, key: &str) -> Result<u32, ModelFileError> {
        match v {
            Some(s) if *s.get_ref() == 0 => {
                Err(self.err(s.span().start, format!("{key} must be at least 1")))
            }
            Some(s) => Ok(*s.get_ref()),
            None => Ok(1),
        }
    }

    /// `min_velocity`, 0–127 (1 where unset).
    fn min_velocity(&self, v: &Option<Spanned<u8>>) -> Result<u8, ModelFileError> {
        match v {
            Some(s) if *s.get_ref() > 127 => {
                Err(self.err(s.span().start, "min_velocity must be 0–127"))
            }
            Some(s) => Ok(*s.get_ref()),
            None => Ok(1),
        }
    }

    /// `bars = [first, last]`, counting from 1.
    pub(super) fn bars(
        &self,
        bars: &Option<Spanned<[usize; 2]>>,
    ) -> Result<Option<[usize; 2]>, ModelFileError> {
        Ok(match bars {
            Some(b) if b.get_ref()[0] == 0 || b.get_ref()[0] > b.get_ref()[1] => {
                return Err(self.err(
                    b.span().start,
                    "bars must be [first, last], counting from 1, first ≤ last",
                ));
            }
            Some(b) => Some(*b.get_ref()),
            None => None,
        })
    }

    /// The mixes of `postures` (one) or `cycle` (in turn), names checked against the pool.
    fn moves(&self, r: &RuleToml, at: usize) -> Result<Vec<Vec<Layer>>, ModelFileError> {
        Ok(match (&r.postures, &r.cycle) {
            (Some(_), Some(c)) => {
                return Err(self.err(
                    c.first().map_or(at, |s| s.span().start),
                    "a rule takes `postures` (one mix) or `cycle` (mixes in turn), not both",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    at,
                    "a rule needs `postures` (one mix) or `cycle` (mixes in turn)",
                ));
            }
            (Some(p), None) => {
                let mut mix = Vec::with_capacity(p.len());
                for s in p {
                    mix.push(self.layer(s.get_ref(), s.span().start)?);
                }
                vec![mix]
            }
            (None, Some(c)) if c.is_empty() => {
                return Err(self.err(at, "`cycle` needs at least one mix"));
            }
            (None, Some(c)) => c.iter().map(|s| self.mix(s)).collect::<Result<_, _>>()?,
        })
    }

    /// `extent` (a number or `"velocity"`) and `velocity_range`.
    fn extent(&self, r: &RuleToml) -> Result<Extent, ModelFileError> {
        Ok(match (&r.extent, &r.velocity_range) {
            (Some(e), range) => {
                match e.get_ref() {
                    ExtentToml::Number(c) => {
                        if let Some(v) = range {
                            return Err(self.err(
                                v.span().start,
                                "`velocity_range` needs `extent = \"velocity\"`",
                            ));
                        }
                        if !(c.is_finite() && (0.0..=f64::from(MAX_EXTENT)).contains(c)) {
                            return Err(self.err(
                                e.span().start,
                                format!("extent must be between 0 and {MAX_EXTENT}"),
                            ));
                        }
                        Extent::Constant(*c)
                    }
                    ExtentToml::Word(w) if w == "velocity" => {
                        let range = match range {
                            Some(v) => {
                                let [lo, hi] = *v.get_ref();
                                let ok = |x: f64| {
                                    x.is_finite() && (0.0..=f64::from(MAX_EXTENT)).contains(&x)
                                };
                                if !(ok(lo) && ok(hi)) {
                                    return Err(self.err(
                                    v.span().start,
                                    format!("velocity_range extents must be between 0 and {MAX_EXTENT}"),
                                ));
                                }
                                [lo, hi]
                            }
                            None => DEFAULT_VELOCITY_RANGE,
                        };
                        Extent::Velocity { range }
                    }
                    ExtentToml::Word(w) => {
                        return Err(self.err(
                            e.span().start,
                            format!("extent must be a number or \"velocity\", not \"{w}\""),
                        ));
                    }
                }
            }
            (None, Some(v)) => {
                return Err(self.err(
                    v.span().start,
                    "`velocity_range` needs `extent = \"velocity\"`",
                ));
            }
            (None, None) => Extent::Constant(1.0),
        })
    }

    fn override_(&self, o: Spanned<OverrideToml>) -> Result<Override, ModelFileError> {
        let at = o.span().start;
        let o = o.into_inner();
        let when = match (&o.bar, &o.beat, &o.time_s) {
            (Some(bar), beat, None) => {
                if *bar.get_ref() == 0 {
                    return Err(self.err(bar.span().start, "bar counts from 1"));
                }
                let beat = match beat {
                    Some(b) if *b.get_ref() == 0 => {
                        return Err(self.err(b.span().start, "beat counts from 1"));
                    }
                    Some(b) => *b.get_ref(),
                    None => 1,
                };
                OverrideTime::Beat {
                    bar: *bar.get_ref(),
                    beat,
                }
            }
            (None, None, Some(t)) => {
                if !(t.get_ref().is_finite() && *t.get_ref() >= 0.0) {
                    return Err(self.err(t.span().start, "time_s must be a time ≥ 0"));
                }
                OverrideTime::Time(*t.get_ref())
            }
            (None, Some(b), None) => {
                return Err(self.err(b.span().start, "an override with `beat` needs `bar`"));
            }
            (Some(_), _, Some(t)) | (None, Some(_), Some(t)) => {
                return Err(self.err(
                    t.span().start,
                    "an override lands at `bar`/`beat` or at `time_s`, not both",
                ));
            }
            (None, None, None) => {
                return Err(self.err(at, "an override needs `bar` (and `beat`) or `time_s`"));
            }
        };
        let mut layers = Vec::with_capacity(o.postures.len());
        for s in &o.postures {
            layers.push(self.layer(s.get_ref(), s.span().start)?);
        }
        Ok(Override {
            at: when,
            layers,
            style: self.style(o.style)?,
        })
    }
}
