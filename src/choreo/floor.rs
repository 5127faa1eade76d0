//! The floor plan: where a dancer's feet go. [`FloorPlan::new`] lays a sequence of steps on the
//! beats of a song — each foot's planted places and swings, the weight on each foot, the bounce —
//! and [`FloorPlan::at`] gives the [`Stance`] at any instant for the footing to stand the body on.
//!
//! Touch this to change how steps become a path over the stage. The rules:
//!
//! * **Landings are on the beat.** A move landing on beat `b` of a step placed on beat `B` touches
//!   down exactly at beat `B + b` of the grid (fractional beats interpolate it). It lifts its swing
//!   earlier ([`swing`]), never before time 0 nor before the same foot's last landing plus
//!   [`FloorSettings::min_stance_s`]; a move that cannot swing for [`FloorSettings::shortest_swing_s`]
//!   is dropped (and counted).
//! * **The stance frame.** A step's targets are its moves' offsets from each foot's home, in the
//!   frame the step starts in; the next step's frame sits at the mean of where the feet ended,
//!   facing their mean yaw.
//! * **The weight.** A foot's weight leaves it over [`FloorSettings::shift_s`] before it lifts
//!   (not for a hop) and comes back after a landing with weight; a shift moves it onto the named
//!   feet. The body's centre is the centre of the feet moved the footwork's `weight_shift` of
//!   the way towards the weighted centre of the feet carrying weight.
//! * **Facing.** The body faces the mean of its feet's yaws. The last
//!   [`FloorSettings::facing_steps`] steps before each phrase start are turned (at most the
//!   footwork's `max_turn` each) so that the dancer faces the front (+Z) as the phrase
//!   starts.
//! * **The stage.** A step that would take the body's centre nearer the stage's edge than
//!   [`FloorSettings::margin_m`] is mirrored if that keeps it inside, else turned (at most the
//!   maximum turn) so that it travels towards the stage's centre.
//! * **Height.** The body dips by each step's bounce on (or between) the beats and rises with its
//!   feet when none is on the floor (a hop).
//!
//! Building allocates; [`FloorPlan::at`] allocates nothing and, with a [`FloorCursor`] walking
//! forward through time, costs a few dozen arithmetic operations a foot.

pub mod swing;

use glam::{Quat, Vec2, Vec3};

use crate::model::footwork::{BounceOn, DEFAULT_SWING_BEATS, Footwork, Move, MoveKind, Step};
use crate::physics::footing::{FootState, Stance};
use crate::physics::legs::{FootTarget, Leg};
use swing::{Bump, Place, Swing, eased};

/// How much weight the centre of the feet carries of its own when the body's support is found.
const CENTRE_WEIGHT: f32 = 0.02;

/// A rectangle of floor the dancer stays on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage {
    /// Its centre (`x`, `z`), metres.
    pub centre: Vec2,
    /// Its width along `x`, metres.
    pub width_m: f32,
    /// Its depth along `z`, metres.
    pub depth_m: f32,
}

impl Default for Stage {
    /// 4 m × 4 m around the origin.
    fn default() -> Self {
        Self {
            centre: Vec2::ZERO,
            width_m: 4.0,
            depth_m: 4.0,
        }
    }
}

impl Stage {
    /// Whether `p` lies at least `margin_m` inside the edges.
    pub fn contains(&self, p: Vec2, margin_m: f32) -> bool {
        let d = (p - self.centre).abs();
        d.x <= 0.5 * self.width_m - margin_m && d.y <= 0.5 * self.depth_m - margin_m
    }
}

/// How a floor plan is laid. Defaults suit every built-in model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorSettings {
    /// The stage.
    pub stage: Stage,
    /// How far inside the stage's edges the body's centre stays, metres.
    pub margin_m: f32,
    /// A swinging foot moves over the floor only this high above it, metres: the foot-skate
    /// measure counts feet within 3 cm of the floor, and 5 mm more keeps rounding out of it.
    pub clearance_m: f32,
    /// Height of the floor, metres.
    pub floor_y_m: f32,
    /// A move's default swing (0.6 beat) is kept within `[min_swing_s, max_swing_s]`.
    pub min_swing_s: f64,
    /// See [`FloorSettings::min_swing_s`].
    pub max_swing_s: f64,
    /// A move whose foot cannot swing this long is dropped, seconds.
    pub shortest_swing_s: f64,
    /// Least time a foot stays down between landing and lifting again, seconds.
    pub min_stance_s: f64,
    /// How long the weight takes to leave or settle on a foot, seconds.
    pub shift_s: f64,
    /// How many steps before a phrase start turn the dancer to face the front.
    pub facing_steps: usize,
}

impl Default for FloorSettings {
    /// A 4 m stage with a 0.5 m margin; 3.5 cm clearance; default swings of 0.15–0.5 s, none
    /// shorter than 0.1 s; feet down at least 50 ms; weight moving over 0.15 s; the last two
    /// steps of a phrase turn the dancer front.
    fn default() -> Self {
        Self {
            stage: Stage::default(),
            margin_m: 0.5,
            clearance_m: 0.035,
            floor_y_m: 0.0,
            min_swing_s: 0.15,
            max_swing_s: 0.5,
            shortest_swing_s: 0.1,
            min_stance_s: 0.05,
            shift_s: 0.15,
            facing_steps: 2,
        }
    }
}

/// One step placed on the beat grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepCue {
    /// Index of the step in the footwork's vocabulary.
    pub step: usize,
    /// The beat it starts on (an index into the beat grid).
    pub beat: usize,
    /// Whether it is danced mirrored (left and right swapped).
    pub mirror: bool,
}

/// A foot touching down, as the plan has it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landing {
    /// The foot (an index into the legs).
    pub foot: usize,
    /// When it touches down, seconds.
    pub time_s: f64,
    /// Where, on the floor, metres.
    pub xz: Vec2,
    /// Whether it takes weight.
    pub weight: bool,
}

/// A foot standing in one place for a while.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// Where and how it stands.
    pub place: Place,
    /// When it lands there, seconds (`-∞`: from the start).
    pub from_s: f64,
    /// When it lifts again, seconds (`∞`: to the end).
    pub until_s: f64,
}

/// One foot's plan: its swings in time order and its weight keys.
#[derive(Clone, Debug, PartialEq)]
struct FootPlan {
    start: Place,
    swings: Vec<Swing>,
    weights: Vec<(f64, f32)>,
    /// Rest offsets of the foot's contacts from its foot joint, for the sole's height when pitched.
    contacts: Vec<Vec3>,
    sole_height_m: f32,
}

/// Where a [`FloorPlan::at`] lookup left off, so the next one starts there.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FloorCursor {
    swing: Vec<usize>,
    weight: Vec<usize>,
    bump: usize,
}

/// A dancer's footwork over a whole song: built once, looked up at every step.
#[derive(Clone, Debug, PartialEq)]
pub struct FloorPlan {
    feet: Vec<FootPlan>,
    bumps: Vec<Bump>,
    weight_shift: f32,
    floor_y_m: f32,
    landings: Vec<Landing>,
    dropped: usize,
}

/// The beat grid as a function of fractional beat numbers, extrapolated past both ends; the
/// timing rules a plan lays steps by, for whoever must foresee them (live steps).
pub struct Grid<'a>(pub &'a [f64]);

impl Grid<'_> {
    /// Time of (fractional) beat `beat`, seconds.
    pub fn time(&self, beat: f64) -> f64 {
        let b = self.0;
        match b.len() {
            0 => beat * 0.5,
            1 => b[0] + beat * 0.5,
            n => {
                let i = (beat.floor().max(0.0) as usize).min(n - 2);
                let span = b[i + 1] - b[i];
                b[i] + (beat - i as f64) * span
            }
        }
    }

    /// When move `m` of a step started on beat `b0` wants its feet to lift, seconds: `swing`
    /// beats before it lands, else the default swing kept within the settings' bounds (the plan
    /// lifts no earlier than the same foot's last landing allows).
    pub fn wanted_lift_s(&self, b0: f64, m: &Move, settings: &FloorSettings) -> f64 {
        let land_s = self.time(b0 + m.land_beats);
        match m.swing_beats {
            Some(b) => self.time(b0 + m.land_beats - b),
            None => {
                let natural = land_s - self.time(b0 + m.land_beats - DEFAULT_SWING_BEATS);
                land_s - natural.clamp(settings.min_swing_s, settings.max_swing_s)
            }
        }
    }

    /// The bounce dip `depth_m` deep of a step's beat `at`: centred on it, or between it and the
    /// next, half a beat wide either side.
    pub fn bounce(&self, at: f64, bounce_on: BounceOn, depth_m: f32) -> Bump {
        let (centre_beat, half_width_s) = match bounce_on {
            BounceOn::Beat => (at, 0.5 * (self.time(at + 0.5) - self.time(at - 0.5))),
            BounceOn::Offbeat => (at + 0.5, 0.5 * (self.time(at + 1.0) - self.time(at))),
        };
        Bump {
            centre_s: self.time(centre_beat),
            half_width_s,
            depth_m,
        }
    }
}

/// A step's frame: where its homes are and which way it faces.
#[derive(Clone, Copy, Debug)]
struct Frame {
    origin: Vec2,
    yaw_rad: f32,
}

/// Turns `v` (`x`, `z`) by `yaw` about +Y.
fn turn(yaw: f32, v: Vec2) -> Vec2 {
    let (s, c) = yaw.sin_cos();
    Vec2::new(v.x * c + v.y * s, -v.x * s + v.y * c)
}

/// `a − 2πk`, the `k` that brings it nearest 0.
fn wrap(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    a - tau * (a / tau).round()
}

impl FloorPlan {
    /// Lays `cues` (steps of `footwork`, danced on `legs`) on the beat grid `beats_s`, turning the
    /// dancer front for each of `phrase_starts_s`. `legs` are the footwork's, in its order.
    pub fn new(
        footwork: &Footwork,
        legs: &[Leg],
        cues: &[StepCue],
        beats_s: &[f64],
        phrase_starts_s: &[f64],
        settings: &FloorSettings,
    ) -> Self {
        let grid = Grid(beats_s);
        let fw = &footwork.settings;
        let n = legs.len();
        let centre: Vec2 = if n == 0 {
            Vec2::ZERO
        } else {
            legs.iter().map(|l| xz(l.home())).sum::<Vec2>() / n as f32
        };
        let homes: Vec<Vec2> = legs.iter().map(|l| xz(l.home()) - centre).collect();
        let mut feet: Vec<FootPlan> = legs
            .iter()
            .map(|l| FootPlan {
                start: Place {
                    xz: xz(l.home()),
                    yaw_rad: 0.0,
                    pitch_rad: 0.0,
                },
                swings: Vec::new(),
                weights: vec![(f64::NEG_INFINITY, 1.0)],
                contacts: l.contact_offsets().to_vec(),
                sole_height_m: l.sole_height_m(),
            })
            .collect();
        let mut places: Vec<Place> = feet.iter().map(|f| f.start).collect();
        // Nothing lifts before the performance starts at 0.
        let mut last_land = vec![-settings.min_stance_s; n];
        let mut frame = Frame {
            origin: centre,
            yaw_rad: 0.0,
        };
        let mut events: Vec<WeightEvent> = Vec::new();
        let mut bumps = Vec::new();
        let mut landings = Vec::new();
        let mut dropped = 0;
        let starts: Vec<f64> = cues.iter().map(|c| grid.time(c.beat as f64)).collect();

        for (k, cue) in cues.iter().enumerate() {
            let Some(base) = footwork.steps.get(cue.step) else {
                continue;
            };
            let pick = |mirror: bool| {
                if mirror {
                    base.mirrored(&footwork.mirror_of)
                } else {
                    base.clone()
                }
            };
            let planner = Planner {
                homes: &homes,
                places: &places,
                frame,
                feet: n,
            };
            // Facing: the last steps before a phrase start turn the dancer front.
            let remaining = phrase_starts_s
                .iter()
                .find(|&&p| p > starts[k] + 1e-6)
                .map(|&p| starts[k..].iter().filter(|&&t| t < p - 1e-6).count());
            let face = |step: &Step| match remaining {
                Some(r) if r >= 1 && r <= settings.facing_steps => {
                    planner.facing_turn(step, r, fw.max_turn_rad)
                }
                _ => 0.0,
            };
            let mut step = pick(cue.mirror);
            let mut beta = face(&step);
            let inside = |step: &Step, beta: f32| {
                settings
                    .stage
                    .contains(planner.end(step, beta).origin, settings.margin_m)
            };
            if !inside(&step, beta) {
                let other = pick(!cue.mirror);
                let other_beta = face(&other);
                if inside(&other, other_beta) {
                    step = other;
                    beta = other_beta;
                } else {
                    beta = planner.towards_centre(&step, settings.stage.centre, fw.max_turn_rad);
                }
            }

            let b0 = cue.beat as f64;
            let depth = step.bounce_m;
            if depth > 0.0 {
                for b in 0..step.beats {
                    bumps.push(grid.bounce(b0 + b as f64, step.bounce_on, depth));
                }
            }

            let yaw = frame.yaw_rad + beta;
            for m in &step.moves {
                let land_s = grid.time(b0 + m.land_beats);
                let wanted_lift_s = grid.wanted_lift_s(b0, m, settings);
                if m.kind == MoveKind::Shift {
                    events.push(WeightEvent::Shift {
                        feet: m.feet.clone(),
                        from_s: wanted_lift_s,
                        to_s: land_s,
                    });
                    continue;
                }
                for &f in &m.feet {
                    let lift_s = wanted_lift_s.max(last_land[f] + settings.min_stance_s);
                    if land_s - lift_s < settings.shortest_swing_s {
                        dropped += 1;
                        continue;
                    }
                    let target = Place {
                        xz: frame.origin + turn(yaw, homes[f] + m.to),
                        yaw_rad: yaw + m.turn_rad,
                        pitch_rad: m.pitch_rad,
                    };
                    let (via, height) = match m.via {
                        Some(v) => (
                            Some(frame.origin + turn(yaw, homes[f] + Vec2::new(v.x, v.z))),
                            v.y,
                        ),
                        None => (
                            None,
                            m.height_m.unwrap_or(if m.kind == MoveKind::Hop {
                                fw.hop_height_m
                            } else {
                                fw.swing_height_m
                            }),
                        ),
                    };
                    feet[f].swings.push(Swing::new(
                        lift_s,
                        land_s,
                        places[f],
                        target,
                        height,
                        via,
                        settings.clearance_m,
                    ));
                    if m.kind == MoveKind::Step {
                        events.push(WeightEvent::Lift {
                            foot: f,
                            at_s: lift_s,
                        });
                    }
                    if m.weight {
                        events.push(WeightEvent::Land {
                            foot: f,
                            at_s: land_s,
                        });
                    }
                    landings.push(Landing {
                        foot: f,
                        time_s: land_s,
                        xz: target.xz,
                        weight: m.weight,
                    });
                    places[f] = target;
                    last_land[f] = land_s;
                }
            }
            if n > 0 {
                frame = Frame {
                    origin: places.iter().map(|p| p.xz).sum::<Vec2>() / n as f32,
                    yaw_rad: places.iter().map(|p| p.yaw_rad).sum::<f32>() / n as f32,
                };
            }
        }

        for foot in &mut feet {
            foot.swings.sort_by(|a, b| a.lift_s.total_cmp(&b.lift_s));
        }
        weigh(&mut feet, events, settings.shift_s);
        bumps.sort_by(|a, b| a.centre_s.total_cmp(&b.centre_s));
        landings.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        Self {
            feet,
            bumps,
            weight_shift: fw.weight_shift,
            floor_y_m: settings.floor_y_m,
            landings,
            dropped,
        }
    }

    /// Every foot touchdown, in time order.
    pub fn landings(&self) -> &[Landing] {
        &self.landings
    }

    /// How many moves were dropped because their foot could not swing in time.
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    /// How many feet the plan moves.
    pub fn feet(&self) -> usize {
        self.feet.len()
    }

    /// Where foot `foot` stands from the start and after each landing until it lifts again: the
    /// footprints a studio draws.
    pub fn footprints(&self, foot: usize) -> Vec<Footprint> {
        let plan = &self.feet[foot];
        let mut out = Vec::with_capacity(plan.swings.len() + 1);
        let mut place = plan.start;
        let mut from_s = f64::NEG_INFINITY;
        for s in &plan.swings {
            out.push(Footprint {
                place,
                from_s,
                until_s: s.lift_s,
            });
            place = s.to;
            from_s = s.land_s;
        }
        out.push(Footprint {
            place,
            from_s,
            until_s: f64::INFINITY,
        });
        out
    }

    /// A cursor for [`FloorPlan::at`], at the start.
    pub fn cursor(&self) -> FloorCursor {
        FloorCursor {
            swing: vec![0; self.feet.len()],
            weight: vec![0; self.feet.len()],
            bump: 0,
        }
    }

    /// The stance at `time_s`, written into `stance` (whose `feet` has one entry per foot).
    /// Allocates nothing; looking up later times than the last is cheapest.
    pub fn at(&self, time_s: f64, cursor: &mut FloorCursor, stance: &mut Stance) {
        let n = self.feet.len();
        if n == 0 {
            return;
        }
        let mut sum_xz = Vec2::ZERO;
        let mut sum_yaw = 0.0f32;
        let mut support = Vec2::ZERO;
        let mut weight_total = 0.0f32;
        let mut lowest = f32::INFINITY;
        for (f, plan) in self.feet.iter().enumerate() {
            // The last swing lifting at or before `time_s` (or none).
            let swings = &plan.swings;
            let mut i = cursor.swing[f];
            while i + 1 < swings.len() && swings[i + 1].lift_s <= time_s {
                i += 1;
            }
            while i > 0 && swings[i].lift_s > time_s {
                i -= 1;
            }
            cursor.swing[f] = i;
            let (place, height, planted) = match swings.get(i) {
                Some(s) if s.lift_s <= time_s && time_s < s.land_s => {
                    let (p, h) = s.at(s.fraction(time_s));
                    (p, h, false)
                }
                Some(s) if s.lift_s <= time_s => (s.to, 0.0, true),
                _ => (plan.start, 0.0, true),
            };
            let keys = &plan.weights;
            let mut w = cursor.weight[f];
            while w + 1 < keys.len() && keys[w + 1].0 <= time_s {
                w += 1;
            }
            while w > 0 && keys[w].0 > time_s {
                w -= 1;
            }
            cursor.weight[f] = w;
            let weight = eased(keys, w, time_s);

            let rotation =
                Quat::from_rotation_y(place.yaw_rad) * Quat::from_rotation_x(place.pitch_rad);
            let sole = if place.pitch_rad == 0.0 {
                plan.sole_height_m
            } else {
                -plan
                    .contacts
                    .iter()
                    .map(|o| (rotation * *o).y)
                    .fold(0.0f32, f32::min)
            };
            stance.feet[f] = FootState {
                target: FootTarget {
                    position: Vec3::new(place.xz.x, self.floor_y_m + sole + height, place.xz.y),
                    rotation,
                },
                planted,
            };
            sum_xz += place.xz;
            sum_yaw += place.yaw_rad;
            support += weight * place.xz;
            weight_total += weight;
            lowest = lowest.min(height);
        }
        let centre = sum_xz / n as f32;
        // The centre of the feet counts as a little weight of its own, so the support moves
        // continuously even as the first weight comes back onto a foot.
        let support = (support + CENTRE_WEIGHT * centre) / (weight_total + CENTRE_WEIGHT);
        stance.centre = centre + self.weight_shift * (support - centre);
        stance.yaw_rad = sum_yaw / n as f32;

        let bumps = &self.bumps;
        let mut b = cursor.bump.min(bumps.len().saturating_sub(1));
        while b + 1 < bumps.len() && bumps[b + 1].centre_s <= time_s {
            b += 1;
        }
        while b > 0 && bumps[b].centre_s > time_s {
            b -= 1;
        }
        cursor.bump = b;
        let lo = b.saturating_sub(1);
        let hi = (b + 3).min(bumps.len());
        let dip: f32 = bumps[lo..hi].iter().map(|k| k.at(time_s)).sum();
        stance.lift_m = lowest - dip;
    }
}

/// What a step does to the frame, evaluated before it is committed.
struct Planner<'a> {
    homes: &'a [Vec2],
    places: &'a [Place],
    frame: Frame,
    feet: usize,
}

impl Planner<'_> {
    /// The frame after `step` turned by `beta`: the mean of where the feet end and their yaws.
    fn end(&self, step: &Step, beta: f32) -> Frame {
        let mut ends: Vec<Option<Place>> = vec![None; self.feet];
        let yaw = self.frame.yaw_rad + beta;
        for m in &step.moves {
            if m.kind == MoveKind::Shift {
                continue;
            }
            for &f in &m.feet {
                ends[f] = Some(Place {
                    xz: self.frame.origin + turn(yaw, self.homes[f] + m.to),
                    yaw_rad: yaw + m.turn_rad,
                    pitch_rad: m.pitch_rad,
                });
            }
        }
        let mut origin = Vec2::ZERO;
        let mut yaw_sum = 0.0;
        for f in 0..self.feet {
            let p = ends[f].unwrap_or(self.places[f]);
            origin += p.xz;
            yaw_sum += p.yaw_rad;
        }
        let n = self.feet.max(1) as f32;
        Frame {
            origin: origin / n,
            yaw_rad: yaw_sum / n,
        }
    }

    /// The turn that brings the facing after `step` to the front, shared among the `remaining`
    /// steps before the phrase starts and capped at `max_turn`.
    fn facing_turn(&self, step: &Step, remaining: usize, max_turn: f32) -> f32 {
        let moved = self.moved_share(step);
        if moved <= 0.0 {
            return 0.0;
        }
        let off = wrap(self.end(step, 0.0).yaw_rad);
        (-off / (moved * remaining as f32)).clamp(-max_turn, max_turn)
    }

    /// The turn that points `step`'s travel at `centre`, capped at `max_turn` (none when it does
    /// not travel).
    fn towards_centre(&self, step: &Step, centre: Vec2, max_turn: f32) -> f32 {
        let travel = self.end(step, 0.0).origin - self.frame.origin;
        let to_centre = centre - self.frame.origin;
        if travel.length() < 1e-3 || to_centre.length() < 1e-3 {
            return 0.0;
        }
        // Yaw angles measured from +Z towards +X, as `turn` turns.
        let angle = |v: Vec2| v.x.atan2(v.y);
        wrap(angle(to_centre) - angle(travel)).clamp(-max_turn, max_turn)
    }

    /// The share of the feet that `step` moves.
    fn moved_share(&self, step: &Step) -> f32 {
        let mut moved = vec![false; self.feet];
        for m in &step.moves {
            if m.kind != MoveKind::Shift {
                for &f in &m.feet {
                    moved[f] = true;
                }
            }
        }
        moved.iter().filter(|m| **m).count() as f32 / self.feet.max(1) as f32
    }
}

/// A change of weight, for [`weigh`].
enum WeightEvent {
    /// The foot's weight leaves it before it lifts at `at_s`.
    Lift { foot: usize, at_s: f64 },
    /// The foot takes weight after landing at `at_s`.
    Land { foot: usize, at_s: f64 },
    /// The weight moves onto `feet` (off every other foot) between `from_s` and `to_s`.
    Shift {
        feet: Vec<usize>,
        from_s: f64,
        to_s: f64,
    },
}

impl WeightEvent {
    fn time_s(&self) -> f64 {
        match self {
            Self::Lift { at_s, .. } | Self::Land { at_s, .. } => *at_s,
            Self::Shift { to_s, .. } => *to_s,
        }
    }
}

/// Builds every foot's weight keys from the events, in time order. A foot lifting while no other
/// foot carries weight (after a touch) first puts the weight back on the others, so the body
/// always stands on something unless it hops.
fn weigh(feet: &mut [FootPlan], mut events: Vec<WeightEvent>, shift_s: f64) {
    events.sort_by(|a, b| a.time_s().total_cmp(&b.time_s()));
    for e in events {
        match e {
            WeightEvent::Lift { foot, at_s } => {
                let from_s = at_s - shift_s;
                let others: f32 = (0..feet.len())
                    .filter(|&f| f != foot)
                    .map(|f| eased_at(&feet[f].weights, from_s))
                    .sum();
                if others < 0.5 {
                    for (f, plan) in feet.iter_mut().enumerate() {
                        if f != foot {
                            ramp(&mut plan.weights, from_s - shift_s, from_s, 1.0);
                        }
                    }
                }
                ramp(&mut feet[foot].weights, from_s, at_s, 0.0);
            }
            WeightEvent::Land { foot, at_s } => {
                ramp(&mut feet[foot].weights, at_s, at_s + shift_s, 1.0);
            }
            WeightEvent::Shift {
                feet: on,
                from_s,
                to_s,
            } => {
                let from_s = from_s.max(to_s - 2.0 * shift_s);
                for (f, plan) in feet.iter_mut().enumerate() {
                    let target = if on.contains(&f) { 1.0 } else { 0.0 };
                    if eased_at(&plan.weights, to_s) != target {
                        ramp(&mut plan.weights, from_s, to_s, target);
                    }
                }
            }
        }
    }
}

/// Appends a ramp to `target` over `[from_s, to_s]`, cutting short any key after `from_s` so the
/// weight stays continuous.
fn ramp(keys: &mut Vec<(f64, f32)>, from_s: f64, to_s: f64, target: f32) {
    let from_s = from_s.min(to_s);
    let now = eased_at(keys, from_s);
    while keys.len() > 1 && keys.last().is_some_and(|k| k.0 >= from_s) {
        keys.pop();
    }
    keys.push((from_s, now));
    keys.push((to_s, target));
}

/// The eased value of `keys` at `time_s`, searching for the key.
fn eased_at(keys: &[(f64, f32)], time_s: f64) -> f32 {
    let i = keys.partition_point(|k| k.0 <= time_s).saturating_sub(1);
    eased(keys, i, time_s)
}

fn xz(v: Vec3) -> Vec2 {
    Vec2::new(v.x, v.z)
}

#[cfg(test)]
mod tests;
