//! Bad input, as a user would feed it to the `pirouette` binary: broken MIDI files of every kind,
//! broken TOML (posture pools, mapping rules, dance timelines, key maps, model files), garbage
//! glTF and SoundFonts, missing files, folders and argument mistakes. Each case must end with one
//! line `error: …` that names the file (and the line and column for text files) and the fact that
//! is wrong, and exit status 1 (2 for argument errors) — never a panic, an abort or a hang.
//!
//! Touch this when a reader gains a check (add the case that triggers it) or a message changes.
//! The fixtures are made here from bytes, in a temporary folder per test.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use tempfile::TempDir;

/// How long one run may take before it counts as a hang.
const HANG_LIMIT: Duration = Duration::from_secs(60);

/// Exit status and standard error of one run of the binary.
struct Run {
    code: i32,
    stderr: String,
}

/// Runs the binary with `args` (user folder inside `dir`, no sound), killing it after
/// [`HANG_LIMIT`].
fn pirouette(dir: &Path, args: &[&str]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(args)
        .current_dir(dir)
        .env("PIROUETTE_USER_DIR", dir.join("user"))
        .env("PIROUETTE_SOUNDFONT", dir.join("no-such.sf2"))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("waits") {
            break status;
        }
        if start.elapsed() > HANG_LIMIT {
            let _ = child.kill();
            panic!("{args:?} hung for over {HANG_LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    let code = status
        .code()
        .unwrap_or_else(|| panic!("{args:?} died by a signal: {stderr}"));
    assert_ne!(code, 101, "{args:?} panicked: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    Run { code, stderr }
}

/// Runs `args` and checks: exit status 1, standard error one line `error: …` holding every one
/// of `facts`. Returns that line.
fn fails(dir: &Path, args: &[&str], facts: &[&str]) -> String {
    let run = pirouette(dir, args);
    assert_eq!(run.code, 1, "{args:?}: exit status; stderr: {}", run.stderr);
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "{args:?}: one line expected: {}",
        run.stderr
    );
    let line = lines[0];
    assert!(line.starts_with("error: "), "{args:?}: {line}");
    for fact in facts {
        assert!(line.contains(fact), "{args:?}: {line:?} lacks {fact:?}");
    }
    line.to_owned()
}

/// A temporary folder with `files` written into it (name → bytes).
fn fixtures(files: &[(&str, &[u8])]) -> TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in files {
        let path = dir.path().join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
    dir
}

fn song(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("songs")
        .join(name)
        .display()
        .to_string()
}

/// A MIDI file: header (format 0, one track per body, `division`) and the track bodies, each with
/// its true length unless `lengths` overrides it.
fn midi(division: u16, tracks: &[&[u8]], lengths: &[Option<u32>]) -> Vec<u8> {
    let mut out = b"MThd".to_vec();
    out.extend(6u32.to_be_bytes());
    out.extend(0u16.to_be_bytes());
    out.extend((tracks.len() as u16).to_be_bytes());
    out.extend(division.to_be_bytes());
    for (i, body) in tracks.iter().enumerate() {
        out.extend(b"MTrk");
        let len = lengths.get(i).copied().flatten();
        out.extend(len.unwrap_or(body.len() as u32).to_be_bytes());
        out.extend(*body);
    }
    out
}

/// One note C4 for a beat, then the end of the track.
const ONE_NOTE: &[u8] = b"\x00\x90\x3c\x40\x60\x80\x3c\x40\x00\xff\x2f\x00";

/// MIDI files that cannot be read at all: each an error naming the file and what is wrong.
#[test]
fn unreadable_midi_files_are_one_line_errors() {
    let truncated_header = &midi(96, &[], &[])[..9];
    let huge_deltas: &[u8] = b"\x00\x90\x3c\x40\x8f\xff\xff\x7f\x80\x3c\x40\x8f\xff\xff\x7f\
        \x90\x3c\x40\x8f\xff\xff\x7f\x80\x3c\x40\x00\xff\x2f\x00";
    let dir = fixtures(&[
        ("empty.mid", b""),
        ("random.mid", &xorshift_bytes(7, 500)),
        ("text.mid", b"hello, this is not music\n"),
        ("truncated_header.mid", truncated_header),
        ("zero_division.mid", &midi(0, &[ONE_NOTE], &[])),
        ("huge_delta.mid", &midi(96, &[huge_deltas], &[])),
        ("folder.mid/x", b""),
    ]);
    let d = dir.path();
    let cases: &[(&str, &[&str])] = &[
        ("empty.mid", &["empty.mid", "not a MIDI file", "empty"]),
        ("random.mid", &["random.mid", "not a MIDI file", "MThd"]),
        ("text.mid", &["text.mid", "not a MIDI file"]),
        (
            "truncated_header.mid",
            &["truncated_header.mid", "truncated", "header"],
        ),
        (
            "zero_division.mid",
            &["zero_division.mid", "0 ticks per beat"],
        ),
        (
            "huge_delta.mid",
            &["huge_delta.mid", "implausible timing", "corrupt"],
        ),
        (
            "missing.mid",
            &["missing.mid", "cannot read", "No such file"],
        ),
        ("folder.mid", &["folder.mid", "cannot read", "directory"]),
    ];
    for (file, facts) in cases {
        fails(d, &["analyze", file], facts);
    }
    // Every command that reads a song says the same.
    fails(
        d,
        &["choreograph", "random.mid"],
        &["random.mid", "not a MIDI file"],
    );
    fails(
        d,
        &["export", "empty.mid", "-o", "out.bvh"],
        &["empty.mid", "empty"],
    );
    fails(
        d,
        &["render", "text.mid", "-o", "out.gif"],
        &["text.mid", "not a MIDI file"],
    );
    fails(
        d,
        &["live", "--song", "zero_division.mid", "--no-audio"],
        &["zero_division.mid"],
    );
    assert!(
        !d.join("out.bvh").exists(),
        "a failed export writes nothing"
    );
}

/// Damaged but readable MIDI files are read leniently: exit 0, and `analyze` reports what it
/// skipped or repaired, so the user learns why a song sounds short.
#[test]
fn damaged_midi_files_read_leniently_with_a_warning() {
    let zero_tempo = [b"\x00\xff\x51\x03\x00\x00\x00".as_slice(), ONE_NOTE].concat();
    // Running status with no status byte before it: `3c 40` with nothing to run on.
    let no_status: &[u8] = b"\x00\x3c\x40\x60\x3c\x00\x00\xff\x2f\x00";
    let dir = fixtures(&[
        (
            "truncated_track.mid",
            &midi(96, &[&ONE_NOTE[..7]], &[Some(12)]),
        ),
        ("lying_length.mid", &midi(96, &[ONE_NOTE], &[Some(100_000)])),
        ("zero_tempo.mid", &midi(96, &[&zero_tempo], &[])),
        ("no_status.mid", &midi(96, &[no_status], &[])),
        // SMPTE division: 25 frames/s (0xE7 = -25), 40 ticks per frame.
        ("smpte.mid", &midi(0xE728, &[ONE_NOTE], &[])),
        ("no_notes.mid", &midi(96, &[b"\x00\xff\x2f\x00"], &[])),
        ("no_tracks.mid", &midi(96, &[], &[])),
    ]);
    let d = dir.path();
    let warned: &[(&str, &str)] = &[
        ("truncated_track.mid", "cut short"),
        ("lying_length.mid", "declares 100000 bytes"),
        ("zero_tempo.mid", "tempo of 0"),
        ("no_status.mid", "unreadable data"),
    ];
    for (file, warning) in warned {
        let out = Command::new(env!("CARGO_BIN_EXE_pirouette"))
            .args(["analyze", file])
            .current_dir(d)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("read leniently"), "{file}: {stdout}");
        assert!(
            stdout.contains(warning),
            "{file}: no {warning:?} in {stdout}"
        );
    }
    for file in [
        "smpte.mid",
        "no_notes.mid",
        "no_tracks.mid",
        "zero_tempo.mid",
    ] {
        let run = pirouette(d, &["analyze", "--json", file]);
        assert_eq!(run.code, 0, "{file}: {}", run.stderr);
        // A song without notes still dances (standing still) and exports.
        let run = pirouette(d, &["export", file, "-o", "out.bvh"]);
        assert_eq!(run.code, 0, "{file}: {}", run.stderr);
    }
}

/// Deterministic pseudo-random bytes, without end (xorshift).
fn noise(seed: u64) -> impl FnMut() -> usize {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 24) as u8 as usize
    }
}

/// `len` deterministic pseudo-random bytes.
fn xorshift_bytes(seed: u64, len: usize) -> Vec<u8> {
    let mut next = noise(seed);
    (0..len).map(|_| next() as u8).collect()
}

/// Real songs with bits flipped: `analyze` and `choreograph` end with 0 or a one-line error,
/// never a panic or a hang.
#[test]
fn bit_flipped_songs_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let originals: Vec<Vec<u8>> = ["groove_44.mid", "waltz_34.mid", "tempo_ramp.mid"]
        .iter()
        .map(|s| std::fs::read(song(s)).unwrap())
        .collect();
    let mut next = noise(42);
    let (mut ok, mut errors) = (0, 0);
    for i in 0..200 {
        let mut bytes = originals[i % originals.len()].clone();
        for _ in 0..1 + next() % 8 {
            // Flips land mostly near the start, where the header and the chunk lengths are.
            let limit = if next().is_multiple_of(2) {
                64
            } else {
                bytes.len()
            };
            let at = (next() << 8 | next()) % limit.min(bytes.len());
            bytes[at] ^= 1 << (next() % 8);
        }
        let name = format!("flipped{i}.mid");
        std::fs::write(d.join(&name), &bytes).unwrap();
        let command = if i % 4 == 0 { "choreograph" } else { "analyze" };
        let run = pirouette(d, &[command, &name]);
        match run.code {
            0 => ok += 1,
            1 => {
                assert_eq!(run.stderr.lines().count(), 1, "{name}: {}", run.stderr);
                assert!(run.stderr.contains(&name), "{name}: {}", run.stderr);
                errors += 1;
            }
            code => panic!("{name}: exit status {code}: {}", run.stderr),
        }
    }
    assert_eq!(ok + errors, 200);
    assert!(ok > 0, "some flips leave a readable song");
}

/// Many more flipped songs, read and analysed in-process (the same code as the binary, faster):
/// no panic on any of them.
#[test]
fn bit_flipped_songs_never_panic_in_process() {
    use pirouette::midi;
    let originals: Vec<Vec<u8>> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("songs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "mid"))
            .map(|p| std::fs::read(p).unwrap())
            .collect();
    let mut next = noise(7);
    for i in 0..3000 {
        let mut bytes = originals[i % originals.len()].clone();
        for _ in 0..1 + next() % 16 {
            let at = (next() << 16 | next() << 8 | next()) % bytes.len();
            bytes[at] ^= 1 << (next() % 8);
        }
        if next().is_multiple_of(8) {
            bytes.truncate(next() << 8 | next());
        }
        if let Ok(score) = midi::parse_score(&bytes, Path::new("flipped.mid")) {
            let _ = score.bars();
            let _ = score.beat_energy();
            let _ = score.repeated_bars();
            let _ = score.analysis_json();
        }
    }
}

/// A posture pool line: `model = "human"` and one posture moving `joint` by `rotation`.
fn pool(joint: &str, rotation: &str) -> String {
    format!(
        "model = \"human\"\n\n[[postures]]\nname = \"mine\"\n\n[postures.joints]\n{joint} = {rotation}\n"
    )
}

/// Broken user posture pools: the file, line and column, and the fact (with a suggestion for a
/// misspelt joint).
#[test]
fn broken_posture_pools_name_file_line_and_fact() {
    for (case, text, facts) in [
        (
            "syntax",
            "model = \"human\"\n[[postures]\nname = \"x\"\n".to_owned(),
            &["human.toml:2:", "expected `]`"][..],
        ),
        (
            "joint",
            pool("left_elbw", "[0.1, 0.0, 0.0]"),
            &[
                "human.toml:7:1",
                "unknown joint `left_elbw`",
                "did you mean `left_elbow`?",
            ][..],
        ),
        (
            "nan",
            pool("left_elbow", "[nan, 0.0, 0.0]"),
            &["human.toml:7:", "left_elbow", "not finite"][..],
        ),
        (
            "inf",
            pool("left_elbow", "[0.0, -inf, 0.0]"),
            &["human.toml:7:", "left_elbow", "not finite"][..],
        ),
        (
            "short",
            pool("left_elbow", "[0.1, 0.0]"),
            &["human.toml:7:14", "expected an array of length 3"][..],
        ),
    ] {
        let dir = fixtures(&[("pools/human.toml", text.as_bytes())]);
        let d = dir.path();
        eprintln!("pool case {case}");
        fails(d, &["postures", "human", "--user-dir", "pools"], facts);
        fails(d, &["pose", "human", "--user-dir", "pools"], facts);
    }
}

/// Unknown names on the command line get the nearest name as a suggestion; a joint or posture
/// the model lacks, or a bad extent or target, is a usage error (exit 2), a model that is neither
/// built in nor a file an error (exit 1).
#[test]
fn unknown_names_on_the_command_line_get_suggestions() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    misused(
        d,
        &["pose", "human", "--posture", "bwo"],
        &["`bwo`", "did you mean `bow`?"],
    );
    misused(
        d,
        &["pose", "human", "--drag", "left_hnd=0,1,0"],
        &["`left_hnd`", "did you mean `left_hand`?"],
    );
    misused(
        d,
        &[
            "pose",
            "human",
            "--fix",
            "lefthand",
            "--drag",
            "left_hand=0,1,0",
        ],
        &["`lefthand`", "did you mean `left_hand`?"],
    );
    fails(d, &["skeleton", "humna"], &["humna", "human"]);
    misused(
        d,
        &["pose", "human", "--posture", "bow:nan"],
        &["bow:nan", "extent"],
    );
    misused(
        d,
        &["pose", "human", "--posture", "bow:3"],
        &["bow:3", "between 0 and 2"],
    );
    misused(
        d,
        &["pose", "human", "--drag", "left_hand=nan,1,0"],
        &["finite"],
    );
}

/// Broken mapping rules: file, line, column and fact.
#[test]
fn broken_mappings_name_file_line_and_fact() {
    let rule = |body: &str| format!("model = \"human\"\n\n[[rules]]\nname = \"x\"\n{body}");
    let dir = fixtures(&[
        ("syntax.map.toml", b"model = \"human\"\n[[rules]\n"),
        (
            "posture.map.toml",
            rule("on = \"beat\"\npostures = [\"bwo\"]\n").as_bytes(),
        ),
        (
            "nan.map.toml",
            rule("on = \"beat\"\npostures = [\"bow\"]\nextent = nan\n").as_bytes(),
        ),
        (
            "event.map.toml",
            rule("on = \"beet\"\npostures = [\"bow\"]\n").as_bytes(),
        ),
        (
            "field.map.toml",
            rule("on = \"beat\"\npostures = [\"bow\"]\nextnt = 1.0\n").as_bytes(),
        ),
    ]);
    let d = dir.path();
    let s = song("groove_44.mid");
    let cases: &[(&str, &[&str])] = &[
        ("syntax.map.toml", &["syntax.map.toml:2:", "expected `]`"]),
        (
            "posture.map.toml",
            &["posture.map.toml:6:", "`bwo`", "did you mean `bow`?"],
        ),
        ("nan.map.toml", &["nan.map.toml:7:", "extent"]),
        (
            "event.map.toml",
            &["event.map.toml:5:", "`beet`", "did you mean `beat`?"],
        ),
        ("field.map.toml", &["field.map.toml:7:", "extnt"]),
    ];
    for (file, facts) in cases {
        fails(d, &["choreograph", &s, "--mapping", file], facts);
        fails(
            d,
            &["export", &s, "--mapping", file, "-o", "out.bvh"],
            facts,
        );
    }
}

/// Broken dance timelines (`*.dance.toml`): file, line, column and fact — an unknown posture
/// too, although it can only be checked once the model is known.
#[test]
fn broken_dance_files_name_file_line_and_fact() {
    let keyframe = |time: &str, posture: &str, style: &str| {
        format!(
            "model = \"human\"\n\n[[keyframes]]\ntime_s = {time}\nsend_s = 0.0\n\
             postures = [\"{posture}\"]\nstyle = \"{style}\"\n"
        )
    };
    let dir = fixtures(&[
        ("syntax.dance.toml", b"model = \"human\"\n[[keyframes]\n"),
        (
            "posture.dance.toml",
            keyframe("0.5", "bwo:1", "soft").as_bytes(),
        ),
        (
            "nan.dance.toml",
            keyframe("nan", "bow:1", "soft").as_bytes(),
        ),
        (
            "inf.dance.toml",
            keyframe("0.5", "bow:inf", "soft").as_bytes(),
        ),
        (
            "style.dance.toml",
            keyframe("0.5", "bow", "sfot").as_bytes(),
        ),
        (
            "send.dance.toml",
            keyframe("-1.0", "bow", "soft").as_bytes(),
        ),
    ]);
    let d = dir.path();
    let s = song("groove_44.mid");
    let cases: &[(&str, &[&str])] = &[
        (
            "syntax.dance.toml",
            &["syntax.dance.toml:2:", "expected `]`"],
        ),
        (
            "posture.dance.toml",
            &["posture.dance.toml:6:", "`bwo`", "did you mean `bow`?"],
        ),
        ("nan.dance.toml", &["nan.dance.toml:3:", "NaN"]),
        (
            "inf.dance.toml",
            &["inf.dance.toml:6:", "bow:inf", "extent"],
        ),
        (
            "style.dance.toml",
            &["style.dance.toml:3:", "`sfot`", "did you mean `soft`?"],
        ),
        ("send.dance.toml", &["send.dance.toml:3:", "-1"]),
    ];
    for (file, facts) in cases {
        fails(d, &["export", &s, "--dance", file, "-o", "out.bvh"], facts);
    }
    fails(
        d,
        &[
            "export",
            &s,
            "--dance",
            "missing.dance.toml",
            "-o",
            "out.bvh",
        ],
        &["missing.dance.toml", "No such file"],
    );
}

/// Broken key maps (for `live`): file, line, column and fact.
#[test]
fn broken_key_maps_name_file_line_and_fact() {
    let dir = fixtures(&[
        ("syntax.toml", b"[[keys]\n"),
        (
            "posture.toml",
            b"[[keys]]\nkey = \"C4\"\nposture = \"bwo\"\n",
        ),
        ("key.toml", b"[[keys]]\nkey = \"H9\"\nposture = \"bow\"\n"),
        (
            "extent.toml",
            b"[[keys]]\nkey = 60\nposture = \"bow\"\nextent = nan\n",
        ),
    ]);
    let d = dir.path();
    let cases: &[(&str, &[&str])] = &[
        ("syntax.toml", &["syntax.toml:1:", "expected `]`"]),
        (
            "posture.toml",
            &["posture.toml:3:", "`bwo`", "did you mean"],
        ),
        ("key.toml", &["key.toml:2:", "H9", "key name"]),
        ("extent.toml", &["extent.toml:4:", "extent"]),
    ];
    for (file, facts) in cases {
        fails(
            d,
            &["live", "--keymap", file, "--no-audio", "--seconds", "0.1"],
            facts,
        );
    }
}

/// Model files whose skeleton is not a tree, or whose numbers are not numbers.
#[test]
fn broken_model_files_name_file_line_and_fact() {
    let joints = |a_parent: &str, b_offset: &str| {
        format!(
            "name = \"loop\"\ndescription = \"x\"\n\n[[joints]]\nname = \"root\"\noffset = [0.0, 0.0, 0.0]\n\n\
             [[joints]]\nname = \"a\"\nparent = \"{a_parent}\"\noffset = [0.0, 0.1, 0.0]\n\n\
             [[joints]]\nname = \"b\"\nparent = \"a\"\noffset = {b_offset}\n\n\
             [[joints]]\nname = \"c\"\nparent = \"b\"\noffset = [0.0, 0.1, 0.0]\n"
        )
    };
    let dir = fixtures(&[
        ("cycle.toml", joints("c", "[0.0, 0.1, 0.0]").as_bytes()),
        ("parent.toml", joints("rooot", "[0.0, 0.1, 0.0]").as_bytes()),
        ("nan.toml", joints("root", "[0.0, nan, 0.0]").as_bytes()),
        ("syntax.toml", b"name = \"x\"\n[[joints]\n"),
    ]);
    let d = dir.path();
    let cases: &[(&str, &[&str])] = &[
        ("cycle.toml", &["cycle.toml:8:", "own ancestor", "cycle"]),
        (
            "parent.toml",
            &["parent.toml:10:", "`rooot`", "did you mean `root`?"],
        ),
        ("nan.toml", &["nan.toml:16:", "`b`", "non-finite"]),
        ("syntax.toml", &["syntax.toml:2:"]),
    ];
    for (file, facts) in cases {
        fails(d, &["skeleton", file], facts);
        fails(d, &["postures", file], facts);
    }
}

/// Garbage glTF characters and SoundFonts: the file and what it is not.
#[test]
fn garbage_gltf_and_soundfonts_are_one_line_errors() {
    let dir = fixtures(&[
        ("garbage.glb", &xorshift_bytes(3, 300)),
        ("truncated.glb", b"glTF\x02\x00\x00\x00\xff\xff\x00\x00"),
        ("garbage.sf2", &xorshift_bytes(5, 300)),
        ("empty.sf2", b""),
    ]);
    let d = dir.path();
    let s = song("groove_44.mid");
    fails(
        d,
        &["skeleton", "garbage.glb"],
        &["garbage.glb", "not glTF"],
    );
    fails(
        d,
        &["export", &s, "--model", "garbage.glb", "-o", "out.bvh"],
        &["garbage.glb", "not glTF"],
    );
    fails(
        d,
        &["skeleton", "truncated.glb"],
        &["truncated.glb", "binary glTF"],
    );
    fails(
        d,
        &["export", &s, "--soundfont", "garbage.sf2", "-o", "out.wav"],
        &["garbage.sf2", "SoundFont"],
    );
    fails(
        d,
        &["export", &s, "--soundfont", "empty.sf2", "-o", "out.wav"],
        &["empty.sf2", "SoundFont"],
    );
    fails(
        d,
        &["live", "--soundfont", "garbage.sf2", "--seconds", "0.1"],
        &["garbage.sf2", "SoundFont"],
    );
    fails(
        d,
        &["export", &s, "--soundfont", "missing.sf2", "-o", "out.wav"],
        &["missing.sf2"],
    );
    assert!(!d.join("out.wav").exists());
}

/// Runs `args` and checks: exit status 2 (a usage error), standard error one line `error: …`
/// holding every one of `facts`.
fn misused(dir: &Path, args: &[&str], facts: &[&str]) {
    let run = pirouette(dir, args);
    assert_eq!(run.code, 2, "{args:?}: exit status; stderr: {}", run.stderr);
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "{args:?}: one line expected: {}",
        run.stderr
    );
    assert!(lines[0].starts_with("error: "), "{args:?}: {}", lines[0]);
    for fact in facts {
        assert!(
            lines[0].contains(fact),
            "{args:?}: {:?} lacks {fact:?}",
            lines[0]
        );
    }
}

/// Argument mistakes exit with status 2: clap's usage errors, and the values clap accepts but
/// the command refuses, which say so in one line naming the option.
#[test]
fn argument_errors_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = song("groove_44.mid");
    for args in [
        &["bogus"][..],
        &["analyze"][..],
        &["analyze", "a.mid", "b.mid"][..],
        &["export", &s][..],
        &["export", &s, "-o", "x.bvh", "--fps", "abc"][..],
        &["export", &s, "-o", "x.bvh", "--interp", "cubic"][..],
        &["pose", "human", "--hops", "0"][..],
        &["render", &s, "-o", "x.mp4", "--camera", "top"][..],
        &["render", &s, "-o", "x.mp4", "--crf", "60"][..],
        &["render", &s, "-o", "x.mp4", "--preset", "ludicrous"][..],
    ] {
        let run = pirouette(d, args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.starts_with("error: "),
            "{args:?}: {}",
            run.stderr
        );
    }
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["export", &s, "-o", "x.bvh", "--fps", "0"],
            &["--fps 0", "above 0"],
        ),
        (&["export", &s, "-o", "x.bvh", "--wind", "nan"], &["--wind"]),
        (&["export", &s, "-o", "x.bvh", "--rate=-5"], &["--rate -5"]),
        (&["export", &s, "-o", "x.xyz"], &["x.xyz", "format"]),
        (
            &["export", &s, "-o", "x.bvh", "--start", "soon"],
            &["--start soon"],
        ),
        (
            &["export", &s, "-o", "x.bvh", "--start=-2"],
            &["--start -2", "at least 0"],
        ),
        (
            &["export", &s, "-o", "x.bvh", "--start", "900b"],
            &["--start 900b", "bars"],
        ),
        (
            &["export", &s, "-o", "x.bvh", "--duration", "0"],
            &["--duration 0"],
        ),
        (
            &["export", &s, "-o", "x.wav", "--start", "99999"],
            &["--start 99999", "long"],
        ),
        (
            &["render", &s, "-o", "x.mp4", "--size", "0x0"],
            &["--size 0x0"],
        ),
        (
            &["render", &s, "-o", "x.mp4", "--size", "321x180"],
            &["--size 321x180", "even"],
        ),
        (
            &["render", &s, "-o", "x.mp4", "--fps", "1000"],
            &["--fps 1000"],
        ),
        (&["render", &s, "-o", "x.mkv"], &["x.mkv", "video format"]),
        (
            &["pose", "human", "--posture", "bow:-1"],
            &["--posture bow:-1", "between 0 and 2"],
        ),
        (
            &["pose", "human", "--posture", "bwo"],
            &["`bwo`", "did you mean `bow`"],
        ),
        (
            &["pose", "human", "--drag", "hand"],
            &["--drag hand", "JOINT=X,Y,Z"],
        ),
        (
            &["pose", "human", "--drag", "left_hand=1,2,inf"],
            &["finite"],
        ),
        (&["live", "--headless", "--seconds=-1"], &["--seconds -1"]),
        (&["score", "x.txt", &s], &["x.txt", "dance format"]),
    ];
    for (args, facts) in cases {
        misused(d, args, facts);
    }
}

/// Saving into a place that cannot be written is an error naming the place, and the old file is
/// kept.
#[test]
fn unwritable_outputs_are_one_line_errors() {
    let dir = fixtures(&[("blocker", b"a file, not a folder")]);
    let d = dir.path();
    let s = song("groove_44.mid");
    fails(d, &["export", &s, "-o", "blocker/out.bvh"], &["blocker"]);
    fails(
        d,
        &["choreograph", &s, "-o", "blocker/dance.toml"],
        &["blocker"],
    );
    fails(
        d,
        &[
            "pose",
            "human",
            "--posture",
            "bow",
            "--save",
            "mine",
            "--user-dir",
            "blocker/p",
        ],
        &["blocker"],
    );
    assert_eq!(
        std::fs::read(d.join("blocker")).unwrap(),
        b"a file, not a folder"
    );
}
