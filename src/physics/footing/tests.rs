use glam::{Quat, Vec2, Vec3};

use super::*;
use crate::model::builtin;
use crate::model::file::Model;

struct Posed {
    model: Model,
    footing: Footing,
    positions: Vec<Vec3>,
    world: Vec<Quat>,
    pose: Pose,
}

fn posed(name: &str, posture: Option<&str>) -> Posed {
    let model = builtin::load(name).unwrap();
    let s = &model.skeleton;
    let pose = match posture {
        Some(p) => model.pool.get(p).unwrap().to_pose(s, 1.0),
        None => Pose::rest(s.len()),
    };
    let mut positions = vec![Vec3::ZERO; s.len()];
    let mut world = vec![Quat::IDENTITY; s.len()];
    pose.forward_kinematics(s, &mut positions, &mut world);
    let footing = Footing::new(s, Leg::detect_all(s), FootingSettings::default());
    Posed {
        model,
        footing,
        positions,
        world,
        pose,
    }
}

impl Posed {
    /// Places the body for `stance` and returns the placed world positions.
    fn place(&self, stance: &Stance) -> (Placement, Vec<Vec3>) {
        let s = &self.model.skeleton;
        let mut placement = self.footing.placement(s.len());
        self.footing
            .place(&self.positions, &self.world, stance, &mut placement);
        let mut p = vec![Vec3::ZERO; s.len()];
        let mut w = vec![Quat::IDENTITY; s.len()];
        let pose = &self.pose;
        self.footing.forward_kinematics(
            s,
            |i| Quat::from_scaled_axis(pose.rotations[i]),
            &placement,
            &mut p,
            &mut w,
        );
        (placement, p)
    }

    fn joint(&self, name: &str) -> usize {
        self.model.skeleton.find(name).unwrap().index()
    }
}

fn assert_feet_on_targets(posed: &Posed, stance: &Stance, placement: &Placement, p: &[Vec3]) {
    for (i, leg) in posed.footing.legs().iter().enumerate() {
        let target = stance.feet[i].target.position;
        let got = p[leg.foot().index()];
        assert!(
            (got - target).length() < 1e-4,
            "{}: {got} vs {target} ({:?})",
            leg.name(),
            placement.reports[i]
        );
    }
}

/// The rest stance puts the rest body back where it stands, soft-kneed: hips at most 5 mm lower,
/// every contact on the floor.
#[test]
fn rest_stance_stands_at_rest() {
    for model in ["human", "quadruped", "myriapod"] {
        let posed = posed(model, None);
        let stance = Stance::rest(&posed.footing);
        let (placement, p) = posed.place(&stance);
        assert_feet_on_targets(&posed, &stance, &placement, &p);
        let rest = posed.model.skeleton.rest_positions();
        let drop = rest[0].y - p[0].y;
        assert!((0.0..0.005).contains(&drop), "{model}: root {drop} m low");
        assert!((Vec2::new(p[0].x, p[0].z) - Vec2::new(rest[0].x, rest[0].z)).length() < 1e-5);
        for c in posed.model.skeleton.contacts() {
            let y = p[c.index()].y;
            assert!(
                (y - rest[c.index()].y).abs() < 1e-4,
                "{model}: {} at {y}",
                posed.model.skeleton.joint(c).name
            );
        }
    }
}

/// A yawed stance turns the whole dancer about its centre: the root's rotation is the yaw, the
/// head points the new way, the feet stand on their turned homes.
#[test]
fn the_stance_yaw_turns_the_body() {
    let posed = posed("human", None);
    let mut stance = Stance::rest(&posed.footing);
    let turn = Quat::from_rotation_y(90f32.to_radians());
    stance.yaw_rad = 90f32.to_radians();
    for foot in &mut stance.feet {
        foot.target.position = turn * foot.target.position;
        foot.target.rotation = turn;
    }
    let (placement, p) = posed.place(&stance);
    assert_feet_on_targets(&posed, &stance, &placement, &p);
    assert!(placement.root_rotation.angle_between(turn) < 1e-5);
    let eye = p[posed.joint("left_eye")] - p[posed.joint("head")];
    assert!(
        eye.x > 0.05,
        "the face looks along +X after a left quarter turn: {eye}"
    );
}

/// A crouching posture lowers the body as the posed legs would; the feet stay on their targets.
#[test]
fn a_crouch_lowers_the_body_over_planted_feet() {
    let standing = posed("human", None);
    let crouch = posed("human", Some("bend_knees"));
    let stance = Stance::rest(&standing.footing);
    let (_, up) = standing.place(&stance);
    let (placement, down) = crouch.place(&stance);
    assert_feet_on_targets(&crouch, &stance, &placement, &down);
    let lowered = up[0].y - down[0].y;
    assert!(lowered > 0.1, "lowered {lowered} m");
}

/// A lift raises the root as far as the feet are raised (a hop), and no further than they reach.
#[test]
fn a_hop_lifts_the_body_with_its_feet() {
    let posed = posed("human", None);
    let rest = Stance::rest(&posed.footing);
    let (_, ground) = posed.place(&rest);
    let mut hop = rest.clone();
    hop.lift_m = 0.06;
    for foot in &mut hop.feet {
        foot.target.position.y += 0.06;
        foot.planted = false;
    }
    let (placement, air) = posed.place(&hop);
    assert_feet_on_targets(&posed, &hop, &placement, &air);
    assert!((air[0].y - ground[0].y - 0.06).abs() < 2e-3, "{}", air[0].y);
    // A lift without raising the feet cannot take the hips above the legs' reach.
    let mut reach = rest.clone();
    reach.lift_m = 0.2;
    let (placement, p) = posed.place(&reach);
    assert_feet_on_targets(&posed, &reach, &placement, &p);
}

/// Feet set wide apart lower the hips until both legs reach, and the soles stay flat.
#[test]
fn a_wide_stance_lowers_the_hips() {
    let posed = posed("human", None);
    let mut stance = Stance::rest(&posed.footing);
    stance.feet[0].target.position.x += 0.25;
    stance.feet[1].target.position.x -= 0.25;
    let (placement, p) = posed.place(&stance);
    assert_feet_on_targets(&posed, &stance, &placement, &p);
    assert!(p[0].y < 0.93, "hips at {}", p[0].y);
    for c in posed.model.skeleton.contacts() {
        assert!(p[c.index()].y.abs() < 1e-4);
    }
}

/// The dog's front legs follow its bowed chest, and its feet stay down.
#[test]
fn the_dog_bows_over_its_front_paws() {
    let posed = posed("quadruped", Some("play_bow"));
    let stance = Stance::rest(&posed.footing);
    let (placement, p) = posed.place(&stance);
    assert_feet_on_targets(&posed, &stance, &placement, &p);
}

/// A plant has no legs: footing leaves it where it stands, only turning it.
#[test]
fn plants_stay_rooted() {
    let posed = posed("lily", None);
    assert!(posed.footing.legs().is_empty());
    let stance = Stance::rest(&posed.footing);
    let (placement, p) = posed.place(&stance);
    assert_eq!(placement.root_position, posed.positions[0]);
    assert_eq!(p[0], posed.positions[0]);
}

/// The placement written into a pose gives the same positions through the pose's own forward
/// kinematics (what exports read).
#[test]
fn placement_written_into_a_pose() {
    let posed = posed("human", Some("hip_sway"));
    let mut stance = Stance::rest(&posed.footing);
    stance.yaw_rad = 0.4;
    stance.centre += Vec2::new(0.3, -0.2);
    let turn = Quat::from_rotation_y(0.4);
    for foot in &mut stance.feet {
        let p = foot.target.position;
        foot.target.position = turn * p + Vec3::new(0.3, 0.0, -0.2);
        foot.target.rotation = turn;
    }
    let (placement, p) = posed.place(&stance);
    assert_feet_on_targets(&posed, &stance, &placement, &p);
    let mut pose = posed.pose.clone();
    posed
        .footing
        .write_pose(&posed.model.skeleton, &placement, &mut pose);
    let again = pose.positions(&posed.model.skeleton);
    for (a, b) in p.iter().zip(&again) {
        assert!((*a - *b).length() < 1e-4, "{a} vs {b}");
    }
}

/// The soft minimum is never above the smallest value and at most `σ ln n` below it.
#[test]
fn soft_min_bounds() {
    let values = [0.91f32, 0.9, 0.95, 0.9005];
    let m = soft_min(values.iter().copied(), 0.002);
    assert!(m <= 0.9 && m >= 0.9 - 0.002 * 4f32.ln(), "{m}");
    let one = soft_min([0.5f32, 2.0].iter().copied(), 0.002);
    assert!((one - 0.5).abs() < 1e-6);
}
