//! The mapping-rules panel: the rules of the song's mapping file as an editable list — event kind
//! and its filter, the posture mixes used in turn, the extent source, style, priority — applied
//! live (the dance is planned again, manual keyframes kept) and saved with the dance.
//!
//! Touch this when rules gain a field ([`crate::choreo::mapping::Rule`]).

use egui::RichText;

use super::app::StudioApp;
use crate::choreo::mapping::{
    EVENT_KINDS, EnergyRange, Event, Extent, Rule, StyleChoice, drum_kind_name, format_mix,
    parse_mix,
};
use crate::midi::{Channel, DrumKind};
use crate::physics::elastic::Style;

/// The panel's state: the mix texts being typed (applied when they parse).
#[derive(Clone, Debug, Default)]
pub struct MappingPanel {
    /// Per rule, the moves as typed (`star + bend_knees:0.5 | nod`).
    pub moves_text: Vec<String>,
    /// The rules the texts were made from (to notice outside changes).
    pub texts_for: Vec<Rule>,
}

/// A default event of `kind` (one of [`EVENT_KINDS`]).
pub fn default_event(kind: &str) -> Event {
    match kind {
        "downbeat" => Event::Downbeat {
            every: 1,
            offset: 0,
        },
        "bar" => Event::Bar {
            every: 1,
            offset: 0,
            beat: 3,
        },
        "note" => Event::Note {
            channel: None,
            pitch: [0, 127],
            min_velocity: 1,
        },
        "drum" => Event::Drum {
            kind: DrumKind::Kick,
            min_velocity: 1,
        },
        "phrase" => Event::Phrase { repeated: None },
        "section" => Event::Section {
            energy: EnergyRange::default(),
        },
        _ => Event::Beat {
            every: 1,
            offset: 0,
        },
    }
}

/// Text of a rule's moves: mixes separated by ` | `.
pub fn moves_text(rule: &Rule) -> String {
    rule.moves
        .iter()
        .map(|m| format_mix(m))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Parses ` | `-separated mixes, checking names against the pool.
pub fn parse_moves(
    text: &str,
    pool: &crate::pose::PosturePool,
) -> Result<Vec<Vec<crate::pose::Layer>>, String> {
    let mut moves = Vec::new();
    for part in text.split('|') {
        let mix = parse_mix(part.trim())?;
        for l in &mix {
            pool.require(&l.posture).map_err(|e| e.to_string())?;
        }
        moves.push(mix);
    }
    if moves.is_empty() {
        return Err("a rule needs at least one posture mix".into());
    }
    Ok(moves)
}

fn event_editor(ui: &mut egui::Ui, event: &mut Event) -> bool {
    let mut changed = false;
    let mut kind = event.kind_name();
    egui::ComboBox::from_id_salt("event kind")
        .selected_text(kind)
        .show_ui(ui, |ui| {
            for k in EVENT_KINDS {
                ui.selectable_value(&mut kind, k, k);
            }
        });
    if kind != event.kind_name() {
        *event = default_event(kind);
        changed = true;
    }
    let drag = |ui: &mut egui::Ui, label: &str, v: &mut u32, lo: u32| -> bool {
        ui.label(label);
        ui.add(egui::DragValue::new(v).range(lo..=1024)).changed()
    };
    ui.horizontal_wrapped(|ui| match event {
        Event::Beat { every, offset } | Event::Downbeat { every, offset } => {
            changed |= drag(ui, "every", every, 1);
            changed |= drag(ui, "from", offset, 0);
        }
        Event::Bar {
            every,
            offset,
            beat,
        } => {
            changed |= drag(ui, "beat", beat, 1);
            changed |= drag(ui, "every", every, 1);
            changed |= drag(ui, "bars from", offset, 0);
        }
        Event::Note {
            channel,
            pitch,
            min_velocity,
        } => {
            ui.label("keys");
            changed |= ui
                .add(egui::DragValue::new(&mut pitch[0]).range(0..=127))
                .changed();
            ui.label("–");
            changed |= ui
                .add(egui::DragValue::new(&mut pitch[1]).range(0..=127))
                .changed();
            ui.label("min vel");
            changed |= ui
                .add(egui::DragValue::new(min_velocity).range(0..=127))
                .changed();
            let mut ch = channel.map_or(0, |c| c.number());
            ui.label("channel");
            if ui
                .add(
                    egui::DragValue::new(&mut ch)
                        .range(0..=16)
                        .custom_formatter(|v, _| {
                            if v == 0.0 {
                                "any".into()
                            } else {
                                format!("{v:.0}")
                            }
                        }),
                )
                .changed()
            {
                *channel = if ch == 0 { None } else { Channel::new(ch - 1) };
                changed = true;
            }
        }
        Event::Drum { kind, min_velocity } => {
            egui::ComboBox::from_id_salt("drum kind")
                .selected_text(drum_kind_name(*kind))
                .show_ui(ui, |ui| {
                    for k in DrumKind::ALL {
                        changed |= ui.selectable_value(kind, k, drum_kind_name(k)).changed();
                    }
                });
            ui.label("min vel");
            changed |= ui
                .add(egui::DragValue::new(min_velocity).range(0..=127))
                .changed();
        }
        Event::Phrase { repeated } => {
            let mut which = match repeated {
                None => 0,
                Some(true) => 1,
                Some(false) => 2,
            };
            changed |= ui.radio_value(&mut which, 0, "all").changed();
            changed |= ui.radio_value(&mut which, 1, "repeats").changed();
            changed |= ui.radio_value(&mut which, 2, "new").changed();
            *repeated = match which {
                1 => Some(true),
                2 => Some(false),
                _ => None,
            };
        }
        Event::Section { energy } => {
            let mut lo = energy.min.unwrap_or(0.0);
            let mut hi = energy.max.unwrap_or(1.0);
            ui.label("energy");
            let a = ui
                .add(egui::DragValue::new(&mut lo).range(0.0..=1.0).speed(0.01))
                .changed();
            ui.label("–");
            let b = ui
                .add(egui::DragValue::new(&mut hi).range(0.0..=1.0).speed(0.01))
                .changed();
            if a || b {
                energy.min = Some(lo);
                energy.max = Some(hi);
                changed = true;
            }
        }
    });
    changed
}

/// The panel.
pub fn panel(app: &mut StudioApp, ui: &mut egui::Ui) {
    let source = app.session.rules_path.as_ref().map_or_else(
        || "auto-choreography".to_owned(),
        |p| p.display().to_string(),
    );
    ui.label(RichText::new(format!("Rules from {source}")).small().weak());
    if app.session.song.is_none() {
        ui.label("Open a song to edit its rules.");
        return;
    }
    let mut rules = app.session.rules.rules.clone();
    if app.mapping.texts_for != rules {
        app.mapping.moves_text = rules.iter().map(moves_text).collect();
        app.mapping.texts_for = rules.clone();
    }
    let pool = app.session.model.pool.clone();
    let mut changed = false;
    let mut remove = None;
    let mut swap = None;
    let mut error = None;
    egui::ScrollArea::vertical()
        .id_salt("rules")
        .show(ui, |ui| {
            for (i, rule) in rules.iter_mut().enumerate() {
                ui.push_id(i, |ui| {
                    egui::Frame::group(ui.style()).show(ui, |ui| {
                        ui.horizontal(|ui| {
                            ui.label(RichText::new(format!("{}.", i + 1)).strong());
                            let mut name = rule.name.clone().unwrap_or_default();
                            if ui
                                .add(
                                    egui::TextEdit::singleline(&mut name)
                                        .hint_text(rule.label(i))
                                        .desired_width(110.0),
                                )
                                .lost_focus()
                            {
                                let new = (!name.trim().is_empty()).then(|| name.trim().to_owned());
                                if new != rule.name {
                                    rule.name = new;
                                    changed = true;
                                }
                            }
                            if ui
                                .small_button("⬆")
                                .on_hover_text("earlier wins ties")
                                .clicked()
                                && i > 0
                            {
                                swap = Some((i - 1, i));
                            }
                            if ui.small_button("⬇").clicked() {
                                swap = Some((i, i + 1));
                            }
                            if ui
                                .small_button("✖")
                                .on_hover_text("delete this rule")
                                .clicked()
                            {
                                remove = Some(i);
                            }
                        });
                        ui.horizontal(|ui| {
                            ui.label("on");
                            changed |= event_editor(ui, &mut rule.event);
                        });
                        ui.horizontal(|ui| {
                            ui.label("moves");
                            let text = &mut app.mapping.moves_text[i];
                            let r = ui.add(
                                egui::TextEdit::singleline(text)
                                    .hint_text("raise_arms + bend_knees:0.5 | nod")
                                    .desired_width(f32::INFINITY),
                            );
                            if r.lost_focus() {
                                match parse_moves(text, &pool) {
                                    Ok(m) if m != rule.moves => {
                                        rule.moves = m;
                                        changed = true;
                                    }
                                    Ok(_) => {}
                                    Err(e) => error = Some(format!("rule {}: {e}", i + 1)),
                                }
                            }
                        });
                        ui.horizontal_wrapped(|ui| {
                            ui.label("extent");
                            let mut by_velocity = matches!(rule.extent, Extent::Velocity { .. });
                            if ui.checkbox(&mut by_velocity, "from velocity").changed() {
                                rule.extent = if by_velocity {
                                    Extent::Velocity {
                                        range: crate::choreo::mapping::DEFAULT_VELOCITY_RANGE,
                                    }
                                } else {
                                    Extent::Constant(1.0)
                                };
                                changed = true;
                            }
                            match &mut rule.extent {
                                Extent::Constant(c) => {
                                    changed |= ui
                                        .add(egui::DragValue::new(c).range(0.0..=2.0).speed(0.01))
                                        .changed();
                                }
                                Extent::Velocity { range } => {
                                    changed |= ui
                                        .add(
                                            egui::DragValue::new(&mut range[0])
                                                .range(0.0..=2.0)
                                                .speed(0.01),
                                        )
                                        .changed();
                                    ui.label("–");
                                    changed |= ui
                                        .add(
                                            egui::DragValue::new(&mut range[1])
                                                .range(0.0..=2.0)
                                                .speed(0.01),
                                        )
                                        .changed();
                                }
                            }
                        });
                        ui.horizontal_wrapped(|ui| {
                            ui.label("style");
                            let current = rule.style.map_or("section's", |s| s.name());
                            egui::ComboBox::from_id_salt("rule style")
                                .selected_text(current)
                                .show_ui(ui, |ui| {
                                    let mut s = rule.style;
                                    ui.selectable_value(&mut s, None, "section's");
                                    ui.selectable_value(
                                        &mut s,
                                        Some(StyleChoice::Normal),
                                        "normal",
                                    );
                                    for st in Style::ALL {
                                        ui.selectable_value(
                                            &mut s,
                                            Some(StyleChoice::Styled(st)),
                                            crate::choreo::timeline::style_name(st),
                                        );
                                    }
                                    if s != rule.style {
                                        rule.style = s;
                                        changed = true;
                                    }
                                });
                            ui.label("priority");
                            changed |= ui.add(egui::DragValue::new(&mut rule.priority)).changed();
                            changed |= ui
                                .checkbox(&mut rule.mirror_alternate, "mirror every other")
                                .changed();
                            changed |= ui.checkbox(&mut rule.snap, "snap to beat").changed();
                        });
                    });
                });
            }
            if ui.button("➕ Add a rule").clicked() {
                let first = pool.postures().first().map(|p| p.name.clone());
                if let Some(name) = first {
                    rules.push(Rule::new(
                        default_event("beat"),
                        vec![vec![crate::pose::Layer {
                            posture: name,
                            extent: 1.0,
                        }]],
                    ));
                    changed = true;
                }
            }
        });
    if let Some(i) = remove {
        rules.remove(i);
        changed = true;
    }
    if let Some((a, b)) = swap
        && b < rules.len()
    {
        rules.swap(a, b);
        changed = true;
    }
    if let Some(e) = error {
        app.report(&anyhow::anyhow!(e));
    }
    if changed {
        let old = std::mem::replace(&mut app.session.rules.rules, rules);
        if let Err(e) = app.session.rules_edited() {
            app.session.rules.rules = old;
            app.report(&e);
        } else {
            app.notify("rules applied: the dance is planned again (your own keyframes kept)");
        }
    }
}
