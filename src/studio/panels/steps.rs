//! The timeline's step lane: the dance's steps as blocks spanning their beats, and the row that
//! puts the model's steps on the beat under the playhead, mirrors them or takes them off.
//!
//! Touch this for how steps are shown and edited in the timeline; what an edit does to the dance
//! is the session's (`session/steps.rs`).

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, Vec2};

use super::PanelContext;

/// Height of the step lane, points.
const STEPS_PT: f32 = 22.0;

/// The step lane's state: the step picked to put down, and whether mirrored.
#[derive(Clone, Debug)]
pub struct StepLane {
    /// The step the Add button puts down (none yet: the model's first).
    pub pick: Option<String>,
    /// Whether it is put down mirrored.
    pub mirror: bool,
    /// Where the lane was last drawn.
    pub rect: Rect,
}

impl Default for StepLane {
    fn default() -> Self {
        Self {
            pick: None,
            mirror: false,
            rect: Rect::NOTHING,
        }
    }
}

impl StepLane {
    /// The row of step edits: pick a step, mirrored or not, put it on the
    /// playhead's beat; mirror or delete the step at the playhead. Nothing for a model that does
    /// not step.
    pub fn toolbar(&mut self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>) {
        let names = ctx.session.step_names();
        if names.is_empty() {
            return;
        }
        if self.pick.as_ref().is_none_or(|p| !names.contains(p)) {
            self.pick = names.first().cloned();
        }
        let position = ctx.session.position_s();
        let at = ctx.session.step_at(position);
        ui.horizontal(|ui| {
            let picked = self.pick.clone().unwrap_or_default();
            egui::ComboBox::from_label("Step")
                .selected_text(&picked)
                .show_ui(ui, |ui| {
                    for name in &names {
                        ui.selectable_value(&mut self.pick, Some(name.clone()), name);
                    }
                });
            ui.checkbox(&mut self.mirror, "mirrored")
                .on_hover_text("left and right swapped");
            if ui
                .button("Add step at playhead beat")
                .on_hover_text("put the step on the beat nearest the playhead")
                .clicked()
            {
                let mirror = self.mirror;
                ctx.attempt(|ctx| {
                    let index = ctx.session.add_step(position, &picked, mirror)?;
                    let time_s = ctx.session.timeline().steps[index].time_s;
                    ctx.notify(format!("step `{picked}` at {time_s:.2} s"));
                    Ok(())
                });
            }
            if ui
                .add_enabled(at.is_some(), egui::Button::new("Mirror step"))
                .on_hover_text("swap left and right in the step danced at the playhead")
                .clicked()
                && let Some(i) = at
            {
                ctx.attempt(|ctx| {
                    ctx.session.mirror_step(i)?;
                    ctx.notify("step mirrored");
                    Ok(())
                });
            }
            if ui
                .add_enabled(at.is_some(), egui::Button::new("Delete step"))
                .on_hover_text("take the step danced at the playhead off the dance")
                .clicked()
                && let Some(i) = at
            {
                ctx.attempt(|ctx| {
                    ctx.session.delete_step(i)?;
                    ctx.notify("step deleted");
                    Ok(())
                });
            }
        });
    }

    /// The lane: one block per step from its first beat to the beat after its last, named, a
    /// mirrored one marked `↔`; the playhead over it. `x_of` places a time.
    pub fn lane(
        &mut self,
        ui: &mut egui::Ui,
        ctx: &mut PanelContext<'_>,
        x_of: impl Fn(f64) -> f32,
    ) {
        let timeline = ctx.session.timeline();
        let Some(footwork) = ctx.session.model().footwork.clone() else {
            return;
        };
        let width = ui.available_width();
        let (rect, response) = ui.allocate_exact_size(Vec2::new(width, STEPS_PT), Sense::hover());
        self.rect = rect;
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, Color32::from_rgb(22, 24, 32));
        let beats = &timeline.beats_s;
        let mut hovered = None;
        for (i, key) in timeline.steps.iter().enumerate() {
            let beats_long = footwork.step(&key.step).map_or(1, |s| s.beats.max(1)) as usize;
            let first = timeline.beat_index(key.time_s).unwrap_or(0);
            let end_s = beats
                .get(first + beats_long)
                .copied()
                .unwrap_or(key.time_s + 0.5 * beats_long as f64);
            let block = Rect::from_x_y_ranges(
                x_of(key.time_s)..=(x_of(end_s) - 1.0),
                rect.min.y + 3.0..=rect.max.y - 3.0,
            );
            if !block.intersects(rect) {
                continue;
            }
            let fill = if key.mirror {
                Color32::from_rgb(150, 90, 40)
            } else {
                Color32::from_rgb(40, 90, 160)
            };
            painter.rect_filled(block, 3.0, fill);
            let label = if key.mirror {
                format!("↔ {}", key.step)
            } else {
                key.step.clone()
            };
            painter.with_clip_rect(block.intersect(rect)).text(
                block.left_center() + Vec2::new(4.0, 0.0),
                Align2::LEFT_CENTER,
                label,
                FontId::proportional(11.0),
                Color32::WHITE,
            );
            if response.hover_pos().is_some_and(|p| block.contains(p)) {
                hovered = Some(i);
            }
        }
        let px = x_of(ctx.session.position_s());
        painter.line_segment(
            [Pos2::new(px, rect.min.y), Pos2::new(px, rect.max.y)],
            Stroke::new(2.0, Color32::from_rgb(255, 80, 80)),
        );
        if let Some(i) = hovered {
            let key = &ctx.session.timeline().steps[i];
            let text = format!(
                "{}{} from {:.2} s · {}",
                key.step,
                if key.mirror { " (mirrored)" } else { "" },
                key.time_s,
                key.source
            );
            response.on_hover_text_at_pointer(text);
        }
    }
}
