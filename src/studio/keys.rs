//! The keyboard: the studio's shortcuts (listed in [`SHORTCUTS`] for the help window) and the
//! computer keyboard played like a MIDI keyboard while dancing ([`KEYBOARD_NOTES`]).
//!
//! Touch this to add a shortcut: read it in [`Keyboard::read`], answer with an [`Action`], and
//! list it in [`SHORTCUTS`].

use super::action::{Action, Mode};

/// Every keyboard shortcut, for the help window.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    ("Home", "frame the model"),
    ("Ctrl+S", "save the dance and the rules"),
    ("Ctrl+O", "open a MIDI file"),
    ("Ctrl+Z / Ctrl+Shift+Z (Ctrl+Y)", "undo / redo posing"),
    ("Tab", "switch between dancing and posing"),
    ("F (pose mode, over a joint)", "fix / unfix the joint"),
    ("1 2 3 (pose mode)", "springs across 1, 2 or 3 bones"),
    ("Left / Right arrow", "seek 5 s back / forward"),
    (
        "L",
        "loop the bar range selected in the timeline (again: stop looping)",
    ),
    ("F1", "this help"),
    (
        "A W S E D F T G Y H U J K (dance mode)",
        "play postures like a MIDI keyboard from middle C",
    ),
    (
        "Left-drag a joint",
        "pose it (the spring model moves the rest)",
    ),
    ("Left-drag empty space", "orbit"),
    ("Right/middle-drag, Shift+left-drag", "pan"),
    ("Scroll", "zoom (over the timeline: zoom the timeline)"),
];

/// The computer keyboard as a MIDI keyboard: key → semitones above middle C (C4 = 60).
pub const KEYBOARD_NOTES: &[(egui::Key, u8)] = &[
    (egui::Key::A, 0),
    (egui::Key::W, 1),
    (egui::Key::S, 2),
    (egui::Key::E, 3),
    (egui::Key::D, 4),
    (egui::Key::F, 5),
    (egui::Key::T, 6),
    (egui::Key::G, 7),
    (egui::Key::Y, 8),
    (egui::Key::H, 9),
    (egui::Key::U, 10),
    (egui::Key::J, 11),
    (egui::Key::K, 12),
];

/// Seconds the arrow keys seek.
pub const ARROW_SEEK_S: f64 = 5.0;

/// The keys of the computer keyboard held down as MIDI notes.
#[derive(Clone, Debug, Default)]
pub struct Keyboard {
    notes_down: Vec<u8>,
}

impl Keyboard {
    /// This frame's key presses as actions. In `mode` dance with `piano` on (no MIDI device, or
    /// the user asked for it), the letter keys of [`KEYBOARD_NOTES`] play notes. Nothing while
    /// a text field has the keyboard.
    pub fn read(&mut self, ctx: &egui::Context, mode: Mode, piano: bool) -> Vec<Action> {
        let mut actions = Vec::new();
        if ctx.egui_wants_keyboard_input() {
            return actions;
        }
        let events = ctx.input(|i| i.events.clone());
        let modifiers = ctx.input(|i| i.modifiers);
        for event in events {
            let egui::Event::Key {
                key,
                pressed,
                repeat,
                modifiers: m,
                ..
            } = event
            else {
                continue;
            };
            if repeat {
                continue;
            }
            if m.command && pressed {
                actions.extend(match key {
                    egui::Key::S => Some(Action::Save),
                    egui::Key::O => Some(Action::OpenDialog),
                    egui::Key::Z if m.shift => Some(Action::Redo),
                    egui::Key::Z => Some(Action::Undo { to_pose_mode: true }),
                    egui::Key::Y => Some(Action::Redo),
                    _ => None,
                });
                continue;
            }
            if mode == Mode::Dance
                && !modifiers.any()
                && piano
                && let Some(&(_, semis)) = KEYBOARD_NOTES.iter().find(|(k, _)| *k == key)
            {
                let note = 60 + semis;
                if pressed && !self.notes_down.contains(&note) {
                    self.notes_down.push(note);
                    actions.push(Action::PlayKey([0x90, note, 100]));
                } else if !pressed {
                    self.notes_down.retain(|&n| n != note);
                    actions.push(Action::PlayKey([0x80, note, 0]));
                }
                continue;
            }
            if !pressed {
                continue;
            }
            actions.extend(match key {
                egui::Key::Space => Some(Action::TogglePlaying),
                egui::Key::Tab => Some(Action::ToggleMode),
                egui::Key::F1 => Some(Action::ToggleHelp),
                egui::Key::ArrowLeft => Some(Action::SeekBy(-ARROW_SEEK_S)),
                egui::Key::ArrowRight => Some(Action::SeekBy(ARROW_SEEK_S)),
                egui::Key::L => Some(Action::ToggleLoop),
                egui::Key::Num1 if mode == Mode::Pose => Some(Action::SetHops(1)),
                egui::Key::Num2 if mode == Mode::Pose => Some(Action::SetHops(2)),
                egui::Key::Num3 if mode == Mode::Pose => Some(Action::SetHops(3)),
                _ => None,
            });
        }
        actions
    }
}
