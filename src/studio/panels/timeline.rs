//! The transport (play/pause, seek, loop, volume, tempo and meter) and the timeline: bars and
//! beats ruled, a note-density lane, the keyframe lane with posture names, the step lane
//! ([`super::steps`]), the playhead following the audio.
//!
//! Touch this for how the timeline answers the mouse. Click the ruler to seek; drag across the
//! note lane to select a range (loop it, regenerate it); click the keyframe lane to put the
//! selected posture on the nearest beat; drag a keyframe to move it (it snaps to beats; hold Alt
//! to place it freely); right-click a keyframe to delete it; scroll to zoom, Shift+scroll to
//! scroll.

use egui::{Align2, Color32, FontId, Pos2, Rect, RichText, Sense, Stroke, Vec2};

use super::PanelContext;
use super::postures::PosturePick;
use super::steps::StepLane;
use crate::choreo::mapping::{OVERRIDE_SOURCE, format_mix};
use crate::midi::Score;
use crate::pose::Layer;
use crate::studio::action::{Action, Pending};
use crate::studio::session::TimeSpan;

/// Height of the bar ruler, points.
const RULER_PT: f32 = 18.0;
/// Height of the note lane, points (lower than it was, to make room for the step row).
const NOTES_PT: f32 = 22.0;
/// Height of the keyframe lane, points (with the step lane under it, as tall as it was alone).
const KEYS_PT: f32 = 32.0;

/// A keyframe being dragged along the lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyframeDrag {
    /// Its index in the timeline.
    pub index: usize,
    /// Where it is now, song seconds.
    pub time_s: f64,
}

/// The transport's and the timeline's state: zoom, scroll, selection, a drag in progress.
#[derive(Clone, Debug)]
pub struct TimelinePanel {
    /// Points per second.
    pub px_per_s: f32,
    /// Time at the left edge, seconds.
    pub scroll_s: f64,
    /// The selected range, seconds.
    pub selection: Option<TimeSpan>,
    /// The keyframe being dragged.
    pub dragging: Option<KeyframeDrag>,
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
    /// The keyframe the open context menu is for (index, landing time): the one under the
    /// pointer when it opened, not wherever the pointer went since.
    menu_key: Option<(usize, f64)>,
    /// The step lane and its row of edits.
    pub steps: StepLane,
}

impl Default for TimelinePanel {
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
            menu_key: None,
            steps: StepLane::default(),
        }
    }
}

/// Width of the Play/Pause button, points (the wider caption's).
const PLAY_BUTTON_PT: f32 = 72.0;

/// How near a keyframe's diamond the pointer must be to take it, points.
const HIT_PT: f32 = 6.0;

/// Width of a note-density bin, seconds.
const DENSITY_BIN_S: f64 = 0.05;

impl TimelinePanel {
    /// The x of time `t_s` in the lanes last drawn.
    pub fn x_of(&self, t_s: f64) -> f32 {
        self.keys_rect.min.x + ((t_s - self.scroll_s) as f32) * self.px_per_s
    }

    /// The time at `x`.
    pub fn t_of(&self, x: f32) -> f64 {
        self.scroll_s + f64::from((x - self.keys_rect.min.x) / self.px_per_s)
    }

    /// The keyframe whose diamond is nearest `x` in the keyframe lane, within [`HIT_PT`].
    fn key_at(&self, keyframes: &[crate::choreo::timeline::Keyframe], x: f32) -> Option<usize> {
        keyframes
            .iter()
            .enumerate()
            .map(|(i, k)| (i, (self.x_of(k.time_s) - x).abs()))
            .filter(|&(_, d)| d < HIT_PT)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }
}

/// `t` as minutes and seconds: `1:05.3`.
fn fmt_time(t: f64) -> String {
    let t = t.max(0.0);
    format!("{}:{:04.1}", (t / 60.0).floor() as u64, t % 60.0)
}

impl TimelinePanel {
    /// The transport row, then the timeline's toolbar and lanes. `pick` is the posture a click
    /// on the keyframe lane puts there.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        ctx: &mut PanelContext<'_>,
        pick: &PosturePick,
    ) -> Vec<Action> {
        let mut actions = self.transport(ui, ctx);
        ui.separator();
        actions.extend(self.toolbar(ui, ctx, pick));
        self.steps.toolbar(ui, ctx);
        self.lanes(ui, ctx, pick);
        let (scroll_s, px_per_s, left) = (self.scroll_s, self.px_per_s, self.keys_rect.min.x);
        self.steps
            .lane(ui, ctx, |t| left + (t - scroll_s) as f32 * px_per_s);
        actions
    }

    /// The transport row: play, seek, meter and bar, loop, tempo, volume.
    fn transport(&mut self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>) -> Vec<Action> {
        let mut actions = Vec::new();
        let position = ctx.session.position_s();
        let end = ctx.session.song_end_s();
        ui.horizontal(|ui| {
            if ui
                .button("⏮")
                .accessible_name("back to the start")
                .on_hover_text("back to the start")
                .clicked()
            {
                ctx.session.seek(0.0);
            }
            let playing = ctx.session.is_playing();
            // Both captions at one width, so the buttons after it stay put as it toggles.
            let caption = if playing { "⏸ Pause" } else { "▶ Play" };
            let button = egui::Button::new(caption).min_size(Vec2::new(PLAY_BUTTON_PT, 0.0));
            if ui.add(button).on_hover_text("Space").clicked() {
                actions.push(Action::TogglePlaying);
            }
            if ctx.session.song().is_some() {
                ui.label(
                    RichText::new(format!("{} / {}", fmt_time(position), fmt_time(end)))
                        .monospace(),
                );
                let mut seek = position as f32;
                let slider = ui
                    .add(
                        egui::Slider::new(&mut seek, 0.0..=end.max(0.1) as f32)
                            .show_value(false)
                            .trailing_fill(true),
                    )
                    .accessible_name("position");
                if slider.changed() {
                    ctx.session.seek(f64::from(seek));
                }
            } else {
                // No song to seek in: the time the keys have been dancing.
                ui.label(RichText::new(fmt_time(position)).monospace())
                    .on_hover_text("no song: the dancer follows the keys");
            }
            if let Some(song) = ctx.session.song() {
                let score = &song.score;
                // The tempo heard: the song's at the playback tempo scale.
                let bpm = score.tempo_map().tempo_at_s(position).bpm() * ctx.session.tempo_scale();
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
            let looping = ctx.session.loop_range().is_some();
            if ui
                .selectable_label(looping, "🔁 Loop")
                .on_hover_text("loop the selected range (drag across the note lane to select); L")
                .clicked()
            {
                self.toggle_loop(ctx);
            }
            ui.separator();
            let label = ui.label("Tempo");
            let r = ui
                .add(
                    egui::DragValue::new(&mut self.tempo)
                        .range(0.25..=2.0)
                        .speed(0.01)
                        .fixed_decimals(2)
                        .suffix("×"),
                )
                .labelled_by(label.id)
                .on_hover_text("play the song slower or faster (same pitch); double-click to type");
            let scale = self.tempo;
            if (r.changed() && !r.dragged()) || r.drag_stopped() {
                ctx.attempt(|ctx| ctx.session.set_tempo_scale(scale));
            }
            if scale != 1.0 && ui.small_button("1×").clicked() {
                self.tempo = 1.0;
                ctx.attempt(|ctx| ctx.session.set_tempo_scale(1.0));
            }
            ui.separator();
            let label = ui.label("Volume");
            let mut v = ctx.session.volume();
            if ui
                .add(egui::Slider::new(&mut v, 0.0..=2.0).show_value(false))
                .labelled_by(label.id)
                .changed()
            {
                actions.push(Action::SetVolume(v));
            }
        });
        actions
    }

    /// Loops the selection (a bar if nothing is selected), or stops looping.
    pub fn toggle_loop(&mut self, ctx: &mut PanelContext<'_>) {
        if ctx.session.loop_range().is_some() {
            ctx.session.set_loop(None);
            ctx.notify("loop off");
            return;
        }
        let range = self.selection.or_else(|| {
            let song = ctx.session.song()?;
            let d = song.score.downbeats_s();
            let p = ctx.session.position_s();
            let i = d.partition_point(|&t| t <= p).saturating_sub(1);
            Some(TimeSpan {
                start_s: *d.get(i)?,
                end_s: *d.get(i + 1)?,
            })
        });
        match range {
            Some(span) if span.length_s() > 0.05 => {
                ctx.session.set_loop(Some(span));
                ctx.notify(format!(
                    "looping {} – {}",
                    fmt_time(span.start_s),
                    fmt_time(span.end_s)
                ));
            }
            _ => ctx.notify("select a range in the note lane to loop it"),
        }
    }

    /// The row over the lanes: what a click puts, regenerate, save, reload, follow, zoom.
    fn toolbar(
        &mut self,
        ui: &mut egui::Ui,
        ctx: &mut PanelContext<'_>,
        pick: &PosturePick,
    ) -> Vec<Action> {
        let mut actions = Vec::new();
        ui.horizontal(|ui| {
            ui.label(match &pick.name {
                Some(p) => RichText::new(format!(
                    "click a beat to put `{p}` (extent {:.2}) there",
                    pick.extent
                )),
                None => {
                    RichText::new("select a posture in the Postures tab, then click a beat").weak()
                }
            });
            ui.separator();
            let sel = self.selection;
            if ui
                .add_enabled(sel.is_some(), egui::Button::new("⟳ Regenerate selection"))
                .on_hover_text(
                    "plan the selected range again from the rules; your own keyframes stay",
                )
                .clicked()
                && let Some(span) = sel
            {
                ctx.attempt(|ctx| {
                    ctx.session.regenerate(span.start_s..span.end_s)?;
                    ctx.notify(format!(
                        "regenerated {} – {}",
                        fmt_time(span.start_s),
                        fmt_time(span.end_s)
                    ));
                    Ok(())
                });
            }
            if ui.button("💾 Save").on_hover_text("Ctrl+S").clicked() {
                actions.push(Action::Save);
            }
            if ui.button("Reload").clicked() {
                actions.push(Action::Request(Pending::ReloadDance));
            }
            ui.checkbox(&mut self.follow, "follow playhead");
            if ui.small_button("−").on_hover_text("zoom out").clicked() {
                self.px_per_s = (self.px_per_s / 1.5).max(2.0);
            }
            if ui.small_button("+").on_hover_text("zoom in").clicked() {
                self.px_per_s = (self.px_per_s * 1.5).min(2000.0);
            }
        });
        actions
    }

    /// The ruler, the note lane and the keyframe lane, and what the mouse does on them.
    fn lanes(&mut self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>, pick: &PosturePick) {
        let position = ctx.session.position_s();
        let width = ui.available_width();
        let (rect, response) = ui.allocate_exact_size(
            Vec2::new(width, RULER_PT + NOTES_PT + KEYS_PT),
            Sense::click_and_drag(),
        );
        self.ruler_rect = Rect::from_min_size(rect.min, Vec2::new(width, RULER_PT));
        self.notes_rect = Rect::from_min_size(
            rect.min + Vec2::new(0.0, RULER_PT),
            Vec2::new(width, NOTES_PT),
        );
        self.keys_rect = Rect::from_min_size(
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
                    self.scroll_s -= f64::from(dy / self.px_per_s);
                } else if let Some(p) = pointer {
                    let t = self.t_of(p.x);
                    self.px_per_s = (self.px_per_s * (dy * 0.003).exp()).clamp(2.0, 2000.0);
                    self.scroll_s = t - f64::from((p.x - rect.min.x) / self.px_per_s);
                }
                self.follow = false;
            }
        }
        let visible_s = f64::from(width / self.px_per_s);
        if self.follow
            && ctx.session.is_playing()
            && (position > self.scroll_s + visible_s * 0.85 || position < self.scroll_s)
        {
            self.scroll_s = position - visible_s * 0.15;
        }
        let end = ctx.session.song_end_s();
        self.scroll_s = self.scroll_s.clamp(-1.0, (end - visible_s * 0.5).max(-1.0));

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, Color32::from_rgb(18, 20, 26));
        painter.rect_filled(self.ruler_rect, 0.0, Color32::from_rgb(30, 33, 42));
        let shown = TimeSpan {
            start_s: self.scroll_s,
            end_s: self.scroll_s + visible_s,
        };

        let Some((song_path, score)) = ctx
            .session
            .song()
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
        if self.density_for.as_deref() != Some(song_path.as_path()) {
            self.density = note_density(score);
            self.density_for = Some(song_path);
        }
        self.draw_density(&painter, rect);

        // Selection and loop.
        if let Some(span) = self.selection {
            let r = Rect::from_x_y_ranges(
                self.x_of(span.start_s)..=self.x_of(span.end_s),
                rect.min.y + RULER_PT..=rect.max.y,
            );
            painter.rect_filled(r, 0.0, Color32::from_rgba_unmultiplied(90, 160, 255, 36));
        }
        if let Some(span) = ctx.session.loop_range() {
            let r = Rect::from_x_y_ranges(
                self.x_of(span.start_s)..=self.x_of(span.end_s),
                self.ruler_rect.y_range(),
            );
            painter.rect_filled(r, 0.0, Color32::from_rgba_unmultiplied(90, 220, 120, 90));
        }
        self.draw_grid(&painter, rect, score, shown);
        let pointer = response.hover_pos().or(response.interact_pointer_pos());
        let hovered_key = self.draw_keyframes(&painter, ctx, pointer, shown);
        // Playhead.
        let px = self.x_of(position);
        painter.line_segment(
            [Pos2::new(px, rect.min.y), Pos2::new(px, rect.max.y)],
            Stroke::new(2.0, Color32::from_rgb(255, 80, 80)),
        );
        self.interact(ui, &response, ctx, pick, score.beats_s(), hovered_key);
    }

    /// The note lane: the song's note density, drawn like a waveform.
    fn draw_density(&self, painter: &egui::Painter, rect: Rect) {
        // One mesh for the whole lane: a 2-pt column per step, two triangles each (a line
        // segment per column would be eight, feathered: thousands of triangles a frame).
        let mid_y = self.notes_rect.center().y;
        let half_h = NOTES_PT * 0.45;
        let step_px = 2.0f32;
        let colour = Color32::from_rgb(70, 130, 170);
        let mut lane = egui::Mesh::default();
        let mut x = rect.min.x;
        let last = self.density.len() - 1;
        while x < rect.max.x {
            let t = self.t_of(x);
            if t >= 0.0 {
                let i = (t / DENSITY_BIN_S) as usize;
                let j = ((self.t_of(x + step_px)) / DENSITY_BIN_S) as usize;
                let v = self.density[i.min(last)..=j.min(last)]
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
    }

    /// Beats, bars (numbered) and tempo changes in the `shown` span.
    fn draw_grid(&self, painter: &egui::Painter, rect: Rect, score: &Score, shown: TimeSpan) {
        let (t0, t1) = (shown.start_s, shown.end_s);
        let beats = score.beats_s();
        let downbeats = score.downbeats_s();
        let beat_px = if beats.len() > 1 {
            ((beats[beats.len() - 1] - beats[0]) / (beats.len() - 1) as f64) as f32 * self.px_per_s
        } else {
            100.0
        };
        if beat_px > 6.0 {
            for &b in beats.iter().filter(|&&b| b >= t0 && b <= t1) {
                let x = self.x_of(b);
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
            let x = self.x_of(d);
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
        for change in score.tempo_map().changes().iter().skip(1) {
            let t = score.tempo_map().seconds_at(change.tick as f64);
            if t >= t0 && t <= t1 {
                painter.text(
                    Pos2::new(self.x_of(t) + 3.0, rect.min.y + RULER_PT + 2.0),
                    Align2::LEFT_TOP,
                    format!("♩={:.0}", change.bpm()),
                    FontId::proportional(10.0),
                    Color32::from_rgb(240, 200, 120),
                );
            }
        }
    }

    /// The keyframes in the `shown` span (the one being dragged where it is now), with their
    /// postures' names; returns the one under `pointer`, if any.
    fn draw_keyframes(
        &self,
        painter: &egui::Painter,
        ctx: &PanelContext<'_>,
        pointer: Option<Pos2>,
        shown: TimeSpan,
    ) -> Option<usize> {
        let keys_y = self.keys_rect.center().y;
        let keyframes = &ctx.session.timeline().keyframes;
        // While a keyframe is dragged it is the one lit, not whichever it passes.
        let hovered_key = match self.dragging {
            Some(drag) => Some(drag.index),
            None => pointer
                .filter(|p| self.keys_rect.contains(*p))
                .and_then(|p| self.key_at(keyframes, p.x)),
        };
        let mut last_label_x = f32::NEG_INFINITY;
        let mut order: Vec<usize> = (0..keyframes.len()).collect();
        order.sort_by(|&a, &b| keyframes[a].time_s.total_cmp(&keyframes[b].time_s));
        for &i in &order {
            let k = &keyframes[i];
            let time_s = match self.dragging {
                Some(drag) if drag.index == i => drag.time_s,
                _ => k.time_s,
            };
            if time_s < shown.start_s - 5.0 || time_s > shown.end_s + 1.0 {
                continue;
            }
            let x = self.x_of(time_s);
            let xs = self.x_of(k.send_s.min(time_s));
            painter.line_segment(
                [Pos2::new(xs, keys_y + 10.0), Pos2::new(x, keys_y + 10.0)],
                Stroke::new(1.0, Color32::from_rgb(80, 90, 120)),
            );
            let manual = k.source == OVERRIDE_SOURCE;
            let hot = hovered_key == Some(i);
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
            // A label that would run into the one before is left out (the hovered one is
            // drawn over it, on a background).
            if x > last_label_x + 4.0 || hot {
                let label = if k.layers.is_empty() {
                    "rest".to_owned()
                } else {
                    k.layers
                        .iter()
                        .map(|l| l.posture.as_str())
                        .collect::<Vec<_>>()
                        .join("+")
                };
                let at = Pos2::new(x + 2.0, self.keys_rect.min.y + 2.0);
                let galley = painter.layout_no_wrap(label, FontId::proportional(10.5), color);
                let r = Rect::from_min_size(at, galley.size());
                if hot {
                    // Your own keyframes' names stay readable over the planned ones'.
                    painter.rect_filled(r.expand(1.0), 2.0, Color32::from_rgb(18, 20, 26));
                }
                painter.galley(at, galley, color);
                if !hot {
                    last_label_x = r.max.x;
                }
            }
        }
        hovered_key
    }

    /// What the mouse does on the lanes: seek on the ruler, select on the note lane, put the
    /// picked posture on a beat, drag a keyframe, the keyframe's tooltip and menu.
    fn interact(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        ctx: &mut PanelContext<'_>,
        pick: &PosturePick,
        beats: &[f64],
        hovered_key: Option<usize>,
    ) {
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
            if self.keys_rect.contains(o) {
                // The keyframe where the press began: an ordinary drag is already a few points
                // away from it when egui calls it a drag.
                if let Some(i) = self.key_at(&ctx.session.timeline().keyframes, o.x) {
                    self.dragging = Some(KeyframeDrag {
                        index: i,
                        time_s: ctx.session.timeline().keyframes[i].time_s,
                    });
                }
            } else if self.notes_rect.contains(o) {
                self.select_from = Some(self.t_of(o.x).max(0.0));
            }
        }
        if response.dragged()
            && let Some(p) = response.interact_pointer_pos()
        {
            let t = self.t_of(p.x);
            if let Some(drag) = &mut self.dragging {
                drag.time_s = snap(t);
            } else if let Some(a) = self.select_from {
                self.selection = Some(TimeSpan::between(a, t.max(0.0)));
            } else if self.ruler_rect.contains(p) {
                ctx.session.seek(t.max(0.0));
            }
        }
        if response.drag_stopped() {
            self.select_from = None;
            if let Some(drag) = self.dragging.take() {
                ctx.attempt(|ctx| {
                    ctx.session.move_keyframe(drag.index, drag.time_s)?;
                    ctx.notify(format!("keyframe moved to {}", fmt_time(drag.time_s)));
                    Ok(())
                });
                return;
            }
        }
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
        {
            let t = self.t_of(p.x);
            if self.ruler_rect.contains(p) {
                ctx.session.seek(t.max(0.0));
            } else if self.notes_rect.contains(p) {
                self.selection = None;
            } else if self.keys_rect.contains(p) {
                match pick.name.clone() {
                    Some(name) => {
                        let at = snap(t);
                        let extent = pick.extent;
                        ctx.attempt(|ctx| {
                            ctx.session.assign(
                                at,
                                vec![Layer {
                                    posture: name.clone(),
                                    extent,
                                }],
                                None,
                            )?;
                            ctx.notify(format!("`{name}` at {}", fmt_time(at)));
                            Ok(())
                        });
                    }
                    None => ctx.notify("select a posture in the Postures tab first"),
                }
            }
        }
        if let Some(i) = hovered_key {
            let k = &ctx.session.timeline().keyframes[i];
            let text = format!(
                "{} · lands {} · sent {} · {}\nright-click to delete, drag to move",
                if k.layers.is_empty() {
                    "rest".to_owned()
                } else {
                    format_mix(&k.layers)
                },
                fmt_time(k.time_s),
                fmt_time(k.send_s),
                k.source
            );
            response.clone().on_hover_text_at_pointer(text);
        }
        if response.secondary_clicked() {
            let keyframes = &ctx.session.timeline().keyframes;
            self.menu_key = hovered_key.map(|i| (i, keyframes[i].time_s));
        }
        let mut delete = None;
        let menu_key = self.menu_key.filter(|&(i, t)| {
            ctx.session
                .timeline()
                .keyframes
                .get(i)
                .is_some_and(|k| k.time_s == t)
        });
        response.context_menu(|ui| {
            if let Some((i, t)) = menu_key {
                if ui
                    .button("Delete keyframe")
                    .on_hover_text(format!("the keyframe at {}", fmt_time(t)))
                    .clicked()
                {
                    delete = Some(i);
                    ui.close();
                }
            } else {
                ui.label("right-click a keyframe to delete it");
            }
        });
        if let Some(i) = delete {
            self.menu_key = None;
            ctx.attempt(|ctx| {
                ctx.session.delete_keyframe(i)?;
                ctx.notify("keyframe deleted");
                Ok(())
            });
        }
    }
}

/// The note density of `score` in bins of [`DENSITY_BIN_S`], smoothed a little so the lane
/// reads as a level, the loudest bin 1.
fn note_density(score: &Score) -> Vec<f32> {
    let bins = (score.end_time_s() / DENSITY_BIN_S).ceil() as usize + 1;
    let mut d = vec![0f32; bins.min(1_000_000)];
    for n in score.notes() {
        let i = (n.start_s / DENSITY_BIN_S) as usize;
        if let Some(v) = d.get_mut(i) {
            *v += f32::from(n.velocity.value()) / 127.0;
        }
    }
    let smooth: Vec<f32> = (0..d.len())
        .map(|i| {
            let lo = i.saturating_sub(2);
            let hi = (i + 3).min(d.len());
            d[lo..hi].iter().sum::<f32>() / (hi - lo) as f32
        })
        .collect();
    let max = smooth.iter().copied().fold(1e-6, f32::max);
    smooth.into_iter().map(|v| v / max).collect()
}
