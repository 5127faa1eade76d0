//! What the live controllers have done to the physics ([`LiveControls`]): the stiffness and
//! damping scales and the wind in effect, and who set each last ([`ControlSource`]): the caller's
//! own setting (the studio's sliders) or a MIDI controller (the mod wheel, CC 74, pitch bend).
//! The engine core keeps it and the real-time loop publishes it with each pose, so the studio
//! can show what is live rather than only its own settings.
//!
//! Touch this to report another live value. It is plain `Copy` data: publishing it allocates
//! nothing.

use crate::physics::wind::Wind;

/// Who set a live value last.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ControlSource {
    /// The caller's own setting (the studio's slider; the dance's own at the start).
    #[default]
    Setting,
    /// The mod wheel, CC 1 (stiffness).
    ModWheel,
    /// Controller 74 (damping).
    Cc74,
    /// The pitch bend wheel (wind).
    PitchBend,
}

impl ControlSource {
    /// The controller's name as a player knows it (`None` for the caller's own setting).
    pub fn controller_name(self) -> Option<&'static str> {
        match self {
            ControlSource::Setting => None,
            ControlSource::ModWheel => Some("mod wheel"),
            ControlSource::Cc74 => Some("CC 74"),
            ControlSource::PitchBend => Some("pitch bend"),
        }
    }
}

/// The live values in effect and where each came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveControls {
    /// Every joint's stiffness × this.
    pub stiffness_scale: f64,
    /// Who set [`LiveControls::stiffness_scale`].
    pub stiffness_from: ControlSource,
    /// Every joint's damping × this.
    pub damping_scale: f64,
    /// Who set [`LiveControls::damping_scale`].
    pub damping_from: ControlSource,
    /// The wind blowing (the setting's, or bent by the pitch wheel).
    pub wind: Wind,
    /// Whether the wind is the setting's or the pitch wheel's.
    pub wind_from: ControlSource,
}

impl LiveControls {
    /// The dance's own dynamics (scales of 1) and `wind`, all from the setting.
    pub fn settled(wind: Wind) -> Self {
        Self {
            stiffness_scale: 1.0,
            stiffness_from: ControlSource::Setting,
            damping_scale: 1.0,
            damping_from: ControlSource::Setting,
            wind,
            wind_from: ControlSource::Setting,
        }
    }
}

impl Default for LiveControls {
    fn default() -> Self {
        Self::settled(Wind::default())
    }
}
