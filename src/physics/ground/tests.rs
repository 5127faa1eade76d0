//! Tests of grounding: bodies stand on their contacts as they dance (knees bending, a foot sliding
//! out, pointed feet, a sitting dog), plants stay rooted, and a model without contacts is left
//! where it is.

use super::*;
use crate::model::builtin;
use crate::model::file::Model;
use crate::physics::elastic::JointDynamics;

fn grounded(name: &str) -> (Body, Ground, Model) {
    let model = builtin::load(name).unwrap();
    let mut body = Body::new(model.skeleton.clone(), model.joint_dynamics());
    let mut ground = Ground::new(&model.skeleton, GroundSettings::default());
    ground.apply(&mut body, 0.0);
    (body, ground, model)
}

fn settle(body: &mut Body, ground: &mut Ground, target: &[Vec3], seconds: f64) {
    let dt = 1e-3;
    for _ in 0..(seconds / dt) as usize {
        body.step(dt, target);
        ground.apply(body, dt);
    }
}

fn joint(model: &Model, name: &str) -> JointId {
    model.skeleton.find(name).unwrap()
}

/// Bending the knees lowers the hips and keeps the feet on the floor where they stood.
#[test]
fn bending_knees_lowers_the_hips() {
    let (mut body, mut ground, model) = grounded("human");
    let hips = joint(&model, "hips").index();
    let heel = joint(&model, "left_heel").index();
    let hips_rest = body.positions()[hips];
    let heel_rest = body.positions()[heel];
    let target = model
        .pool
        .get("bend_knees")
        .unwrap()
        .to_pose(&model.skeleton, 1.0);
    settle(&mut body, &mut ground, &target.rotations, 3.0);
    let hips_now = body.positions()[hips];
    assert!(
        hips_now.y < hips_rest.y - 0.1,
        "hips {hips_now} vs {hips_rest}"
    );
    let heel_now = body.positions()[heel];
    assert!(heel_now.y.abs() < 1e-3, "heel {heel_now}");
    assert!(
        (xz(heel_now) - xz(heel_rest)).length() < 5e-3,
        "heel slid: {heel_now}"
    );
    let lowest = body
        .positions()
        .iter()
        .map(|p| p.y)
        .fold(f32::INFINITY, f32::min);
    assert!(lowest.abs() < 2e-3, "lowest point {lowest}");
}

/// A leg sliding out sideways gives way; the standing foot stays planted and still.
#[test]
fn the_standing_foot_stays_while_the_other_slides() {
    let (mut body, mut ground, model) = grounded("human");
    let left = joint(&model, "left_heel");
    let start = body.positions()[left.index()];
    let target = model
        .pool
        .get("star")
        .unwrap()
        .to_pose(&model.skeleton, 1.0);
    settle(&mut body, &mut ground, &target.rotations, 3.0);
    let now = body.positions()[left.index()];
    assert!(
        (xz(now) - xz(start)).length() < 4e-3,
        "left heel {start} → {now}"
    );
    assert!(ground.planted().any(|c| c == left));
    let right = joint(&model, "right_heel");
    assert!(ground.planted().all(|c| c != right));
}

/// Pointing the feet lifts the body onto its toes: the heels leave the floor, the toe tips
/// carry the weight.
#[test]
fn pointed_feet_stand_on_the_toes() {
    let (mut body, mut ground, model) = grounded("human");
    let target = model
        .pool
        .get("bend_ankles")
        .unwrap()
        .to_pose(&model.skeleton, 1.0);
    settle(&mut body, &mut ground, &target.rotations, 3.0);
    let heel = body.positions()[joint(&model, "left_heel").index()];
    let toe = body.positions()[joint(&model, "left_toe_end").index()];
    assert!(
        heel.y > 0.03 && toe.y.abs() < 2e-3,
        "heel {heel}, toe tip {toe}"
    );
    assert!(ground.planted().any(|c| c == joint(&model, "left_toe_end")));
}

/// A plant's root stays rooted on the floor whatever its stem does in the wind.
#[test]
fn plants_stay_rooted() {
    let (mut body, mut ground, model) = grounded("lily");
    body.wind = crate::physics::wind::Wind::new(Vec3::X, 8.0, 0.5);
    let target = model.pool.get("bow").unwrap().to_pose(&model.skeleton, 1.0);
    settle(&mut body, &mut ground, &target.rotations, 2.0);
    let root = model.skeleton.rest_positions()[0];
    assert!(body.positions()[0].abs_diff_eq(root, 1e-6));
}

/// A sitting dog keeps its paws on the floor: the lowest paw at floor height.
#[test]
fn the_dog_sits_on_the_floor() {
    let (mut body, mut ground, model) = grounded("quadruped");
    let target = model.pool.get("sit").unwrap().to_pose(&model.skeleton, 1.0);
    settle(&mut body, &mut ground, &target.rotations, 3.0);
    let lowest = ground
        .contacts()
        .iter()
        .map(|c| body.positions()[c.index()].y)
        .fold(f32::INFINITY, f32::min);
    assert!(lowest.abs() < 2e-3, "lowest paw at {lowest}");
}

/// A model without contacts is left where it is.
#[test]
fn no_contacts_no_grounding() {
    let s = Skeleton::new(
        "stick",
        vec![
            crate::skeleton::Joint::new("a", None, Vec3::new(0.0, 1.0, 0.0)),
            crate::skeleton::Joint::new("b", Some("a"), Vec3::new(0.0, -0.5, 0.0)),
        ],
    )
    .unwrap();
    let mut body = Body::new(s.clone(), vec![JointDynamics::default(); 2]);
    let mut ground = Ground::new(&s, GroundSettings::default());
    body.root_translation = Vec3::new(0.3, 0.2, 0.1);
    ground.apply(&mut body, 1e-3);
    assert_eq!(body.root_translation, Vec3::new(0.3, 0.2, 0.1));
}
