//! The camera follows a travelling dancer: over the human's stepping dance to `groove_44.mid`,
//! filmed as `pirouette render` films it (every frame at 30 fps, each preset), the hips stay in
//! the middle of every picture while the dancer travels more than a metre. No GPU is needed: the
//! hips are projected through the film's camera.

use glam::{UVec2, Vec2};
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::render::CameraPreset;
use pirouette::render::camera::FollowingCamera;

/// `pirouette render`'s default picture.
const SIZE: UVec2 = UVec2::new(1280, 720);

/// Every frame of the human's dance to `groove_44.mid` from each preset puts the hips within the
/// central 60 % of the picture's width and height, while the hips travel at least a metre from
/// where they started.
#[test]
fn the_camera_keeps_a_travelling_dancer_in_the_middle() {
    let (score, model, timeline) = super::groove_dance();
    assert!(!timeline.steps.is_empty(), "the human steps to the groove");
    let skeleton = &model.skeleton;
    let root = skeleton.root().index();
    let fps = 30.0;
    let frames = (score.end_time_s() * fps) as u64;
    let mut performer = Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
    let mut cameras = [CameraPreset::Orbit, CameraPreset::Front, CameraPreset::Side]
        .map(|preset| FollowingCamera::new(preset, skeleton));
    let mut start = None;
    let mut travel_m = 0.0f32;
    let mut worst = Vec2::ZERO;
    for f in 0..frames {
        let time_s = f as f64 / fps;
        performer.step_to(time_s);
        let positions = performer.body().positions();
        let hips = positions[root];
        let here = Vec2::new(hips.x, hips.z);
        travel_m = travel_m.max((here - *start.get_or_insert(here)).length());
        for following in &mut cameras {
            following.follow(positions, time_s);
            let camera = following.camera(skeleton, SIZE, time_s);
            let p = camera
                .project(hips)
                .expect("the hips are in front of the camera");
            // Distance from the centre as a share of the half-size: 0.6 of the picture is 0.6.
            let off = ((p / SIZE.as_vec2()) * 2.0 - 1.0).abs();
            worst = worst.max(off);
            assert!(
                off.x <= 0.6 && off.y <= 0.6,
                "{:?} at {time_s:.2} s: hips at {p} px, {off} of the half-size from the middle",
                following.preset
            );
        }
    }
    assert!(travel_m >= 1.0, "the hips travel only {travel_m:.2} m");
    eprintln!("hips travel {travel_m:.2} m; furthest from the middle {worst} of the half-size");
}
