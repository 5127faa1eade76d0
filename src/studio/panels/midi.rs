//! The MIDI panel: input ports (connected as they come and go), the output (the internal synth or
//! an external one), an activity monitor of what the engine received and what it triggered, the
//! key-map editor ("Learn": play a key to bind it to the picked posture), and recording a live
//! take.
//!
//! Touch this for live-input features. Ports are polled every half second (inputs at once when
//! JACK reports a change); messages go from midir's thread straight to the engine (through the
//! sender kept in [`crate::midi::live::LiveSink`]); what the engine integrated comes back on its
//! log, which [`MidiPanel::poll`] drains every frame, shown or not.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use egui::{Color32, RichText};

use super::PanelContext;
use super::postures::PosturePick;
use crate::engine::{EngineSlot, LogRecord, live_sink};
use crate::midi::keymap::key_name;
use crate::midi::live::{LiveInputs, RETRY_UNAVAILABLE};
use crate::midi::out::OutputPorts;
use crate::studio::action::Action;
use crate::studio::session::Session;

/// Messages kept in the activity monitor.
pub const ACTIVITY_LEN: usize = 64;
/// Seconds between port scans.
const POLL_S: f64 = 0.5;

/// One line of the activity monitor.
#[derive(Clone, Debug, PartialEq)]
pub struct Activity {
    /// Status, data1, data2.
    pub bytes: [u8; 3],
    /// The posture it triggered, if any.
    pub posture: Option<String>,
    /// When it was seen.
    pub at: Instant,
}

/// MIDI input that could not start, tried again at each poll (on JACK, whose server may start
/// after the studio).
#[derive(Clone, Debug)]
struct InputRetry {
    /// Only inputs whose name contains this.
    port_filter: Option<String>,
    /// The clock origin the inputs stamp messages from.
    origin: Instant,
}

/// The panel's state and the live inputs.
pub struct MidiPanel {
    inputs: Option<LiveInputs>,
    /// Lists the output ports (external synths), when MIDI is on.
    output_ports: Option<OutputPorts>,
    /// The output ports last listed.
    outputs: Vec<String>,
    /// Why there are no inputs, if so.
    pub unavailable: Option<String>,
    sender: EngineSlot,
    next_poll: Instant,
    retry: Option<InputRetry>,
    /// Recent messages, newest last.
    pub activity: VecDeque<Activity>,
    /// Binding the next key played to the picked posture.
    learning: bool,
    /// A key played while learning, bound when the panel is next drawn.
    pending_learn: Option<u8>,
    /// A take being recorded.
    recording: Option<Vec<LogRecord>>,
    /// Where takes go (`PREFIX.mid`, `PREFIX.dance.toml`).
    pub take_prefix: String,
}

impl MidiPanel {
    /// Opens the MIDI system (if `enabled`) and connects to every input port (or those whose
    /// name contains `port_filter`).
    pub fn new(session: &Session, enabled: bool, port_filter: Option<&str>) -> Self {
        let sender: EngineSlot = Arc::new(Mutex::new(None));
        // Stamped on the engine's clock, as the engine's own log is.
        let origin = session.clock_origin();
        let (inputs, unavailable) = if enabled {
            match LiveInputs::new(port_filter, origin, live_sink(&sender)) {
                Ok(i) => (Some(i), None),
                Err(e) => (None, Some(e.to_string())),
            }
        } else {
            (None, Some("MIDI input off".into()))
        };
        let take_dir = session.data_dir().join("takes");
        let output_ports = if enabled {
            OutputPorts::new().ok()
        } else {
            None
        };
        Self {
            outputs: output_ports
                .as_ref()
                .map(OutputPorts::names)
                .unwrap_or_default(),
            output_ports,
            inputs,
            unavailable,
            sender,
            next_poll: Instant::now(),
            retry: (enabled && RETRY_UNAVAILABLE).then(|| InputRetry {
                port_filter: port_filter.map(str::to_owned),
                origin,
            }),
            activity: VecDeque::with_capacity(ACTIVITY_LEN),
            learning: false,
            pending_learn: None,
            recording: None,
            take_prefix: take_dir.join("take").display().to_string(),
        }
    }

    /// The model changed: forget what was being learnt and the activity.
    pub fn model_changed(&mut self) {
        self.learning = false;
        self.activity.clear();
    }

    /// Number of input ports connected.
    pub fn connected_count(&self) -> usize {
        self.inputs.as_ref().map_or(0, |i| i.connected().len())
    }

    /// Whether Learn waits for a key.
    pub fn is_learning(&self) -> bool {
        self.learning
    }

    /// Messages in the take being recorded, if one is.
    pub fn recording_len(&self) -> Option<usize> {
        self.recording.as_ref().map(Vec::len)
    }

    /// Scans ports, hands the current engine's sender to the inputs, and drains the engine's log.
    pub fn poll(&mut self, session: &mut Session) {
        if let Ok(mut s) = self.sender.lock() {
            *s = Some(session.engine().sender());
        }
        if Instant::now() >= self.next_poll {
            self.next_poll = Instant::now() + Duration::from_secs_f64(POLL_S);
            if self.inputs.is_none()
                && let Some(retry) = &self.retry
                && let Ok(inputs) = LiveInputs::new(
                    retry.port_filter.as_deref(),
                    retry.origin,
                    live_sink(&self.sender),
                )
            {
                self.inputs = Some(inputs);
                self.unavailable = None;
                if self.output_ports.is_none() {
                    self.output_ports = OutputPorts::new().ok();
                }
            }
            if let Some(inputs) = &mut self.inputs {
                inputs.poll();
            }
            if let Some(ports) = &self.output_ports {
                self.outputs = ports.names();
            }
        } else if let Some(inputs) = &mut self.inputs
            && inputs.ports_changed()
        {
            // JACK says ports came or went: scan now (a keyboard replugged within a scan).
            inputs.poll();
        }
        let pool = session.model().pool.clone();
        let records: Vec<LogRecord> = session.engine().log().try_iter().collect();
        for r in records {
            if self.learning && r.bytes[0] & 0xF0 == 0x90 && r.bytes[2] > 0 {
                self.learning = false;
                self.pending_learn = Some(r.bytes[1]);
            }
            if let Some(take) = &mut self.recording {
                take.push(r);
            }
            if self.activity.len() == ACTIVITY_LEN {
                self.activity.pop_front();
            }
            self.activity.push_back(Activity {
                bytes: r.bytes,
                posture: r
                    .posture
                    .and_then(|p| pool.postures().get(p))
                    .map(|p| p.name.clone()),
                at: Instant::now(),
            });
        }
    }

    /// The panel. `pick` is the posture Learn binds; `keyboard_always` whether the computer
    /// keyboard plays even with a device connected (a setting, changed through the action).
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        ctx: &mut PanelContext<'_>,
        pick: &PosturePick,
        keyboard_always: bool,
    ) -> Vec<Action> {
        let mut actions = Vec::new();
        if let Some(key) = self.pending_learn.take() {
            learn(ctx, pick, key);
        }
        ui.label(RichText::new("Inputs").strong());
        match &self.inputs {
            Some(inputs) => {
                let connected = inputs.connected();
                let available = inputs.available();
                if available.is_empty() {
                    ui.label(
                        RichText::new("no MIDI input ports (plug one in: it connects by itself)")
                            .weak(),
                    );
                }
                for p in available {
                    let on = connected.contains(&p);
                    ui.label(
                        RichText::new(format!("{} {p}", if on { "⏺" } else { "○" })).color(if on {
                            Color32::from_rgb(120, 220, 120)
                        } else {
                            Color32::GRAY
                        }),
                    );
                }
            }
            None => {
                ui.label(RichText::new(self.unavailable.clone().unwrap_or_default()).weak());
            }
        }
        let kb = self.connected_count() == 0 || keyboard_always;
        ui.label(
            RichText::new(if kb {
                "the computer keyboard plays postures (A W S E D F T G … from middle C) while dancing"
            } else {
                "a MIDI device is connected: the computer keyboard is for shortcuts"
            })
            .small(),
        );
        let mut always = keyboard_always;
        if ui
            .checkbox(&mut always, "computer keyboard plays even with a device")
            .changed()
        {
            actions.push(Action::SetKeyboardAlways(always));
        }

        ui.separator();
        ui.label(RichText::new("Output").strong());
        self.output_picker(ui, ctx);

        ui.separator();
        ui.label(RichText::new("Activity").strong());
        self.activity_monitor(ui);

        ui.separator();
        ui.label(RichText::new("Key map").strong());
        self.key_map(ui, ctx, pick);

        ui.separator();
        ui.label(RichText::new("Record a take").strong());
        self.take(ui, ctx);
        actions
    }

    /// Where the song sounds: the internal synth, or an external one on a MIDI output port.
    fn output_picker(&self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>) {
        const INTERNAL: &str = "internal synth";
        let current = ctx.session.midi_out().map(str::to_owned);
        let mut choice: Option<Option<String>> = None;
        egui::ComboBox::from_id_salt("midi out")
            .selected_text(current.clone().unwrap_or_else(|| INTERNAL.into()))
            .width(ui.available_width() - 8.0)
            .show_ui(ui, |ui| {
                if ui.selectable_label(current.is_none(), INTERNAL).clicked() {
                    choice = Some(None);
                }
                for port in &self.outputs {
                    if ui
                        .selectable_label(current.as_deref() == Some(port.as_str()), port)
                        .clicked()
                    {
                        choice = Some(Some(port.clone()));
                    }
                }
            })
            .response
            .accessible_name("MIDI output");
        ui.label(
            RichText::new(if current.is_some() {
                "the song and the keys go to this MIDI port; the internal synth is muted"
            } else if self.outputs.is_empty() {
                "no MIDI output ports: an external synth's input shows up here"
            } else {
                "or send the song and the keys to an external synth"
            })
            .small(),
        );
        if let Some(choice) = choice {
            ctx.attempt(|ctx| {
                ctx.session.set_midi_out(choice.as_deref())?;
                let said = match ctx.session.midi_out() {
                    Some(port) => format!("the song goes to {port}"),
                    None => "the song sounds on the internal synth".into(),
                };
                ctx.notify(said);
                Ok(())
            });
        }
    }

    fn activity_monitor(&self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical()
            .id_salt("activity")
            .max_height(140.0)
            .stick_to_bottom(true)
            .show(ui, |ui| {
                if self.activity.is_empty() {
                    ui.label(RichText::new("play a key…").weak());
                }
                for a in &self.activity {
                    let fresh = a.at.elapsed() < Duration::from_millis(400);
                    let text = match &a.posture {
                        Some(p) => format!("{}  => {p}", describe(a.bytes)),
                        None => describe(a.bytes),
                    };
                    ui.label(RichText::new(text).monospace().small().color(if fresh {
                        Color32::from_rgb(255, 230, 120)
                    } else {
                        Color32::from_rgb(170, 175, 190)
                    }));
                }
            });
    }

    /// Learn and the bindings, each with a button to unbind it.
    fn key_map(&mut self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>, pick: &PosturePick) {
        ui.horizontal(|ui| {
            let can = pick.name.is_some();
            let label = if self.learning {
                "press a key… (click to cancel)".to_owned()
            } else {
                match &pick.name {
                    Some(p) => format!("🎹 Learn: bind a key to `{p}`"),
                    None => "select a posture to bind a key".to_owned(),
                }
            };
            if ui
                .add_enabled(can || self.learning, egui::Button::new(label))
                .clicked()
            {
                self.learning = !self.learning;
            }
        });
        let pool = ctx.session.model().pool.clone();
        let bindings: Vec<(u8, usize)> = ctx
            .session
            .keymap()
            .bindings()
            .map(|(k, b)| (k, b.posture))
            .collect();
        let mut unbind = None;
        egui::ScrollArea::vertical()
            .id_salt("keymap")
            .max_height(160.0)
            .show(ui, |ui| {
                egui::Grid::new("keymap grid").striped(true).show(ui, |ui| {
                    for (key, posture) in bindings {
                        ui.label(RichText::new(key_name(key)).monospace());
                        ui.label(
                            pool.postures()
                                .get(posture)
                                .map_or("?", |p| p.name.as_str()),
                        );
                        if ui
                            .small_button("✖")
                            .accessible_name(format!("unbind {}", key_name(key)))
                            .on_hover_text("unbind")
                            .clicked()
                        {
                            unbind = Some(key);
                        }
                        ui.end_row();
                    }
                });
            });
        if let Some(key) = unbind {
            ctx.attempt(|ctx| {
                let path = ctx.session.bind_key(key, None)?;
                ctx.notify(format!("{} unbound ({})", key_name(key), path.display()));
                Ok(())
            });
        }
    }

    /// Where the take goes, and Record / Stop and save.
    fn take(&mut self, ui: &mut egui::Ui, ctx: &mut PanelContext<'_>) {
        ui.horizontal(|ui| {
            ui.label("to");
            ui.add(egui::TextEdit::singleline(&mut self.take_prefix).desired_width(170.0))
                .accessible_name("take to");
        });
        ui.horizontal(|ui| match self.recording.take() {
            None => {
                if ui.button("⏺ Record").clicked() {
                    self.recording = Some(Vec::new());
                }
            }
            Some(take) => {
                ui.label(
                    RichText::new(format!("⏺ recording: {} messages", take.len()))
                        .color(Color32::from_rgb(255, 90, 90)),
                );
                if ui.button("⏹ Stop and save").clicked() {
                    self.save_take(ctx, &take);
                } else {
                    self.recording = Some(take);
                }
            }
        });
    }

    /// Writes `take` to the take prefix.
    fn save_take(&self, ctx: &mut PanelContext<'_>, take: &[LogRecord]) {
        let prefix = PathBuf::from(self.take_prefix.trim());
        ctx.attempt(|ctx| {
            // Over a song, the take layers on its dance, at the song times it was played.
            let dance = ctx.session.song().map(|_| ctx.session.timeline());
            let files = crate::choreo::take::write_take_over(
                &prefix,
                take,
                ctx.session.model(),
                ctx.session.keymap(),
                dance,
            )
            .map_err(|e| anyhow::anyhow!("{}: cannot write the take: {e}", prefix.display()))?;
            ctx.notify(format!(
                "take saved: {} ({} messages), {} ({} keyframes)",
                files.midi.display(),
                take.len(),
                files.dance.display(),
                files.keyframes
            ));
            Ok(())
        });
    }
}

/// A MIDI message for people: `note on  C4 vel 100 (ch 1)`.
fn describe(bytes: [u8; 3]) -> String {
    let [s, a, b] = bytes;
    let ch = (s & 0x0F) + 1;
    match s & 0xF0 {
        0x90 if b > 0 => format!("note on  {} vel {b} (ch {ch})", key_name(a)),
        0x80 | 0x90 => format!("note off {} (ch {ch})", key_name(a)),
        0xB0 => format!("control {a} = {b} (ch {ch})"),
        0xE0 => format!(
            "pitch bend {:+} (ch {ch})",
            ((i32::from(b) << 7) | i32::from(a)) - 8192
        ),
        0xC0 => format!("program {a} (ch {ch})"),
        _ => format!("{s:02X} {a:02X} {b:02X}"),
    }
}

/// Binds `key` to the picked posture and saves the key map.
fn learn(ctx: &mut PanelContext<'_>, pick: &PosturePick, key: u8) {
    let Some(name) = pick.name.clone() else {
        return;
    };
    let Some(index) = ctx
        .session
        .model()
        .pool
        .postures()
        .iter()
        .position(|p| p.name == name)
    else {
        return;
    };
    ctx.attempt(|ctx| {
        let path = ctx.session.bind_key(key, Some(index))?;
        ctx.notify(format!(
            "{} plays `{name}` (saved in {})",
            key_name(key),
            path.display()
        ));
        Ok(())
    });
}
