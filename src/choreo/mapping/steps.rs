//! Step rules in a mapping file (`[[steps]]`): reading one (its TOML form is in [`super::format`]),
//! with every step name checked against the model's footwork.
//!
//! Touch this when step rules gain a key. What a step rule means is in [`super::StepRule`]; the
//! file's example is in [`super::format`].

use toml::Spanned;

use super::format::StepRuleToml;
use super::read::Reader;
use super::{EnergyRange, StepRule};
use crate::fsutil::nearest;
use crate::model::file::ModelFileError;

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
