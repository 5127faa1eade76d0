//! The status bar and the notices it shows: the engine's counters, the sound device, the
//! frame time, and the latest message from whatever the user did last.
//!
//! Touch this to change what the status bar says. Panels say things through [`Notices`], the
//! sink they get in their [`super::panels::PanelContext`].

use std::time::{Duration, Instant};

use egui::{Color32, RichText};

use super::session::{AudioState, Session};

/// How long a notice stays in the status bar.
pub const NOTICE_SHOWN_S: f64 = 12.0;

/// A message for the status bar.
#[derive(Clone, Debug)]
pub struct Notice {
    /// What it says.
    pub text: String,
    /// An error (shown red) or news (green).
    pub error: bool,
    /// When it was said.
    pub at: Instant,
}

/// Where messages for the status bar go; the latest one is shown.
#[derive(Clone, Debug, Default)]
pub struct Notices {
    latest: Option<Notice>,
}

impl Notices {
    /// Says `text` in the status bar.
    pub fn notify(&mut self, text: impl Into<String>) {
        self.latest = Some(Notice {
            text: text.into(),
            error: false,
            at: Instant::now(),
        });
    }

    /// Reports an error in the status bar.
    pub fn report(&mut self, e: &anyhow::Error) {
        self.latest = Some(Notice {
            text: format!("{e:#}"),
            error: true,
            at: Instant::now(),
        });
    }

    /// The latest message.
    pub fn latest(&self) -> Option<&Notice> {
        self.latest.as_ref()
    }
}

/// The status bar: engine counters, where the time comes from, the frame time, the notice.
pub fn status_bar(ui: &mut egui::Ui, session: &Session, frame_ms: f32, notices: &Notices) {
    ui.horizontal(|ui| {
        let stats = session.stats();
        let audio = match session.audio_state() {
            AudioState::Device(d) => format!("audio: {d}"),
            AudioState::Wall(why) => format!("audio: {why}; wall clock"),
        };
        ui.label(format!(
            "engine: step {:.1} µs (max {:.0}), {} late of {}, {} dropped{}",
            stats.last_step_us,
            stats.max_step_us,
            stats.late_steps,
            stats.steps,
            stats.dropped,
            if stats.realtime { ", real-time" } else { "" }
        ));
        ui.separator();
        ui.label(audio);
        ui.separator();
        ui.label(format!("frame {frame_ms:.1} ms"));
        if let Some(n) = notices.latest()
            && n.at.elapsed() < Duration::from_secs_f64(NOTICE_SHOWN_S)
        {
            ui.separator();
            let color = if n.error {
                Color32::from_rgb(255, 120, 100)
            } else {
                Color32::from_rgb(150, 220, 150)
            };
            ui.label(RichText::new(&n.text).color(color));
        }
    });
}
