//! The physics panel: the paper's §5.2 style presets, every joint's inertia, damping and
//! stiffness (and fitting them to the tempo), the live scales, one joint's own parameters, and
//! the wind. Every slider edits the session at once. Under the live scales and the wind a line
//! says what is live in the engine beside the setting ("stiffness ×1.00 · live ×2.30 (mod
//! wheel)"): the mod wheel, CC 74 and pitch bend move them on from the sliders.
//!
//! Touch this to change what the physics panel offers.

use egui::RichText;
use glam::Vec3;

use super::PanelContext;
use crate::engine::{ControlSource, LiveControls};
use crate::physics::elastic::{
    DAMPING_RANGE, INERTIA_RANGE, JointDynamics, STIFFNESS_RANGE, Style,
};
use crate::physics::wind::Wind;
use crate::skeleton::JointId;

/// The physics panel's state.
#[derive(Clone, Debug, Default)]
pub struct PhysicsPanel {
    /// The joint whose own dynamics are shown.
    pub joint: Option<JointId>,
    /// The style preset last applied (`None`: the model's own).
    pub style: Option<Style>,
}

/// Sliders for one set of dynamics; returns the edited set if a slider moved.
fn dynamics_sliders(ui: &mut egui::Ui, id: &str, d: JointDynamics) -> Option<JointDynamics> {
    let mut e = d;
    let mut changed = false;
    egui::Grid::new(id).num_columns(2).show(ui, |ui| {
        let label = ui.label("Inertia m");
        changed |= ui
            .add(
                egui::Slider::new(&mut e.inertia, INERTIA_RANGE.0..=INERTIA_RANGE.1)
                    .logarithmic(true)
                    .suffix(" kg·m²"),
            )
            .labelled_by(label.id)
            .on_hover_text("larger: clumsy; smaller: brisk")
            .changed();
        ui.end_row();
        let label = ui.label("Damping c");
        changed |= ui
            .add(
                egui::Slider::new(&mut e.damping, DAMPING_RANGE.0..=DAMPING_RANGE.1)
                    .logarithmic(true)
                    .smallest_positive(0.01)
                    .suffix(" N·m·s/rad"),
            )
            .labelled_by(label.id)
            .on_hover_text("smaller: crazier, overshooting")
            .changed();
        ui.end_row();
        let label = ui.label("Stiffness k");
        changed |= ui
            .add(
                egui::Slider::new(&mut e.stiffness, STIFFNESS_RANGE.0..=STIFFNESS_RANGE.1)
                    .logarithmic(true)
                    .suffix(" N·m/rad"),
            )
            .labelled_by(label.id)
            .on_hover_text("larger: rigid")
            .changed();
        ui.end_row();
    });
    ui.label(
        RichText::new(format!(
            "natural frequency √(k/m) = {:.2} Hz · damping ratio c/(2√(km)) = {:.2}{}",
            e.natural_frequency_hz(),
            e.damping_ratio(),
            match e.damping_ratio() {
                z if z < 0.95 => " (overshoots)",
                z if z <= 1.05 => " (critical)",
                _ => " (sluggish)",
            }
        ))
        .small(),
    );
    changed.then_some(e)
}

impl PhysicsPanel {
    /// The panel; `hovered` is the joint under the mouse in the 3-D view (it becomes the joint
    /// shown).
    pub fn ui(&mut self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>, hovered: Option<JointId>) {
        egui::ScrollArea::vertical()
            .id_salt("physics")
            .show(ui, |ui| {
                self.styles(ui, ctx);
                ui.separator();
                every_joint(ui, ctx);
                ui.separator();
                self.one_joint(ui, ctx, hovered);
                ui.separator();
                wind(ui, ctx);
            });
    }

    fn styles(&mut self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>) {
        ui.label(RichText::new("Style presets (paper §5.2)").strong());
        ui.horizontal_wrapped(|ui| {
            let mut pick = None;
            if ui
                .selectable_label(self.style.is_none(), "normal")
                .clicked()
            {
                pick = Some(None);
            }
            for style in Style::ALL {
                let name = crate::choreo::timeline::style_name(style);
                if ui
                    .selectable_label(self.style == Some(style), name)
                    .clicked()
                {
                    pick = Some(Some(style));
                }
            }
            if let Some(style) = pick {
                self.style = style;
                ctx.attempt(|ctx| ctx.session.apply_style(style));
            }
        });
    }

    fn one_joint(
        &mut self,
        ui: &mut egui::Ui,
        ctx: &mut PanelContext<'_>,
        hovered: Option<JointId>,
    ) {
        ui.label(RichText::new("One joint").strong());
        let skeleton = ctx.session.model().skeleton.clone();
        if let Some(h) = hovered {
            self.joint = Some(h);
        }
        let mut joint = self.joint.unwrap_or(skeleton.root());
        egui::ComboBox::from_id_salt("joint")
            .selected_text(skeleton.joint(joint).name.clone())
            .show_ui(ui, |ui| {
                for id in skeleton.ids() {
                    ui.selectable_value(&mut joint, id, skeleton.joint(id).name.clone());
                }
            })
            .response
            .accessible_name("joint");
        self.joint = Some(joint);
        ui.label(
            RichText::new("(or hover a joint in the view)")
                .small()
                .weak(),
        );
        let own = skeleton.joint(joint).dynamics != Default::default();
        let mut overridden = own;
        if ui.checkbox(&mut overridden, "its own parameters").changed() {
            let d = overridden.then(|| ctx.session.joint_dynamics(joint));
            ctx.attempt(|ctx| ctx.session.set_joint_dynamics(joint, d));
        }
        if overridden
            && let Some(d) =
                dynamics_sliders(ui, "joint dynamics", ctx.session.joint_dynamics(joint))
        {
            ctx.attempt(|ctx| ctx.session.set_joint_dynamics(joint, Some(d)));
        }
    }
}

/// Every joint's dynamics, the tempo fit and the live scales.
fn every_joint(ui: &mut egui::Ui, ctx: &mut PanelContext<'_>) {
    ui.label(RichText::new("Every joint").strong());
    if let Some(d) = dynamics_sliders(ui, "global dynamics", ctx.session.dynamics()) {
        ctx.attempt(|ctx| ctx.session.set_dynamics(d));
    }
    let mut fit = ctx.session.performer_settings().tempo_fit.is_some();
    if ui
        .checkbox(&mut fit, "Fit the stiffness to the tempo")
        .on_hover_text(
            "scales each joint's frequency per keyframe so moves arrive on the beat \
             (ratios between joints are kept)",
        )
        .changed()
    {
        ctx.attempt(|ctx| ctx.session.set_tempo_fit(fit));
    }
    ui.label(RichText::new("Live scales (instant; the mod wheel and CC 74 move them too)").small());
    let mut scales = ctx.session.live_scales();
    let mut live = false;
    ui.horizontal(|ui| {
        let label = ui.label("stiffness ×");
        live |= ui
            .add(egui::Slider::new(&mut scales.stiffness, 0.25..=4.0).logarithmic(true))
            .labelled_by(label.id)
            .changed();
    });
    ui.horizontal(|ui| {
        let label = ui.label("damping ×");
        live |= ui
            .add(egui::Slider::new(&mut scales.damping, 0.25..=4.0).logarithmic(true))
            .labelled_by(label.id)
            .changed();
    });
    if live {
        ctx.session.set_live_scales(scales);
    }
    let now = ctx.session.live_controls();
    live_line(
        ui,
        format!(
            "stiffness ×{:.2} · live ×{:.2}",
            scales.stiffness, now.stiffness_scale
        ),
        now.stiffness_from,
        "moving the stiffness slider takes over",
    );
    live_line(
        ui,
        format!(
            "damping ×{:.2} · live ×{:.2}",
            scales.damping, now.damping_scale
        ),
        now.damping_from,
        "moving the damping slider takes over",
    );
}

/// A line saying what is live beside the setting: `text` (the setting, then the value in
/// effect) and who set that value, marked when a controller did.
fn live_line(ui: &mut egui::Ui, text: String, from: ControlSource, take_over: &str) {
    let (text, hover) = match from.controller_name() {
        Some(controller) => (
            RichText::new(format!("{text} ({controller})")).color(ui.visuals().warn_fg_color),
            format!(
                "first: your setting; live: what the dancer has now, set last by the {controller} \
                 ({take_over})"
            ),
        ),
        None => (
            RichText::new(format!("{text} (as set)")),
            "first: your setting; live: what the dancer has now, which is your setting".to_owned(),
        ),
    };
    ui.label(text.small()).on_hover_text(hover);
}

/// The compass name of a wind blowing towards `angle_deg` (0°: +X, 90°: +Z).
fn direction_name(angle_deg: f64) -> &'static str {
    let names = ["+X", "+Z (front)", "−X", "−Z (back)"];
    names[(((angle_deg + 360.0 + 45.0) % 360.0) / 90.0) as usize % 4]
}

/// The angle in the ground plane a wind blows towards, degrees (0°: +X, 90°: +Z).
fn towards_deg(wind: &Wind) -> f32 {
    wind.direction.z.atan2(wind.direction.x).to_degrees()
}

/// "3.0 m/s towards +X", or "calm".
fn wind_words(wind: &Wind) -> String {
    if wind.is_calm() {
        "calm".to_owned()
    } else {
        format!(
            "{:.1} m/s towards {}",
            wind.strength_m_s,
            direction_name(f64::from(towards_deg(wind)))
        )
    }
}

/// The wind set and the wind live (pitch bend blows along ±X on top of the setting).
fn live_wind_line(ui: &mut egui::Ui, set: &Wind, now: &LiveControls) {
    live_line(
        ui,
        format!("wind {} · live {}", wind_words(set), wind_words(&now.wind)),
        now.wind_from,
        "centre the wheel for the wind set",
    );
}

/// The wind's strength, direction and gusts.
fn wind(ui: &mut egui::Ui, ctx: &mut PanelContext<'_>) {
    ui.label(RichText::new("Wind").strong());
    let mut wind = ctx.session.wind();
    let mut angle_deg = towards_deg(&wind);
    let mut changed = false;
    changed |= ui
        .add(
            egui::Slider::new(&mut wind.strength_m_s, 0.0..=20.0)
                .suffix(" m/s")
                .text("strength"),
        )
        .changed();
    changed |= ui
        .add(
            egui::Slider::new(&mut angle_deg, -180.0..=180.0)
                .text("towards")
                .custom_formatter(|v, _| format!("{v:.0}° {}", direction_name(v))),
        )
        .changed();
    changed |= ui
        .add(egui::Slider::new(&mut wind.gustiness, 0.0..=1.0).text("gusts"))
        .changed();
    if changed {
        let a = angle_deg.to_radians();
        wind = Wind {
            direction: Vec3::new(a.cos(), 0.0, a.sin()),
            ..wind
        };
        ctx.session.set_wind(wind);
    }
    let now = ctx.session.live_controls();
    live_wind_line(ui, &wind, &now);
}
