//! The studio: an eframe (egui 0.37, wgpu) application for posing, posture pools, physics, the
//! timeline and mapping rules, live MIDI and playback, with the 3-D view drawn by
//! [`crate::render`] on eframe's own wgpu device.
//!
//! Touch this folder for anything the user sees in the window. The layers, each using only
//! those below it: [`session`] is the document and the running engine (no UI: tests drive it
//! directly); [`posing`] the pose editor and its spring-model drag; [`viewport`] the 3-D view,
//! picking and thumbnails; [`panels`] the panels, each a struct with its own state that draws
//! with a narrow [`panels::PanelContext`] and answers with [`action::Action`]s, as the
//! [`import_motion`] window does (File → Import motion…); [`menu`],
//! [`keys`] and [`status`] the menu bar and toolbar, the keyboard, the status bar; [`app`] the
//! window layout, and the one place actions are carried out. Beside them: [`settings`] (what is
//! remembered, how a run starts), [`recovery`] (the copy of unsaved edits), [`clock`] (the timers'
//! clock), [`measure`] (`--measure`), [`look`] (colours and spacing). `anyhow` carries errors here, as in the CLI: every one ends
//! in the status bar as one line.

pub mod action;
pub mod app;
pub mod clock;
pub mod import_motion;
pub mod keys;
pub mod look;
pub mod measure;
pub mod menu;
pub mod panels;
pub mod posing;
pub mod recovery;
pub mod session;
pub mod settings;
pub mod status;
pub mod viewport;

pub use action::{Action, Mode, Pending};
pub use app::StudioApp;
pub use clock::Clock;
pub use session::{AudioMode, Session};
pub use settings::{Settings, StudioOptions};

/// Opens the studio window and runs it until it is closed.
pub fn run(mut options: StudioOptions) -> anyhow::Result<()> {
    options.started.get_or_insert_with(std::time::Instant::now);
    // A depth buffer in the window's pass, for the 3-D view to draw into (egui ignores it).
    options.window_depth = Some(viewport::window_depth_format());
    let mut wgpu_options = eframe::egui_wgpu::WgpuConfiguration::default();
    if let eframe::egui_wgpu::WgpuSetup::CreateNew(setup) = &mut wgpu_options.wgpu_setup {
        // The 3-D view's limits, not egui's WebGL2 defaults on the GL backend (they leave out
        // the vertex-stage storage buffers it reads the joints from).
        setup.device_descriptor = std::sync::Arc::new(|adapter| wgpu::DeviceDescriptor {
            label: Some("pirouette studio"),
            required_limits: crate::render::required_limits(adapter),
            ..Default::default()
        });
    }
    if options.measure_s.is_some() {
        // Measure what a frame costs, not the display's refresh.
        wgpu_options.surface.present_mode = wgpu::PresentMode::AutoNoVsync;
    }
    let native = eframe::NativeOptions {
        wgpu_options,
        viewport: egui::ViewportBuilder::default()
            .with_title("Pirouette")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([900.0, 560.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        depth_buffer: viewport::WINDOW_DEPTH_BITS,
        // egui dithers to hide banding in smooth gradients; the studio paints flat colours and
        // shows its 8-bit 3-D view 1:1, so there is nothing to smooth, and the noise costs a
        // software rasteriser time every frame.
        dithering: false,
        ..Default::default()
    };
    let result = eframe::run_native(
        "pirouette",
        native,
        Box::new(|cc| {
            let remembered: Settings = cc
                .storage
                .and_then(|s| eframe::get_value(s, settings::SETTINGS_KEY))
                .unwrap_or_default();
            look::style(&cc.egui_ctx);
            let app = StudioApp::new(options, remembered, cc.wgpu_render_state.clone())
                .map_err(|e| -> Box<dyn std::error::Error + Send + Sync> { e.into() })?;
            Ok(Box::new(app))
        }),
    );
    result.map_err(|e| anyhow::anyhow!("cannot open the studio window: {e}"))
}
