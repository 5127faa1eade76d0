//! End to end with a real MIDI client (the `jack` build): `jack_midiseq` from jackd2 plays notes
//! into a JACK server (CI starts `jackd --no-realtime -d dummy`), `pirouette live --headless`
//! receives every one, triggers postures, and integrates each within 1 ms (p99). The sender comes
//! and goes during the run, so hot-plug is exercised too. A second test kills a private JACK
//! server under `pirouette live --song` and starts it again: the dance plays on through the
//! outage on the monotonic clock and the sound device is reopened where the song is; others
//! start a server after `live` and after the studio, which find it (sound and MIDI); two send
//! the song to an external synth (a virtual JACK MIDI input), one of them timing every note. CI
//! runs these one at a time (`--test-threads=1`): the timing tests want the machine to itself.
#![cfg(feature = "jack")]

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Whether the default JACK server answers (CI starts one).
fn jack_running() -> bool {
    server_up(None)
}

/// Whether the JACK server `name` (or the default one) answers `jack_lsp`.
fn server_up(name: Option<&str>) -> bool {
    let mut lsp = Command::new("jack_lsp");
    if let Some(name) = name {
        lsp.args(["-s", name]).env("JACK_DEFAULT_SERVER", name);
    }
    lsp.stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Seconds between the note-ons [`midiseq`] plays.
const NOTE_SPACING_S: f64 = 0.05;

/// A 0.1 s loop at 48 kHz: C4 (60) at 0 for 1/30 s, D#4 (63) at 0.05 s for 1/30 s — 40
/// messages a second, so that a p99 over a few seconds is not simply the worst message — on
/// the default JACK server.
fn midiseq(name: &str) -> Child {
    midiseq_on(None, name)
}

/// [`midiseq`] on the JACK server `server` (or the default one).
fn midiseq_on(server: Option<&str>, name: &str) -> Child {
    let mut seq = Command::new("jack_midiseq");
    if let Some(server) = server {
        seq.env("JACK_DEFAULT_SERVER", server);
    }
    seq.args([name, "4800", "0", "60", "1600", "2400", "63", "1600"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("jack_midiseq (package jackd2) runs")
}

#[derive(Debug)]
struct Line {
    t_recv_s: f64,
    t_applied_s: f64,
    status: u8,
    key: u8,
    velocity: u8,
    posture: Option<String>,
}

/// Notes from JACK MIDI senders that come and go during a `live` run trigger postures, each
/// integrated within a millisecond of its arrival, and are recorded.
#[test]
fn jack_midiseq_notes_trigger_postures_within_a_millisecond() {
    assert!(
        jack_running(),
        "no JACK server: start `jackd --no-realtime -d dummy -r 48000 -p 256 &` first (CI does)"
    );
    let dir = std::env::temp_dir().join(format!("pirouette-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("live.jsonl");
    let record = dir.join("take");
    let live = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args([
            "live",
            "--headless",
            "--seconds",
            "5",
            "--port",
            "pirseq",
            "--log",
        ])
        .arg(&log)
        .arg("--record")
        .arg(&record)
        .env("PIROUETTE_USER_DIR", &dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    let mut a = midiseq("pirseqA");
    std::thread::sleep(Duration::from_millis(1800));
    a.kill().unwrap();
    a.wait().unwrap();
    std::thread::sleep(Duration::from_millis(600));
    let mut b = midiseq("pirseqB");
    let out = live.wait_with_output().unwrap();
    b.kill().unwrap();
    b.wait().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    // Hot-plug: the first sender was found, lost, and the second found, without a restart.
    assert!(stderr.contains("MIDI input connected: pirseqA"), "{stderr}");
    assert!(stderr.contains("MIDI input gone: pirseqA"), "{stderr}");
    assert!(stderr.contains("MIDI input connected: pirseqB"), "{stderr}");

    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<Line> = text
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        // Message lines only (not the sound device's events).
        .filter(|v| v.get("event").is_none())
        .map(|v| Line {
            t_recv_s: v["t_recv_s"].as_f64().unwrap(),
            t_applied_s: v["t_applied_s"].as_f64().unwrap(),
            status: v["status"].as_u64().unwrap() as u8,
            key: v["data1"].as_u64().unwrap() as u8,
            velocity: v["data2"].as_u64().unwrap() as u8,
            posture: v["posture"].as_str().map(str::to_owned),
        })
        .collect();
    let ons: Vec<&Line> = lines.iter().filter(|l| l.status == 0x90).collect();
    // Every note: within a run of the sender, note-ons come every 50 ms, alternating C4 and
    // D#4; the gap where the sender was away is the only long one. A lost note leaves two of the
    // same key in a row, two lost ones a run short of notes by two. (Not the spacing itself: on
    // a loaded machine JACK delivers a note held up by tens of milliseconds right before the
    // next one.)
    let mut runs: Vec<Vec<&Line>> = vec![Vec::new()];
    for w in ons.windows(2) {
        if runs.last().unwrap().is_empty() {
            runs.last_mut().unwrap().push(w[0]);
        }
        if w[1].t_recv_s - w[0].t_recv_s > 0.3 {
            runs.push(vec![w[1]]);
            continue;
        }
        assert_ne!(
            w[0].key, w[1].key,
            "two of the same key in a row: one was lost"
        );
        runs.last_mut().unwrap().push(w[1]);
    }
    assert!(runs.len() <= 2, "{} runs of notes", runs.len());
    for run in &runs {
        let span_s = run[run.len() - 1].t_recv_s - run[0].t_recv_s;
        let expected = (span_s / NOTE_SPACING_S).round() as usize + 1;
        assert!(
            run.len().abs_diff(expected) <= 1,
            "{} note-ons over {span_s:.3} s: {expected} were sent",
            run.len()
        );
    }
    // ~1.8 s of sender A and ~1.6 s of B: at least 50 note-ons in all (20 a second).
    assert!(ons.len() >= 50, "{} note-ons", ons.len());
    let offs = lines.iter().filter(|l| l.status == 0x80).count();
    assert!(
        offs + 2 >= ons.len(),
        "{offs} note-offs for {} note-ons",
        ons.len()
    );
    // Each note-on triggered its key's posture (default key map: C4 → the pool's first, D#4 →
    // its fourth).
    let model = pirouette::model::builtin::load("human").unwrap();
    let names = model.pool.postures();
    for on in &ons {
        let want = &names[usize::from(on.key - 60)].name;
        assert_eq!(on.posture.as_deref(), Some(want.as_str()), "key {}", on.key);
    }
    // Latency from midir's delivery to the integrator's first use.
    let mut lat: Vec<f64> = lines.iter().map(|l| l.t_applied_s - l.t_recv_s).collect();
    assert!(lat.iter().all(|d| *d >= 0.0), "applied before received");
    lat.sort_by(f64::total_cmp);
    let p99 = lat[((lat.len() - 1) as f64 * 0.99).round() as usize];
    assert!(
        p99 <= 0.001,
        "p99 latency {:.3} ms over {} messages (max {:.3} ms)",
        p99 * 1e3,
        lat.len(),
        lat[lat.len() - 1] * 1e3
    );
    eprintln!(
        "{} messages: p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        lat.len(),
        lat[lat.len() / 2] * 1e3,
        p99 * 1e3,
        lat[lat.len() - 1] * 1e3
    );
    // The take was recorded: the MIDI reads back with the same note count, the dance loads.
    let take = pirouette::midi::load_score(&record.with_extension("mid")).unwrap();
    // (A note cut off by the sender's exit, or ended after the run, has no end.)
    assert!(take.notes().len() <= ons.len() && take.notes().len() + 2 >= ons.len());
    // A keyframe at every press, and at every release of a held key; with nothing held after
    // a release, it goes back to the dance (no layers). Counted from the messages received: a
    // note-off lost on the way (JACK's dummy driver drops one in an xrun now and then) leaves
    // its key held, as it would on any synth.
    // The keys held in press order, as the engine layers them: pressing a held key again
    // moves it to the top, which changes nothing when it is the only one held.
    let mut held: Vec<(u8, u8)> = Vec::new();
    let (mut changes, mut back_to_dance) = (0, 0);
    for l in &lines {
        let before = held.clone();
        match l.status & 0xF0 {
            0x90 if l.velocity > 0 => {
                held.retain(|h| h.0 != l.key);
                held.push((l.key, l.velocity));
            }
            0x80 | 0x90 => held.retain(|h| h.0 != l.key),
            _ => {}
        }
        if held != before {
            changes += 1;
            back_to_dance += usize::from(held.is_empty());
        }
    }
    assert!(
        2 * back_to_dance >= ons.len(),
        "{back_to_dance} releases to the dance for {} presses",
        ons.len()
    );
    let dance = pirouette::choreo::timeline::Timeline::load(&dir.join("take.dance.toml")).unwrap();
    assert_eq!(dance.keyframes.len(), changes);
    let empty = dance
        .keyframes
        .iter()
        .filter(|k| k.layers.is_empty())
        .count();
    assert_eq!(empty, back_to_dance);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A private JACK server (its own name, so the other tests' server is left alone), up and
/// taking clients when this returns; its output goes to a log, quoted if it does not come up.
///
/// The name is the same from run to run: JACK's registry (in /dev/shm, which outlives a
/// clone) holds 8 servers, and reclaims a killed server's entry only for a server of the same
/// name. Dropping it stops it (SIGTERM), which lets it leave the registry.
fn private_jackd(name: &str) -> Jackd {
    private_jackd_with_period(name, 256)
}

/// [`private_jackd`] with a period of `period_frames` (at 48 kHz).
fn private_jackd_with_period(name: &str, period_frames: u32) -> Jackd {
    let log_path = std::env::temp_dir().join(format!("{name}.jackd.log"));
    let log = std::fs::File::create(&log_path).unwrap();
    let period = period_frames.to_string();
    let mut child = Command::new("jackd")
        .args([
            "-n",
            name,
            "--no-realtime",
            "-d",
            "dummy",
            "-r",
            "48000",
            "-p",
            &period,
        ])
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .spawn()
        .expect("jackd (package jackd2) runs");
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        if server_up(Some(name)) {
            return Jackd(child);
        }
        let exited = child.try_wait().unwrap();
        if exited.is_some() || Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "the JACK server {name} did not come up ({exited:?}):\n{}",
                std::fs::read_to_string(&log_path).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// A private JACK server, stopped the way a user would (SIGTERM, so it leaves JACK's registry)
/// when dropped, even by a failing test.
struct Jackd(Child);

impl Jackd {
    /// Kills it as a crash would (SIGKILL: its registry entry stays, reclaimed by the next
    /// server of its name).
    fn crash(mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for Jackd {
    fn drop(&mut self) {
        if self.0.try_wait().is_ok_and(|s| s.is_some()) {
            return;
        }
        let _ = Command::new("kill").arg(self.0.id().to_string()).status();
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.0.try_wait().is_ok_and(|s| s.is_none()) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A child's stderr, read as it comes: lines can be waited for, and the whole read at the end.
struct StderrLines {
    lines: std::sync::mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl StderrLines {
    fn new(child: &mut Child) -> Self {
        let stderr = child.stderr.take().expect("stderr piped");
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            use std::io::BufRead;
            for line in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            lines,
            seen: Vec::new(),
        }
    }

    /// Waits (at most `timeout`) for a line containing `text`.
    fn wait_for(&mut self, text: &str, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        if self.seen.iter().any(|l| l.contains(text)) {
            return true;
        }
        while let Some(left) = deadline.checked_duration_since(Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    let found = line.contains(text);
                    self.seen.push(line);
                    if found {
                        return true;
                    }
                }
                Err(_) => return false,
            }
        }
        false
    }

    /// Everything the child wrote, once it has ended.
    fn all(mut self) -> String {
        self.seen.extend(self.lines.iter());
        self.seen.join("\n")
    }
}

/// Waits for `live` to end, then stops its server; asserts that it succeeded and ended on the
/// server's clock (its summary's engine and clock within 50 ms). Its stderr and the engine's
/// time, s.
fn ended_on_the_server_clock(live: &mut Child, stderr: StderrLines, jackd: Jackd) -> (String, f64) {
    let status = live.wait().unwrap();
    drop(jackd);
    let stderr = stderr.all();
    assert!(status.success(), "live failed: {status:?}\n{stderr}");
    let (engine_s, clock_s) = engine_and_clock_s(&stderr);
    assert!(
        (engine_s - clock_s).abs() < 0.05,
        "engine and clock apart: {stderr}"
    );
    (stderr, engine_s)
}

/// The summary line's engine and clock positions (s).
fn engine_and_clock_s(stderr: &str) -> (f64, f64) {
    let summary = stderr
        .lines()
        .find(|l| l.contains("steps,"))
        .expect("the summary line");
    let nums: Vec<f64> = summary
        .split("engine ")
        .nth(1)
        .unwrap()
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse().ok())
        .collect();
    (nums[0], nums[1])
}

/// `pirouette live --headless --song groove_44.mid` for `seconds` on the JACK server `server`,
/// logging to `log`, and its stderr as it comes.
fn live_song(server: &str, seconds: u32, log: &std::path::Path) -> (Child, StderrLines) {
    let song = concat!(env!("CARGO_MANIFEST_DIR"), "/songs/groove_44.mid");
    let mut live = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(["live", "--headless", "--song", song, "--log"])
        .arg(log)
        .args(["--seconds", &seconds.to_string()])
        .env("JACK_DEFAULT_SERVER", server)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = StderrLines::new(&mut live);
    (live, stderr)
}

/// The sound-device events of a `--log` file, which it removes.
fn device_events(log: &std::path::Path) -> Vec<serde_json::Value> {
    let events = std::fs::read_to_string(log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v.get("event").is_some())
        .collect();
    let _ = std::fs::remove_file(log);
    events
}

/// A private JACK server killed under `live --song` and started again: the dance plays on through
/// the outage and the sound reopens where the song is.
#[test]
fn the_sound_server_dies_and_comes_back_while_the_dance_plays_on() {
    let server = "pirouette-test-loss";
    let log = std::env::temp_dir().join(format!("{server}.jsonl"));
    let jackd = private_jackd(server);
    let (mut live, mut stderr) = live_song(server, 8, &log);
    // The server goes 2.5 s after the song starts playing on it, for 2 s.
    let playing = stderr.wait_for("audio: ", Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(2500));
    jackd.crash();
    std::thread::sleep(Duration::from_millis(2000));
    let jackd = private_jackd(server);
    // The dance played on through the outage: at the end the engine is at the 8 s mark and on
    // the clock of the reopened device.
    let (stderr, engine_s) = ended_on_the_server_clock(&mut live, stderr, jackd);
    assert!(playing, "live never played on the server:\n{stderr}");
    assert!(stderr.contains("audio device lost"), "{stderr}");
    assert!(stderr.contains("audio device back"), "{stderr}");
    assert!(
        (7.0..9.5).contains(&engine_s),
        "the engine is at {engine_s} s after 8 s: {stderr}"
    );
    // The log has the outage: lost while the song was about 2.5 s in, back 2 s or more later,
    // at a later song position (the dance went on).
    let events = device_events(&log);
    let names: Vec<&str> = events
        .iter()
        .map(|v| v["event"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["audio_lost", "audio_back"], "{events:?}");
    let (lost, back) = (&events[0], &events[1]);
    let song_lost = lost["song_s"].as_f64().unwrap();
    assert!((1.5..4.5).contains(&song_lost), "{lost}");
    assert!(back["t_s"].as_f64().unwrap() - lost["t_s"].as_f64().unwrap() >= 1.5);
    assert!(back["song_s"].as_f64().unwrap() > song_lost + 1.5, "{back}");
}

/// `live` started before its sound server: the dance starts on the monotonic clock, and once
/// the server is up the song is heard from where the dance is, on the server's clock.
#[test]
fn a_sound_server_started_after_live_is_found() {
    let server = "pirouette-test-late";
    let log = std::env::temp_dir().join(format!("{server}.jsonl"));
    let (mut live, mut stderr) = live_song(server, 6, &log);
    let waiting = stderr.wait_for("connecting when there is one", Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(1500));
    let jackd = private_jackd(server);
    let (stderr, engine_s) = ended_on_the_server_clock(&mut live, stderr, jackd);
    assert!(waiting, "live did not say it waits for a server:\n{stderr}");
    assert!(stderr.contains("audio device found"), "{stderr}");
    assert!(stderr.contains("MIDI input available"), "{stderr}");
    assert!((5.0..7.5).contains(&engine_s), "{stderr}");
    let events = device_events(&log);
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0]["event"], "audio_found", "{events:?}");
    let found_s = events[0]["song_s"].as_f64().unwrap();
    assert!((1.0..5.0).contains(&found_s), "{events:?}");
}

/// Messages an external synth received: midir's stamp (µs) and the bytes.
type Received = std::sync::Arc<std::sync::Mutex<Vec<(u64, [u8; 3])>>>;

/// A virtual JACK MIDI input `client:port` (an external synth's, as far as we can tell) and
/// what it receives; the port lives as long as the connection returned.
fn virtual_synth(client: &str, port: &str) -> (midir::MidiInputConnection<()>, Received) {
    use midir::os::unix::VirtualInput;
    let received: Received = Received::default();
    let sink = std::sync::Arc::clone(&received);
    let connection = midir::MidiInput::new(client)
        .unwrap()
        .create_virtual(
            port,
            move |stamp_us, bytes, _| {
                if let [a, b, c] = *bytes {
                    sink.lock().unwrap().push((stamp_us, [a, b, c]));
                }
            },
            (),
        )
        .unwrap();
    (connection, received)
}

/// A studio session on the human and a copy of groove_44.mid in a fresh folder `NAME-PID` (the
/// folder, to remove afterwards, and the session).
fn studio_session(
    name: &str,
    audio: pirouette::studio::AudioMode,
) -> (std::path::PathBuf, pirouette::studio::Session) {
    let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let song = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/songs/groove_44.mid"));
    std::fs::copy(song, dir.join("groove_44.mid")).unwrap();
    let session = pirouette::studio::Session::new(
        "human",
        Some(&dir.join("groove_44.mid")),
        dir.join("postures"),
        audio,
        None,
    )
    .unwrap();
    (dir, session)
}

/// The JACK period the MIDI-out timing is measured at, frames at 48 kHz (1.3 ms). midir's JACK
/// output puts every message at the start of the period after the one it was sent in, so the
/// period alone spreads the arrivals over its length: at CI's 256 frames (5.3 ms) that is more
/// than the 3 ms the README states for the song's own timing.
const MIDI_OUT_PERIOD_FRAMES: u32 = 64;

/// `--midi-out`: the song goes out to an external synth's input in order and in time with the
/// song, and all notes off at the end. The synth is a virtual JACK MIDI port on a private server
/// with a [`MIDI_OUT_PERIOD_FRAMES`] period; the half that opens it and runs `live` runs in a
/// child process of this test binary, whose JACK clients go to that server.
#[test]
fn the_song_goes_out_to_an_external_synth_in_time() {
    let server = "pirouette-test-midi-out";
    let jackd = private_jackd_with_period(server, MIDI_OUT_PERIOD_FRAMES);
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "external_synth_half_of_the_midi_out_test",
            "--include-ignored",
            "--nocapture",
        ])
        .env("JACK_DEFAULT_SERVER", server)
        .env("PIROUETTE_MIDI_OUT_SERVER", server)
        .output()
        .unwrap();
    drop(jackd);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("1 passed"),
        "the synth half did not run:\n{text}"
    );
    for line in text.lines().filter(|l| l.contains("notes out")) {
        eprintln!("{line}");
    }
}

/// The synth half of [`the_song_goes_out_to_an_external_synth_in_time`] (ignored: it runs only
/// as that test's child, on the server it names).
///
/// Timing: each note-on's arrival (midir stamps a message with the time its JACK callback runs)
/// against the song's time for it, less the notes' median offset (the path's constant latency:
/// the period the message waits for, the callback's place in the cycle), is within 3 ms for 95 %
/// of the notes and within 6 ms for every one: this VM stalls for 3-5 ms a few times a minute
/// (the hypervisor holding the vCPU, which the soak measures), and a note sent in one lands late
/// whatever the engine does.
#[test]
#[ignore = "run by the_song_goes_out_to_an_external_synth_in_time"]
fn external_synth_half_of_the_midi_out_test() {
    let Ok(server) = std::env::var("PIROUETTE_MIDI_OUT_SERVER") else {
        return;
    };
    assert!(server_up(Some(&server)), "no JACK server {server}");
    let (_port, received) = virtual_synth("synthtest", "synth-in");
    let song = concat!(env!("CARGO_MANIFEST_DIR"), "/songs/groove_44.mid");
    let out = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        // On the monotonic clock: the JACK audio clock stalls through the xruns the dummy
        // driver has while clients start, which the test's wall-clock stamps would count.
        .args([
            "live",
            "--headless",
            "--song",
            song,
            "--seconds",
            "3",
            "--no-audio",
        ])
        .args(["--midi-out", "synth-in"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "live failed\n{stderr}");
    assert!(stderr.contains("MIDI out: synthtest:synth-in"), "{stderr}");
    std::thread::sleep(Duration::from_millis(100));
    let got = received.lock().unwrap().clone();

    // What the song says for its first 2.8 s.
    let bytes = std::fs::read(song).unwrap();
    let score = pirouette::midi::parse_score(&bytes, std::path::Path::new(song)).unwrap();
    let sequence = pirouette::audio::sequence::Sequence::from_midi(&bytes, &score);
    let is_on = |b: &[u8; 3]| b[0] & 0xF0 == 0x90 && b[2] > 0;
    let expected: Vec<(f64, [u8; 3])> = sequence
        .messages()
        .iter()
        .map(|m| (m.time_s, [m.status, m.data1, m.data2]))
        .filter(|(t, b)| is_on(b) && *t < 2.8)
        .collect();
    let ons: Vec<(u64, [u8; 3])> = got.iter().copied().filter(|(_, b)| is_on(b)).collect();
    assert!(expected.len() > 20, "{} notes", expected.len());
    assert!(
        ons.len() >= expected.len(),
        "{} of {} notes",
        ons.len(),
        expected.len()
    );
    for (i, ((_, want), (_, seen))) in expected.iter().zip(&ons).enumerate() {
        assert_eq!(want, seen, "note {i}");
    }
    // In time: each note against the song, less the notes' median offset from it (not the
    // first note's, which a stall at the start would move every other note away from).
    let offsets_ms: Vec<f64> = expected
        .iter()
        .zip(&ons)
        .map(|((t, _), (us, _))| ((*us - ons[0].0) as f64 * 1e-6 - (t - expected[0].0)) * 1e3)
        .collect();
    let mut sorted = offsets_ms.clone();
    sorted.sort_by(f64::total_cmp);
    let median_ms = sorted[sorted.len() / 2];
    let errors_ms: Vec<f64> = offsets_ms.iter().map(|o| o - median_ms).collect();
    let mut abs_ms: Vec<f64> = errors_ms.iter().map(|e| e.abs()).collect();
    abs_ms.sort_by(f64::total_cmp);
    let p95_ms = abs_ms[(abs_ms.len() * 95).div_ceil(100) - 1];
    let worst_ms = abs_ms[abs_ms.len() - 1];
    assert!(
        p95_ms <= 3.0 && worst_ms <= 6.0,
        "p95 {p95_ms:.2} ms, worst {worst_ms:.2} ms; timing errors (ms): {errors_ms:?}"
    );
    // The end: all notes off on every channel.
    for channel in 0..16u8 {
        assert!(
            got.iter().any(|(_, b)| *b == [0xB0 | channel, 123, 0]),
            "no all-notes-off on channel {channel}"
        );
    }
    eprintln!(
        "{} notes out at a {MIDI_OUT_PERIOD_FRAMES}-frame period, timing error p95 {p95_ms:.2} ms, \
         max {worst_ms:.2} ms ({:.2} ms early to {:.2} ms late of the median)",
        ons.len().min(expected.len()),
        -sorted[0] + median_ms,
        sorted[sorted.len() - 1] - median_ms
    );
}

/// The studio's MIDI out (the MIDI panel's output picker): the session sends the song to the
/// external synth, mutes the internal one, keeps sending after the engine restarts (a new dance
/// or model), and stops when set back to the internal synth.
#[test]
fn the_studio_sends_the_song_to_an_external_synth() {
    use pirouette::studio::AudioMode;
    assert!(jack_running(), "no JACK server (CI starts one)");
    let (_port, received) = virtual_synth("studiosynth", "studio-synth-in");
    let (dir, mut session) = studio_session("pirouette-studio-out", AudioMode::Off);
    let ons = |r: &Received| {
        r.lock()
            .unwrap()
            .iter()
            .filter(|(_, b)| b[0] & 0xF0 == 0x90 && b[2] > 0)
            .count()
    };
    session.set_midi_out(Some("studio-synth-in")).unwrap();
    assert_eq!(session.midi_out(), Some("studiosynth:studio-synth-in"));
    assert_eq!(session.volume(), 0.0, "the internal synth is muted");
    session.set_playing(true);
    std::thread::sleep(Duration::from_millis(1200));
    let first = ons(&received);
    assert!(first > 5, "{first} notes in 1.2 s");
    // A restart (what a new model or dance does) keeps the external synth.
    session.restart_engine().unwrap();
    std::thread::sleep(Duration::from_millis(1000));
    let second = ons(&received);
    assert!(second > first + 5, "{first} then {second} notes");
    // Back to the internal synth: nothing more goes out, the sound is back.
    session.set_midi_out(None).unwrap();
    assert_eq!(session.volume(), 1.0);
    std::thread::sleep(Duration::from_millis(100));
    let stopped = ons(&received);
    std::thread::sleep(Duration::from_millis(800));
    assert_eq!(
        ons(&received),
        stopped,
        "notes after the MIDI out was turned off"
    );
    session.set_playing(false);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The studio started before its JACK server: once the server is up, the session moves onto
/// its sound device and the MIDI panel finds the server's ports (a sender started with it).
/// The studio half runs in a child process of this test binary (the server's name is in its
/// environment), this half starts the server under it.
#[test]
fn the_studio_finds_a_sound_server_started_after_it() {
    let server = "pirouette-test-studio-late";
    let child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "studio_half_of_a_late_server",
            "--include-ignored",
            "--nocapture",
        ])
        .env("JACK_DEFAULT_SERVER", server)
        .env("PIROUETTE_LATE_SERVER", server)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let jackd = private_jackd(server);
    let mut sender = midiseq_on(Some(server), "latesender");
    let out = child.wait_with_output().unwrap();
    let _ = sender.kill();
    let _ = sender.wait();
    drop(jackd);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("1 passed"),
        "the studio half did not run:\n{text}"
    );
}

/// The studio half of [`the_studio_finds_a_sound_server_started_after_it`] (ignored: it runs
/// only as that test's child, on the server it names).
#[test]
#[ignore = "run by the_studio_finds_a_sound_server_started_after_it"]
fn studio_half_of_a_late_server() {
    use pirouette::studio::AudioMode;
    use pirouette::studio::panels::MidiPanel;
    use pirouette::studio::session::AudioState;
    let Ok(server) = std::env::var("PIROUETTE_LATE_SERVER") else {
        return;
    };
    assert!(!server_up(Some(&server)), "{server} is up already");
    let (dir, mut session) = studio_session("pirouette-studio-late", AudioMode::Device);
    let mut midi = MidiPanel::new(&session, true, Some("latesender"));
    assert!(matches!(session.audio_state(), AudioState::Wall(_)));
    assert!(midi.unavailable.is_some());
    session.set_playing(true);
    let deadline = std::time::Instant::now() + Duration::from_secs(20);
    let mut found = None;
    while std::time::Instant::now() < deadline && (found.is_none() || midi.connected_count() == 0) {
        if let Some(what) = session.check_audio() {
            found = Some(what);
        }
        midi.poll(&mut session);
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = std::fs::remove_dir_all(&dir);
    let found = found.expect("the session never found the sound device");
    assert!(found.starts_with("audio device found"), "{found}");
    assert!(matches!(session.audio_state(), AudioState::Device(_)));
    assert!(midi.unavailable.is_none());
    assert_eq!(midi.connected_count(), 1, "the sender's port");
    assert!(session.is_playing(), "the song plays on");
}
