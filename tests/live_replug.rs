//! A keyboard pulled out and plugged back in quickly (the `jack` build, on the JACK server CI
//! starts): a `jack_midiseq` sender is killed and a sender of the test's own takes its name within
//! 100 ms — far inside one of `live`'s 250 ms port scans — and `pirouette live --headless`
//! connects to it again and receives its notes. Matched by name only, the dead connection would
//! be kept and every note after the replug lost. Touch this when hot-plug changes.
#![cfg(feature = "jack")]

use std::process::{Child, Command, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use midir::os::unix::VirtualOutput;

/// The sender's JACK client, and its port's full name.
const SENDER: &str = "pirreplug";
const SENDER_PORT: &str = "pirreplug:out";

/// Seconds between the replug and the first note the new sender plays: past a whole port scan,
/// so that the notes asserted do not depend on how soon the notification comes.
const FIRST_NOTE_AFTER_S: f64 = 0.3;

/// Note-ons the new sender plays, 50 ms apart.
const NOTES: usize = 16;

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

/// A sender killed and replaced under the same port name within 100 ms is connected again by
/// `live`, which says so ("MIDI input gone", then "connected" a second time), and the notes
/// played after the replug trigger their postures.
#[test]
fn a_sender_replugged_within_100_ms_is_connected_again() {
    assert!(
        jack_running(),
        "no JACK server: start `jackd --no-realtime -d dummy -r 48000 -p 256 &` first (CI does)"
    );
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("live.jsonl");
    let mut live = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(["live", "--headless", "--no-audio", "--seconds", "5"])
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
    // Plugged back in: a port of the same name, from this test.
    let mut second = midir::MidiOutput::new(SENDER)
        .unwrap()
        .create_virtual("out")
        .unwrap();
    let port_back = poll_until(Duration::from_secs(1), || {
        watch.port_by_name(SENDER_PORT).is_some()
    })
    .expect("the new sender's port did not appear under the old name");
    let gap_ms = (port_back - port_gone).as_secs_f64() * 1e3;
    assert!(gap_ms <= 100.0, "the replug took {gap_ms:.1} ms");

    // How soon `live` says it connected again (as read here, through its stderr pipe).
    let reconnected_ms = wait_for(
        &lines,
        &mut seen,
        &connected,
        Duration::from_secs_f64(FIRST_NOTE_AFTER_S),
    )
    .map(|t| (t - port_back).as_secs_f64() * 1e3);

    // Notes from the new sender, on keys the first did not play (D4, F4).
    let first_note = port_back + Duration::from_secs_f64(FIRST_NOTE_AFTER_S);
    for i in 0..NOTES {
        let key = if i % 2 == 0 { 62 } else { 65 };
        let due = first_note + Duration::from_millis(50 * i as u64);
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
        second.send(&[0x90, key, 100]).unwrap();
        std::thread::sleep(Duration::from_millis(25));
        second.send(&[0x80, key, 0]).unwrap();
    }
    let status = live.wait().unwrap();
    seen.extend(lines.iter());
    let stderr = seen.join("\n");
    assert!(status.success(), "{stderr}");
    let connects = seen.iter().filter(|l| l.contains(&connected)).count();
    assert_eq!(connects, 2, "not connected twice: {stderr}");
    let gone = format!("MIDI input gone: {SENDER_PORT}");
    assert_eq!(
        seen.iter().filter(|l| l.contains(&gone)).count(),
        1,
        "{stderr}"
    );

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
    let before = ons.iter().filter(|(k, _)| [60, 63].contains(k)).count();
    let after: Vec<&(u8, Option<String>)> =
        ons.iter().filter(|(k, _)| [62, 65].contains(k)).collect();
    assert!(
        before >= 5,
        "{before} notes from the first sender: {stderr}"
    );
    assert_eq!(
        after.len(),
        NOTES,
        "{} of the {NOTES} notes after the replug received: {stderr}",
        after.len()
    );
    // Each triggered its key's posture (default key map: from C4 up, the pool in order).
    for (key, posture) in after {
        let want = &names[usize::from(key - 60)].name;
        assert_eq!(posture.as_deref(), Some(want.as_str()), "key {key}");
    }
    let reconnected = reconnected_ms.map_or("not within 0.3 s".into(), |ms| format!("{ms:.1} ms"));
    eprintln!(
        "replug gap {gap_ms:.1} ms, connected again after {reconnected}; {before} notes \
         before it, {NOTES} of {NOTES} after it"
    );
}
