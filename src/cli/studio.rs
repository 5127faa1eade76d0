//! `pirouette studio [SONG.mid] [--model M] [--play]` (also what `pirouette` alone runs): opens
//! the studio window on a song (the last one, else the bundled groove) with a model (the last
//! one, else the human).
//!
//! Touch this for the studio's command-line options; the window itself is `pirouette::studio`.

use std::path::PathBuf;

use clap::Args;

use pirouette::studio::{self, AudioMode, StudioOptions};

/// Arguments of `pirouette studio`.
#[derive(Args, Debug, Default)]
pub struct StudioArgs {
    /// The song to open (default: the last one, else songs/groove_44.mid).
    #[arg(value_name = "SONG.mid")]
    pub song: Option<PathBuf>,
    /// A built-in model, a model file, or a skinned character (.glb/.gltf).
    #[arg(long)]
    pub model: Option<String>,
    /// Start playing at once.
    #[arg(long)]
    pub play: bool,
    /// No sound: the engine runs on the monotonic clock.
    #[arg(long)]
    pub no_audio: bool,
    /// Do not connect to MIDI inputs.
    #[arg(long)]
    pub no_midi: bool,
    /// Send the song and the keys to the first MIDI output port whose name contains this (an
    /// external synth), muting the internal one; the MIDI panel changes it.
    #[arg(long, value_name = "SUBSTRING")]
    pub midi_out: Option<String>,
    /// SoundFont for the song's sound (default: `$PIROUETTE_SOUNDFONT`, else the first in the
    /// usual places).
    #[arg(long, value_name = "SF2")]
    pub soundfont: Option<PathBuf>,
    /// Folder of the user's posture pools.
    #[arg(long, value_name = "DIR")]
    pub user_dir: Option<PathBuf>,
    /// Play for this many seconds with vsync off, print frame times and the time to the first
    /// frame, and close.
    #[arg(long, value_name = "SECONDS")]
    pub measure: Option<f64>,
}

/// Runs `pirouette studio`.
pub fn run(args: &StudioArgs) -> anyhow::Result<()> {
    if let Some(song) = &args.song
        && !song.is_file()
    {
        anyhow::bail!("{}: no such MIDI file", song.display());
    }
    if let Some(sf) = &args.soundfont {
        pirouette::audio::synth::load_soundfont(sf)?;
    }
    if let Some(wanted) = &args.midi_out {
        // Said here, before a window opens, if the port is not there.
        drop(pirouette::midi::out::MidiOut::connect(wanted)?);
    }
    if let Some(s) = args.measure
        && !(s.is_finite() && s > 0.0)
    {
        super::usage!("--measure {s} must be a positive number of seconds");
    }
    studio::run(StudioOptions {
        song: args.song.clone(),
        model: args.model.clone(),
        play: args.play,
        audio: if args.no_audio {
            AudioMode::Off
        } else {
            AudioMode::Device
        },
        user_dir: args.user_dir.clone(),
        midi: !args.no_midi,
        midi_port: None,
        live: false,
        keymap: None,
        soundfont: args.soundfont.clone(),
        midi_out: args.midi_out.clone(),
        measure_s: args.measure,
        started: None,
        window_depth: None,
        clock: Default::default(),
    })
}
