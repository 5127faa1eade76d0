//! Physics benchmarks: the spring model's drag solve, the elastic step with forward kinematics,
//! and the same elastic problem stepped by rapier3d, side by side in one run.
//!
//! Run with `cargo bench --bench physics`; `docs/performance.md` says how the figures are read.
//! The rapier case is the elastic model's own problem, not a rigid-body simulation of a body: the
//! human's skeleton as one rapier multibody whose every joint is a three-axis angular spring with
//! the elastic model's `m`, `c` and `k` (joint armature, joint damping and a passive joint spring
//! in rapier's terms, all three per degree of freedom), massless links so that no joint's inertia
//! leans on another's (the elastic model's joints are decoupled, paper eq. 15), no gravity, no
//! colliders (so the broad phase has nothing to do), no sleeping, and the same targets switched at
//! the same steps. Ours steps without joint limits there, as rapier's joints have none. Before
//! timing, both run half a second from rest and the bench prints how far apart their joint angles
//! end (rapier integrates by implicit Euler, ours exactly).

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

/// Steps between switches of the targets: every half second at 1 kHz, so the joints keep moving.
const SWITCH_STEPS: u32 = 500;

/// One 1 ms step of the whole human (39 joints): exact elastic step plus forward kinematics, with
/// the human's joint limits (`human_step_fk`) and without them, beside rapier stepping the same
/// problem (`human_step_fk_no_limits`, `rapier_multibody_step`). Throughput is in joint-steps per
/// second.
fn elastic_step(c: &mut Criterion) {
    let model = builtin::load("human").unwrap();
    let s = model.skeleton.clone();
    let dynamics = model.joint_dynamics();
    let targets = model.pool.get("jump_ready").unwrap().to_pose(&s, 1.0);
    let rest = Pose::rest(s.len());
    let target_at = |i: u32| {
        if (i / SWITCH_STEPS).is_multiple_of(2) {
            &targets
        } else {
            &rest
        }
    };
    rapier::check_same_problem(&s, &dynamics, &targets.rotations);
    let mut group = c.benchmark_group("elastic");
    group.throughput(Throughput::Elements(s.len() as u64));
    for (label, limits) in [("human_step_fk", true), ("human_step_fk_no_limits", false)] {
        let mut body = Body::new(s.clone(), dynamics.clone());
        body.elastic.set_limits_enabled(limits);
        let mut i = 0u32;
        group.bench_function(label, |b| {
            b.iter(|| {
                i = i.wrapping_add(1);
                body.step(1e-3, black_box(&target_at(i).rotations));
            })
        });
    }
    let mut world = rapier::SpringWorld::new(&s, &dynamics);
    let mut i = 0u32;
    group.bench_function("rapier_multibody_step", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            if i.is_multiple_of(SWITCH_STEPS) {
                world.set_targets(black_box(&target_at(i).rotations));
            }
            world.step();
            black_box(world.world.bodies.len())
        })
    });
    group.finish();
}

mod rapier {
    //! The elastic model's problem in rapier3d: the skeleton as one multibody, each joint a
    //! spherical joint whose three angular degrees of freedom carry the joint's `m` (armature),
    //! `c` (joint damping) and `k` (a passive spring towards the target), on massless links.
    use glam::Vec3;
    use pirouette::physics::elastic::{ElasticModel, JointDynamics};
    use pirouette::skeleton::Skeleton;
    use rapier3d::prelude::*;

    /// Index of the first angular degree of freedom in rapier's spatial layout.
    const ANGULAR: usize = 3;

    /// The rapier world and, per joint, its multibody link.
    pub struct SpringWorld {
        /// Bodies, joints and the pipeline.
        pub world: PhysicsWorld,
        /// Each joint's multibody joint handle, by joint index.
        joints: Vec<MultibodyJointHandle>,
        /// Each joint's stiffness, N·m/rad.
        stiffness: Vec<f32>,
    }

    impl SpringWorld {
        /// The skeleton at rest, pivoting about a fixed anchor at the root, targets at rest.
        pub fn new(s: &Skeleton, dynamics: &[JointDynamics]) -> Self {
            let mut world = PhysicsWorld {
                gravity: Vector::ZERO,
                ..PhysicsWorld::default()
            };
            world.integration_parameters.dt = 1e-3;
            let at = |p: Vec3| Vector::new(p.x, p.y, p.z);
            let anchor =
                world.insert_body(RigidBodyBuilder::fixed().translation(at(s.rest_positions()[0])));
            let bodies: Vec<RigidBodyHandle> = s
                .ids()
                .map(|id| {
                    world.insert_body(
                        RigidBodyBuilder::dynamic()
                            .translation(at(s.rest_positions()[id.index()]))
                            .can_sleep(false),
                    )
                })
                .collect();
            let joints: Vec<MultibodyJointHandle> = s
                .ids()
                .map(|id| {
                    // Joint `i` turns its children about itself: the link of joint `i` pivots at
                    // joint `i`, which sits at its rest offset in its parent's link.
                    let (parent, offset) = match s.parent(id) {
                        Some(p) => (bodies[p.index()], s.joint(id).rest_offset),
                        None => (anchor, Vec3::ZERO),
                    };
                    let joint = SphericalJointBuilder::new()
                        .local_anchor1(at(offset))
                        .local_anchor2(Vector::ZERO);
                    world
                        .multibody_joints
                        .insert(parent, bodies[id.index()], joint, true)
                        .expect("a tree is a multibody")
                })
                .collect();
            let mut springs = Self {
                world,
                joints,
                stiffness: dynamics.iter().map(|d| d.stiffness as f32).collect(),
            };
            for (j, d) in dynamics.iter().enumerate() {
                let (multibody, link) = springs
                    .world
                    .multibody_joints
                    .get_mut(springs.joints[j])
                    .unwrap();
                let first = multibody.link(link).unwrap().assembly_id();
                for axis in 0..3 {
                    multibody.armature_mut()[first + axis] = d.inertia as f32;
                    multibody.damping_mut()[first + axis] = d.damping as f32;
                }
            }
            springs.set_targets(&vec![Vec3::ZERO; s.len()]);
            springs
        }

        /// Points every joint's spring at its target (a rotation vector per joint).
        pub fn set_targets(&mut self, targets: &[Vec3]) {
            for (j, target) in targets.iter().enumerate() {
                let (multibody, link) =
                    self.world.multibody_joints.get_mut(self.joints[j]).unwrap();
                let joint = &mut multibody.link_mut(link).unwrap().joint;
                for axis in 0..3 {
                    joint.set_spring(ANGULAR + axis, self.stiffness[j], target[axis]);
                }
            }
        }

        /// One 1 ms step.
        pub fn step(&mut self) {
            self.world.step();
        }

        /// Joint `j`'s three angular coordinates (integrated angular velocity, radians).
        pub fn angles(&self, j: usize) -> Vec3 {
            let (multibody, link) = self.world.multibody_joints.get(self.joints[j]).unwrap();
            let coords = multibody.link(link).unwrap().joint().coords();
            Vec3::new(coords[ANGULAR], coords[ANGULAR + 1], coords[ANGULAR + 2])
        }
    }

    /// Runs both models half a second from rest towards `targets` and prints the largest
    /// difference of any joint angle (panicking past 2 % of the largest target angle, where they
    /// would not be solving the same problem).
    pub fn check_same_problem(s: &Skeleton, dynamics: &[JointDynamics], targets: &[Vec3]) {
        let mut ours = ElasticModel::with_dynamics(dynamics.to_vec());
        let mut theirs = SpringWorld::new(s, dynamics);
        theirs.set_targets(targets);
        for _ in 0..500 {
            ours.step(1e-3, targets, None);
            theirs.step();
        }
        let largest = targets
            .iter()
            .map(|t| t.abs().max_element())
            .fold(0.0, f32::max);
        let apart = (0..s.len())
            .map(|j| {
                (ours.angle(j).as_vec3() - theirs.angles(j))
                    .abs()
                    .max_element()
            })
            .fold(0.0, f32::max);
        println!(
            "rapier vs the elastic model after 0.5 s: joint angles within {apart:.2e} rad \
             (targets up to {largest:.2} rad)"
        );
        assert!(
            apart <= 0.02 * largest,
            "not the same problem: {apart} rad apart"
        );
    }
}

criterion_group!(benches, spring_drag, elastic_step);
criterion_main!(benches);
