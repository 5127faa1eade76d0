//! The session's edits to the dance and its rules: putting, moving and deleting keyframes,
//! planning a range again, replacing the rules, and saving or reloading both.
//!
//! Touch this for what a timeline or mapping edit does to the document. Every edit marks the
//! dance unsaved and hands the engine a fresh performer.

use std::ops::Range;
use std::path::PathBuf;

use anyhow::Context as _;

use super::Session;
use super::plan::timeline_path_for;
use crate::choreo::mapping::{OVERRIDE_SOURCE, Rule, mapping_path_for};
use crate::choreo::schedule;
use crate::choreo::send::assign_send_times;
use crate::choreo::timeline::{Keyframe, Timeline};
use crate::physics::elastic::Style;
use crate::pose::Layer;

impl Session {
    /// Puts a keyframe of `layers` landing at `time_s` (a manual override: regenerating keeps it),
    /// replacing one within 10 ms of it; returns its index in the timeline.
    pub fn assign(
        &mut self,
        time_s: f64,
        layers: Vec<Layer>,
        style: Option<Style>,
    ) -> anyhow::Result<usize> {
        self.timeline
            .keyframes
            .retain(|k| (k.time_s - time_s).abs() >= 0.01);
        let keyframe = Keyframe {
            time_s,
            send_s: time_s,
            layers,
            style,
            source: OVERRIDE_SOURCE.to_owned(),
        };
        self.timeline.keyframes.push(keyframe);
        let index = self.resort_and_send(time_s);
        self.edited()?;
        Ok(index)
    }

    /// Moves keyframe `index` to land at `time_s` (it becomes an override); returns its new index.
    pub fn move_keyframe(&mut self, index: usize, time_s: f64) -> anyhow::Result<usize> {
        let Some(k) = self.timeline.keyframes.get_mut(index) else {
            anyhow::bail!("no keyframe {index}");
        };
        let time_s = time_s.max(0.0);
        k.time_s = time_s;
        k.source = OVERRIDE_SOURCE.to_owned();
        let index = self.resort_and_send(time_s);
        self.edited()?;
        Ok(index)
    }

    /// Deletes keyframe `index`.
    pub fn delete_keyframe(&mut self, index: usize) -> anyhow::Result<()> {
        if index < self.timeline.keyframes.len() {
            self.timeline.keyframes.remove(index);
            self.edited()?;
        }
        Ok(())
    }

    /// Replaces the dance for keyframes landing in `range_s` with a fresh plan from the rules,
    /// keeping manual overrides (see [`schedule::regenerate`]).
    pub fn regenerate(&mut self, range_s: Range<f64>) -> anyhow::Result<()> {
        let Some(song) = &self.song else {
            anyhow::bail!("open a song first");
        };
        self.timeline = schedule::regenerate(
            &self.timeline,
            range_s,
            &song.score,
            &self.model,
            Some(&self.rules),
        )?;
        self.edited()
    }

    /// Replaces the rules with `rules` and plans the whole song again from them, keeping
    /// manual overrides. If the new rules cannot be planned, the old ones stay (the rules are
    /// still marked unsaved) and the error says why.
    pub fn set_rules(&mut self, rules: Vec<Rule>) -> anyhow::Result<()> {
        let old = std::mem::replace(&mut self.rules.rules, rules);
        let planned = self.rules_edited();
        if planned.is_err() {
            self.rules.rules = old;
        }
        planned
    }

    /// The rules were edited: plan the whole song again from them, keeping manual overrides.
    fn rules_edited(&mut self) -> anyhow::Result<()> {
        self.rules_unsaved = true;
        self.rules.check_postures(&self.model.pool)?;
        let end = self.song_end_s() + 1.0;
        self.regenerate(0.0..end)
    }

    /// Saves the dance (atomically) beside the song.
    pub fn save_timeline(&mut self) -> anyhow::Result<PathBuf> {
        let path = self
            .dance_path
            .clone()
            .or_else(|| self.song.as_ref().map(|s| timeline_path_for(&s.path)))
            .context("no song open: nowhere to save the dance")?;
        self.timeline
            .save(&path)
            .with_context(|| format!("{}: cannot save", path.display()))?;
        self.dance_path = Some(path.clone());
        self.dance_unsaved = false;
        Ok(path)
    }

    /// Saves the rules (atomically) beside the song.
    pub fn save_rules(&mut self) -> anyhow::Result<PathBuf> {
        let path = self
            .rules_path
            .clone()
            .or_else(|| self.song.as_ref().map(|s| mapping_path_for(&s.path)))
            .context("no song open: nowhere to save the rules")?;
        let mut rules = self.rules.clone();
        rules.model = Some(self.model.skeleton.name().to_owned());
        rules
            .save(&path)
            .with_context(|| format!("{}: cannot save", path.display()))?;
        self.rules_path = Some(path.clone());
        self.rules_unsaved = false;
        Ok(path)
    }

    /// Reads the saved dance back (discarding unsaved edits).
    pub fn reload_timeline(&mut self) -> anyhow::Result<()> {
        let path = self
            .dance_path
            .clone()
            .context("the dance has not been saved yet")?;
        let timeline = Timeline::load(&path)?;
        timeline
            .check_postures(&self.model.pool)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        self.timeline = timeline;
        self.dance_unsaved = false;
        self.reload_performer()
    }

    /// Keyframes sorted by landing time, the send time of the one landing at `time_s`
    /// recomputed (the others keep theirs); returns its index in the timeline.
    fn resort_and_send(&mut self, time_s: f64) -> usize {
        let keyframes = &mut self.timeline.keyframes;
        keyframes.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let recompute: Vec<bool> = keyframes.iter().map(|k| k.time_s == time_s).collect();
        assign_send_times(keyframes, &self.model, &recompute);
        self.timeline.sort();
        self.timeline
            .keyframes
            .iter()
            .position(|k| k.time_s == time_s)
            .unwrap_or(0)
    }

    /// The dance was edited: it is unsaved and the engine performs it from now on.
    fn edited(&mut self) -> anyhow::Result<()> {
        self.dance_unsaved = true;
        self.reload_performer()
    }
}
