//! Steps played live: a key bound to a step ([`crate::midi::keymap`]) asks for it, and
//! [`LiveSteps::press`] places it on the beat grid and lays the floor plan again with it. The
//! engine's service thread does this (it allocates) and hands the plan to the real-time thread;
//! a take replays the same presses to record the steps. No threads, no devices.
//!
//! Touch this to change where a live step goes. The rules:
//!
//! * **The grid.** The song's beats when a song plays (its timeline's `beats_s`), else the key
//!   map's tempo from time 0; past its last beat the grid runs on at its last interval, as the
//!   floor plan extrapolates it.
//! * **The next beat.** A step starts on the first beat `B` at or after the press whose every
//!   change to the plan — its first swing's lift, the weight leaving the foot
//!   ([`FloorSettings::shift_s`]) before it, its bounce — comes at least [`LIVE_STEP_GUARD_S`]
//!   after the press, so the plan in force until then is unchanged and swapping in the new one
//!   is seamless. Its landings are on beats, as every step's are.
//! * **Back to back.** A step waits for the live step before it and for a song step in progress
//!   to end; the song's steps that would start during it make way (their own swings must not
//!   have begun either).
//! * **Mirroring.** Each step alternates: its first press is danced as written, the next
//!   mirrored, and so on.
//!
//! One thing this does not keep seamless: with a song's phrases, the floor plan turns the last
//! steps before a phrase start front, so a step added before a phrase start can change the turn
//! of the one before it. Live alone (no phrases) it cannot.

use std::sync::Arc;

use super::floor::{FloorPlan, FloorSettings, Grid, Stage, StepCue};
use super::timeline::{StepKey, Timeline};
use crate::model::file::Model;
use crate::model::footwork::{Footwork, MoveKind};
use crate::physics::legs::Leg;

/// Least time from a press to the first change its step makes, seconds: what the service thread
/// has to lay the new plan and hand it over.
pub const LIVE_STEP_GUARD_S: f64 = 0.03;

/// Beats past the first candidate a press looks for room in before it gives up.
const MAX_WAIT_BEATS: usize = 64;

/// Where the `source` of a live step says it came from.
pub const LIVE_SOURCE: &str = "live";

/// A step placed on the grid, and what made it.
#[derive(Clone, Debug, PartialEq)]
struct Placed {
    cue: StepCue,
    source: String,
}

/// The steps of a performance that takes live steps: the song's, the live ones, and the floor
/// plan they make.
#[derive(Clone, Debug)]
pub struct LiveSteps {
    footwork: Arc<Footwork>,
    legs: Vec<Leg>,
    settings: FloorSettings,
    beats_s: Vec<f64>,
    phrases_s: Vec<f64>,
    /// Every step, the song's and the live ones, by beat.
    placed: Vec<Placed>,
    /// The beat after the last live step (where the next may start).
    live_end: usize,
    /// Per step of the vocabulary: whether its next press is mirrored.
    mirror_next: Vec<bool>,
    plan: Arc<FloorPlan>,
}

impl LiveSteps {
    /// Live steps over `timeline`'s (its steps, beats and phrases; the tempo `tempo_bpm` from
    /// time 0 when it has fewer than two beats) for `model` on `stage`; `None` when the model has
    /// no steps.
    pub fn new(model: &Model, timeline: &Timeline, stage: Stage, tempo_bpm: f64) -> Option<Self> {
        let footwork = model.footwork.as_ref().filter(|f| !f.steps.is_empty())?;
        let beats_s = if timeline.beats_s.len() >= 2 {
            timeline.beats_s.clone()
        } else {
            let period_s = 60.0 / tempo_bpm.clamp(20.0, 400.0);
            vec![0.0, period_s]
        };
        let grid = Timeline {
            beats_s: beats_s.clone(),
            ..Timeline::default()
        };
        let mut placed: Vec<Placed> = timeline
            .steps
            .iter()
            .filter_map(|k| {
                Some(Placed {
                    cue: StepCue {
                        step: footwork.step_index(&k.step)?,
                        beat: grid.beat_index(k.time_s)?,
                        mirror: k.mirror,
                    },
                    source: k.source.clone(),
                })
            })
            .collect();
        placed.sort_by_key(|p| p.cue.beat);
        let legs = footwork.solver_legs(&model.skeleton);
        let settings = FloorSettings {
            stage,
            ..FloorSettings::default()
        };
        let plan = lay(
            footwork,
            &legs,
            &placed,
            &beats_s,
            &timeline.phrases_s,
            &settings,
        );
        Some(Self {
            footwork: Arc::clone(footwork),
            legs,
            settings,
            beats_s,
            phrases_s: timeline.phrases_s.clone(),
            placed,
            live_end: 0,
            mirror_next: vec![false; footwork.steps.len()],
            plan,
        })
    }

    /// The floor plan with every step placed so far.
    pub fn plan(&self) -> &Arc<FloorPlan> {
        &self.plan
    }

    /// The beat grid the steps are on (the song's, or two beats of the tempo).
    pub fn beats_s(&self) -> &[f64] {
        &self.beats_s
    }

    /// Time of (fractional) beat `beat`, seconds, extrapolated past the grid as the floor plan
    /// does.
    pub fn beat_time_s(&self, beat: f64) -> f64 {
        Grid(&self.beats_s).time(beat)
    }

    /// Step `step` (an index into the footwork's steps) pressed at song time `press_s`: placed on
    /// the next beat it fits (see the module docs), mirrored on alternate presses, and the plan
    /// laid again. The cue placed, or `None` for an unknown step or one with no room within
    /// [`MAX_WAIT_BEATS`].
    pub fn press(&mut self, step: usize, press_s: f64) -> Option<StepCue> {
        let beats = self.footwork.steps.get(step)?.beats.max(1) as usize;
        let earliest_s = press_s + LIVE_STEP_GUARD_S;
        let first = self.first_beat_at_or_after(press_s).max(self.live_end);
        let beat = (first..first + MAX_WAIT_BEATS).find(|&b| self.fits(step, b, earliest_s))?;
        let cue = StepCue {
            step,
            beat,
            mirror: self.mirror_next[step],
        };
        self.mirror_next[step] = !cue.mirror;
        self.placed
            .retain(|p| !(beat..beat + beats).contains(&p.cue.beat));
        let at = self.placed.partition_point(|p| p.cue.beat < beat);
        self.placed.insert(
            at,
            Placed {
                cue,
                source: LIVE_SOURCE.into(),
            },
        );
        self.live_end = beat + beats;
        self.plan = lay(
            &self.footwork,
            &self.legs,
            &self.placed,
            &self.beats_s,
            &self.phrases_s,
            &self.settings,
        );
        Some(cue)
    }

    /// Every step placed, as the timeline's steps on a beat grid long enough for them: a take's
    /// timeline written with these plays the same floor plan.
    pub fn write_steps(&self, timeline: &mut Timeline) {
        let names = &self.footwork.steps;
        timeline.steps = self
            .placed
            .iter()
            .map(|p| StepKey {
                time_s: self.beat_time_s(p.cue.beat as f64),
                step: names[p.cue.step].name.clone(),
                mirror: p.cue.mirror,
                source: p.source.clone(),
            })
            .collect();
        let last = self
            .placed
            .iter()
            .map(|p| p.cue.beat + names[p.cue.step].beats as usize + 1)
            .max()
            .unwrap_or(0);
        let mut beats_s = self.beats_s.clone();
        for i in beats_s.len()..=last {
            beats_s.push(self.beat_time_s(i as f64));
        }
        timeline.beats_s = beats_s;
        timeline.phrases_s.clone_from(&self.phrases_s);
    }

    /// The first beat at or after `time_s` (within a microsecond).
    fn first_beat_at_or_after(&self, time_s: f64) -> usize {
        let b = &self.beats_s;
        let n = b.len();
        if time_s <= b[n - 1] + 1e-6 {
            return b.partition_point(|&t| t < time_s - 1e-6);
        }
        let span = b[n - 1] - b[n - 2];
        let past = ((time_s - 1e-6 - b[n - 2]) / span).ceil().max(0.0) as usize;
        let mut beat = n - 2 + past;
        while self.beat_time_s(beat as f64) < time_s - 1e-6 {
            beat += 1;
        }
        beat
    }

    /// Whether step `step` can start on beat `beat` with nothing changing before `earliest_s`: no
    /// song step still running then, and neither its changes nor those of the song steps it
    /// displaces coming earlier.
    fn fits(&self, step: usize, beat: usize, earliest_s: f64) -> bool {
        let steps = &self.footwork.steps;
        let beats = steps[step].beats.max(1) as usize;
        let running = self
            .placed
            .iter()
            .any(|p| p.cue.beat < beat && p.cue.beat + steps[p.cue.step].beats as usize > beat);
        if running || self.first_change_s(step, beat) < earliest_s {
            return false;
        }
        self.placed
            .iter()
            .filter(|p| (beat..beat + beats).contains(&p.cue.beat))
            .all(|p| self.first_change_s(p.cue.step, p.cue.beat) >= earliest_s)
    }

    /// The first time step `step` started on beat `beat` changes the plan, seconds: its earliest
    /// lift less the weight's shift off the foot, a weight shift's start, or its first bounce's,
    /// timed by the floor plan's own rules ([`Grid`]).
    fn first_change_s(&self, step: usize, beat: usize) -> f64 {
        let s = &self.settings;
        let grid = Grid(&self.beats_s);
        let b0 = beat as f64;
        let st = &self.footwork.steps[step];
        let mut first = grid.time(b0);
        for m in &st.moves {
            let lift_s = grid.wanted_lift_s(b0, m, s);
            let change_s = match m.kind {
                MoveKind::Step => lift_s - s.shift_s,
                MoveKind::Hop | MoveKind::Shift => lift_s,
            };
            first = first.min(change_s);
        }
        if st.bounce_m > 0.0 {
            let bump = grid.bounce(b0, st.bounce_on, st.bounce_m);
            first = first.min(bump.centre_s - bump.half_width_s);
        }
        first
    }
}

/// The floor plan of the steps `placed`.
fn lay(
    footwork: &Footwork,
    legs: &[Leg],
    placed: &[Placed],
    beats_s: &[f64],
    phrases_s: &[f64],
    settings: &FloorSettings,
) -> Arc<FloorPlan> {
    let cues: Vec<StepCue> = placed.iter().map(|p| p.cue).collect();
    Arc::new(FloorPlan::new(
        footwork, legs, &cues, beats_s, phrases_s, settings,
    ))
}

#[cfg(test)]
mod tests;
