//! The command-line interface as a user types it: `models`, `skeleton`, `postures` and `pose`,
//! their `--json` shapes, saving to the user pool, one-line errors with the right exit status
//! (2 for every argument mistake), what `analyze` says of a compound meter's tempo, `score`'s
//! warning when dance and song differ in length and its foot measures, and `tour`, whose every
//! printed command must run.
//!
//! Touch this when a command's output changes shape or the tour lists another command.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn pirouette(args: &[&str], user_dir: &PathBuf) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(args)
        .env("PIROUETTE_USER_DIR", user_dir)
        .output()
        .expect("runs")
}

fn json(args: &[&str], user_dir: &PathBuf) -> Value {
    let out = pirouette(args, user_dir);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pirouette-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn position(pose: &Value, joint: &str) -> [f32; 3] {
    let j = pose["joints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"] == joint)
        .unwrap();
    let p = j["position"].as_array().unwrap();
    [0, 1, 2].map(|i| p[i].as_f64().unwrap() as f32)
}

/// The distance between two points, metres.
fn distance_m(a: [f32; 3], b: [f32; 3]) -> f32 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f32>().sqrt()
}

/// The posture `name` in a `postures --json` listing.
fn listed<'a>(pool: &'a Value, name: &str) -> &'a Value {
    pool.as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == name)
        .expect("saved posture listed")
}

/// `models --json` lists every built-in model with its joint count, human first with 39.
#[test]
fn models_json() {
    let dir = temp_dir("models");
    let v = json(&["models", "--json"], &dir);
    let rows = v.as_array().unwrap();
    assert_eq!(rows[0], serde_json::json!({"name": "human", "joints": 39}));
    for row in rows {
        assert_eq!(row.as_object().unwrap().len(), 2);
    }
}

/// `skeleton human --json` gives parents as indices (root null, parents before children), rest
/// positions in metres with the feet on the floor, and every joint's limits as the model file
/// sets them (radians; the knee a hinge), free joints with none.
#[test]
fn skeleton_json() {
    let dir = temp_dir("skeleton");
    let v = json(&["skeleton", "human", "--json"], &dir);
    assert_eq!(v["name"], "human");
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 39);
    assert!(joints[0]["parent"].is_null());
    for (i, j) in joints.iter().enumerate().skip(1) {
        assert!((j["parent"].as_u64().unwrap() as usize) < i);
        assert_eq!(j["rest_position"].as_array().unwrap().len(), 3);
    }
    let head = joints.iter().find(|j| j["name"] == "head_top").unwrap();
    assert!(head["rest_position"][1].as_f64().unwrap() > 1.6);

    let model = pirouette::model::builtin::load("human").unwrap();
    let s = &model.skeleton;
    for (id, j) in s.ids().zip(joints) {
        let joint = s.joint(id);
        assert_eq!(j["contact"], joint.contact, "{}", joint.name);
        match &joint.limit {
            None => assert!(j["limit"].is_null(), "{}: {}", joint.name, j["limit"]),
            Some(limit) => {
                let l = &j["limit"];
                let rad = |key: &str| l[key].as_f64().unwrap() as f32;
                assert_eq!(rad("swing_max_rad"), limit.swing_max_rad, "{}", joint.name);
                assert_eq!(rad("twist_min_rad"), limit.twist_min_rad, "{}", joint.name);
                assert_eq!(rad("twist_max_rad"), limit.twist_max_rad, "{}", joint.name);
                assert_eq!(
                    l["hinge"].is_null(),
                    limit.hinge.is_none(),
                    "{}",
                    joint.name
                );
            }
        }
    }
    assert!(
        joints.iter().filter(|j| !j["limit"].is_null()).count() >= 10,
        "the human's limits are listed"
    );
    let knee = joints.iter().find(|j| j["name"] == "left_knee").unwrap();
    let bend = knee["limit"]["hinge"]["bend_max_rad"].as_f64().unwrap();
    assert!(bend > 1.5, "a knee bends well past a right angle: {bend}");
    let text = pirouette(&["skeleton", "human"], &dir);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.lines()
            .any(|l| l.contains("left_knee") && l.contains("bends")),
        "{text}"
    );
}

/// `analyze` says a compound meter's tempo in its own beats with the file's quarter-note tempo
/// beside it (the 6/8 jig: 112 dotted quarters a minute, 168 quarters), and a 4/4 song's plainly.
#[test]
fn analyze_says_the_tempo_in_the_meters_beats() {
    let dir = temp_dir("analyze");
    let jig = pirouette(&["analyze", "songs/jig_68.mid"], &dir);
    let jig = String::from_utf8_lossy(&jig.stdout);
    assert!(
        jig.contains("tempo:         112.0 dotted-quarter beats a minute (168.0 quarter-note BPM)"),
        "{jig}"
    );
    let groove = pirouette(&["analyze", "songs/groove_44.mid"], &dir);
    let groove = String::from_utf8_lossy(&groove.stdout);
    let tempo = groove.lines().find(|l| l.contains("tempo:")).unwrap();
    assert!(
        tempo.ends_with(" BPM") && !tempo.contains("beats a minute"),
        "{tempo}"
    );
}

/// `score` warns, on standard error, when the dance is shorter or longer than the song, saying by
/// how much; a whole-song export draws no warning.
#[test]
fn score_warns_when_dance_and_song_differ_in_length() {
    let dir = temp_dir("score");
    let user = dir.join("user");
    let (whole, part) = (dir.join("whole.json"), dir.join("part.json"));
    for (out, range) in [(&whole, &[][..]), (&part, &["--duration", "30"][..])] {
        let mut args = vec!["export", "songs/groove_44.mid", "--fps", "20"];
        args.extend(range);
        args.extend(["-o", out.to_str().unwrap()]);
        assert!(pirouette(&args, &user).status.success());
    }
    let score = |dance: &PathBuf, song: &str| {
        let out = pirouette(&["score", dance.to_str().unwrap(), song], &user);
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    assert_eq!(score(&whole, "songs/groove_44.mid"), "");
    let song_s = pirouette::midi::load_score(std::path::Path::new("songs/groove_44.mid"))
        .unwrap()
        .end_time_s();
    let warning = score(&part, "songs/groove_44.mid");
    assert!(
        warning.starts_with("warning: the dance lasts 30.00 s")
            && warning.contains(&format!("the dance is {:.2} s shorter", song_s - 30.0)),
        "{warning}"
    );
    let longer = score(&whole, "songs/jig_68.mid");
    assert!(longer.contains("s longer"), "{longer}");
}

/// `score --json` gives the foot-skate ratio, PFC and foot travel that EDGE's code (adapted to
/// Y up) and numpy give on the motions in `tests/data/footwork`: the reference numbers in its
/// `reference.json` are what `tests/footwork/eval_pfc.py --fixtures` wrote.
#[test]
fn score_feet_match_the_python_reference() {
    let user = temp_dir("score-feet-ref");
    let dir = PathBuf::from("tests/data/footwork");
    let reference: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("reference.json")).unwrap())
            .unwrap();
    let files = reference["files"].as_object().unwrap();
    assert_eq!(files.len(), 3);
    for (name, expected) in files {
        let dance = dir.join(name);
        let got = json(
            &[
                "score",
                dance.to_str().unwrap(),
                "songs/groove_44.mid",
                "--json",
            ],
            &user,
        );
        for key in ["pfc", "foot_skate_ratio", "foot_travel_m_per_min"] {
            let (have, want) = (got[key].as_f64().unwrap(), expected[key].as_f64().unwrap());
            assert!(
                (have - want).abs() <= 1e-4 * want.abs() + 1e-6,
                "{name}: {key} {have}, the reference {want}"
            );
        }
    }
}

/// `score` measures the feet of a BVH and a JSON export of the same dance alike; a dog has no
/// PFC (no ankle and toe on each side) but skates and travels; a plant has no feet, and says so.
#[test]
fn score_measures_the_feet_of_exports() {
    let dir = temp_dir("score-feet");
    let user = dir.join("user");
    let export = |model: &str, ext: &str| {
        let out = dir.join(format!("{model}.{ext}"));
        let args = [
            "export",
            "songs/groove_44.mid",
            "--model",
            model,
            "--duration",
            "10",
            "--fps",
            "30",
            "-o",
            out.to_str().unwrap(),
        ];
        assert!(pirouette(&args, &user).status.success(), "{model}.{ext}");
        out
    };
    let score = |dance: &PathBuf| {
        json(
            &[
                "score",
                dance.to_str().unwrap(),
                "songs/groove_44.mid",
                "--json",
            ],
            &user,
        )
    };
    let (bvh, positions) = (
        score(&export("human", "bvh")),
        score(&export("human", "json")),
    );
    for key in ["pfc", "foot_skate_ratio", "foot_travel_m_per_min"] {
        let (b, j) = (bvh[key].as_f64().unwrap(), positions[key].as_f64().unwrap());
        assert!(
            j >= 0.0 && (b - j).abs() <= 0.02 * j + 1e-3,
            "{key}: BVH {b}, JSON {j}"
        );
    }
    assert!(positions["foot_skate_ratio"].as_f64().unwrap() <= 1.0);
    assert!(positions["foot_travel_m_per_min"].as_f64().unwrap() > 0.0);
    let dog = score(&export("quadruped", "json"));
    assert!(dog["pfc"].is_null(), "{dog}");
    assert!(dog["foot_skate_ratio"].is_number() && dog["foot_travel_m_per_min"].is_number());
    let lily = export("lily", "json");
    let v = score(&lily);
    for key in ["pfc", "foot_skate_ratio", "foot_travel_m_per_min"] {
        assert!(v[key].is_null(), "{key}: {v}");
    }
    let text = pirouette(
        &["score", lily.to_str().unwrap(), "songs/groove_44.mid"],
        &user,
    );
    assert!(String::from_utf8_lossy(&text.stdout).contains("feet: none"));
    let human = dir.join("human.json");
    let text = pirouette(
        &["score", human.to_str().unwrap(), "songs/groove_44.mid"],
        &user,
    );
    let text = String::from_utf8_lossy(&text.stdout);
    for line in ["foot skate ", "PFC ", "foot travel "] {
        assert!(text.contains(line), "no `{line}` in {text}");
    }
}

/// `postures human --json` lists at least 12 presets with the joints each moves.
#[test]
fn postures_json() {
    let dir = temp_dir("postures");
    let v = json(&["postures", "human", "--json"], &dir);
    let rows = v.as_array().unwrap();
    assert!(rows.len() >= 12);
    let knees = rows.iter().find(|r| r["name"] == "bend_knees").unwrap();
    let moved: Vec<&str> = knees["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap())
        .collect();
    assert!(moved.contains(&"left_knee") && moved.contains(&"right_knee"));
}

/// `pose --drag` with `--fix`: the fixed shoulder is bit-identical, the hand lands on target, no
/// spring is more than 5 % off; `--save` stores the pose and `postures` then lists it.
#[test]
fn pose_drag_fix_and_save() {
    let dir = temp_dir("pose");
    let rest = json(&["pose", "human", "--json"], &dir);
    let shoulder = position(&rest, "left_shoulder");
    let hand = position(&rest, "left_hand");
    // The hand swung 0.16 rad forward about the shoulder: within the straight arm's reach (a
    // point 10 cm straight ahead of the hanging hand is 8 mm beyond it).
    let (dy, dz) = (hand[1] - shoulder[1], hand[2] - shoulder[2]);
    let (sin, cos) = 0.16f32.sin_cos();
    let target = [
        hand[0],
        shoulder[1] + dy * cos - dz * sin,
        shoulder[2] + dy * sin + dz * cos,
    ];
    let drag = format!("left_hand={},{},{}", target[0], target[1], target[2]);
    let posed = json(
        &[
            "pose",
            "human",
            "--drag",
            &drag,
            "--fix",
            "left_shoulder",
            "--save",
            "reach",
            "--json",
        ],
        &dir,
    );
    // The answer is a rigid pose (what the saved rotations give back): the fixed shoulder
    // stays and the hand lands, each within a tenth of a millimetre.
    let moved = distance_m(position(&posed, "left_shoulder"), shoulder);
    assert!(moved < 1e-4, "the fixed shoulder moved {moved} m");
    let miss = distance_m(position(&posed, "left_hand"), target);
    assert!(miss < 1e-4, "hand {miss} m off target");
    assert!(posed["max_elongation"].as_f64().unwrap() <= 0.05);
    assert_eq!(posed.as_object().unwrap().len(), 2);
    let pool = json(&["postures", "human", "--json"], &dir);
    let saved = listed(&pool, "reach");
    let moved: Vec<&str> = saved["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap())
        .collect();
    assert!(moved.contains(&"left_elbow"), "{moved:?}");
    // The saved posture reproduces the dragged arm when applied again.
    let again = json(&["pose", "human", "--posture", "reach", "--json"], &dir);
    let off = round_trip_mm(&posed, &again);
    assert!(
        off <= 1.0,
        "the saved posture gives a joint back {off} mm from where the drag put it"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Postures layer with extents, and `--mirror` moves the other side.
#[test]
fn pose_layers_and_mirror() {
    let dir = temp_dir("layers");
    let one = json(
        &["pose", "human", "--posture", "raise_right_arm", "--json"],
        &dir,
    );
    let mirrored = json(
        &[
            "pose",
            "human",
            "--posture",
            "raise_right_arm",
            "--mirror",
            "--json",
        ],
        &dir,
    );
    assert!(position(&one, "right_hand")[1] > 1.9);
    assert!(position(&mirrored, "left_hand")[1] > 1.9);
    assert!(position(&mirrored, "right_hand")[1] < 1.0);
    let half = json(
        &[
            "pose",
            "human",
            "--posture",
            "raise_arms:0.5",
            "--posture",
            "bend_knees",
            "--json",
        ],
        &dir,
    );
    assert!(position(&half, "left_hand")[1] < position(&one, "right_hand")[1]);
}

/// Bad arguments end in one line naming the problem, exit 2 (every argument mistake: a value out
/// of range or malformed, a joint or posture the model lacks), exit 1 for a file that is not
/// there; never a panic.
#[test]
fn bad_input_is_one_clear_line() {
    let dir = temp_dir("bad");
    let cases: [(&[&str], i32, &str); 13] = [
        (&["skeleton", "humna"], 1, "did you mean `human`"),
        (
            &["pose", "human", "--posture", "raise_armz"],
            2,
            "did you mean `raise_arms`",
        ),
        (
            &["pose", "human", "--posture", "raise_arms:3"],
            2,
            "between 0 and 2",
        ),
        (
            &["pose", "human", "--posture", "bow:-1"],
            2,
            "--posture bow:-1",
        ),
        (&["pose", "human", "--posture", "bow:x"], 2, "not a number"),
        (
            &["pose", "human", "--drag", "left_hand=1,2"],
            2,
            "three numbers",
        ),
        (
            &["pose", "human", "--drag", "left_hnd=1,2,3"],
            2,
            "did you mean `left_hand`",
        ),
        (
            &["pose", "human", "--fix", "hipz"],
            2,
            "did you mean `hips`",
        ),
        (
            &["export", "songs/groove_44.mid", "--fps", "0", "-o", "x.bvh"],
            2,
            "--fps 0",
        ),
        (
            &[
                "render",
                "songs/groove_44.mid",
                "--size",
                "321x180",
                "-o",
                "x.mp4",
            ],
            2,
            "--size 321x180",
        ),
        (
            &[
                "export",
                "songs/groove_44.mid",
                "--start",
                "1000",
                "-o",
                "x.bvh",
            ],
            2,
            "the song is",
        ),
        (&["pose", "human", "--hops", "4"], 2, "hops"),
        (
            &["skeleton", "/nonexistent/model.toml"],
            1,
            "/nonexistent/model.toml",
        ),
    ];
    for (args, code, needle) in cases {
        let out = pirouette(args, &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        // clap's own usage errors add a usage line and a hint; everything else is one line.
        if !args.contains(&"--hops") {
            assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
            assert!(err.starts_with("error: "), "{args:?}: {err}");
        }
    }
}

/// The commands `tour` prints, as a user would copy them: each line of the tour that starts with
/// `pirouette`, up to the description that follows two spaces or more.
fn tour_commands(tour: &str) -> Vec<Vec<String>> {
    tour.lines()
        .map(str::trim_start)
        .filter(|line| line.starts_with("pirouette "))
        .map(|line| {
            let command = line.split("  ").next().unwrap_or(line);
            command
                .split_whitespace()
                .skip(1)
                .map(str::to_owned)
                .collect()
        })
        .collect()
}

/// The hand heights of the tour's demo: each `  POSTURE h1 h2 … m` line, metres.
fn demo_heights(tour: &str) -> Vec<(String, Vec<f64>)> {
    tour.lines()
        .filter_map(|line| line.strip_suffix(" m"))
        .filter_map(|line| {
            let mut words = line.split_whitespace();
            let name = words.next()?.to_owned();
            let heights: Option<Vec<f64>> = words.map(|w| w.parse().ok()).collect();
            Some((name, heights?))
        })
        .collect()
}

/// `pirouette tour` keeps its promises: every command it prints runs and succeeds, in the order
/// printed, from a folder holding the bundled songs (`render` with a small, short picture, `live`
/// headless for half a second: the same commands, cheaper); and its demo's figures are what the
/// elastic model says — the human's natural frequency and damping ratio, ten finite hand heights
/// a posture, raising the arms lifting the hand, every posture settled by its last tenth.
#[test]
fn tour_commands_run_and_its_demo_is_sane() {
    let dir = temp_dir("tour");
    std::fs::create_dir_all(dir.join("songs")).unwrap();
    for entry in std::fs::read_dir("songs").unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join("songs").join(path.file_name().unwrap())).unwrap();
    }
    let user_dir = dir.join("user");
    let tour = pirouette(&["tour"], &user_dir);
    assert!(
        tour.status.success(),
        "{}",
        String::from_utf8_lossy(&tour.stderr)
    );
    let text = String::from_utf8_lossy(&tour.stdout).into_owned();

    let commands = tour_commands(&text);
    let names: Vec<&str> = commands.iter().map(|c| c[0].as_str()).collect();
    for expected in [
        "models",
        "skeleton",
        "postures",
        "pose",
        "analyze",
        "choreograph",
        "export",
        "render",
        "score",
        "live",
    ] {
        assert!(
            names.contains(&expected),
            "the tour lists no `{expected}`: {names:?}"
        );
    }
    for command in &commands {
        let mut args: Vec<&str> = command.iter().map(String::as_str).collect();
        match args[0] {
            "render" => args.extend(["--size", "96x54", "--fps", "4", "--msaa", "1"]),
            "live" => args.extend(["--headless", "--no-audio", "--seconds", "0.5"]),
            _ => {}
        }
        let out = Command::new(env!("CARGO_BIN_EXE_pirouette"))
            .args(&args)
            .current_dir(&dir)
            .env("PIROUETTE_USER_DIR", &user_dir)
            .output()
            .expect("runs");
        assert!(
            out.status.success(),
            "`pirouette {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for written in [
        "groove.bvh",
        "groove.mp4",
        "waltz.dance.toml",
        "user/postures/human.toml",
    ] {
        assert!(
            dir.join(written).is_file(),
            "the tour's commands wrote no {written}"
        );
    }

    let model = pirouette::model::builtin::load("human").unwrap();
    let dynamics = format!(
        "f = {:.2} Hz, damping ratio {:.2}",
        model.dynamics.natural_frequency_hz(),
        model.dynamics.damping_ratio()
    );
    assert!(
        text.contains(&dynamics),
        "the demo does not say {dynamics}:\n{text}"
    );
    let heights = demo_heights(&text);
    let postures: Vec<&str> = heights.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        postures,
        ["raise_arms", "bend_knees", "clap", "bow"],
        "{text}"
    );
    for name in &postures {
        assert!(
            model.pool.get(name).is_some(),
            "the demo dances `{name}`, not in the pool"
        );
    }
    let s = &model.skeleton;
    let rest_hand_m = f64::from(s.rest_positions()[s.find("left_hand").unwrap().index()].y);
    for (name, h) in &heights {
        assert_eq!(h.len(), 10, "{name}: {h:?}");
        assert!(
            h.iter().all(|y| y.is_finite() && (0.0..2.5).contains(y)),
            "{name}: {h:?}"
        );
        assert!(
            (h[9] - h[8]).abs() <= 0.02,
            "{name} is still moving at its end: {h:?}"
        );
    }
    let raised_m = heights[0].1[9];
    assert!(
        raised_m > rest_hand_m + 0.3,
        "raising the arms took the hand from {rest_hand_m:.2} m to {raised_m:.2} m"
    );
}

/// The distance to its target, millimetres, that `pose --drag` reports ("… it is 0.0 mm from the
/// target").
fn drag_miss_mm(stdout: &str) -> Option<f64> {
    let line = stdout.lines().find(|l| l.starts_with("dragged "))?;
    let (before, _) = line.split_once(" mm from the target")?;
    before.rsplit(' ').next()?.parse().ok()
}

/// Every drag the README and the tour print reaches its target, run as printed: within 1 mm (the
/// drags are ones the body can follow from the joints they fix; the paper's 3-hop stiffness keeps
/// a fixed shoulder's arm from bending towards a nearer target, so none asks for that).
#[test]
fn documented_drags_reach_their_targets() {
    let dir = temp_dir("drags");
    let readme = std::fs::read_to_string("README.md").unwrap();
    let mut drags: Vec<Vec<String>> = readme
        .split('`')
        .filter(|s| s.starts_with("pirouette pose") && s.contains("--drag"))
        .map(|s| s.split_whitespace().skip(1).map(str::to_owned).collect())
        .collect();
    let readme_count = drags.len();
    let tour = pirouette(&["tour"], &dir);
    let text = String::from_utf8_lossy(&tour.stdout).into_owned();
    drags.extend(
        tour_commands(&text)
            .into_iter()
            .filter(|c| c[0] == "pose" && c.iter().any(|a| a == "--drag")),
    );
    assert!(
        readme_count >= 1 && drags.len() > readme_count,
        "a drag example in both the README and the tour: {drags:?}"
    );
    for command in &drags {
        let args: Vec<&str> = command.iter().map(String::as_str).collect();
        let out = pirouette(&args, &dir);
        assert!(out.status.success(), "{args:?}");
        let stdout = String::from_utf8_lossy(&out.stdout);
        let miss = drag_miss_mm(&stdout).unwrap_or_else(|| panic!("{args:?}: {stdout}"));
        assert!(
            miss <= 1.0,
            "`pirouette {}` stops {miss} mm short",
            args.join(" ")
        );
        // Saved, the pose comes back: every joint within 1 mm of the drag's answer, the hips
        // placed where they were (a posture holds rotations; the grounding places it).
        let Some(at) = args.iter().position(|a| *a == "--save") else {
            continue;
        };
        let mut shown_args = args.clone();
        shown_args.drain(at..at + 2);
        shown_args.push("--json");
        let shown = json(&shown_args, &dir);
        let again = json(
            &["pose", "human", "--posture", args[at + 1], "--json"],
            &dir,
        );
        let off = round_trip_mm(&shown, &again);
        assert!(
            off <= 1.0,
            "`pirouette {}` saved comes back {off} mm off",
            args.join(" ")
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The largest distance between a joint of `a` and of `b` (`pose --json`), millimetres, with
/// `b` moved so that the hips coincide.
fn round_trip_mm(a: &Value, b: &Value) -> f32 {
    let (ha, hb) = (position(a, "hips"), position(b, "hips"));
    a["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| {
            let name = j["name"].as_str().unwrap();
            let pb = position(b, name);
            let moved = [0, 1, 2].map(|i| pb[i] + ha[i] - hb[i]);
            distance_m(position(a, name), moved) * 1000.0
        })
        .fold(0.0, f32::max)
}

/// A posture saved after a drag says what made it (the postures under it, the joint dragged and
/// where, the joints fixed) and keeps every joint of the arm the drag turned, hand included.
#[test]
fn a_saved_drag_describes_itself_and_keeps_the_arm() {
    let dir = temp_dir("saved-drag");
    let out = pirouette(
        &[
            "pose",
            "human",
            "--posture",
            "raise_arms:0.5",
            "--drag",
            "left_hand=0.21,0.79,0.1",
            "--fix",
            "left_shoulder",
            "--save",
            "reach",
        ],
        &dir,
    );
    assert!(out.status.success());
    let pool = json(&["postures", "human", "--json"], &dir);
    let saved = listed(&pool, "reach");
    // `postures --json` lists names and joints; the description is in the saved file.
    let file = std::fs::read_to_string(dir.join("postures/human.toml")).unwrap();
    let description = file
        .lines()
        .find_map(|l| l.strip_prefix("description = "))
        .expect("a description");
    for part in [
        "raise_arms:0.5",
        "left_hand dragged to (0.210, 0.790, 0.100)",
        "left_shoulder fixed",
    ] {
        assert!(description.contains(part), "{description:?} lacks {part:?}");
    }
    let moved: Vec<&str> = saved["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap())
        .collect();
    for joint in [
        "left_shoulder",
        "left_elbow",
        "left_wrist",
        "left_hand",
        "right_shoulder",
    ] {
        assert!(moved.contains(&joint), "{joint} not saved: {moved:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `pose --posture bend_knees` stands on the floor as the dance does: the feet keep their rest
/// height (within 1 mm) and the hips come down instead.
#[test]
fn a_crouch_keeps_its_feet_on_the_floor() {
    let dir = temp_dir("crouch");
    let rest = json(&["pose", "human", "--json"], &dir);
    let crouch = json(
        &["pose", "human", "--posture", "bend_knees", "--json"],
        &dir,
    );
    for foot in ["left_ankle", "right_heel", "left_toe"] {
        let (a, b) = (position(&rest, foot)[1], position(&crouch, foot)[1]);
        assert!((a - b).abs() < 1e-3, "{foot} at {b} m, {a} m at rest");
    }
    assert!(position(&crouch, "hips")[1] < position(&rest, "hips")[1] - 0.05);
}

/// `--wind STRENGTH@FROM-TO` is taken by `export`, and a span that ends before it starts is a
/// usage error naming the option, status 2.
#[test]
fn wind_takes_a_time_span() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gust.json");
    let song = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("songs/groove_44.mid");
    let run = |wind: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_pirouette"))
            .args([
                "export",
                song.to_str().unwrap(),
                "--model",
                "lily",
                "--fps",
                "10",
            ])
            .args(["--wind", wind, "-o", out.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let ok = run("8@2-5");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(out.is_file());
    for bad in ["8@5-2", "8@x-3", "fast@1-2"] {
        let err = run(bad);
        assert_eq!(err.status.code(), Some(2), "{bad}");
        let text = String::from_utf8_lossy(&err.stderr);
        assert!(
            text.starts_with("error: --wind") && text.lines().count() == 1,
            "{bad}: {text}"
        );
    }
}

/// The ankle drag with the hips fixed and 2-hop springs: the pelvis holds its frame (the
/// left hip stays on the left, the right on the right, each within 1 mm of where it was) while
/// the ankle reaches its target; before, springs turned the pelvis round and crossed the legs.
#[test]
fn a_fixed_pelvis_keeps_its_frame_under_a_leg_drag() {
    let dir = temp_dir("pelvis");
    let rest = json(&["pose", "human", "--json"], &dir);
    let posed = json(
        &[
            "pose",
            "human",
            "--drag",
            "left_ankle=0.09,0.3,0.35",
            "--fix",
            "hips",
            "--hops",
            "2",
            "--json",
        ],
        &dir,
    );
    for hip in ["left_hip", "right_hip", "spine"] {
        let moved = distance_m(position(&posed, hip), position(&rest, hip));
        assert!(moved < 1e-3, "{hip} moved {moved} m");
    }
    let miss = distance_m(position(&posed, "left_ankle"), [0.09, 0.3, 0.35]);
    assert!(miss < 1e-3, "ankle {miss} m off target");
    let _ = std::fs::remove_dir_all(&dir);
}
