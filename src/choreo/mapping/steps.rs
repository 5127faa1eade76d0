//! Step rules in a mapping file (`[[steps]]`): the TOML form of a [`StepRule`], its writer and
//! its reader, which checks every step name against the model's footwork.
//!
//! Touch this when step rules gain a key. What a step rule means is in [`super::StepRule`]; the
//! file's example is in [`super::format`].

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::read::Reader;
use super::{EnergyRange, StepRule};
use crate::fsutil::nearest;
use crate::model::file::ModelFileError;

/// One `[[steps]]` entry as written.
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StepRuleToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    steps: Spanned<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bars: Option<Spanned<[usize; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_energy: Option<Spanned<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mirror_alternate: Option<bool>,
}

/// `rule` as the file writes it.
pub(super) fn step_rule_toml(rule: &StepRule) -> Spanned<StepRuleToml> {
    let at = |v: f64| Spanned::new(0..0, v);
    Spanned::new(
        0..0,
        StepRuleToml {
            name: rule.name.clone(),
            steps: Spanned::new(0..0, rule.steps.join(" | ")),
            bars: rule.bars.map(|b| Spanned::new(0..0, b)),
            min_energy: rule.energy.min.map(at),
            max_energy: rule.energy.max.map(at),
            mirror_alternate: (!rule.mirror_alternate).then_some(false),
        },
    )
}

/// The step names of `text` (`"a | b"`), in order; an error for an empty name.
pub fn parse_steps(text: &str) -> Result<Vec<String>, String> {
    text.split('|')
        .map(|s| {
            let s = s.trim();
            if s.is_empty() {
                Err(format!("`{text}`: an empty step name"))
            } else {
                Ok(s.to_owned())
            }
        })
        .collect()
}

impl Reader<'_> {
    /// Reads one step rule, its names checked against the model's footwork where there is a
    /// model.
    pub(super) fn step_rule(&self, r: Spanned<StepRuleToml>) -> Result<StepRule, ModelFileError> {
        let at = r.span().start;
        let r = r.into_inner();
        let steps_at = r.steps.span().start;
        let steps = parse_steps(r.steps.get_ref()).map_err(|m| self.err(steps_at, m))?;
        if let Some(model) = self.model {
            let known: Vec<&str> = model
                .footwork
                .as_ref()
                .map(|f| f.steps.iter().map(|s| s.name.as_str()).collect())
                .unwrap_or_default();
            for name in &steps {
                if known.contains(&name.as_str()) {
                    continue;
                }
                let target = model.skeleton.name();
                let message = if known.is_empty() {
                    format!("model `{target}` has no steps (it dances on the spot)")
                } else {
                    let hint = nearest(name, known.iter().copied())
                        .map(|s| format!(" (did you mean `{s}`?)"))
                        .unwrap_or_default();
                    format!(
                        "unknown step `{name}` of `{target}`{hint}; its steps: {}",
                        known.join(", ")
                    )
                };
                return Err(self.err(steps_at, message));
            }
        }
        let energy: EnergyRange = self.energy(r.min_energy, r.max_energy, at)?;
        Ok(StepRule {
            name: r.name,
            steps,
            bars: self.bars(&r.bars)?,
            energy,
            mirror_alternate: r.mirror_alternate.unwrap_or(true),
        })
    }
}
