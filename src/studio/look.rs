//! The studio's look: egui's dark visuals a little roomier, and panels drawn unfilled over a
//! window cleared to their colour.
//!
//! Touch this to change the studio's colours or spacing.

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
