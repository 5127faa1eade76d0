//! `pirouette live [--model M] [--port SUBSTRING] [--keymap F] [--song SONG.mid] [--headless]
//! [--seconds N] [--log FILE.jsonl] [--record PREFIX]`: plays postures (and steps, on keys a key map
//! binds to them) from a MIDI keyboard, over
//! a song's dance or alone, with the song (and the keys) heard through the synth.
//!
//! Touch this for the live command's options and outputs. Without `--headless` (or a headless
//! option: `--seconds`, `--log`, `--record`) it opens the studio in live mode: the MIDI panel in
//! front, the song playing (or the dancer alone), the key map and port filter given. Headless, it
//! connects to every MIDI input (or those matching `--port`), keeps connecting as ports come and
//! go, reopens a sound device that went away, and prints what it does on stderr. `--log` writes
//! one JSON line per message
//! received: `{"t_recv_s", "t_applied_s", "song_s", "status", "data1", "data2", "posture"}`
//! (seconds on the engine's clock: when midir delivered it, and when the integrator first used
//! it; and where in the song the integrator was then), and one line
//! per sound-device event, `{"event": "audio_lost" | "audio_back", "t_s", "song_s"}` (when, on
//! the same clock, and where in the song). `--record P`
//! writes the take as `P.mid` (the messages) and `P.dance.toml` (the postures triggered, layered
//! over the song's dance, as an editable timeline), both at the song times they were played.

use std::io::Write;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;

use pirouette::audio::clock::PlaybackClock;
use pirouette::audio::output;
use pirouette::audio::sequence::Sequence;
use pirouette::audio::synth;
use pirouette::choreo::live_steps::LiveSteps;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::choreo::take;
use pirouette::choreo::timeline::Timeline;
use pirouette::engine::{
    ClockSource, Command, Engine, EngineCore, EngineSetup, EngineSlot, LogRecord, live_sink,
};
use pirouette::midi;
use pirouette::midi::keymap::{self, KeyMap};
use pirouette::midi::live::LiveInputs;
use pirouette::midi::out::MidiOut;

use super::model_arg::ModelArg;

/// Arguments of `pirouette live`.
#[derive(Args, Debug)]
pub struct LiveArgs {
    /// A built-in model or a model file.
    #[arg(long, default_value = "human")]
    pub model: String,
    /// Folder of the user's posture pools.
    #[arg(long, value_name = "DIR")]
    pub user_dir: Option<PathBuf>,
    /// Only MIDI inputs whose name contains this (case-insensitive); default: every input.
    #[arg(long, value_name = "SUBSTRING")]
    pub port: Option<String>,
    /// Key map (TOML; default: the user's `keymaps/MODEL.toml`, else keys from middle C up
    /// across two octaves → the model's postures in order).
    #[arg(long, value_name = "FILE")]
    pub keymap: Option<PathBuf>,
    /// A song to dance and play while the keys layer postures over it.
    #[arg(long, value_name = "SONG")]
    pub song: Option<PathBuf>,
    /// Run without a window (else the studio opens in live mode; `--seconds`, `--log` and
    /// `--record` run headless too).
    #[arg(long)]
    pub headless: bool,
    /// Headless: stop after this many seconds (default: run until interrupted, or the song's
    /// end + 1 s).
    #[arg(long, value_name = "N")]
    pub seconds: Option<f64>,
    /// Write one JSON line per received MIDI message here.
    #[arg(long, value_name = "FILE.jsonl")]
    pub log: Option<PathBuf>,
    /// Record the take: `PREFIX.mid` and `PREFIX.dance.toml`.
    #[arg(long, value_name = "PREFIX")]
    pub record: Option<PathBuf>,
    /// SoundFont for the synth.
    #[arg(long, value_name = "SF2")]
    pub soundfont: Option<PathBuf>,
    /// No sound: the engine runs on the monotonic clock.
    #[arg(long)]
    pub no_audio: bool,
    /// Send the song and the keys to the first MIDI output port whose name contains this (an
    /// external synth), muting the internal one.
    #[arg(long, value_name = "SUBSTRING")]
    pub midi_out: Option<String>,
}

/// Sample rate used when there is no device to ask, Hz.
const FALLBACK_RATE_HZ: u32 = 48_000;

/// Runs `pirouette live`.
pub fn run(args: &LiveArgs) -> anyhow::Result<()> {
    if let Some(s) = args.seconds
        && !(s.is_finite() && s > 0.0)
    {
        super::usage!("--seconds {s} must be a positive number");
    }
    let model = Arc::new(
        ModelArg {
            model: args.model.clone(),
            user_dir: args.user_dir.clone(),
        }
        .load()?,
    );
    let keymap = match &args.keymap {
        Some(path) => KeyMap::load_with(path, &model.pool, model.footwork.as_deref())?,
        None => {
            let own = keymap::user_keymap_path(model.skeleton.name());
            if own.is_file() {
                KeyMap::load_with(&own, &model.pool, model.footwork.as_deref())?
            } else {
                KeyMap::default_for(&model.pool)
            }
        }
    };
    if let Some(sf) = &args.soundfont {
        synth::load_soundfont(sf)?;
    }
    let (timeline, sequence) = match &args.song {
        Some(song) if pirouette::recording::is_recording_path(song) => {
            let (score, analysis) = pirouette::recording::load_score(song)?;
            let timeline = plan(&score, &model, Some(song), None)?.timeline;
            let backing = pirouette::engine::backing::spawn(song, analysis.duration_s)?;
            (timeline, Sequence::recording(backing))
        }
        Some(song) => {
            let bytes =
                std::fs::read(song).with_context(|| format!("{}: cannot read", song.display()))?;
            let score = midi::parse_score(&bytes, song)?;
            let timeline = plan(&score, &model, Some(song), None)?.timeline;
            (timeline, Sequence::from_midi(&bytes, &score))
        }
        None => (
            Timeline {
                model: model.skeleton.name().to_owned(),
                song: None,
                keyframes: Vec::new(),
                ..Default::default()
            },
            Sequence::empty(),
        ),
    };
    if !(args.headless || args.seconds.is_some() || args.log.is_some() || args.record.is_some()) {
        if let Some(wanted) = &args.midi_out {
            // Said here, before a window opens, if the port is not there.
            drop(MidiOut::connect(wanted)?);
        }
        // Everything given has loaded: the studio takes it from here.
        return pirouette::studio::run(pirouette::studio::StudioOptions {
            song: args.song.clone(),
            model: Some(args.model.clone()),
            play: args.song.is_some(),
            audio: if args.no_audio {
                pirouette::studio::AudioMode::Off
            } else {
                pirouette::studio::AudioMode::Device
            },
            user_dir: args.user_dir.clone(),
            midi: true,
            midi_port: args.port.clone(),
            live: true,
            keymap: args.keymap.as_ref().map(|_| keymap.clone()),
            soundfont: args.soundfont.clone(),
            midi_out: args.midi_out.clone(),
            measure_s: None,
            started: None,
            window_depth: None,
            clock: Default::default(),
        });
    }
    let sequence = Arc::new(sequence);
    let settings = PerformerSettings::default();
    let clock = Arc::new(PlaybackClock::new(FALLBACK_RATE_HZ));
    let start = |quiet: bool| -> anyhow::Result<Engine> {
        let mut performer = Box::new(Performer::new(&model, &timeline, settings)?);
        // Step keys step the dancer even over a song that has no steps of its own.
        let stepping = keymap.step_bindings().next().is_some() && performer.stand_on_feet(&model);
        let core = EngineCore::new(Arc::clone(&model), performer, keymap.clone());
        let audio = if args.no_audio {
            if !quiet {
                eprintln!("audio off (--no-audio): the engine runs on the monotonic clock");
            }
            None
        } else {
            match output::open_default(Arc::clone(&sequence), args.soundfont.as_deref(), &clock) {
                Ok((out, tx, which)) => {
                    if !quiet {
                        eprintln!("synth: {which}");
                    }
                    Some((ClockSource::Audio(out), tx))
                }
                Err(e) => {
                    if !quiet {
                        eprintln!("no audio device ({e}): the engine runs on the monotonic clock");
                    }
                    None
                }
            }
        };
        let mut engine = Engine::start(
            EngineSetup {
                core,
                sequence: Arc::clone(&sequence),
                rate_hz: settings.rate_hz,
            },
            Arc::clone(&clock),
            audio,
        )
        .context("cannot start the engine thread")?;
        if stepping
            && let Some(live) = LiveSteps::new(&model, &timeline, settings.stage, keymap.tempo_bpm)
        {
            engine.set_live_steps(live);
        }
        if let ClockSource::Audio(out) = engine.source() {
            eprintln!("audio: {} at {} Hz", out.description, out.sample_rate_hz);
        }
        if let Some(wanted) = &args.midi_out {
            let out = MidiOut::connect(wanted)?;
            if !quiet {
                eprintln!(
                    "MIDI out: {} (the song and the keys; the internal synth is muted)",
                    out.port()
                );
            }
            engine
                .attach_midi_out(out)
                .context("cannot start the MIDI-out thread")?;
            engine.send(Command::Volume(0.0));
        }
        Ok(engine)
    };
    let mut engine = start(false)?;
    // The inputs send to whichever engine runs (a new one after the sound device came back).
    let sender: EngineSlot = Arc::new(Mutex::new(Some(engine.sender())));
    let open_inputs = || LiveInputs::new(args.port.as_deref(), clock.origin(), live_sink(&sender));
    let mut inputs = match open_inputs() {
        Ok(i) => Some(i),
        Err(e) => {
            if pirouette::midi::live::RETRY_UNAVAILABLE {
                eprintln!("{e}: no live input yet (trying again every 2 s)");
            } else {
                eprintln!("{e}: no live input");
            }
            None
        }
    };
    let mut log = match &args.log {
        Some(path) => Some(std::io::BufWriter::new(
            std::fs::File::create(path)
                .with_context(|| format!("{}: cannot create", path.display()))?,
        )),
        None => None,
    };
    let until_s = args
        .seconds
        .or_else(|| args.song.as_ref().map(|_| sequence.end_s() + 1.0));
    engine.play();
    let started = Instant::now();
    let mut records: Vec<LogRecord> = Vec::new();
    let mut next_poll = started;
    // A device that went away, or that the host had none of at the start (a JACK server not
    // started yet): watched every second, and the engine moved onto it when there is one.
    let mut audio_wait = if !args.no_audio
        && !matches!(engine.source(), ClockSource::Audio(_))
        && !output::device_available()
    {
        eprintln!("no sound server or device yet: connecting when there is one");
        Some(AudioWait::NotYet)
    } else {
        None
    };
    let mut next_audio_check = started;
    let mut next_input_retry = started;
    // `--port` that matches nothing at the first look is said once, with the ports there are.
    let mut told_no_match = false;
    loop {
        // A sound device that went away: play on silently, and reopen it (here, or when it is
        // back) at the same song position.
        if !args.no_audio && Instant::now() >= next_audio_check {
            next_audio_check = Instant::now() + Duration::from_secs(1);
            let lost_now = matches!(engine.source(), ClockSource::Audio(out) if out.is_lost());
            if lost_now && audio_wait.is_none() {
                eprintln!("audio device lost: playing on silently, reconnecting when it is back");
                audio_wait = Some(AudioWait::Lost);
                if let Some(log) = &mut log {
                    let song_s = clock.read().position_s;
                    writeln!(log, "{}", event_line("audio_lost", clock.now_s(), song_s))?;
                }
            }
            if let Some(wait) = audio_wait
                && output::device_available()
            {
                let position_s = clock.read().position_s;
                let fresh = start(true)?;
                if matches!(fresh.source(), ClockSource::Audio(_)) {
                    while let Ok(r) = engine.log().try_recv() {
                        if let Some(log) = &mut log {
                            writeln!(log, "{}", log_line(&r, &model.pool))?;
                        }
                        records.push(r);
                    }
                    let old = std::mem::replace(&mut engine, fresh);
                    old.stop();
                    if let Ok(mut s) = sender.lock() {
                        *s = Some(engine.sender());
                    }
                    engine.seek(position_s);
                    engine.play();
                    audio_wait = None;
                    let (said, event) = match wait {
                        AudioWait::Lost => ("audio device back: reconnected", "audio_back"),
                        AudioWait::NotYet => ("audio device found: playing", "audio_found"),
                    };
                    if let ClockSource::Audio(out) = engine.source() {
                        eprintln!(
                            "{said} at {position_s:.2} s ({} at {} Hz)",
                            out.description, out.sample_rate_hz
                        );
                    }
                    if let Some(log) = &mut log {
                        writeln!(log, "{}", event_line(event, clock.now_s(), position_s))?;
                    }
                } else {
                    fresh.stop();
                }
            }
        }
        // MIDI input that could not start (no JACK server yet): tried again every 2 s.
        if pirouette::midi::live::RETRY_UNAVAILABLE
            && inputs.is_none()
            && Instant::now() >= next_input_retry
        {
            next_input_retry = Instant::now() + Duration::from_secs(2);
            if let Ok(i) = open_inputs() {
                eprintln!("MIDI input available");
                inputs = Some(i);
            }
        }
        // Ports are scanned every 250 ms, and at once when JACK says the port graph changed (a
        // keyboard replugged within one scan is then connected again before it plays).
        let poll_due = Instant::now() >= next_poll;
        if poll_due || inputs.as_ref().is_some_and(LiveInputs::ports_changed) {
            if let Some(inputs) = &mut inputs {
                let changes = inputs.poll();
                for p in &changes.disconnected {
                    eprintln!("MIDI input gone: {p}");
                }
                for p in &changes.connected {
                    eprintln!("MIDI input connected: {p}");
                }
                for p in &changes.failed {
                    eprintln!("MIDI input failed: {p}");
                }
                if let Some(wanted) = &args.port
                    && !told_no_match
                    && inputs.connected().is_empty()
                {
                    told_no_match = true;
                    eprintln!("{}", no_match_line(wanted, &inputs.available()));
                }
            }
            if poll_due {
                next_poll += Duration::from_millis(250);
            }
        }
        while let Ok(r) = engine.log().try_recv() {
            if let Some(log) = &mut log {
                writeln!(log, "{}", log_line(&r, &model.pool))?;
            }
            records.push(r);
        }
        if until_s.is_some_and(|u| started.elapsed().as_secs_f64() >= u) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // The last messages in flight.
    std::thread::sleep(Duration::from_millis(20));
    while let Ok(r) = engine.log().try_recv() {
        if let Some(log) = &mut log {
            writeln!(log, "{}", log_line(&r, &model.pool))?;
        }
        records.push(r);
    }
    if let Some(log) = &mut log {
        log.flush()?;
    }
    let stats = engine.stats();
    let clock_s = clock.read().position_s;
    drop(inputs);
    engine.stop();
    let mut lat: Vec<f64> = records
        .iter()
        .map(|r| (r.t_applied_s - r.t_recv_s) * 1e3)
        .collect();
    lat.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        lat.get(((lat.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    eprintln!(
        "{} messages; MIDI-in → integrator p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; {} steps, {} late, {} dropped, {} requests dropped; engine {:.3} s, clock {:.3} s{}",
        records.len(),
        pct(0.5),
        pct(0.99),
        lat.last().copied().unwrap_or(0.0),
        stats.steps,
        stats.late_steps,
        stats.dropped,
        stats.dropped_requests,
        stats.time_s,
        clock_s,
        if stats.realtime {
            ""
        } else {
            " (no real-time scheduling)"
        }
    );
    if let Some(prefix) = &args.record {
        let dance = args.song.as_ref().map(|_| &timeline);
        let files = take::write_take_over(prefix, &records, &model, &keymap, dance)
            .with_context(|| format!("{}: cannot write the take", prefix.display()))?;
        eprintln!(
            "recorded {} messages to {} and {} keyframes to {}",
            records.len(),
            files.midi.display(),
            files.keyframes,
            files.dance.display()
        );
    }
    Ok(())
}

/// Why `live` is waiting for a sound device.
#[derive(Clone, Copy)]
enum AudioWait {
    /// The one playing went away.
    Lost,
    /// There was none at the start.
    NotYet,
}

/// The line for a `--port` filter that matches no input: the ports there are.
fn no_match_line(wanted: &str, available: &[String]) -> String {
    let there = if available.is_empty() {
        "none".to_owned()
    } else {
        available.join(", ")
    };
    format!("no MIDI input matches `{wanted}` (there are: {there}): connecting when one appears")
}

/// A sound-device event for the log: what, when on the engine's clock, where in the song.
fn event_line(event: &str, t_s: f64, song_s: f64) -> String {
    serde_json::json!({
        "event": event,
        "t_s": t_s,
        "song_s": song_s,
    })
    .to_string()
}

fn log_line(r: &LogRecord, pool: &pirouette::pose::PosturePool) -> String {
    serde_json::json!({
        "t_recv_s": r.t_recv_s,
        "t_applied_s": r.t_applied_s,
        "song_s": r.song_s,
        "status": r.bytes[0],
        "data1": r.bytes[1],
        "data2": r.bytes[2],
        "posture": r.posture.and_then(|p| pool.postures().get(p)).map(|p| p.name.clone()),
    })
    .to_string()
}
