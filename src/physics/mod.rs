//! The physics core: the spring model for drag posing ([`spring`]), the elastic joint integrator
//! ([`elastic`]), wind ([`wind`]), grounding ([`ground`]), and [`Body`], which steps the elastic
//! model, wind and forward kinematics together for one dancer.
//!
//! Touch this file to change what one step of a dancer does or which kinematics it keeps current.
//! Everything here is a plain struct stepped by the caller — no threads, no clocks, no allocation
//! in a step — so tests, export and the real-time engine drive the same code and get
//! bit-identical results. The models are described in `docs/design.md` ("Physics").

pub mod elastic;
pub mod footing;
pub mod ground;
pub mod legs;
pub mod spring;
pub mod wind;

use std::sync::Arc;

use glam::{Quat, Vec3};

use crate::pose::Pose;
use crate::skeleton::Skeleton;
use elastic::{ElasticModel, JointDynamics};
use wind::{Wind, WindScratch};

/// One dancer: skeleton, elastic state, wind, and the forward-kinematics buffers, sized once.
#[derive(Clone, Debug)]
pub struct Body {
    /// Shared: a clone of a body (a performer's start, a seek checkpoint) copies only its state.
    skeleton: Arc<Skeleton>,
    /// The elastic joint model.
    pub elastic: ElasticModel,
    /// The wind blowing on the body (calm by default).
    pub wind: Wind,
    /// Root translation applied to the pose (metres).
    pub root_translation: Vec3,
    time_s: f64,
    positions: Vec<Vec3>,
    world: Vec<Quat>,
    torques: Vec<Vec3>,
    scratch: Vec<WindScratch>,
    /// What [`Body::step`] recomputes of the kinematics.
    scope: KinematicsScope,
    /// The contact joints and their ancestors, ascending.
    contact_chain: Vec<u16>,
}

/// How much forward kinematics [`Body::step`] does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum KinematicsScope {
    /// Every joint, every step (default): [`Body::positions`] is always current.
    #[default]
    Full,
    /// Only the contact joints and their ancestors (what grounding needs), unless wind needs the
    /// whole body; call [`Body::update_kinematics`] before reading other positions. For stepping
    /// many times between looks (export at 1 kHz, sampled at 60 fps).
    Contacts,
}

impl Body {
    /// A body at rest with per-joint elastic parameters and the skeleton's limits.
    pub fn new(skeleton: Skeleton, dynamics: Vec<JointDynamics>) -> Self {
        let n = skeleton.len();
        let elastic = ElasticModel::for_skeleton(&skeleton, dynamics);
        let skeleton = Arc::new(skeleton);
        let mut body = Self {
            skeleton,
            elastic,
            wind: Wind::default(),
            root_translation: Vec3::ZERO,
            time_s: 0.0,
            positions: vec![Vec3::ZERO; n],
            world: vec![Quat::IDENTITY; n],
            torques: vec![Vec3::ZERO; n],
            scratch: vec![WindScratch::default(); n],
            scope: KinematicsScope::Full,
            contact_chain: Vec::new(),
        };
        body.contact_chain = body.skeleton.contact_chain();
        body.update_kinematics();
        body
    }

    /// The skeleton.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Simulated time, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Recomputes joint positions and world rotations from the elastic state.
    pub fn update_kinematics(&mut self) {
        let elastic = &self.elastic;
        self.skeleton.forward_kinematics_with(
            |i| elastic.rotation(i),
            self.root_translation,
            &mut self.positions,
            &mut self.world,
        );
    }

    /// How much forward kinematics each step does.
    pub fn kinematics_scope(&self) -> KinematicsScope {
        self.scope
    }

    /// Sets how much forward kinematics each step does.
    pub fn set_kinematics_scope(&mut self, scope: KinematicsScope) {
        self.scope = scope;
    }

    /// Recomputes the kinematics the scope asks for (after setting joint states by hand).
    pub fn refresh_kinematics(&mut self) {
        match self.scope {
            KinematicsScope::Full => self.update_kinematics(),
            KinematicsScope::Contacts => self.update_contact_kinematics(),
        }
    }

    /// Recomputes the positions and world rotations of the contact joints and their ancestors.
    pub fn update_contact_kinematics(&mut self) {
        let elastic = &self.elastic;
        self.skeleton.forward_kinematics_subset(
            |i| elastic.rotation(i),
            self.root_translation,
            &self.contact_chain,
            &mut self.positions,
            &mut self.world,
        );
    }

    /// Advances the body by `dt_s` towards `targets` (rotation vectors per joint): wind torques from
    /// the current pose, one exact elastic step, forward kinematics (see [`KinematicsScope`]).
    /// Allocates nothing.
    pub fn step(&mut self, dt_s: f64, targets: &[Vec3]) {
        let external = if !self.wind.blows_at(self.time_s as f32) {
            None
        } else {
            self.wind.torques(
                &self.skeleton,
                &self.positions,
                &self.world,
                self.time_s as f32,
                &mut self.scratch,
                &mut self.torques,
            );
            Some(&self.torques[..])
        };
        self.elastic.step(dt_s, targets, external);
        self.time_s += dt_s;
        if self.scope == KinematicsScope::Full || !self.wind.is_calm() {
            self.update_kinematics();
        } else {
            self.update_contact_kinematics();
        }
    }

    /// Moves the root to `translation` (metres from rest) and every joint with it, without redoing
    /// forward kinematics: a root translation moves all positions alike.
    pub fn set_root_translation(&mut self, translation: Vec3) {
        let shift = translation - self.root_translation;
        for p in &mut self.positions {
            *p += shift;
        }
        self.root_translation = translation;
    }

    /// Replaces the kinematics by `place`'s (footwork standing the body on its feet): it gets the
    /// skeleton, the elastic model and the position and world-rotation buffers, writes every
    /// joint's, and returns the root translation they imply. Allocates nothing.
    pub fn override_kinematics(
        &mut self,
        place: impl FnOnce(&Skeleton, &ElasticModel, &mut [Vec3], &mut [Quat]) -> Vec3,
    ) {
        self.root_translation = place(
            &self.skeleton,
            &self.elastic,
            &mut self.positions,
            &mut self.world,
        );
    }

    /// World joint positions after the last step, metres.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// World joint rotations after the last step.
    pub fn world_rotations(&self) -> &[Quat] {
        &self.world
    }

    /// The current pose.
    pub fn pose(&self) -> Pose {
        let mut pose = self.elastic.pose(&self.skeleton);
        pose.root_translation = self.root_translation;
        pose
    }
}
