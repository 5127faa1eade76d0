//! `pirouette live` as a performer runs it, apart from the JACK timing tests of `live_jack.rs`:
//! startup on a machine without a sound card says so in one line (alsa-lib's own error lines kept
//! off stderr), and an unknown `--port` lists the ports there are.

use std::process::Command;

/// Runs `pirouette live --headless --seconds 0.5` with `extra` arguments; its stderr.
fn live_stderr(extra: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(["live", "--headless", "--seconds", "0.5"])
        .args(extra)
        .env("PIROUETTE_USER_DIR", dir.path())
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    stderr
}

/// Startup with no sound card (this machine and CI have none) prints the one clear line about
/// the audio device and none of alsa-lib's `ALSA lib …` lines.
#[test]
fn no_sound_card_gives_one_clear_line_and_no_alsa_noise() {
    let stderr = live_stderr(&[]);
    let noise: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("ALSA lib"))
        .collect();
    assert!(noise.is_empty(), "alsa-lib's lines on stderr:\n{stderr}");
    assert!(
        stderr.contains("no audio device") || stderr.contains("audio: "),
        "no line about the audio device:\n{stderr}"
    );
}

/// The JACK build, with a performer's MIDI sent from this test through a JACK port of its own
/// (CI starts `jackd --no-realtime -d dummy`): takes recorded over a song.
#[cfg(feature = "jack")]
mod jack {
    use std::path::Path;
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};

    use midir::os::unix::VirtualOutput;

    /// A JACK MIDI output port named `name` (our keyboard).
    fn keyboard(name: &str) -> midir::MidiOutputConnection {
        let jack_up = Command::new("jack_lsp")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        assert!(
            jack_up,
            "no JACK server: start `jackd --no-realtime -d dummy -r 48000 -p 256 &` (CI does)"
        );
        midir::MidiOutput::new(name)
            .unwrap()
            .create_virtual("out")
            .unwrap()
    }

    /// Plays `messages` (seconds after `start`, bytes) on `port`.
    fn play(port: &mut midir::MidiOutputConnection, start: Instant, messages: &[(f64, [u8; 3])]) {
        for (at_s, bytes) in messages {
            let due = start + Duration::from_secs_f64(*at_s);
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
            port.send(bytes).unwrap();
        }
    }

    /// `live --headless --song groove_44 --record take --log` with input `port`, while
    /// `messages` are played (seconds after it starts); the log's message lines.
    fn record_over_song(
        dir: &Path,
        port: &str,
        messages: &[(f64, [u8; 3])],
    ) -> Vec<serde_json::Value> {
        let mut keys = keyboard(port);
        let song = concat!(env!("CARGO_MANIFEST_DIR"), "/songs/groove_44.mid");
        let last_s = messages.last().map_or(0.0, |m| m.0);
        let start = Instant::now();
        let live = Command::new(env!("CARGO_BIN_EXE_pirouette"))
            .args([
                "live",
                "--headless",
                "--no-audio",
                "--song",
                song,
                "--port",
                port,
            ])
            .args(["--seconds", &format!("{}", last_s + 1.0)])
            .arg("--record")
            .arg(dir.join("take"))
            .arg("--log")
            .arg(dir.join("live.jsonl"))
            .env("PIROUETTE_USER_DIR", dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        play(&mut keys, start, messages);
        let out = live.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{stderr}");
        assert!(stderr.contains("MIDI input connected"), "{stderr}");
        std::fs::read_to_string(dir.join("live.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|v| v.get("event").is_none())
            .collect()
    }

    /// Joint positions of `export SONG [--dance D]` at 200 frames a second.
    fn export_frames(dir: &Path, dance: Option<&Path>, name: &str) -> Vec<Vec<[f64; 3]>> {
        let song = concat!(env!("CARGO_MANIFEST_DIR"), "/songs/groove_44.mid");
        let out_path = dir.join(name);
        let mut export = Command::new(env!("CARGO_BIN_EXE_pirouette"));
        export
            .args(["export", song, "--fps", "200", "-o"])
            .arg(&out_path);
        if let Some(d) = dance {
            export.arg("--dance").arg(d);
        }
        let out = export.env("PIROUETTE_USER_DIR", dir).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_path).unwrap()).unwrap();
        serde_json::from_value(json["frames"].clone()).unwrap()
    }

    /// Eight notes played from 4.2 s into a song are recorded where they were played: the
    /// take's MIDI and dance start at the song position, each live keyframe at the song time
    /// the note arrived at (±5 ms), and `export --dance` of the take plays the song's dance
    /// unchanged until the first note and the key's posture over it from then on (±5 ms).
    #[test]
    fn a_take_over_a_song_replays_where_it_was_played() {
        let dir = tempfile::tempdir().unwrap();
        let notes: Vec<(f64, [u8; 3])> = (0..8)
            .flat_map(|i| {
                // About 4.2 s into the song (`live` takes about a second to start it).
                let t = 5.2 + 0.4 * f64::from(i);
                let key = if i % 2 == 0 { 60 } else { 62 };
                [(t, [0x90, key, 100]), (t + 0.2, [0x80, key, 0])]
            })
            .collect();
        let lines = record_over_song(dir.path(), "pirtake", &notes);
        assert_eq!(lines.len(), notes.len(), "{lines:?}");
        // Where in the song each message arrived: the song runs on the engine's clock, so
        // song_s − t_recv_s is the same for every message, and the sender's spacing is kept.
        let arrived: Vec<f64> = lines
            .iter()
            .map(|l| {
                let (recv, applied, song) = (
                    l["t_recv_s"].as_f64().unwrap(),
                    l["t_applied_s"].as_f64().unwrap(),
                    l["song_s"].as_f64().unwrap(),
                );
                song - (applied - recv)
            })
            .collect();
        // (The sender's messages leave at the next 256-frame JACK period: 5.3 ms of jitter.)
        let period_s = 256.0 / 48_000.0;
        for (a, n) in arrived.iter().zip(&notes) {
            let drift_s = (a - arrived[0]) - (n.0 - notes[0].0);
            assert!(
                drift_s.abs() <= 0.005 + period_s,
                "arrived {a:.4} s, {drift_s:+.4} s off the spacing"
            );
        }
        assert!(
            arrived[0] > 3.5,
            "the first note arrived at song time {:.3} s",
            arrived[0]
        );

        let take = pirouette::midi::load_score(&dir.path().join("take.mid")).unwrap();
        let starts: Vec<f64> = take.notes().iter().map(|n| n.start_s).collect();
        assert_eq!(starts.len(), 8);
        for (s, a) in starts.iter().zip(arrived.iter().step_by(2)) {
            assert!(
                (s - a).abs() <= 0.005,
                "take.mid note at {s:.4} s, played at {a:.4} s"
            );
        }

        let dance_path = dir.path().join("take.dance.toml");
        let dance = pirouette::choreo::timeline::Timeline::load(&dance_path).unwrap();
        let live: Vec<f64> = dance
            .keyframes
            .iter()
            .filter(|k| k.source == "live")
            .map(|k| k.send_s)
            .collect();
        assert_eq!(live.len(), 16, "a live keyframe per press and release");
        for (k, a) in live.iter().zip(&arrived) {
            assert!(
                (k - a).abs() <= 0.005,
                "live keyframe at {k:.4} s, played at {a:.4} s"
            );
        }
        // The song's dance is there before, between and after the notes.
        assert!(
            dance
                .keyframes
                .iter()
                .any(|k| k.source != "live" && k.send_s < 4.0)
        );
        assert!(
            dance
                .keyframes
                .iter()
                .any(|k| k.source != "live" && k.send_s > 8.0)
        );

        let plain = export_frames(dir.path(), None, "plain.json");
        let replay = export_frames(dir.path(), Some(&dance_path), "take.json");
        assert_eq!(plain.len(), replay.len(), "the take plays the whole song");
        let differs = |f: usize| {
            plain[f]
                .iter()
                .zip(&replay[f])
                .any(|(a, b)| a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-4))
        };
        let first = (0..plain.len())
            .find(|&f| differs(f))
            .expect("the take changes the dance");
        let first_s = first as f64 / 200.0;
        assert!(
            (first_s - live[0]).abs() <= 0.005 + 1.0 / 200.0,
            "the replay leaves the song's dance at {first_s:.3} s, the first note came at {:.3} s",
            live[0]
        );
    }

    /// Two keys released while the sustain pedal is down stay in the take until the pedal comes
    /// up, as the engine held them: no live keyframe at their note-offs, and the one releasing
    /// both at the pedal's release (±5 ms of where it arrived).
    #[test]
    fn a_take_holds_what_the_pedal_held() {
        let dir = tempfile::tempdir().unwrap();
        let messages = [
            (3.5, [0xB0, 64, 127]),
            (3.7, [0x90, 60, 100]),
            (3.9, [0x90, 62, 100]),
            (4.1, [0x80, 60, 0]),
            (4.3, [0x80, 62, 0]),
            (5.0, [0xB0, 64, 0]),
        ];
        let lines = record_over_song(dir.path(), "pirpedal", &messages);
        assert_eq!(lines.len(), messages.len(), "{lines:?}");
        let pedal_up_s = {
            let l = &lines[5];
            l["song_s"].as_f64().unwrap()
                - (l["t_applied_s"].as_f64().unwrap() - l["t_recv_s"].as_f64().unwrap())
        };
        let dance =
            pirouette::choreo::timeline::Timeline::load(&dir.path().join("take.dance.toml"))
                .unwrap();
        let live: Vec<&pirouette::choreo::timeline::Keyframe> = dance
            .keyframes
            .iter()
            .filter(|k| k.source == "live")
            .collect();
        assert_eq!(live.len(), 3, "press, press, pedal up: {live:?}");
        assert!((live[2].send_s - pedal_up_s).abs() <= 0.005);
        // Both keys' postures stay on every song keyframe sent before the pedal came up.
        let model = pirouette::model::builtin::load("human").unwrap();
        let names = model.pool.postures();
        let (a, b) = (&names[0].name, &names[2].name);
        for k in dance.keyframes.iter().filter(|k| k.send_s > live[1].send_s) {
            let held = k.layers.iter().any(|l| &l.posture == a)
                && k.layers.iter().any(|l| &l.posture == b);
            assert_eq!(
                held,
                k.send_s < live[2].send_s,
                "at {:.3} s: {:?}",
                k.send_s,
                k.layers
            );
        }
    }
}

/// `--port` naming no input there is says so in one line listing the inputs there are (a JACK
/// port of this test's among them), instead of running silently.
#[cfg(feature = "jack")]
#[test]
fn an_unmatched_port_lists_the_inputs_there_are() {
    let _keys = midir::os::unix::VirtualOutput::create_virtual(
        midir::MidiOutput::new("pirlisted").unwrap(),
        "out",
    )
    .unwrap();
    let stderr = live_stderr(&["--no-audio", "--port", "nosuchkeyboard"]);
    let line = stderr
        .lines()
        .find(|l| l.starts_with("no MIDI input matches `nosuchkeyboard`"))
        .unwrap_or_else(|| panic!("no line about the port:\n{stderr}"));
    assert!(line.contains("pirlisted"), "{line}");
}
