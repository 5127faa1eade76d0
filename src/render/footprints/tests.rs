use glam::Vec2;

use super::*;
use crate::choreo::perform::{Performer, PerformerSettings};
use crate::choreo::timeline::{StepKey, Timeline};
use crate::model::builtin;

/// The human side-stepping to a beat every half second for ten seconds, alternating sides.
fn side_steps() -> (crate::model::file::Model, Performer) {
    let model = builtin::load("human").unwrap();
    let beats_s: Vec<f64> = (0..24).map(|b| 0.5 + 0.5 * b as f64).collect();
    let steps = (0..5)
        .map(|k| StepKey {
            time_s: beats_s[4 * k],
            step: "side_step".to_owned(),
            mirror: k % 2 == 1,
            source: "test".to_owned(),
        })
        .collect();
    let timeline = Timeline {
        model: "human".to_owned(),
        steps,
        beats_s,
        phrases_s: vec![0.5],
        ..Timeline::default()
    };
    let performer = Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
    (model, performer)
}

/// The human's left foot (on its +X side at rest) is found left and marked blue, the right
/// orange.
#[test]
fn left_and_right_feet_are_told_apart() {
    let (model, performer) = side_steps();
    let plan = performer.floor_plan().expect("the human steps");
    let left = left_feet(plan);
    assert_eq!(left.len(), 2);
    assert_ne!(left[0], left[1]);
    let rest = model.skeleton.rest_positions();
    for (foot, &is_left) in left.iter().enumerate() {
        let start = plan.footprints(foot)[0].place.xz;
        let nearest = rest
            .iter()
            .min_by(|a, b| {
                (Vec2::new(a.x, a.z) - start)
                    .length()
                    .total_cmp(&(Vec2::new(b.x, b.z) - start).length())
            })
            .unwrap();
        assert_eq!(is_left, nearest.x > 0.0, "foot {foot} starts at {start}");
    }
    let prints = FootprintMarks::new(plan, &model.skeleton);
    let mut marks = Vec::new();
    prints.marks_at(0.0, &mut marks);
    // The prints stood on now are the opaque ones; the coming ones are fainter.
    marks.retain(|m| m.alpha == PRINT_ALPHA);
    assert_eq!(marks.len(), 2, "both feet stand at the start: {marks:?}");
    assert!(marks.iter().any(|m| m.rgb == LEFT_RGB) && marks.iter().any(|m| m.rgb == RIGHT_RGB));
}

/// Only prints within two seconds of the moment show; those stood on now are the most opaque,
/// and a print fades the further it lies in time.
#[test]
fn prints_show_near_their_time_and_fade_with_it() {
    let (model, performer) = side_steps();
    let plan = performer.floor_plan().unwrap();
    let prints = FootprintMarks::new(plan, &model.skeleton);
    assert!(prints.len() > 6, "{} prints", prints.len());
    let time_s = 3.0;
    let mut marks = Vec::new();
    prints.marks_at(time_s, &mut marks);
    assert!(
        marks.len() > 2 && marks.len() < prints.len(),
        "{}",
        marks.len()
    );
    let strongest = marks.iter().map(|m| m.alpha).fold(0.0, f32::max);
    let weakest = marks.iter().map(|m| m.alpha).fold(1.0, f32::min);
    assert!(weakest < 0.8 * strongest, "{weakest} vs {strongest}");
    for m in &marks {
        let length = 2.0 * m.half_size_m.y;
        assert!(
            (0.15..0.35).contains(&length),
            "a human sole {length} m long"
        );
        assert!(m.half_size_m.x < m.half_size_m.y);
    }
    let mut late = Vec::new();
    prints.marks_at(1e3, &mut late);
    assert_eq!(
        late.len(),
        2,
        "long after the dance only the last prints stay"
    );
}

/// The stage's edges are four bars along the rectangle's sides.
#[test]
fn the_stage_is_marked_by_its_four_edges() {
    let stage = Stage {
        centre: Vec2::new(1.0, -0.5),
        width_m: 4.0,
        depth_m: 3.0,
    };
    let mut marks = Vec::new();
    stage_marks(&stage, &mut marks);
    assert_eq!(marks.len(), 4);
    let mut xs: Vec<f32> = marks.iter().map(|m| m.centre_xz.x).collect();
    xs.sort_by(f32::total_cmp);
    assert_eq!(xs, vec![-1.0, 1.0, 1.0, 3.0]);
    for m in &marks {
        assert_eq!(m.shape, MarkShape::Bar);
        let along = 2.0 * m.half_size_m.y - 2.0 * STAGE_LINE_HALF_M;
        let expected = if m.centre_xz.x == 1.0 { 4.0 } else { 3.0 };
        assert!((along - expected).abs() < 1e-5, "{along}");
    }
}
