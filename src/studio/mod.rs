//! The studio: an eframe (egui 0.37, wgpu) application for posing, posture pools, physics, the
//! timeline and mapping rules, live MIDI and playback, with the 3-D view drawn by
//! [`crate::render`] on eframe's own wgpu device.
//!
//! Touch this folder for anything the user sees in the window. The pieces: [`session`] is the
//! document and the running engine (no UI: tests drive it directly); [`posing`] the pose editor
//! and its spring-model drag; [`viewport`] the 3-D view, picking and thumbnails; [`app`] the
//! window layout, shortcuts and settings; [`panels`], [`timeline_ui`], [`mapping_ui`] and
//! [`midi_ui`] the panels. `anyhow` carries errors here, as in the CLI: every one ends in the
//! status bar as one line.

pub mod app;
pub mod mapping_ui;
pub mod midi_ui;
pub mod panels;
pub mod posing;
pub mod session;
pub mod timeline_ui;
pub mod viewport;

pub use app::{Settings, StudioApp, StudioOptions};
pub use session::{AudioMode, Session};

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
        // shows its 8-bit 3-D view 1:1, so there is nothing to smooth, and on a software
        // rasteriser the noise costs about 2 ms a frame.
        dithering: false,
        ..Default::default()
    };
    let result = eframe::run_native(
        "pirouette",
        native,
        Box::new(|cc| {
            let settings: Settings = cc
                .storage
                .and_then(|s| eframe::get_value(s, app::SETTINGS_KEY))
                .unwrap_or_default();
            style(&cc.egui_ctx);
            let app = StudioApp::new(options, settings, cc.wgpu_render_state.clone())
                .map_err(|e| -> Box<dyn std::error::Error + Send + Sync> { e.into() })?;
            Ok(Box::new(app))
        }),
    );
    result.map_err(|e| anyhow::anyhow!("cannot open the studio window: {e}"))
}

/// The panels' colour. The window is cleared to it (the app's `clear_color`) and the panels are
/// drawn with no fill of their own: egui would otherwise paint every panel over the cleared
/// window, which on a software rasteriser (lavapipe) is the largest single cost of a frame.
pub fn panel_colour() -> egui::Color32 {
    egui::Visuals::dark().panel_fill
}

/// The studio's look: dark, a little roomier than egui's default; panels unfilled over a window
/// cleared to [`panel_colour`].
pub fn style(ctx: &egui::Context) {
    let mut visuals = egui::Visuals::dark();
    visuals.panel_fill = egui::Color32::TRANSPARENT;
    ctx.set_visuals(visuals);
    ctx.global_style_mut(|s| {
        s.spacing.item_spacing = egui::vec2(6.0, 5.0);
        s.spacing.button_padding = egui::vec2(6.0, 3.0);
    });
}
