//! What the studio remembers between runs ([`Settings`], in eframe's storage) and how one run
//! starts ([`StudioOptions`], from the command line or a test), with the bundled songs it falls
//! back on.
//!
//! Touch this to remember something new (give it a default: `#[serde(default)]` keeps old
//! settings files loading) or to add a start-up option.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::clock::Clock;
use super::session::AudioMode;
use crate::midi::keymap::KeyMap;

/// The eframe storage key of [`Settings`].
pub const SETTINGS_KEY: &str = "pirouette-studio";

/// What the studio remembers between runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The last model.
    pub model: String,
    /// The last song.
    pub song: Option<PathBuf>,
    /// Output gain.
    pub volume: f32,
    /// MSAA samples of the viewport.
    pub samples: u32,
    /// Resolution of the 3-D view relative to the screen (`None`: full).
    pub render_scale: Option<f32>,
    /// Springs across this many bones.
    pub hops: u8,
    /// Left panel tab.
    pub left_tab: LeftTab,
    /// Right panel tab.
    pub right_tab: RightTab,
    /// The computer keyboard plays postures even with a MIDI device connected.
    pub keyboard_always: bool,
    /// Camera yaw, radians.
    pub camera_yaw_rad: f32,
    /// glTF characters opened before (offered in the model pool).
    pub characters: Vec<String>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            model: "human".into(),
            song: None,
            volume: 0.8,
            samples: 1,
            render_scale: None,
            hops: 3,
            left_tab: LeftTab::Postures,
            right_tab: RightTab::Mapping,
            keyboard_always: false,
            camera_yaw_rad: 0.5,
            characters: Vec::new(),
        }
    }
}

/// Tabs of the left panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LeftTab {
    /// The model pool.
    Models,
    /// The posture pool.
    Postures,
    /// The physics.
    Physics,
}

/// Tabs of the right panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RightTab {
    /// The mapping rules.
    Mapping,
    /// MIDI input, key map, recording.
    Midi,
}

/// How the studio starts.
#[derive(Clone, Debug)]
pub struct StudioOptions {
    /// The song (default: the last one, else the bundled groove).
    pub song: Option<PathBuf>,
    /// The model (default: the last one, else the human).
    pub model: Option<String>,
    /// Start playing at once.
    pub play: bool,
    /// Sound through the default device, or off.
    pub audio: AudioMode,
    /// Folder of the user's postures (default: the user data folder).
    pub user_dir: Option<PathBuf>,
    /// Connect to MIDI inputs.
    pub midi: bool,
    /// Only MIDI inputs whose name contains this (case-insensitive); `None`: every input.
    pub midi_port: Option<String>,
    /// Opened by `pirouette live`: the MIDI panel in front and playing at once; without a song
    /// (none given) the keys drive the dancer alone.
    pub live: bool,
    /// The key map for the first model (a `--keymap` file), instead of the user's own.
    pub keymap: Option<KeyMap>,
    /// The SoundFont for the song's sound (default: the first found).
    pub soundfont: Option<PathBuf>,
    /// Send the song and the keys to the first MIDI output port whose name contains this.
    pub midi_out: Option<String>,
    /// Measure frame times for this many seconds (playing), print them and close.
    pub measure_s: Option<f64>,
    /// When the studio was asked for (the first frame is timed from here).
    pub started: Option<Instant>,
    /// The depth format of the window's egui pass, if it has one: [`super::run`] asks eframe
    /// for [`super::viewport::window_depth_format`], so that the 3-D view draws straight into
    /// the window ([`super::viewport::Viewport::window_depth`]); a test harness's pass has none.
    pub window_depth: Option<wgpu::TextureFormat>,
    /// The clock of the studio's own timers (the recovery copy): the monotonic clock, or a
    /// test's [`Clock::manual`].
    pub clock: Clock,
}

impl Default for StudioOptions {
    fn default() -> Self {
        Self {
            song: None,
            model: None,
            play: false,
            audio: AudioMode::Device,
            user_dir: None,
            midi: true,
            midi_port: None,
            live: false,
            keymap: None,
            soundfont: None,
            midi_out: None,
            measure_s: None,
            started: None,
            window_depth: None,
            clock: Clock::monotonic(),
        }
    }
}

/// The bundled song the studio opens first.
pub fn bundled_song() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("songs/groove_44.mid");
    if here.is_file() {
        here
    } else {
        PathBuf::from("songs/groove_44.mid")
    }
}

/// The songs shipped in `songs/`.
pub fn bundled_songs() -> Vec<PathBuf> {
    let dir = bundled_song()
        .parent()
        .map_or_else(|| PathBuf::from("songs"), Path::to_path_buf);
    let mut songs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "mid"))
                .collect()
        })
        .unwrap_or_default();
    songs.sort();
    songs
}
