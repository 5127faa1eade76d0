//! Keyboards pulled out and plugged back in quickly (the `jack` build, on the JACK server CI
//! starts), under `pirouette live --headless`: a `jack_midiseq` sender killed and a sender of the
//! test's own opened under its name at once, then that sender's port unregistered and registered
//! again within 100 ms (as a bridge such as a2jmidid does when a USB keyboard is replugged) — both
//! inside one of `live`'s 250 ms port scans. Each time `live` connects again and the notes played
//! afterwards trigger their postures; matched by name only, the dead connection was kept and every
//! later note lost. Touch this when hot-plug changes.
#![cfg(feature = "jack")]

use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, Sender};
use std::time::{Duration, Instant};

/// The sender's JACK client, and its port's full name.
const SENDER: &str = "pirreplug";
const SENDER_PORT: &str = "pirreplug:out";

/// Seconds between a replug and the first note played after it: past a whole port scan, so
/// that the notes asserted do not depend on how soon JACK's notification comes.
const FIRST_NOTE_AFTER_S: f64 = 0.3;

/// Note-ons played after each replug, 50 ms apart.
const NOTES: usize = 8;

/// The keyboard of this test: its port plays, at the next JACK cycle, what comes on `notes`.
struct Keys {
    port: jack::Port<jack::MidiOut>,
    notes: Receiver<[u8; 3]>,
}

impl jack::ProcessHandler for Keys {
    fn process(&mut self, _: &jack::Client, ps: &jack::ProcessScope) -> jack::Control {
        let mut out = self.port.writer(ps);
        while let Ok(bytes) = self.notes.try_recv() {
            let _ = out.write(&jack::RawMidi {
                time: 0,
                bytes: &bytes,
            });
        }
        jack::Control::Continue
    }
}

/// Plays [`NOTES`] note-ons (each let go 25 ms later), alternating `keys`, from `start`.
fn play(notes: &Sender<[u8; 3]>, start: Instant, keys: [u8; 2]) {
    for i in 0..NOTES {
        let key = keys[i % 2];
        let due = start + Duration::from_millis(50 * i as u64);
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
        notes.send([0x90, key, 100]).unwrap();
        std::thread::sleep(Duration::from_millis(25));
        notes.send([0x80, key, 0]).unwrap();
    }
}

/// Whether the default JACK server answers `jack_lsp`.
fn jack_running() -> bool {
    Command::new("jack_lsp")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// The lines of `child`'s stderr as they come.
fn stderr_lines(child: &mut Child) -> Receiver<String> {
    let stderr = child.stderr.take().expect("stderr piped");
    let (tx, rx) = std::sync::mpsc::channel();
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
    rx
}

/// Waits (at most `timeout`) for a line of `lines` containing `text`, keeping every line read
/// in `seen`; when it came.
fn wait_for(
    lines: &Receiver<String>,
    seen: &mut Vec<String>,
    text: &str,
    timeout: Duration,
) -> Option<Instant> {
    let deadline = Instant::now() + timeout;
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        let line = lines.recv_timeout(left).ok()?;
        let found = line.contains(text);
        seen.push(line);
        if found {
            return Some(Instant::now());
        }
    }
    None
}

/// Polls (every 0.5 ms, at most `timeout`) until `done` holds; when it first did.
fn poll_until(timeout: Duration, mut done: impl FnMut() -> bool) -> Option<Instant> {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if done() {
            return Some(Instant::now());
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    None
}

/// A sender killed and replaced at once under its name, then that sender's port replaced
/// within 100 ms: `live` connects again each time, says so ("MIDI input gone", then "connected"
/// again), and the notes played after each replug trigger their postures.
#[test]
fn a_sender_replugged_within_100_ms_is_connected_again() {
    assert!(
        jack_running(),
        "no JACK server: start `jackd --no-realtime -d dummy -r 48000 -p 256 &` first (CI does)"
    );
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("live.jsonl");
    let run_s = 6.0;
    let spawned = Instant::now();
    let mut live = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args([
            "live",
            "--headless",
            "--no-audio",
            "--seconds",
            &format!("{run_s}"),
        ])
        .args(["--port", SENDER, "--log"])
        .arg(&log)
        .env("PIROUETTE_USER_DIR", dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = stderr_lines(&mut live);
    let mut seen = Vec::new();
    // The first sender: C4 and D#4 in turn, 20 note-ons a second (see `live_jack.rs`).
    let mut first = Command::new("jack_midiseq")
        .args([SENDER, "4800", "0", "60", "1600", "2400", "63", "1600"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("jack_midiseq (package jackd2) runs");
    let connected = format!("MIDI input connected: {SENDER_PORT}");
    let found = wait_for(&lines, &mut seen, &connected, Duration::from_secs(4));
    assert!(
        found.is_some(),
        "the first sender was not connected: {seen:#?}"
    );
    std::thread::sleep(Duration::from_millis(500));

    // Pulled out: killed, as a keyboard yanked from its socket; its port and client gone
    // (a client of that name still there would make JACK rename the next one).
    let (watch, _) =
        jack::Client::new("pirreplug-watch", jack::ClientOptions::NO_START_SERVER).unwrap();
    first.kill().unwrap();
    first.wait().unwrap();
    let port_gone = poll_until(Duration::from_secs(2), || {
        watch.port_by_name(SENDER_PORT).is_none()
    })
    .expect("the killed sender's port is still there");
    poll_until(Duration::from_secs(2), || {
        watch.uuid_of_client_by_name(SENDER).is_none()
    })
    .expect("the killed sender's client is still there");
    // Plugged back in: the test's own keyboard under the same names.
    let exact = jack::ClientOptions::NO_START_SERVER | jack::ClientOptions::USE_EXACT_NAME;
    let (client, _) = jack::Client::new(SENDER, exact).expect("the sender's name is free");
    let (notes, rx) = std::sync::mpsc::channel();
    let port = client
        .register_port("out", jack::MidiOut::default())
        .unwrap();
    let kill_back = Instant::now();
    let kill_gap_ms = (kill_back - port_gone).as_secs_f64() * 1e3;
    let keys = client.activate_async((), Keys { port, notes: rx }).unwrap();
    play(
        &notes,
        kill_back + Duration::from_secs_f64(FIRST_NOTE_AFTER_S),
        [62, 65],
    );

    // Replugged on the bridge: the port unregistered and registered again under its name while
    // its client stays.
    let (client, (), Keys { port, notes: rx }) = keys.deactivate().unwrap();
    let unplugged = Instant::now();
    client.unregister_port(port).unwrap();
    let port = client
        .register_port("out", jack::MidiOut::default())
        .unwrap();
    let replugged = Instant::now();
    let gap_ms = (replugged - unplugged).as_secs_f64() * 1e3;
    assert!(gap_ms <= 100.0, "the port came back after {gap_ms:.1} ms");
    let keys = client.activate_async((), Keys { port, notes: rx }).unwrap();
    play(
        &notes,
        replugged + Duration::from_secs_f64(FIRST_NOTE_AFTER_S),
        [64, 67],
    );
    let played_s = (Instant::now() - spawned).as_secs_f64();
    assert!(
        played_s < run_s - 0.3,
        "the notes took until {played_s:.2} s of a {run_s} s run"
    );

    let status = live.wait().unwrap();
    drop(keys);
    seen.extend(lines.iter());
    let stderr = seen.join("\n");
    assert!(status.success(), "{stderr}");
    let count = |text: &str| seen.iter().filter(|l| l.contains(text)).count();
    assert_eq!(count(&connected), 3, "not connected three times: {stderr}");
    let gone = format!("MIDI input gone: {SENDER_PORT}");
    assert_eq!(count(&gone), 2, "not gone twice: {stderr}");

    let model = pirouette::model::builtin::load("human").unwrap();
    let names = model.pool.postures();
    let ons: Vec<(u8, Option<String>)> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v.get("event").is_none() && v["status"] == 0x90)
        .map(|v| {
            let key = v["data1"].as_u64().unwrap() as u8;
            (key, v["posture"].as_str().map(str::to_owned))
        })
        .collect();
    let on_keys = |keys: [u8; 2]| ons.iter().filter(|(k, _)| keys.contains(k)).count();
    let (before, after_kill, after_port) =
        (on_keys([60, 63]), on_keys([62, 65]), on_keys([64, 67]));
    assert!(
        before >= 5,
        "{before} notes from the first sender: {stderr}"
    );
    assert_eq!(
        after_kill, NOTES,
        "{after_kill} notes after the sender was replaced: {stderr}"
    );
    assert_eq!(
        after_port, NOTES,
        "{after_port} notes after its port was replaced: {stderr}"
    );
    // Each triggered its key's posture (default key map: from C4 up, the pool in order).
    for (key, posture) in &ons {
        let want = &names[usize::from(key - 60)].name;
        assert_eq!(posture.as_deref(), Some(want.as_str()), "key {key}");
    }
    eprintln!(
        "sender killed and back after {kill_gap_ms:.1} ms, its port replaced in {gap_ms:.2} ms; \
         {before} notes before, {after_kill} and {after_port} of {NOTES} after each"
    );
}
