//! The session's footwork: steps put on, mirrored and taken off the beats of the dance, and the
//! floor plan the dance's steps make (for the view's footprints).
//!
//! Touch this for what a step edit does to the document. Like every dance edit, a step edit marks
//! the dance unsaved and hands the engine a fresh performer, which dances the new steps.

use crate::choreo::floor::{FloorPlan, Stage};
use crate::choreo::mapping::OVERRIDE_SOURCE;
use crate::choreo::perform::floor_plan_of;
use crate::choreo::timeline::{StepKey, Timeline};

use super::Session;
use super::start::scaled_timeline;

/// The floor plan of a dance and what it was made from, so it is made again only when they
/// change.
#[derive(Debug, Default)]
pub(super) struct FloorPlanCache {
    made_from: Option<(String, f64, Timeline)>,
    plan: Option<FloorPlan>,
}

impl Session {
    /// The names of the model's steps, in its vocabulary's order (none for a model that does not
    /// step).
    pub fn step_names(&self) -> Vec<String> {
        self.model
            .footwork
            .as_ref()
            .map(|f| f.steps.iter().map(|s| s.name.clone()).collect())
            .unwrap_or_default()
    }

    /// The stage the dancer keeps to.
    pub fn stage(&self) -> Stage {
        self.settings.stage
    }

    /// The beat grid steps are put on: the dance's own, else the song's beats.
    pub fn step_beats_s(&self) -> Vec<f64> {
        if !self.timeline.beats_s.is_empty() {
            return self.timeline.beats_s.clone();
        }
        self.song
            .as_ref()
            .map(|s| s.score.beats_s().to_vec())
            .unwrap_or_default()
    }

    /// Puts the model's step `name` (mirrored with `mirror`) on the beat nearest `time_s`,
    /// replacing a step that starts on that beat; returns its index among the dance's steps.
    pub fn add_step(&mut self, time_s: f64, name: &str, mirror: bool) -> anyhow::Result<usize> {
        let names = self.step_names();
        if !names.iter().any(|n| n == name) {
            anyhow::bail!(
                "{} has no step `{name}` (its steps: {})",
                self.model.skeleton.name(),
                names.join(", ")
            );
        }
        if self.timeline.beats_s.is_empty() {
            self.timeline.beats_s = self.step_beats_s();
        }
        let Some(beat) = self.timeline.beat_index(time_s) else {
            anyhow::bail!("no beats to put a step on: open a song first");
        };
        let beat_s = self.timeline.beats_s[beat];
        self.timeline
            .steps
            .retain(|s| (s.time_s - beat_s).abs() >= 1e-6);
        self.timeline.steps.push(StepKey {
            time_s: beat_s,
            step: name.to_owned(),
            mirror,
            source: OVERRIDE_SOURCE.to_owned(),
        });
        self.timeline.sort();
        let index = self
            .timeline
            .steps
            .iter()
            .position(|s| s.time_s == beat_s)
            .expect("just put there");
        self.step_edited()?;
        Ok(index)
    }

    /// The step at `time_s`: the one starting on the beat nearest it, else the last one starting
    /// before it.
    pub fn step_at(&self, time_s: f64) -> Option<usize> {
        let steps = &self.timeline.steps;
        self.timeline
            .beat_index(time_s)
            .map(|b| self.timeline.beats_s[b])
            .and_then(|beat_s| steps.iter().position(|s| (s.time_s - beat_s).abs() < 1e-6))
            .or_else(|| steps.iter().rposition(|s| s.time_s <= time_s + 1e-3))
    }

    /// Takes step `index` off the dance.
    pub fn delete_step(&mut self, index: usize) -> anyhow::Result<()> {
        if index >= self.timeline.steps.len() {
            anyhow::bail!("no step {index}");
        }
        self.timeline.steps.remove(index);
        self.step_edited()
    }

    /// Swaps left and right in step `index`.
    pub fn mirror_step(&mut self, index: usize) -> anyhow::Result<()> {
        let Some(step) = self.timeline.steps.get_mut(index) else {
            anyhow::bail!("no step {index}");
        };
        step.mirror = !step.mirror;
        step.source = OVERRIDE_SOURCE.to_owned();
        self.step_edited()
    }

    /// The floor plan of the dance as the engine performs it (none for a model that does not
    /// step), made again when the dance, the model or the tempo changed since it was last asked
    /// for.
    pub fn floor_plan(&mut self) -> Option<&FloorPlan> {
        let stale = self
            .floor_plan
            .made_from
            .as_ref()
            .is_none_or(|(m, scale, t)| {
                *m != self.model_source || *scale != self.tempo_scale || *t != self.timeline
            });
        if stale {
            let timeline = scaled_timeline(&self.timeline, self.tempo_scale);
            self.floor_plan.plan = floor_plan_of(&self.model, &timeline, &self.settings)
                .ok()
                .flatten();
            self.floor_plan.made_from = Some((
                self.model_source.clone(),
                self.tempo_scale,
                self.timeline.clone(),
            ));
        }
        self.floor_plan.plan.as_ref()
    }

    /// A step was edited: the dance is unsaved and the engine dances the new steps.
    fn step_edited(&mut self) -> anyhow::Result<()> {
        self.dance_unsaved = true;
        self.reload_performer()
    }
}
