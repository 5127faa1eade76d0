//! The studio's panels, one room each: a struct holding the panel's own state, whose `ui` draws
//! it with a [`PanelContext`] (the session and the notice sink) plus the few things it reads from
//! elsewhere, and returns the [`super::action::Action`]s it needs from the rest of the studio.
//! No panel sees the whole app (the pattern of egui's demo windows, `egui_demo_lib/src/demo/`).
//!
//! Touch this folder to change a panel: [`models`] the model pool, [`postures`] the posture
//! pool, [`physics`] the dynamics and wind, [`mapping`] the mapping rules, [`midi`] MIDI input,
//! the key map and takes, [`timeline`] the transport and the timeline.

pub mod mapping;
pub mod midi;
pub mod models;
pub mod physics;
pub mod postures;
pub mod steps;
pub mod timeline;

pub use self::mapping::MappingPanel;
pub use self::midi::MidiPanel;
pub use self::models::ModelPanel;
pub use self::physics::PhysicsPanel;
pub use self::postures::PosturePanel;
pub use self::postures::PosturePick;
pub use self::timeline::TimelinePanel;

use super::session::Session;
use super::status::Notices;

/// What every panel gets to work with: the document and where to say things.
pub struct PanelContext<'a> {
    /// The document and the engine.
    pub session: &'a mut Session,
    /// The status bar's messages.
    pub notices: &'a mut Notices,
}

impl PanelContext<'_> {
    /// Says `text` in the status bar.
    pub fn notify(&mut self, text: impl Into<String>) {
        self.notices.notify(text);
    }

    /// Reports an error in the status bar.
    pub fn report(&mut self, e: &anyhow::Error) {
        self.notices.report(e);
    }

    /// Runs `f` and reports its error, if any.
    pub fn attempt(&mut self, f: impl FnOnce(&mut Self) -> anyhow::Result<()>) {
        if let Err(e) = f(self) {
            self.notices.report(&e);
        }
    }
}
