//! Planning a song's dance: [`plan`] finds the rules (the `--mapping` file, the song's own
//! `.map.toml`, or the auto-choreographer's) and schedules them into a [`Plan`].
//!
//! Touch this to change where a song's rules come from. The scheduling itself is
//! [`super::schedule`]'s; the rules' format is [`super::mapping`]'s.

use std::path::{Path, PathBuf};

use super::auto;
use super::mapping::{MappingRules, find_mapping};
use super::schedule::{ScheduleError, schedule};
use super::timeline::Timeline;
use crate::midi::Score;
use crate::model::file::{Model, ModelFileError};

/// A planned dance: the timeline, the rules it was scheduled from, and the file they came from.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The keyframes, with the song's path filled in.
    pub timeline: Timeline,
    /// The rules used.
    pub rules: MappingRules,
    /// The mapping file the rules were read from (`None`: the auto-choreographer wrote them).
    pub mapping: Option<PathBuf>,
}

/// Why a song could not be planned: its mapping file, or scheduling it.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The mapping file could not be read or is invalid.
    #[error(transparent)]
    Mapping(#[from] ModelFileError),
    /// The rules do not fit the score or the model.
    #[error("{origin}: {source}")]
    Schedule {
        /// The mapping file, or `auto-choreography`.
        origin: String,
        /// What went wrong.
        source: ScheduleError,
    },
}

/// Plans a dance for `score`: the rules from `mapping`, else from the song's own `.map.toml` (see
/// [`choose_mapping`]), else from the auto-choreographer, scheduled on the score. Posture names in
/// a mapping file are checked against the model's pool, with the file's line.
pub fn plan(
    score: &Score,
    model: &Model,
    song: Option<&Path>,
    mapping: Option<&Path>,
) -> Result<Plan, PlanError> {
    let file = choose_mapping(model, song, mapping);
    let rules = match &file {
        Some(path) => MappingRules::load(path, Some(model))?,
        None => auto::choreograph(score, model),
    };
    let mut timeline = schedule(score, model, &rules).map_err(|source| PlanError::Schedule {
        origin: file.as_ref().map_or_else(
            || "auto-choreography".to_owned(),
            |p| p.display().to_string(),
        ),
        source,
    })?;
    timeline.song = song.map(Path::to_path_buf);
    Ok(Plan {
        timeline,
        rules,
        mapping: file,
    })
}

/// The mapping file [`plan`] uses: `mapping` when given; else the song's own `NAME.map.toml`
/// ([`find_mapping`]) unless it says it is for another model (`model = "…"`), so that a song's
/// mapping for the human does not stop the lily from dancing it; else none (auto-choreography).
/// A song's mapping that does not parse is still chosen, so that its error is reported.
pub fn choose_mapping(
    model: &Model,
    song: Option<&Path>,
    mapping: Option<&Path>,
) -> Option<PathBuf> {
    if let Some(path) = mapping {
        return Some(path.to_path_buf());
    }
    let path = find_mapping(song?)?;
    let text = std::fs::read_to_string(&path).ok()?;
    match MappingRules::parse(&text, &path, None) {
        Ok(rules)
            if rules
                .model
                .as_deref()
                .is_some_and(|m| m != model.skeleton.name()) =>
        {
            None
        }
        _ => Some(path),
    }
}
