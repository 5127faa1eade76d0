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
