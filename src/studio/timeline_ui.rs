//! The transport (play/pause, seek, loop, volume, tempo and meter) and the timeline: bars and
//! beats ruled, a note-density lane, the keyframe lane with posture names, the playhead
//! following the audio.
//!
//! Touch this for how the timeline answers the mouse. Click the ruler to seek; drag across the
//! note lane to select a range (loop it, regenerate it); click the keyframe lane to put the
//! selected posture on the nearest beat; drag a keyframe to move it (it snaps to beats; hold Alt
//! to place it freely); right-click a keyframe to delete it; scroll to zoom, Shift+scroll to
//! scroll.

use egui::{Align2, Color32, FontId, Pos2, Rect, RichText, Sense, Stroke, Vec2};

use super::app::StudioApp;
use crate::pose::Layer;

/// Height of the bar ruler, points.
const RULER_PT: f32 = 18.0;
/// Height of the note lane, points.
const NOTES_PT: f32 = 44.0;
/// Height of the keyframe lane, points.
const KEYS_PT: f32 = 54.0;

/// The timeline's zoom, scroll and selection.
#[derive(Clone, Debug)]
pub struct TimelineView {
    /// Points per second.
    pub px_per_s: f32,
    /// Time at the left edge, seconds.
    pub scroll_s: f64,
    /// The selected range, seconds.
    pub selection: Option<(f64, f64)>,
    /// The keyframe being dragged (index) and where it is now, seconds.
    pub dragging: Option<(usize, f64)>,
    /// Keep the playhead in view while playing.
    pub follow: bool,
    /// The tempo scale being edited (applied when the drag ends).
    pub tempo: f64,
    /// Where the lanes were last drawn (for tests and hit testing).
    pub ruler_rect: Rect,
    /// Where the keyframe lane was last drawn.
    pub keys_rect: Rect,
    /// Where the note lane was last drawn.
    pub notes_rect: Rect,
    density: Vec<f32>,
    density_for: Option<std::path::PathBuf>,
    select_from: Option<f64>,
}

impl Default for TimelineView {
    fn default() -> Self {
        Self {
            px_per_s: 60.0,
            scroll_s: 0.0,
            selection: None,
            dragging: None,
            follow: true,
            tempo: 1.0,
            ruler_rect: Rect::NOTHING,
            keys_rect: Rect::NOTHING,
            notes_rect: Rect::NOTHING,
            density: Vec::new(),
            density_for: None,
            select_from: None,
        }
    }
}

/// Width of a note-density bin, seconds.
const DENSITY_BIN_S: f64 = 0.05;

impl TimelineView {
    /// The x of time `t_s` in the lanes last drawn.
    pub fn x_of(&self, t_s: f64) -> f32 {
        self.keys_rect.min.x + ((t_s - self.scroll_s) as f32) * self.px_per_s
    }

    /// The time at `x`.
    pub fn t_of(&self, x: f32) -> f64 {
        self.scroll_s + f64::from((x - self.keys_rect.min.x) / self.px_per_s)
    }
}

fn fmt_time(t: f64) -> String {
    let t = t.max(0.0);
    format!("{}:{:04.1}", (t / 60.0).floor() as u64, t % 60.0)
}

/// The transport row.
pub fn transport(app: &mut StudioApp, ui: &mut egui::Ui) {
    let position = app.session.position_s();
    let end = app.session.song_end_s();
    ui.horizontal(|ui| {
        if ui.button("⏮").on_hover_text("back to the start").clicked() {
            app.session.seek(0.0);
        }
        let playing = app.session.is_playing();
        if ui
            .button(if playing { "⏸ Pause" } else { "▶ Play" })
            .on_hover_text("Space")
            .clicked()
        {
            app.session.set_playing(!playing);
        }
        if app.session.song.is_some() {
            ui.label(
                RichText::new(format!("{} / {}", fmt_time(position), fmt_time(end))).monospace(),
            );
            let mut seek = position as f32;
            let slider = ui.add(
                egui::Slider::new(&mut seek, 0.0..=end.max(0.1) as f32)
                    .show_value(false)
                    .trailing_fill(true),
            );
            if slider.changed() {
                app.session.seek(f64::from(seek));
            }
        } else {
            // No song to seek in: the time the keys have been dancing.
            ui.label(RichText::new(fmt_time(position)).monospace())
                .on_hover_text("no song: the dancer follows the keys");
        }
        if let Some(song) = &app.session.song {
            let score = &song.score;
            let bpm = score.tempo_map().tempo_at_s(position).bpm();
            let sig = score
                .time_signatures()
                .iter()
                .rev()
                .find(|s| score.signature_time_s(s) <= position + 1e-9)
                .or(score.time_signatures().first());
            let meter = sig.map_or("4/4".to_owned(), |s| {
                format!("{}/{}", s.numerator, s.denominator)
            });
            let bar = score
                .downbeats_s()
                .partition_point(|&d| d <= position + 1e-9);
            ui.label(
                RichText::new(format!("{bpm:.1} BPM · {meter} · bar {bar}"))
                    .monospace()
                    .color(Color32::from_rgb(170, 200, 255)),
            );
        }
        ui.separator();
        let looping = app.session.loop_range.is_some();
        if ui
            .selectable_label(looping, "🔁 Loop")
            .on_hover_text("loop the selected range (drag across the note lane to select); L")
            .clicked()
        {
            toggle_loop(app);
        }
        ui.separator();
        ui.label("Tempo");
        let scale = &mut app.timeline.tempo;
        let r = ui
            .add(
                egui::DragValue::new(scale)
                    .range(0.25..=2.0)
                    .speed(0.01)
                    .fixed_decimals(2)
                    .suffix("×"),
            )
            .on_hover_text("play the song slower or faster (same pitch); double-click to type");
        let scale = *scale;
        if (r.changed() && !r.dragged()) || r.drag_stopped() {
            app.attempt(|app| app.session.set_tempo_scale(scale));
        }
        if scale != 1.0 && ui.small_button("1×").clicked() {
            app.timeline.tempo = 1.0;
            app.attempt(|app| app.session.set_tempo_scale(1.0));
        }
        ui.separator();
        ui.label("Volume");
        let mut v = app.session.volume;
        if ui
            .add(egui::Slider::new(&mut v, 0.0..=2.0).show_value(false))
            .changed()
        {
            app.session.set_volume(v);
            app.settings.volume = v;
        }
    });
}

/// Loops the selection (a bar if nothing is selected), or stops looping.
pub fn toggle_loop(app: &mut StudioApp) {
    if app.session.loop_range.is_some() {
        app.session.set_loop(None);
        app.notify("loop off");
        return;
    }
    let range = app.timeline.selection.or_else(|| {
        let song = app.session.song.as_ref()?;
        let d = song.score.downbeats_s();
        let p = app.session.position_s();
        let i = d.partition_point(|&t| t <= p).saturating_sub(1);
        Some((*d.get(i)?, *d.get(i + 1)?))
    });
    match range {
        Some((a, b)) if b > a + 0.05 => {
            app.session.set_loop(Some((a, b)));
            app.notify(format!("looping {} – {}", fmt_time(a), fmt_time(b)));
        }
        _ => app.notify("select a range in the note lane to loop it"),
    }
}

/// The timeline lanes and their toolbar.
pub fn timeline(app: &mut StudioApp, ui: &mut egui::Ui) {
    let position = app.session.position_s();
    ui.horizontal(|ui| {
        let selected = app.postures.selected.clone();
        ui.label(match &selected {
            Some(p) => RichText::new(format!(
                "click a beat to put `{p}` (extent {:.2}) there",
                app.postures.extent
            )),
            None => RichText::new("select a posture in the Postures tab, then click a beat").weak(),
        });
        ui.separator();
        let sel = app.timeline.selection;
        if ui
            .add_enabled(sel.is_some(), egui::Button::new("⟳ Regenerate selection"))
            .on_hover_text("plan the selected range again from the rules; your own keyframes stay")
            .clicked()
            && let Some((a, b)) = sel
        {
            app.attempt(|app| {
                app.session.regenerate(a..b)?;
                app.notify(format!("regenerated {} – {}", fmt_time(a), fmt_time(b)));
                Ok(())
            });
        }
        if ui.button("💾 Save").on_hover_text("Ctrl+S").clicked() {
            app.save();
        }
        if ui.button("Reload").clicked() {
            app.request(super::app::Pending::ReloadDance);
        }
        ui.checkbox(&mut app.timeline.follow, "follow playhead");
        if ui.small_button("−").on_hover_text("zoom out").clicked() {
            app.timeline.px_per_s = (app.timeline.px_per_s / 1.5).max(2.0);
        }
        if ui.small_button("+").on_hover_text("zoom in").clicked() {
            app.timeline.px_per_s = (app.timeline.px_per_s * 1.5).min(2000.0);
        }
    });

    let width = ui.available_width();
    let (rect, response) = ui.allocate_exact_size(
        Vec2::new(width, RULER_PT + NOTES_PT + KEYS_PT),
        Sense::click_and_drag(),
    );
    let view = &mut app.timeline;
    view.ruler_rect = Rect::from_min_size(rect.min, Vec2::new(width, RULER_PT));
    view.notes_rect = Rect::from_min_size(
        rect.min + Vec2::new(0.0, RULER_PT),
        Vec2::new(width, NOTES_PT),
    );
    view.keys_rect = Rect::from_min_size(
        rect.min + Vec2::new(0.0, RULER_PT + NOTES_PT),
        Vec2::new(width, KEYS_PT),
    );

    // Zoom and scroll.
    if response.hovered() {
        let (scroll, shift, pointer) = ui.input(|i| {
            (
                i.smooth_scroll_delta,
                i.modifiers.shift,
                i.pointer.hover_pos(),
            )
        });
        let dy = if scroll.y != 0.0 { scroll.y } else { scroll.x };
        if dy != 0.0 {
            if shift || scroll.x != 0.0 {
                view.scroll_s -= f64::from(dy / view.px_per_s);
            } else if let Some(p) = pointer {
                let t = view.t_of(p.x);
                view.px_per_s = (view.px_per_s * (dy * 0.003).exp()).clamp(2.0, 2000.0);
                view.scroll_s = t - f64::from((p.x - rect.min.x) / view.px_per_s);
            }
            view.follow = false;
        }
    }
    let visible_s = f64::from(width / view.px_per_s);
    if view.follow
        && app.session.is_playing()
        && (position > view.scroll_s + visible_s * 0.85 || position < view.scroll_s)
    {
        view.scroll_s = position - visible_s * 0.15;
    }
    let end = app.session.song_end_s();
    view.scroll_s = view.scroll_s.clamp(-1.0, (end - visible_s * 0.5).max(-1.0));

    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_rgb(18, 20, 26));
    painter.rect_filled(view.ruler_rect, 0.0, Color32::from_rgb(30, 33, 42));
    let (t0, t1) = (view.scroll_s, view.scroll_s + visible_s);

    let Some((song_path, score)) = app
        .session
        .song
        .as_ref()
        .map(|s| (s.path.clone(), std::sync::Arc::clone(&s.score)))
    else {
        painter.text(
            rect.center(),
            Align2::CENTER_CENTER,
            "No song: the keys play postures. Open a MIDI file (File menu, or drop one here)",
            FontId::proportional(14.0),
            Color32::GRAY,
        );
        return;
    };
    let score = &*score;

    // Note density, drawn like a waveform.
    if view.density_for.as_deref() != Some(song_path.as_path()) {
        let bins = (score.end_time_s() / DENSITY_BIN_S).ceil() as usize + 1;
        let mut d = vec![0f32; bins.min(1_000_000)];
        for n in score.notes() {
            let i = (n.start_s / DENSITY_BIN_S) as usize;
            if let Some(v) = d.get_mut(i) {
                *v += f32::from(n.velocity.value()) / 127.0;
            }
        }
        // A little smoothing so the lane reads as a level.
        let smooth: Vec<f32> = (0..d.len())
            .map(|i| {
                let lo = i.saturating_sub(2);
                let hi = (i + 3).min(d.len());
                d[lo..hi].iter().sum::<f32>() / (hi - lo) as f32
            })
            .collect();
        let max = smooth.iter().copied().fold(1e-6, f32::max);
        view.density = smooth.into_iter().map(|v| v / max).collect();
        view.density_for = Some(song_path.clone());
    }
    // One mesh for the whole lane: a 2-pt column per step, two triangles each (a line segment per
    // column would be eight, feathered: thousands of triangles a frame for a software rasteriser).
    let mid_y = view.notes_rect.center().y;
    let half_h = NOTES_PT * 0.45;
    let step_px = 2.0f32;
    let colour = Color32::from_rgb(70, 130, 170);
    let mut lane = egui::Mesh::default();
    let mut x = rect.min.x;
    while x < rect.max.x {
        let t = view.t_of(x);
        if t >= 0.0 {
            let i = (t / DENSITY_BIN_S) as usize;
            let j = ((view.t_of(x + step_px)) / DENSITY_BIN_S) as usize;
            let v = view.density[i.min(view.density.len() - 1)..=j.min(view.density.len() - 1)]
                .iter()
                .copied()
                .fold(0.0, f32::max);
            if v > 0.0 {
                let column = Rect::from_x_y_ranges(
                    x - 0.5 * step_px..=x + 0.5 * step_px,
                    mid_y - v * half_h..=mid_y + v * half_h,
                );
                lane.add_colored_rect(column, colour);
            }
        }
        x += step_px;
    }
    painter.add(egui::Shape::mesh(lane));

    // Selection.
    if let Some((a, b)) = view.selection {
        let r = Rect::from_x_y_ranges(
            view.x_of(a)..=view.x_of(b),
            rect.min.y + RULER_PT..=rect.max.y,
        );
        painter.rect_filled(r, 0.0, Color32::from_rgba_unmultiplied(90, 160, 255, 36));
    }
    if let Some((a, b)) = app.session.loop_range {
        let r = Rect::from_x_y_ranges(view.x_of(a)..=view.x_of(b), view.ruler_rect.y_range());
        painter.rect_filled(r, 0.0, Color32::from_rgba_unmultiplied(90, 220, 120, 90));
    }

    // Beats and bars.
    let beats = score.beats_s();
    let downbeats = score.downbeats_s();
    let beat_px = if beats.len() > 1 {
        ((beats[beats.len() - 1] - beats[0]) / (beats.len() - 1) as f64) as f32 * view.px_per_s
    } else {
        100.0
    };
    if beat_px > 6.0 {
        for &b in beats.iter().filter(|&&b| b >= t0 && b <= t1) {
            let x = view.x_of(b);
            painter.line_segment(
                [
                    Pos2::new(x, rect.min.y + RULER_PT),
                    Pos2::new(x, rect.max.y),
                ],
                Stroke::new(1.0, Color32::from_rgb(40, 44, 56)),
            );
        }
    }
    let bar_every = (60.0 / (beat_px * 4.0).max(1.0)).ceil().max(1.0) as usize;
    for (i, &d) in downbeats.iter().enumerate() {
        if d < t0 - 10.0 || d > t1 {
            continue;
        }
        let x = view.x_of(d);
        painter.line_segment(
            [Pos2::new(x, rect.min.y), Pos2::new(x, rect.max.y)],
            Stroke::new(1.0, Color32::from_rgb(75, 80, 100)),
        );
        if i % bar_every == 0 {
            painter.text(
                Pos2::new(x + 3.0, rect.min.y + 2.0),
                Align2::LEFT_TOP,
                format!("{}", i + 1),
                FontId::monospace(11.0),
                Color32::from_rgb(190, 195, 210),
            );
        }
    }
    // Tempo changes.
    for change in score.tempo_map().changes().iter().skip(1) {
        let t = score.tempo_map().seconds_at(change.tick as f64);
        if t >= t0 && t <= t1 {
            painter.text(
                Pos2::new(view.x_of(t) + 3.0, rect.min.y + RULER_PT + 2.0),
                Align2::LEFT_TOP,
                format!("♩={:.0}", change.bpm()),
                FontId::proportional(10.0),
                Color32::from_rgb(240, 200, 120),
            );
        }
    }

    // Keyframes.
    let keys_y = view.keys_rect.center().y;
    let mut hovered_key = None;
    let pointer = response.hover_pos().or(response.interact_pointer_pos());
    let mut last_label_x = f32::NEG_INFINITY;
    let keyframes = &app.session.timeline.keyframes;
    let mut order: Vec<usize> = (0..keyframes.len()).collect();
    order.sort_by(|&a, &b| keyframes[a].time_s.total_cmp(&keyframes[b].time_s));
    for &i in &order {
        let k = &keyframes[i];
        let time_s = match view.dragging {
            Some((d, t)) if d == i => t,
            _ => k.time_s,
        };
        if time_s < t0 - 5.0 || time_s > t1 + 1.0 {
            continue;
        }
        let x = view.x_of(time_s);
        let xs = view.x_of(k.send_s.min(time_s));
        painter.line_segment(
            [Pos2::new(xs, keys_y + 10.0), Pos2::new(x, keys_y + 10.0)],
            Stroke::new(1.0, Color32::from_rgb(80, 90, 120)),
        );
        let manual = k.source == crate::choreo::mapping::OVERRIDE_SOURCE;
        let hot = pointer.is_some_and(|p| view.keys_rect.contains(p) && (p.x - x).abs() < 6.0);
        if hot {
            hovered_key = Some(i);
        }
        let color = if hot {
            Color32::from_rgb(255, 255, 255)
        } else if manual {
            Color32::from_rgb(255, 170, 70)
        } else {
            Color32::from_rgb(140, 200, 255)
        };
        let r = 5.0;
        painter.add(egui::Shape::convex_polygon(
            vec![
                Pos2::new(x, keys_y - r),
                Pos2::new(x + r, keys_y),
                Pos2::new(x, keys_y + r),
                Pos2::new(x - r, keys_y),
            ],
            color,
            Stroke::NONE,
        ));
        if x > last_label_x + 4.0 || hot || manual {
            let label = if k.layers.is_empty() {
                "rest".to_owned()
            } else {
                k.layers
                    .iter()
                    .map(|l| l.posture.as_str())
                    .collect::<Vec<_>>()
                    .join("+")
            };
            let at = Pos2::new(x + 2.0, view.keys_rect.min.y + 2.0);
            let galley = painter.layout_no_wrap(label, FontId::proportional(10.5), color);
            let r = Rect::from_min_size(at, galley.size());
            if manual || hot {
                // Your own keyframes' names stay readable over the planned ones'.
                painter.rect_filled(r.expand(1.0), 2.0, Color32::from_rgb(18, 20, 26));
            }
            painter.galley(at, galley, color);
            last_label_x = r.max.x;
        }
    }
    // Playhead.
    let px = view.x_of(position);
    painter.line_segment(
        [Pos2::new(px, rect.min.y), Pos2::new(px, rect.max.y)],
        Stroke::new(2.0, Color32::from_rgb(255, 80, 80)),
    );

    // Interaction.
    let press = ui.input(|i| i.pointer.press_origin());
    let alt = ui.input(|i| i.modifiers.alt);
    let snap = |t: f64| -> f64 {
        if alt || beats.is_empty() {
            return t.max(0.0);
        }
        let i = beats.partition_point(|&b| b < t);
        let candidates = [i.checked_sub(1), Some(i)];
        candidates
            .into_iter()
            .flatten()
            .filter_map(|i| beats.get(i).copied())
            .min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs()))
            .unwrap_or(t)
    };
    if response.drag_started()
        && let Some(o) = press
    {
        if view.keys_rect.contains(o) {
            if let Some(i) = hovered_key {
                view.dragging = Some((i, keyframes[i].time_s));
            }
        } else if view.notes_rect.contains(o) {
            view.select_from = Some(view.t_of(o.x).max(0.0));
        }
    }
    if response.dragged()
        && let Some(p) = response.interact_pointer_pos()
    {
        let t = view.t_of(p.x);
        if let Some((i, _)) = view.dragging {
            view.dragging = Some((i, snap(t)));
        } else if let Some(a) = view.select_from {
            let t = t.max(0.0);
            view.selection = Some((a.min(t), a.max(t)));
        } else if view.ruler_rect.contains(p) {
            app.session.seek(t.max(0.0));
        }
    }
    if response.drag_stopped() {
        view.select_from = None;
        if let Some((i, t)) = view.dragging.take() {
            app.attempt(|app| {
                app.session.move_keyframe(i, t)?;
                app.notify(format!("keyframe moved to {}", fmt_time(t)));
                Ok(())
            });
            return;
        }
    }
    if response.clicked()
        && let Some(p) = response.interact_pointer_pos()
    {
        let t = view.t_of(p.x);
        if view.ruler_rect.contains(p) {
            app.session.seek(t.max(0.0));
        } else if view.notes_rect.contains(p) {
            view.selection = None;
        } else if view.keys_rect.contains(p) {
            match app.postures.selected.clone() {
                Some(name) => {
                    let at = snap(t);
                    let extent = app.postures.extent;
                    app.attempt(|app| {
                        app.session.assign(
                            at,
                            vec![Layer {
                                posture: name.clone(),
                                extent,
                            }],
                            None,
                        )?;
                        app.notify(format!("`{name}` at {}", fmt_time(at)));
                        Ok(())
                    });
                }
                None => app.notify("select a posture in the Postures tab first"),
            }
        }
    }
    if let Some(i) = hovered_key {
        let k = &app.session.timeline.keyframes[i];
        let text = format!(
            "{} · lands {} · sent {} · {}\nright-click to delete, drag to move",
            if k.layers.is_empty() {
                "rest".to_owned()
            } else {
                crate::choreo::mapping::format_mix(&k.layers)
            },
            fmt_time(k.time_s),
            fmt_time(k.send_s),
            k.source
        );
        response.clone().on_hover_text_at_pointer(text);
    }
    let mut delete = None;
    response.context_menu(|ui| {
        if let Some(i) = hovered_key.or(app.timeline.dragging.map(|d| d.0)) {
            if ui.button("Delete keyframe").clicked() {
                delete = Some(i);
                ui.close();
            }
        } else {
            ui.label("right-click a keyframe to delete it");
        }
    });
    if let Some(i) = delete {
        app.attempt(|app| app.session.delete_keyframe(i));
    }
}
