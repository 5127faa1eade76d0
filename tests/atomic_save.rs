//! Kill during save: `pirouette pose … --save` rewrites the user's posture pool while it is
//! SIGKILLed at random moments, hundreds of times; after every kill the pool file must parse and
//! be byte for byte either the old version or the new one (`fsutil::write_atomic` at work).
//! Leftover temporary files (`.human.toml.tmp-PID`) are allowed and counted, never the target.
//!
//! Touch this if saving changes (another command saving user files can be added the same way).
//! Run with `--nocapture` to see the counts of kills and outcomes.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use pirouette::model::builtin;
use pirouette::model::user_pool;

/// Kills that must land on a running process.
const KILLS: usize = 250;

/// Postures in the pool besides the one saved, so that the file takes a while to
/// read, write and flush (about 400 kB) and the kills have a real window to land in.
const EXTRA_POSTURES: usize = 1500;

/// Runs `pose human --posture bow:EXTENT --save mine` against the pool folder `dir`.
fn save_command(dir: &Path, extent: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pirouette"));
    c.args(["pose", "human", "--posture"])
        .arg(format!("bow:{extent}"))
        .args(["--save", "mine", "--user-dir"])
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

/// A big user pool: `EXTRA_POSTURES` small postures, in the format the CLI reads.
fn big_pool() -> String {
    let mut text = String::from("model = \"human\"\n");
    for i in 0..EXTRA_POSTURES {
        let a = i as f32 * 1e-4;
        text.push_str(&format!(
            "\n[[postures]]\nname = \"p{i}\"\n\n[postures.joints]\nleft_elbow = [{a}, 0.0, 0.0]\n\
             right_knee = [0.0, {a}, 0.0]\nhead = [0.0, 0.0, {a}]\n"
        ));
    }
    text
}

/// Deterministic pseudo-random numbers (xorshift).
fn noise(seed: u64) -> impl FnMut() -> u64 {
    let mut state = seed | 1;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    }
}

/// Every kill leaves the old pool or the new one, whole.
#[test]
fn killed_saves_leave_the_old_or_the_new_pool() {
    // On disk (not tmpfs), so that fsync and rename take their real time.
    let root = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let dir = root.path().join("postures");
    let target = dir.join("human.toml");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&target, big_pool()).unwrap();

    // The two versions, as the CLI writes them: `mine` at extent 0.3 (old), then 0.9 (new).
    assert!(save_command(&dir, "0.3").status().unwrap().success());
    let old = std::fs::read(&target).unwrap();
    // How long a whole save takes: the median of the last five timed runs. The VM's speed
    // drifts over the test's minute, so a run is timed again every 25 attempts.
    let time_run = |durations: &mut Vec<std::time::Duration>| {
        std::fs::write(&target, &old).unwrap();
        let start = Instant::now();
        assert!(save_command(&dir, "0.9").status().unwrap().success());
        durations.push(start.elapsed());
        let mut recent = durations[durations.len().saturating_sub(5)..].to_vec();
        recent.sort();
        recent[recent.len() / 2]
    };
    let mut durations = Vec::new();
    let mut run = std::time::Duration::ZERO;
    for _ in 0..5 {
        run = time_run(&mut durations);
    }
    let new = std::fs::read(&target).unwrap();
    assert_ne!(old, new);

    let skeleton = builtin::load("human").unwrap().skeleton;
    let mut random = noise(0x5eed);
    // Outcomes of killed runs (old, new), runs that finished before the kill, temporary files.
    let (mut kills, mut finished, mut old_count, mut new_count, mut leftovers) = (0, 0, 0, 0, 0);
    while kills < KILLS {
        assert!(kills + finished < 4 * KILLS, "too few kills landed");
        if (kills + finished) % 25 == 24 {
            run = time_run(&mut durations);
        }
        std::fs::write(&target, &old).unwrap();
        // A third of the kills anywhere from the start to a little past the usual end of the
        // run, the rest near its end, where the save is.
        let unit = (random() % 1000) as f64 / 1000.0;
        let at = if random().is_multiple_of(3) {
            1.1 * unit
        } else {
            0.8 + 0.25 * unit
        };
        let delay = run.mul_f64(at);
        let mut child = save_command(&dir, "0.9").spawn().unwrap();
        std::thread::sleep(delay);
        let _ = child.kill();
        let status = child.wait().unwrap();
        let now = std::fs::read(&target).expect("the pool file is still there");
        user_pool::load(&target, &skeleton).expect("the pool file parses");
        if status.success() {
            assert_eq!(now, new, "a finished save leaves the new version");
            finished += 1;
            continue;
        }
        kills += 1;
        if now == old {
            old_count += 1;
        } else if now == new {
            new_count += 1;
        } else {
            panic!("after a kill at {delay:?} the pool is neither the old nor the new version");
        }
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path != target {
                leftovers += 1;
                std::fs::remove_file(path).unwrap();
            }
        }
    }
    eprintln!(
        "atomic save: {kills} kills in runs of about {run:?} (+{finished} runs that finished \
         first): old {old_count}, new {new_count}; {leftovers} temporary files left behind"
    );
    assert_eq!(old_count + new_count, kills);
    assert!(old_count > 0, "no kill landed before the save");
    assert!(new_count > 0, "no kill landed after the save");
}
