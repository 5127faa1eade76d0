//! The MIDI panel: input ports (connected as they come and go), an activity monitor of what the
//! engine received and what it triggered, the key-map editor ("learn": press a key to bind it to
//! the selected posture), and recording a live take.
//!
//! Touch this for live-input features. Ports are polled every half second; messages go from
//! midir's thread straight to the engine (through the sender kept in
//! [`crate::midi::live::LiveSink`]); what the engine integrated comes back on its log, which this
//! panel drains every frame.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use egui::{Color32, RichText};

use super::app::StudioApp;
use super::session::Session;
use crate::engine::{EngineSlot, LogRecord, live_sink};
use crate::midi::keymap::key_name;
use crate::midi::live::{LiveInputs, RETRY_UNAVAILABLE};
use crate::midi::out::OutputPorts;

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

/// The panel's state and the live inputs.
pub struct MidiPanel {
    inputs: Option<LiveInputs>,
    /// Lists the output ports (external synths), when MIDI is on.
    output_ports: Option<OutputPorts>,
    /// The output ports last listed.
    pub outputs: Vec<String>,
    /// Why there are no inputs, if so.
    pub unavailable: Option<String>,
    sender: EngineSlot,
    next_poll: Instant,
    /// MIDI that could not start is tried again at each poll (on JACK, whose server may start
    /// after the studio): the port filter and the clock's origin to open it with.
    retry: Option<(Option<String>, Instant)>,
    /// Recent messages, newest last.
    pub activity: VecDeque<Activity>,
    /// Binding the next key pressed to the selected posture.
    pub learning: bool,
    /// A take being recorded.
    pub recording: Option<Vec<LogRecord>>,
    /// Where takes go (`PREFIX.mid`, `PREFIX.dance.toml`).
    pub take_prefix: String,
    /// A key pressed while learning, to bind on the next frame.
    pub pending_learn: Option<u8>,
}

impl MidiPanel {
    /// Opens the MIDI system (if `enabled`) and connects to every input port (or those whose
    /// name contains `port_filter`).
    pub fn new(session: &Session, enabled: bool, port_filter: Option<&str>) -> Self {
        let sender: EngineSlot = Arc::new(Mutex::new(None));
        let origin = Instant::now();
        let (inputs, unavailable) = if enabled {
            match LiveInputs::new(port_filter, origin, live_sink(&sender)) {
                Ok(i) => (Some(i), None),
                Err(e) => (None, Some(e.to_string())),
            }
        } else {
            (None, Some("MIDI input off".into()))
        };
        let take_dir = session
            .user_dir
            .parent()
            .map_or_else(|| PathBuf::from("takes"), |d| d.join("takes"));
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
            retry: (enabled && RETRY_UNAVAILABLE).then(|| (port_filter.map(str::to_owned), origin)),
            activity: VecDeque::with_capacity(ACTIVITY_LEN),
            learning: false,
            recording: None,
            take_prefix: take_dir.join("take").display().to_string(),
            pending_learn: None,
        }
    }

    /// The model changed: forget what was learnt.
    pub fn model_changed(&mut self, _session: &Session) {
        self.learning = false;
        self.activity.clear();
    }

    /// Number of input ports connected.
    pub fn connected_count(&self) -> usize {
        self.inputs.as_ref().map_or(0, |i| i.connected().len())
    }

    /// Scans ports, hands the current engine's sender to the inputs, and drains the engine's log.
    pub fn poll(&mut self, session: &mut Session) {
        if let Ok(mut s) = self.sender.lock() {
            *s = Some(session.engine().sender());
        }
        if Instant::now() >= self.next_poll {
            self.next_poll = Instant::now() + Duration::from_secs_f64(POLL_S);
            if self.inputs.is_none()
                && let Some((filter, origin)) = &self.retry
                && let Ok(inputs) =
                    LiveInputs::new(filter.as_deref(), *origin, live_sink(&self.sender))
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
        }
        let pool = session.model.pool.clone();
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
}

/// Where the song sounds: the internal synth, or an external one on a MIDI output port.
fn output_picker(app: &mut StudioApp, ui: &mut egui::Ui) {
    const INTERNAL: &str = "internal synth";
    let current = app.session.midi_out.clone();
    let mut choice: Option<Option<String>> = None;
    egui::ComboBox::from_id_salt("midi out")
        .selected_text(current.clone().unwrap_or_else(|| INTERNAL.into()))
        .width(ui.available_width() - 8.0)
        .show_ui(ui, |ui| {
            if ui.selectable_label(current.is_none(), INTERNAL).clicked() {
                choice = Some(None);
            }
            for port in &app.midi.outputs {
                if ui
                    .selectable_label(current.as_deref() == Some(port.as_str()), port)
                    .clicked()
                {
                    choice = Some(Some(port.clone()));
                }
            }
        });
    ui.label(
        RichText::new(if current.is_some() {
            "the song and the keys go to this MIDI port; the internal synth is muted"
        } else if app.midi.outputs.is_empty() {
            "no MIDI output ports: an external synth's input shows up here"
        } else {
            "or send the song and the keys to an external synth"
        })
        .small(),
    );
    if let Some(choice) = choice {
        app.attempt(|app| {
            app.session.set_midi_out(choice.as_deref())?;
            app.notify(match &app.session.midi_out {
                Some(port) => format!("the song goes to {port}"),
                None => "the song sounds on the internal synth".into(),
            });
            Ok(())
        });
    }
}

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

/// The panel.
pub fn panel(app: &mut StudioApp, ui: &mut egui::Ui) {
    if let Some(key) = app.midi.pending_learn.take() {
        learn(app, key);
    }
    ui.label(RichText::new("Inputs").strong());
    match &app.midi.inputs {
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
            ui.label(RichText::new(app.midi.unavailable.clone().unwrap_or_default()).weak());
        }
    }
    let kb = app.midi.connected_count() == 0 || app.settings.keyboard_always;
    ui.label(
        RichText::new(if kb {
            "the computer keyboard plays postures (A W S E D F T G … from middle C) while dancing"
        } else {
            "a MIDI device is connected: the computer keyboard is for shortcuts"
        })
        .small(),
    );
    ui.checkbox(
        &mut app.settings.keyboard_always,
        "computer keyboard plays even with a device",
    );

    ui.separator();
    ui.label(RichText::new("Output").strong());
    output_picker(app, ui);

    ui.separator();
    ui.label(RichText::new("Activity").strong());
    egui::ScrollArea::vertical()
        .id_salt("activity")
        .max_height(140.0)
        .stick_to_bottom(true)
        .show(ui, |ui| {
            if app.midi.activity.is_empty() {
                ui.label(RichText::new("play a key…").weak());
            }
            for a in &app.midi.activity {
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

    ui.separator();
    ui.label(RichText::new("Key map").strong());
    let selected = app.postures.selected.clone();
    ui.horizontal(|ui| {
        let can = selected.is_some();
        let label = if app.midi.learning {
            "press a key… (click to cancel)".to_owned()
        } else {
            match &selected {
                Some(p) => format!("🎹 Learn: bind a key to `{p}`"),
                None => "select a posture to bind a key".to_owned(),
            }
        };
        if ui
            .add_enabled(can || app.midi.learning, egui::Button::new(label))
            .clicked()
        {
            app.midi.learning = !app.midi.learning;
        }
    });
    let pool = app.session.model.pool.clone();
    let bindings: Vec<(u8, usize)> = app
        .session
        .keymap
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
                    if ui.small_button("✖").on_hover_text("unbind").clicked() {
                        unbind = Some(key);
                    }
                    ui.end_row();
                }
            });
        });
    if let Some(key) = unbind {
        app.attempt(|app| {
            let path = app.session.bind_key(key, None)?;
            app.notify(format!("{} unbound ({})", key_name(key), path.display()));
            Ok(())
        });
    }

    ui.separator();
    ui.label(RichText::new("Record a take").strong());
    ui.horizontal(|ui| {
        ui.label("to");
        ui.add(egui::TextEdit::singleline(&mut app.midi.take_prefix).desired_width(170.0));
    });
    ui.horizontal(|ui| match app.midi.recording.take() {
        None => {
            if ui.button("⏺ Record").clicked() {
                app.midi.recording = Some(Vec::new());
            }
        }
        Some(take) => {
            ui.label(
                RichText::new(format!("⏺ recording: {} messages", take.len()))
                    .color(Color32::from_rgb(255, 90, 90)),
            );
            if ui.button("⏹ Stop and save").clicked() {
                stop_recording(app, take);
            } else {
                app.midi.recording = Some(take);
            }
        }
    });
}

/// Stops recording and writes the take.
pub fn stop_recording(app: &mut StudioApp, take: Vec<LogRecord>) {
    let prefix = PathBuf::from(app.midi.take_prefix.trim());
    app.attempt(|app| {
        let files = crate::choreo::take::write_take(
            &prefix,
            &take,
            &app.session.model,
            &app.session.keymap,
        )
        .map_err(|e| anyhow::anyhow!("{}: cannot write the take: {e}", prefix.display()))?;
        app.notify(format!(
            "take saved: {} ({} messages), {} ({} keyframes)",
            files.midi.display(),
            take.len(),
            files.dance.display(),
            files.keyframes
        ));
        Ok(())
    });
}

fn learn(app: &mut StudioApp, key: u8) {
    let Some(name) = app.postures.selected.clone() else {
        return;
    };
    let Some(index) = app
        .session
        .model
        .pool
        .postures()
        .iter()
        .position(|p| p.name == name)
    else {
        return;
    };
    app.attempt(|app| {
        let path = app.session.bind_key(key, Some(index))?;
        app.notify(format!(
            "{} plays `{name}` (saved in {})",
            key_name(key),
            path.display()
        ));
        Ok(())
    });
}
