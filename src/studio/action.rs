//! What the panels, the menus and the keyboard ask the studio to do. They return [`Action`]s
//! instead of reaching into the app; [`super::app::StudioApp`] applies them after each one is
//! drawn (as the viewport's [`super::viewport::ViewEvent`]s are).
//!
//! Touch this when a panel needs something outside its own state and the session: the pose
//! editor, the mode, the view, the remembered settings, or a question before unsaved edits go.

use std::path::PathBuf;

use crate::pose::Layer;

/// Whether the viewport shows the dance or the pose being edited.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The engine's dancer.
    Dance,
    /// The pose editor (the engine holds the same pose).
    Pose,
}

/// Something that discards unsaved edits, so waits for "discard unsaved edits?" when there are
/// some.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    /// Open this song.
    OpenSong(PathBuf),
    /// Switch to this model.
    SetModel(String),
    /// Reload the saved dance.
    ReloadDance,
    /// Quit.
    Quit,
}

/// One thing for the app to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Do this now, or ask first when there are unsaved edits.
    Request(Pending),
    /// Open the file dialog for a MIDI file.
    OpenDialog,
    /// Open the file dialog for a motion (BVH, VMD) to import.
    ImportMotionDialog,
    /// Find the key poses of this motion and show them in the import window.
    ImportMotion(std::path::PathBuf),
    /// Show this posture (not yet in the pool) on the dancer, in Pose mode.
    PreviewPosture(Box<crate::pose::Posture>),
    /// Add these postures to the user's pool.
    AddPostures(Vec<crate::pose::Posture>),
    /// Save the dance and the rules.
    Save,
    /// Play, or pause.
    TogglePlaying,
    /// Seek this many seconds on (back when negative, not before the start).
    SeekBy(f64),
    /// Loop the timeline's selection (a bar if none), or stop looping.
    ToggleLoop,
    /// Open the keyboard-shortcuts window.
    ShowHelp,
    /// Open or close the keyboard-shortcuts window.
    ToggleHelp,
    /// Dance, or pose from where the dancer is.
    SetMode(Mode),
    /// Switch between dancing and posing.
    ToggleMode,
    /// Undo the last pose edit; with `to_pose_mode`, show the pose editor if there was one.
    Undo {
        /// Switch to posing when something was undone (Ctrl+Z does, the buttons do not).
        to_pose_mode: bool,
    },
    /// Redo the last undone pose edit.
    Redo,
    /// Springs join joints up to this many bones apart (1–3).
    SetHops(u8),
    /// Whether joint limits hold while dragging.
    SetLimits(bool),
    /// Pose the mix of these layers (bottom first).
    ApplyLayers(Vec<Layer>),
    /// Mirror the pose left/right.
    MirrorPose,
    /// Back to the rest pose.
    RestPose,
    /// Save the pose as the user's posture of this name.
    SavePoseAs(String),
    /// A MIDI message played on the computer keyboard.
    PlayKey([u8; 3]),
    /// Output gain 0–2, remembered.
    SetVolume(f32),
    /// Whether the computer keyboard plays postures even with a MIDI device connected.
    SetKeyboardAlways(bool),
    /// Look at the model from this yaw (0: the front), framing it.
    LookFrom(f32),
    /// Frame the model.
    FrameModel,
    /// MSAA samples of the 3-D view.
    SetSamples(u32),
    /// Resolution of the 3-D view relative to the screen.
    SetRenderScale(f32),
}
