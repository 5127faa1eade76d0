//! Physics benchmarks: the spring model's drag solve, the elastic step with forward kinematics,
//! and the same skeleton stepped by rapier3d as a multibody with spring (motor) joints, side by
//! side. Run with `cargo bench --bench physics`; figures go in the README's performance table.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use std::hint::black_box;

use pirouette::model::builtin;
use pirouette::physics::Body;
use pirouette::physics::spring::{SpringModel, SpringSettings, settle};
use pirouette::pose::Pose;

/// One frame of dragging the human's left hand (hips fixed), as a studio user does: the solve the
/// viewport runs every frame. Three drags: a 2 cm circle just in front of the hand that the body
/// follows (1 mm a frame), with and without joint limits (limits are on by default for the
/// human), and a 5 cm circle at the arm's full stretch that is partly out of reach (3 mm a frame),
/// where frames try shorter steps before the hand stops.
fn spring_drag(c: &mut Criterion) {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let hand = s.find("left_hand").unwrap();
    let rest_hand = s.rest_positions()[hand.index()];
    let mut group = c.benchmark_group("spring_drag");
    let cases = [
        (
            "human_update",
            false,
            Vec3::new(-0.05, 0.0, 0.05),
            0.02,
            0.05,
        ),
        (
            "human_update_with_limits",
            true,
            Vec3::new(-0.05, 0.0, 0.05),
            0.02,
            0.05,
        ),
        (
            "human_out_of_reach_with_limits",
            true,
            Vec3::new(0.0, 0.05, 0.15),
            0.05,
            0.06,
        ),
    ];
    for (label, limits, offset, radius, step_rad) in cases {
        let settings = SpringSettings {
            limits,
            ..SpringSettings::default()
        };
        let centre = rest_hand + offset;
        let mut springs = SpringModel::new(s, &Pose::rest(s.len()), settings);
        springs.set_fixed(s.find("hips").unwrap(), true);
        settle(
            &mut springs,
            s,
            &[(hand, centre + Vec3::new(radius, 0.0, 0.0))],
            500,
        );
        let mut angle = 0.0f32;
        group.bench_function(label, |b| {
            b.iter(|| {
                angle += step_rad;
                let target = centre + radius * Vec3::new(angle.cos(), angle.sin(), 0.0);
                black_box(springs.drag(s, hand, target))
            })
        });
    }
    group.finish();
}

/// One 1 ms step of the whole human (39 joints): exact elastic step plus forward kinematics.
/// Throughput is in joint-steps per second.
fn elastic_step(c: &mut Criterion) {
    let model = builtin::load("human").unwrap();
    let s = model.skeleton.clone();
    let targets = model.pool.get("jump_ready").unwrap().to_pose(&s, 1.0);
    let rest = Pose::rest(s.len());
    let mut group = c.benchmark_group("elastic");
    group.throughput(Throughput::Elements(s.len() as u64));
    let mut body = Body::new(s.clone(), model.joint_dynamics());
    let mut i = 0u32;
    group.bench_function("human_step_fk", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            // Switch targets every half second so the joints keep moving.
            let t = if (i / 500).is_multiple_of(2) {
                &targets
            } else {
                &rest
            };
            body.step(1e-3, black_box(&t.rotations));
        })
    });
    group.bench_function("rapier_multibody_step", |b| {
        let mut world = rapier::human_world(&s, &model.joint_dynamics());
        b.iter(|| {
            world.step();
            black_box(world.bodies.len())
        })
    });
    group.finish();
}

mod rapier {
    //! The human as a rapier3d multibody: one body per joint, a spherical joint from each parent
    //! whose three angular motors are springs with the elastic model's `k` and `c`.
    use pirouette::physics::elastic::JointDynamics;
    use pirouette::skeleton::Skeleton;
    use rapier3d::prelude::*;

    pub fn human_world(s: &Skeleton, dynamics: &[JointDynamics]) -> PhysicsWorld {
        let mut world = PhysicsWorld {
            gravity: Vector::ZERO,
            ..PhysicsWorld::default()
        };
        world.integration_parameters.dt = 1e-3;
        let mut handles = Vec::with_capacity(s.len());
        for id in s.ids() {
            let p = s.rest_positions()[id.index()];
            let builder = if s.parent(id).is_none() {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            };
            let body = builder.translation(Vector::new(p.x, p.y, p.z));
            let collider = ColliderBuilder::ball(s.joint(id).radius_m.max(0.01))
                .density(1000.0)
                .collision_groups(InteractionGroups::none());
            let (handle, _) = world.insert(body, collider);
            handles.push(handle);
        }
        for id in s.ids().skip(1) {
            let parent = s.parent(id).unwrap();
            let o = s.joint(id).rest_offset;
            let d = dynamics[parent.index()];
            let mut joint = SphericalJointBuilder::new()
                .local_anchor1(Vector::ZERO)
                .local_anchor2(Vector::new(-o.x, -o.y, -o.z));
            for (axis, target) in [
                (JointAxis::AngX, 0.4),
                (JointAxis::AngY, -0.2),
                (JointAxis::AngZ, 0.3),
            ] {
                joint = joint.motor_position(axis, target, d.stiffness as f32, d.damping as f32);
            }
            world.multibody_joints.insert(
                handles[parent.index()],
                handles[id.index()],
                joint,
                true,
            );
        }
        world
    }
}

criterion_group!(benches, spring_drag, elastic_step);
criterion_main!(benches);
