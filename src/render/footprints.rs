//! Footprints and the stage as marks on the floor: where a [`FloorPlan`] puts each foot a little
//! before and after an instant, and the edges of the [`Stage`] the dancer keeps to, as the
//! [`FloorMark`]s the renderer draws (the studio's view, and `pirouette render --footprints`).
//!
//! Touch this to change which footprints show, for how long, or their colours; how marks are
//! drawn is `passes/marks.rs`.

use glam::Vec2;

use super::scene::{FloorMark, MarkShape};
use crate::choreo::floor::{FloorPlan, Footprint, Stage};
use crate::skeleton::Skeleton;

/// Footprints show from this long before the foot lands there until this long after it lifts,
/// fading with the time between, seconds.
pub const FOOTPRINT_WINDOW_S: f64 = 2.0;
/// Colour of a left foot's prints (linear RGB): a sky blue.
pub const LEFT_RGB: [f32; 3] = [0.18, 0.45, 0.95];
/// Colour of a right foot's prints (linear RGB): an orange.
pub const RIGHT_RGB: [f32; 3] = [0.95, 0.40, 0.10];
/// Colour of the stage's edges (linear RGB).
pub const STAGE_RGB: [f32; 3] = [0.80, 0.80, 0.72];
/// Half the width of a drawn stage edge, metres.
const STAGE_LINE_HALF_M: f32 = 0.015;
/// Opacity of a print the foot stands on now; the others fade from it.
const PRINT_ALPHA: f32 = 0.9;

/// A plan's footprints, gathered once, ready to be marked at any instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FootprintMarks {
    /// Every foot's prints, by foot then time, and whether the foot is a left one.
    prints: Vec<(Footprint, bool)>,
    /// Half the width and half the length of a print, metres.
    half_size_m: Vec2,
    /// How far ahead of the foot joint a print's centre lies, metres.
    ahead_m: f32,
}

impl FootprintMarks {
    /// The prints of `plan`, sized for the feet of `skeleton`: soles an eighth of its size long
    /// for a biped, round paws for more legs.
    pub fn new(plan: &FloorPlan, skeleton: &Skeleton) -> Self {
        let left = left_feet(plan);
        let prints = (0..plan.feet())
            .flat_map(|foot| {
                let is_left = left[foot];
                plan.footprints(foot).into_iter().map(move |p| (p, is_left))
            })
            .collect();
        let size_m = skeleton.size_m().max(0.1);
        let (half_size_m, ahead_m) = if plan.feet() <= 2 {
            let length_m = (0.125 * size_m).clamp(0.04, 0.35);
            (Vec2::new(0.19 * length_m, 0.5 * length_m), 0.25 * length_m)
        } else {
            let across_m = (0.06 * size_m).clamp(0.02, 0.2);
            (Vec2::splat(0.5 * across_m), 0.0)
        };
        Self {
            prints,
            half_size_m,
            ahead_m,
        }
    }

    /// How many footprints the plan has, over the whole dance.
    pub fn len(&self) -> usize {
        self.prints.len()
    }

    /// Whether the plan has none.
    pub fn is_empty(&self) -> bool {
        self.prints.is_empty()
    }

    /// Appends to `out` the prints within [`FOOTPRINT_WINDOW_S`] of `time_s`: those the feet
    /// stand on now at full strength, the coming and the past ones fading with the time to them.
    pub fn marks_at(&self, time_s: f64, out: &mut Vec<FloorMark>) {
        for &(print, left) in &self.prints {
            let away_s = if time_s < print.from_s {
                print.from_s - time_s
            } else if time_s > print.until_s {
                time_s - print.until_s
            } else {
                0.0
            };
            if away_s >= FOOTPRINT_WINDOW_S {
                continue;
            }
            let near = 1.0 - (away_s / FOOTPRINT_WINDOW_S) as f32;
            let yaw_rad = print.place.yaw_rad;
            let forward = Vec2::new(yaw_rad.sin(), yaw_rad.cos());
            out.push(FloorMark {
                centre_xz: print.place.xz + self.ahead_m * forward,
                yaw_rad,
                half_size_m: self.half_size_m,
                shape: MarkShape::Foot,
                rgb: if left { LEFT_RGB } else { RIGHT_RGB },
                alpha: PRINT_ALPHA * (0.15 + 0.85 * near * near),
            });
        }
    }
}

/// Which of `plan`'s feet are left feet: those that start on the left (+X at yaw 0) of the feet's
/// mean, in the direction the dancer starts facing.
pub fn left_feet(plan: &FloorPlan) -> Vec<bool> {
    let starts: Vec<Footprint> = (0..plan.feet())
        .map(|foot| plan.footprints(foot)[0])
        .collect();
    let n = starts.len().max(1) as f32;
    let centre = starts.iter().map(|p| p.place.xz).sum::<Vec2>() / n;
    let yaw_rad = starts.iter().map(|p| p.place.yaw_rad).sum::<f32>() / n;
    let left = Vec2::new(yaw_rad.cos(), -yaw_rad.sin());
    starts
        .iter()
        .map(|p| (p.place.xz - centre).dot(left) > 0.0)
        .collect()
}

/// Appends to `out` the four edges of `stage`, thin bars on the floor.
pub fn stage_marks(stage: &Stage, out: &mut Vec<FloorMark>) {
    let (hw, hd) = (0.5 * stage.width_m, 0.5 * stage.depth_m);
    let bar = |centre: Vec2, yaw_rad: f32, half_length_m: f32| FloorMark {
        centre_xz: stage.centre + centre,
        yaw_rad,
        half_size_m: Vec2::new(STAGE_LINE_HALF_M, half_length_m + STAGE_LINE_HALF_M),
        shape: MarkShape::Bar,
        rgb: STAGE_RGB,
        alpha: 0.75,
    };
    let across = std::f32::consts::FRAC_PI_2;
    out.extend([
        bar(Vec2::new(0.0, hd), across, hw),
        bar(Vec2::new(0.0, -hd), across, hw),
        bar(Vec2::new(hw, 0.0), 0.0, hd),
        bar(Vec2::new(-hw, 0.0), 0.0, hd),
    ]);
}

#[cfg(test)]
mod tests;
