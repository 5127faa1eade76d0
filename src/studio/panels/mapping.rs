//! The mapping-rules panel: the rules of the song's mapping file as an editable list — event kind
//! and its filter, the posture mixes used in turn, the extent source, style, priority — applied
//! live (the dance is planned again, manual keyframes kept) and saved with the dance.
//!
//! Touch this when rules gain a field ([`crate::choreo::mapping::Rule`]).

use egui::RichText;

use super::PanelContext;
use crate::choreo::mapping::{
    EVENT_KINDS, EnergyRange, Event, Extent, Rule, StyleChoice, drum_kind_name, format_mix,
    parse_mix,
};
use crate::midi::{Channel, DrumKind};
use crate::physics::elastic::Style;
use crate::pose::PosturePool;

/// The colour of a field that does not parse.
const ERROR_COLOUR: egui::Color32 = egui::Color32::from_rgb(255, 120, 100);

/// The panel's state: the mix texts being typed (applied when they parse).
#[derive(Clone, Debug, Default)]
pub struct MappingPanel {
    /// Per rule, the moves as typed (`star + bend_knees:0.5 | nod`).
    moves_text: Vec<String>,
    /// The rules the texts were made from (to notice outside changes).
    texts_for: Vec<Rule>,
    /// Per rule, why its moves as typed do not parse (an unknown posture): marked at the field.
    moves_error: Vec<Option<String>>,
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
pub fn parse_moves(text: &str, pool: &PosturePool) -> Result<Vec<Vec<crate::pose::Layer>>, String> {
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

/// The editor of a rule's event; `rule` ("rule 2") starts the accessible name of each field, so
/// that a screen reader tells one rule's "every" from the next one's. Whether it changed.
fn event_editor(ui: &mut egui::Ui, rule: &str, event: &mut Event) -> bool {
    let mut changed = false;
    let mut kind = event.kind_name();
    egui::ComboBox::from_id_salt("event kind")
        .selected_text(kind)
        .show_ui(ui, |ui| {
            for k in EVENT_KINDS {
                ui.selectable_value(&mut kind, k, k);
            }
        })
        .response
        .accessible_name(format!("{rule} event"));
    if kind != event.kind_name() {
        *event = default_event(kind);
        changed = true;
    }
    let drag = |ui: &mut egui::Ui, label: &str, v: &mut u32, lo: u32| -> bool {
        ui.label(label);
        ui.add(
            egui::DragValue::new(v)
                .range(lo..=1024)
                .clamp_existing_to_range(false),
        )
        .accessible_name(format!("{rule} {label}"))
        .changed()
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
            changed |= midi_value(ui, &mut pitch[0], format!("{rule} keys from"));
            ui.label("–");
            changed |= midi_value(ui, &mut pitch[1], format!("{rule} keys to"));
            ui.label("min vel");
            changed |= midi_value(ui, min_velocity, format!("{rule} min velocity"));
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
                .accessible_name(format!("{rule} channel"))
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
                })
                .response
                .accessible_name(format!("{rule} drum"));
            ui.label("min vel");
            changed |= midi_value(ui, min_velocity, format!("{rule} min velocity"));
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
            ui.label("energy");
            let name = format!("{rule} energy from");
            changed |= energy_bound(ui, &mut energy.min, "from any", name);
            ui.label("–");
            changed |= energy_bound(ui, &mut energy.max, "to any", format!("{rule} energy to"));
        }
    });
    changed
}

/// One bound of a section's energy range (bar energy, unbounded above): a number, or a button
/// saying there is none; returns whether it changed. The number is never clamped on display:
/// drawing the rule must not change it. `name` is the number's accessible name.
fn energy_bound(ui: &mut egui::Ui, bound: &mut Option<f64>, none_text: &str, name: String) -> bool {
    match bound {
        Some(v) => {
            let mut changed = ui
                .add(
                    egui::DragValue::new(v)
                        .range(0.0..=f64::MAX)
                        .clamp_existing_to_range(false)
                        .speed(0.01),
                )
                .accessible_name(name.clone())
                .changed();
            if ui
                .small_button("✖")
                .accessible_name(format!("{name}: no bound"))
                .on_hover_text("no bound")
                .clicked()
            {
                *bound = None;
                changed = true;
            }
            changed
        }
        None => {
            let clicked = ui.small_button(none_text).clicked();
            if clicked {
                *bound = Some(0.0);
            }
            clicked
        }
    }
}

/// What the user did to the rules this frame.
#[derive(Debug, Default)]
struct RuleEdits {
    /// A rule changed in place.
    changed: bool,
    /// Delete this rule.
    remove: Option<usize>,
    /// Swap the rule at this index with the next one.
    swap_with_next: Option<usize>,
    /// A mix that does not parse, for the status bar.
    error: Option<String>,
}

impl MappingPanel {
    /// The panel: the rules of the song open, edited in place and applied when they change.
    pub fn ui(&mut self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>) {
        let source = ctx.session.rules_path().map_or_else(
            || "auto-choreography".to_owned(),
            |p| p.display().to_string(),
        );
        ui.label(RichText::new(format!("Rules from {source}")).small().weak());
        if ctx.session.song().is_none() {
            ui.label("Open a song to edit its rules.");
            return;
        }
        let mut rules = ctx.session.rules().rules.clone();
        if self.texts_for != rules {
            self.moves_text = rules.iter().map(moves_text).collect();
            self.moves_error = vec![None; rules.len()];
            self.texts_for = rules.clone();
        }
        let pool = ctx.session.model().pool.clone();
        let mut edits = RuleEdits::default();
        egui::ScrollArea::vertical()
            .id_salt("rules")
            .show(ui, |ui| {
                for (i, rule) in rules.iter_mut().enumerate() {
                    ui.push_id(i, |ui| {
                        egui::Frame::group(ui.style()).show(ui, |ui| {
                            let moves = Moves {
                                text: &mut self.moves_text[i],
                                error: &mut self.moves_error[i],
                            };
                            rule_card(ui, i, rule, moves, &pool, &mut edits);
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
                        edits.changed = true;
                    }
                }
            });
        let mut changed = edits.changed;
        if let Some(i) = edits.remove {
            rules.remove(i);
            changed = true;
        }
        if let Some(i) = edits.swap_with_next
            && i + 1 < rules.len()
        {
            rules.swap(i, i + 1);
            changed = true;
        }
        if let Some(e) = edits.error {
            ctx.report(&anyhow::anyhow!(e));
        }
        if changed {
            match ctx.session.set_rules(rules) {
                Ok(()) => ctx
                    .notify("rules applied: the dance is planned again (your own keyframes kept)"),
                Err(e) => ctx.report(&e),
            }
        }
    }
}

/// A rule's moves as typed, and why they do not parse if they do not.
struct Moves<'a> {
    text: &'a mut String,
    error: &'a mut Option<String>,
}

/// One rule, `i`, as an editable card: name and order, event, moves (as typed), extent, style
/// and the rest.
fn rule_card(
    ui: &mut egui::Ui,
    i: usize,
    rule: &mut Rule,
    moves: Moves<'_>,
    pool: &PosturePool,
    edits: &mut RuleEdits,
) {
    let Moves { text, error } = moves;
    let number = format!("rule {}", i + 1);
    ui.horizontal(|ui| {
        ui.label(RichText::new(format!("{}.", i + 1)).strong());
        let mut name = rule.name.clone().unwrap_or_default();
        if ui
            .add(
                egui::TextEdit::singleline(&mut name)
                    .hint_text(rule.label(i))
                    .desired_width(110.0),
            )
            .accessible_name(format!("{number} name"))
            .lost_focus()
        {
            let new = (!name.trim().is_empty()).then(|| name.trim().to_owned());
            if new != rule.name {
                rule.name = new;
                edits.changed = true;
            }
        }
        if ui
            .small_button("⬆")
            .accessible_name(format!("move {number} up"))
            .on_hover_text("earlier wins ties")
            .clicked()
            && i > 0
        {
            edits.swap_with_next = Some(i - 1);
        }
        if ui
            .small_button("⬇")
            .accessible_name(format!("move {number} down"))
            .clicked()
        {
            edits.swap_with_next = Some(i);
        }
        if ui
            .small_button("✖")
            .accessible_name(format!("delete {number}"))
            .on_hover_text("delete this rule")
            .clicked()
        {
            edits.remove = Some(i);
        }
    });
    ui.horizontal(|ui| {
        ui.label("on");
        edits.changed |= event_editor(ui, &number, &mut rule.event);
    });
    ui.horizontal(|ui| {
        ui.label("moves");
        let mut field = egui::TextEdit::singleline(text)
            .hint_text("raise_arms + bend_knees:0.5 | nod")
            .desired_width(f32::INFINITY);
        if error.is_some() {
            field = field.text_color(ERROR_COLOUR);
        }
        let mut r = ui.add(field).accessible_name(format!("{number} moves"));
        if let Some(e) = error.as_deref() {
            ui.painter().rect_stroke(
                r.rect,
                2.0,
                egui::Stroke::new(1.5, ERROR_COLOUR),
                egui::StrokeKind::Outside,
            );
            r = r.on_hover_text(e);
        }
        if r.lost_focus() {
            match parse_moves(text, pool) {
                Ok(m) => {
                    *error = None;
                    if m != rule.moves {
                        rule.moves = m;
                        edits.changed = true;
                    }
                }
                Err(e) => {
                    edits.error = Some(format!("rule {}: {e}", i + 1));
                    *error = Some(e);
                }
            }
        }
    });
    if let Some(e) = error.as_deref() {
        ui.label(RichText::new(e).small().color(ERROR_COLOUR));
    }
    ui.horizontal_wrapped(|ui| {
        ui.label("extent");
        edits.changed |= extent_editor(ui, &number, &mut rule.extent);
    });
    ui.horizontal_wrapped(|ui| {
        ui.label("style");
        let current = rule.style.map_or("section's", |s| s.name());
        egui::ComboBox::from_id_salt("rule style")
            .selected_text(current)
            .show_ui(ui, |ui| {
                let mut s = rule.style;
                ui.selectable_value(&mut s, None, "section's");
                ui.selectable_value(&mut s, Some(StyleChoice::Normal), "normal");
                for st in Style::ALL {
                    ui.selectable_value(
                        &mut s,
                        Some(StyleChoice::Styled(st)),
                        crate::choreo::timeline::style_name(st),
                    );
                }
                if s != rule.style {
                    rule.style = s;
                    edits.changed = true;
                }
            })
            .response
            .accessible_name(format!("{number} style"));
        ui.label("priority");
        edits.changed |= ui
            .add(egui::DragValue::new(&mut rule.priority))
            .accessible_name(format!("{number} priority"))
            .changed();
        edits.changed |= ui
            .checkbox(&mut rule.mirror_alternate, "mirror every other")
            .changed();
        edits.changed |= ui.checkbox(&mut rule.snap, "snap to beat").changed();
    });
}

/// A rule's extent: constant, or from the velocity over a range; returns whether it changed.
/// `rule` ("rule 2") starts the fields' accessible names.
fn extent_editor(ui: &mut egui::Ui, rule: &str, extent: &mut Extent) -> bool {
    let mut changed = false;
    let mut by_velocity = matches!(extent, Extent::Velocity { .. });
    if ui.checkbox(&mut by_velocity, "from velocity").changed() {
        *extent = if by_velocity {
            Extent::Velocity {
                range: crate::choreo::mapping::DEFAULT_VELOCITY_RANGE,
            }
        } else {
            Extent::Constant(1.0)
        };
        changed = true;
    }
    let drag = |ui: &mut egui::Ui, v: &mut f64, name: String| {
        ui.add(
            egui::DragValue::new(v)
                .range(0.0..=2.0)
                .clamp_existing_to_range(false)
                .speed(0.01),
        )
        .accessible_name(name)
        .changed()
    };
    match extent {
        Extent::Constant(c) => changed |= drag(ui, c, format!("{rule} extent")),
        Extent::Velocity { range } => {
            changed |= drag(ui, &mut range[0], format!("{rule} extent low"));
            ui.label("–");
            changed |= drag(ui, &mut range[1], format!("{rule} extent high"));
        }
    }
    changed
}

/// A 0–127 MIDI value (key, velocity) as a drag field; a value outside the range, as read from a
/// file, is shown as it is rather than clamped by being drawn; `name` is its accessible name.
/// Whether it was changed.
fn midi_value(ui: &mut egui::Ui, value: &mut u8, name: String) -> bool {
    ui.add(
        egui::DragValue::new(value)
            .range(0..=127)
            .clamp_existing_to_range(false),
    )
    .accessible_name(name)
    .changed()
}
