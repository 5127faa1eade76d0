//! The session's edits to how the dancer moves: the model's dynamics (every joint, one joint,
//! the paper's §5.2 styles), fitting the stiffness to the tempo, the wind, and the live scales;
//! and what is live in the engine now (the controllers' scales and wind over those settings).
//!
//! Touch this for what a physics-panel edit does. Dynamics edits rebuild the performer; wind
//! and live scales go to the running engine at once.

use std::sync::Arc;

use super::{LiveScales, Session};
use crate::choreo::perform::DEFAULT_TEMPO_FIT;
use crate::engine::{Command, LiveControls};
use crate::physics::elastic::{JointDynamics, Style};
use crate::physics::wind::Wind;
use crate::skeleton::{JointId, Skeleton};

impl Session {
    /// The model's default dynamics (every joint without an override).
    pub fn dynamics(&self) -> JointDynamics {
        self.model.dynamics
    }

    /// A joint's dynamics (its override over the default).
    pub fn joint_dynamics(&self, joint: JointId) -> JointDynamics {
        self.model
            .dynamics
            .with_override(&self.model.skeleton.joint(joint).dynamics)
    }

    /// Sets the model's default dynamics (clamped into the UI's ranges) and reloads the dance.
    pub fn set_dynamics(&mut self, dynamics: JointDynamics) -> anyhow::Result<()> {
        let mut model = (*self.model).clone();
        model.dynamics = dynamics.clamped();
        self.model = Arc::new(model);
        self.reload_performer()
    }

    /// Sets one joint's dynamics (an override; `None` clears it) and reloads the dance.
    pub fn set_joint_dynamics(
        &mut self,
        joint: JointId,
        dynamics: Option<JointDynamics>,
    ) -> anyhow::Result<()> {
        let mut joints = self.model.skeleton.joints().to_vec();
        let o = &mut joints[joint.index()].dynamics;
        match dynamics.map(|d| d.clamped()) {
            Some(d) => {
                o.inertia = Some(d.inertia);
                o.damping = Some(d.damping);
                o.stiffness = Some(d.stiffness);
            }
            None => *o = Default::default(),
        }
        let mut model = (*self.model).clone();
        model.skeleton = Skeleton::new(self.model.skeleton.name(), joints)?;
        self.model = Arc::new(model);
        self.reload_performer()
    }

    /// Restyles every joint's dynamics from the model's defaults (the paper's §5.2 styles;
    /// `None`: the defaults) and reloads the dance.
    pub fn apply_style(&mut self, style: Option<Style>) -> anyhow::Result<()> {
        let defaults = Arc::clone(&self.model_defaults);
        let mut joints = defaults.skeleton.joints().to_vec();
        if let Some(s) = style {
            for j in &mut joints {
                if j.dynamics != Default::default() {
                    let d = defaults
                        .dynamics
                        .with_override(&j.dynamics)
                        .styled(s)
                        .clamped();
                    j.dynamics.inertia = Some(d.inertia);
                    j.dynamics.damping = Some(d.damping);
                    j.dynamics.stiffness = Some(d.stiffness);
                }
            }
        }
        let mut model = (*defaults).clone();
        model.dynamics = style.map_or(defaults.dynamics, |s| defaults.dynamics.styled(s).clamped());
        model.skeleton = Skeleton::new(defaults.skeleton.name(), joints)?;
        self.model = Arc::new(model);
        self.reload_performer()
    }

    /// Whether the stiffness is fitted to the tempo (see
    /// [`crate::choreo::perform::PerformerSettings::tempo_fit`]).
    pub fn set_tempo_fit(&mut self, on: bool) -> anyhow::Result<()> {
        self.settings.tempo_fit = on.then_some(DEFAULT_TEMPO_FIT);
        self.reload_performer()
    }

    /// The wind on the dancer.
    pub fn wind(&self) -> Wind {
        self.wind
    }

    /// Wind from now on.
    pub fn set_wind(&mut self, wind: Wind) {
        self.wind = wind;
        self.settings.wind = wind;
        self.engine.send(Command::Wind(wind));
    }

    /// The live stiffness and damping scales set here (not the MIDI controllers': see
    /// [`Session::live_controls`]).
    pub fn live_scales(&self) -> LiveScales {
        self.live_scales
    }

    /// Scales every joint's stiffness and damping live: the scale that changed takes over from
    /// its controller (the other stays as it is).
    pub fn set_live_scales(&mut self, scales: LiveScales) {
        let old = std::mem::replace(&mut self.live_scales, scales);
        if scales.stiffness != old.stiffness {
            self.engine.send(Command::LiveStiffness(scales.stiffness));
        }
        if scales.damping != old.damping {
            self.engine.send(Command::LiveDamping(scales.damping));
        }
    }

    /// What is live in the engine now: the stiffness and damping scales and the wind in effect,
    /// each the setting's here or a MIDI controller's (the mod wheel, CC 74, pitch bend).
    pub fn live_controls(&mut self) -> LiveControls {
        self.engine.latest().controls
    }
}
