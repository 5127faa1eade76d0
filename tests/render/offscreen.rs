//! The offscreen target's own behaviour: the contact shadow reaches the picture, and frames read
//! back pipelined are the frames read back one at a time.

use pirouette::pose::Layer;
use pirouette::render::offscreen::FRAMES_IN_FLIGHT;
use pirouette::render::{Camera, Offscreen, PosedJoints};

use super::{SIZE, load, standing_floor_y_m};

/// The contact shadow (drawn into its map, then sampled by the floor) darkens the floor beside
/// the feet: a patch 9 cm out from each contact joint is well under the brightness of the same
/// floor 1 m further out.
#[test]
fn the_contact_shadow_darkens_the_floor_beside_the_feet() {
    let (model, body) = load("human");
    let skeleton = &model.skeleton;
    let pose = model.pool.mix(skeleton, &[]).unwrap();
    let posed = PosedJoints::new(skeleton, &pose);
    let floor_y_m = standing_floor_y_m(skeleton, &posed);
    let camera = Camera::framing(skeleton, SIZE, 0.0);
    let mut target = Offscreen::with_mesh(skeleton, body, SIZE, 1, false)
        .unwrap_or_else(|e| panic!("needs a GPU adapter (CI installs lavapipe): {e}"));
    let ground_y_m = floor_y_m - target.renderer().mesh().sole_m(skeleton);
    let rgba = target
        .render(&posed.scene(floor_y_m), &camera)
        .unwrap()
        .to_vec();
    // Mean brightness of the 7×7 pixels around where `point` is seen.
    let brightness = |point: glam::Vec3| {
        let px = camera.project(point).expect("in front of the camera");
        let (cx, cy) = (px.x.round() as i64, px.y.round() as i64);
        let mut sum = 0.0;
        for y in cy - 3..=cy + 3 {
            for x in cx - 3..=cx + 3 {
                assert!(x >= 0 && y >= 0 && x < i64::from(SIZE.x) && y < i64::from(SIZE.y));
                let i = ((y as u32 * SIZE.x + x as u32) * 4) as usize;
                sum += rgba[i..i + 3].iter().map(|&c| f64::from(c)).sum::<f64>() / 3.0;
            }
        }
        sum / 49.0
    };
    let root_x = posed.positions[skeleton.root().index()].x;
    let mut checked = 0;
    for c in skeleton.contacts() {
        let p = posed.positions[c.index()];
        let out = (p.x - root_x).signum();
        let beside = brightness(glam::Vec3::new(p.x + 0.09 * out, ground_y_m, p.z));
        let away = brightness(glam::Vec3::new(p.x + 1.09 * out, ground_y_m, p.z));
        let name = &skeleton.joint(c).name;
        assert!(
            beside < 0.8 * away,
            "{name}: the floor beside it is {beside:.1}, 1 m further out {away:.1}: no shadow"
        );
        checked += 1;
    }
    assert!(checked >= 2, "the human stands on at least two contacts");
}

/// Frames rendered through the pipelined read-back (the video export's) come back one call late,
/// in order, each the same bytes as the frame rendered and waited for on its own: four poses of
/// a dance, each different from the one before.
#[test]
fn pipelined_frames_match_frames_rendered_one_at_a_time() {
    let (model, body) = load("human");
    let skeleton = &model.skeleton;
    let postures = ["jump_ready", "raise_arms", "bend_waist", "lean_left"];
    let poses: Vec<PosedJoints> = postures
        .iter()
        .map(|name| {
            let layer = Layer {
                posture: (*name).to_owned(),
                extent: 1.0,
            };
            let pose = model.pool.mix(skeleton, &[layer]).unwrap();
            PosedJoints::new(skeleton, &pose)
        })
        .collect();
    let camera = Camera::framing(skeleton, SIZE, 20f32.to_radians());
    let mut target = Offscreen::with_mesh(skeleton, body, SIZE, 1, false)
        .unwrap_or_else(|e| panic!("needs a GPU adapter (CI installs lavapipe): {e}"));
    let one_at_a_time: Vec<Vec<u8>> = poses
        .iter()
        .map(|p| target.render(&p.scene(0.0), &camera).unwrap().to_vec())
        .collect();
    for pair in one_at_a_time.windows(2) {
        assert_ne!(pair[0], pair[1], "the test's poses look different");
    }
    let mut pipelined = Vec::new();
    for p in &poses {
        if let Some(rgba) = target.render_pipelined(&p.scene(0.0), &camera).unwrap() {
            pipelined.push(rgba.to_vec());
        }
    }
    assert_eq!(pipelined.len(), poses.len() - FRAMES_IN_FLIGHT);
    while let Some(rgba) = target.finish_pipelined().unwrap() {
        pipelined.push(rgba.to_vec());
    }
    assert_eq!(pipelined.len(), poses.len());
    for (k, (a, b)) in pipelined.iter().zip(&one_at_a_time).enumerate() {
        assert!(a == b, "frame {k} ({}) differs", postures[k]);
    }
}
