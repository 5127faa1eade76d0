//! MikuMikuDance interop end to end: VMD export accuracy against our own joints (on MMD's standard
//! bones built from the rest pose, and on a reference PMX written by pypmxvmd), motion import
//! round trips through BVH and VMD, and bad VMD/BVH input reported in one line naming the file.
//!
//! Touch this when the VMD export, the PMX reader or the motion import changes. The independent
//! readers (pypmxvmd, mmd-bone-tools, mmd-parser) check the same exports in `tests/mmd/`, run by
//! CI.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec3;

use pirouette::choreo::perform::{Interp, Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::choreo::timeline::{Keyframe, Timeline};
use pirouette::export::{self, Recording, bvh, vmd};
use pirouette::midi;
use pirouette::mmd::frame::FPS;
use pirouette::mmd::pmx;
use pirouette::mmd::replay::Replay;
use pirouette::mmd::rig::{Rig, RigPose};
use pirouette::mmd::vmd::Vmd;
use pirouette::model::{Model, builtin};
use pirouette::motion::{clip, import};
use pirouette::pose::{Layer, Pose, angle_between};

fn human() -> Model {
    builtin::load("human").expect("built in")
}

fn song(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("songs")
        .join(name)
}

/// The first `seconds` of the song's planned dance on `model`, recorded at 30 fps.
fn dance(model: &Model, song_name: &str, seconds: f64) -> Recording {
    let path = song(song_name);
    let score = midi::load_score(&path).unwrap();
    let timeline = plan(&score, model, Some(&path), None).unwrap().timeline;
    let mut performer = Performer::new(model, &timeline, PerformerSettings::default()).unwrap();
    export::record(&mut performer, FPS, seconds.min(score.end_time_s()))
}

/// RMS and largest distance (metres) of the rig's bones replayed from `vmd` from the joints they
/// stand on in `recording`, and how many bones were compared.
fn replay_against_joints(vmd: &Vmd, rig: &Rig, recording: &Recording) -> (f32, f32, usize) {
    let replay = Replay::new(vmd, rig);
    let mut pose = RigPose::rest(rig);
    let pairs: Vec<(usize, usize)> = rig
        .bones
        .iter()
        .enumerate()
        .filter_map(|(b, bone)| bone.rest_joint.map(|j| (b, j.index())))
        .collect();
    let (mut sum, mut count, mut max) = (0.0f64, 0usize, 0.0f32);
    for f in 0..recording.frame_count() {
        replay.pose_at(f as f64, &mut pose);
        let joints = recording.frame_positions(f);
        for &(b, j) in &pairs {
            let d = pose.positions[b].distance(joints[j]);
            sum += f64::from(d * d);
            count += 1;
            max = max.max(d);
        }
    }
    (((sum / count as f64).sqrt()) as f32, max, pairs.len())
}

/// MMD's standard bones built from the rest pose replay the VMD export of a dance (its curves
/// interpolated, IK off as the file says) within 1 cm RMS and 2 cm of our joints, with at most
/// 40 % of frames keyed (a stepping dancer's travelling centre and legs need more keys than a
/// dance on the spot's 30 %), and the file reads back as written.
#[test]
fn vmd_replays_within_a_centimetre() {
    let model = human();
    let recording = dance(&model, "groove_44.mid", 24.0);
    let rig = Rig::standard(&recording.skeleton).unwrap();
    let written = vmd::write(&recording, &rig).unwrap();
    let bytes = written.vmd.to_bytes().unwrap();
    let back = Vmd::parse(&bytes, Path::new("dance.vmd")).unwrap();
    assert_eq!(back, written.vmd);
    let (rms, max, compared) = replay_against_joints(&back, &rig, &recording);
    eprintln!(
        "standard rig: {compared} bones, {:.2} mm RMS, {:.2} mm max, {} keys = {:.1} % of frames",
        rms * 1000.0,
        max * 1000.0,
        written.keys,
        written.keyed_fraction * 100.0
    );
    assert!(compared >= 30, "{compared} bones compared");
    assert!(rms <= 0.01 && max <= 0.02, "{rms} m RMS, {max} m max");
    assert!(written.keyed_fraction <= 0.40, "{}", written.keyed_fraction);
    // The IK bones are switched off at frame 0, and the file says so for all four.
    assert_eq!(back.ik.len(), 1);
    assert_eq!(back.ik[0].bones.len(), 4);
    assert!(back.ik[0].bones.iter().all(|(_, on)| !on));
    // The centre carries the body's translation.
    assert!(
        back.bones
            .iter()
            .any(|k| k.bone == "センター" && k.translation.length() > 1e-3)
    );
}

/// A humanoid glTF character (Mixamo's names) exports to MMD's bones just as well.
#[test]
fn gltf_character_exports_to_mmd_bones() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("mixamo.glb");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rigs/mixamo_humanoid.glb"),
        &glb,
    )
    .unwrap();
    let model = pirouette::model::gltf_import::load(&glb, &human())
        .unwrap()
        .model;
    let recording = dance(&model, "jig_68.mid", 12.0);
    let rig = Rig::standard(&recording.skeleton).unwrap();
    for name in ["センター", "上半身", "首", "左腕", "右ひざ", "左足首"] {
        assert!(
            rig.find(name).is_some_and(|b| rig.bones[b].joint.is_some()),
            "{name}"
        );
    }
    let written = vmd::write(&recording, &rig).unwrap();
    let (rms, max, compared) = replay_against_joints(&written.vmd, &rig, &recording);
    assert!(
        compared >= 15 && rms <= 0.01 && max <= 0.02,
        "{compared}: {rms} {max}"
    );
}

fn reference_pmx() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mmd/reference.pmx")
}

/// The reference PMX (written by pypmxvmd from the standard rig) reads as the standard rig's
/// bones, and the dance retargeted onto it replays within a centimetre of our joints.
#[test]
fn pmx_rig_replays_within_a_centimetre() {
    let model = human();
    let pmx = pmx::load(&reference_pmx()).unwrap();
    let standard = Rig::standard(&model.skeleton).unwrap();
    assert_eq!(pmx.bones.len(), standard.bones.len());
    for (p, s) in pmx.bones.iter().zip(&standard.bones) {
        assert_eq!(p.name, s.name);
        let rest = pirouette::mmd::frame::position_from_mmd(p.position);
        assert!(rest.abs_diff_eq(s.rest_m, 1e-5), "{}", p.name);
    }
    assert!(pmx.bones.iter().filter(|b| b.ik.is_some()).count() == 4);
    let rig = Rig::from_pmx(&pmx, &model.skeleton).unwrap();
    let recording = dance(&model, "waltz_34.mid", 15.0);
    let written = vmd::write(&recording, &rig).unwrap();
    let (rms, max, compared) = replay_against_joints(&written.vmd, &rig, &recording);
    assert!(
        compared >= 30 && rms <= 0.01 && max <= 0.02,
        "{compared}: {rms} {max}"
    );
}

/// A dance of presets held around each beat of a song (linear interpolation, so the poses are
/// exact), and the presets it uses in order.
fn preset_dance(
    model: &Model,
    song_path: &Path,
    beats: usize,
) -> (Timeline, Vec<&'static str>, Vec<f64>) {
    const CYCLE: [&str; 10] = [
        "raise_arms",
        "bend_knees",
        "arms_out",
        "bow",
        "lean_left",
        "twist_torso",
        "star",
        "clap",
        "hip_sway",
        "nod_head",
    ];
    let score = midi::load_score(song_path).unwrap();
    let beats_s: Vec<f64> = score.beats_s()[1..=beats].to_vec();
    let gap = beats_s[1] - beats_s[0];
    let mut keyframes = Vec::new();
    let mut used = Vec::new();
    for (i, &t) in beats_s.iter().enumerate() {
        let name = CYCLE[i % CYCLE.len()];
        used.push(name);
        for time_s in [t - 0.25 * gap, t + 0.25 * gap] {
            keyframes.push(Keyframe {
                time_s,
                send_s: time_s,
                layers: vec![Layer {
                    posture: name.into(),
                    extent: 1.0,
                }],
                style: None,
                source: String::new(),
            });
        }
    }
    assert!(model.pool.get(CYCLE[0]).is_some());
    (
        Timeline {
            model: "human".into(),
            song: Some(song_path.to_owned()),
            keyframes,
            ..Default::default()
        },
        used,
        beats_s,
    )
}

fn linear(model: &Model, timeline: &Timeline) -> Performer {
    let settings = PerformerSettings {
        interp: Interp::Linear,
        ..PerformerSettings::default()
    };
    Performer::new(model, timeline, settings).unwrap()
}

/// Largest angle between two poses over the joints that have children (a leaf's rotation moves
/// nothing, and VMD has no bone for most leaves).
fn pose_gap(model: &Model, a: &Pose, b: &Pose) -> f32 {
    let s = &model.skeleton;
    s.ids()
        .filter(|&id| !s.children(id).is_empty())
        .map(|id| angle_between(a.rotations[id.index()], b.rotations[id.index()]))
        .fold(0.0, f32::max)
}

/// Export a dance as BVH and as VMD, import each as postures at the song's beats, choreograph
/// with them: every key pose comes back within 0.02 rad of the preset that made it, the repeats
/// of a preset merge into one posture, and the dance of the imported postures lands each on its
/// beat within 0.02 rad.
#[test]
fn import_round_trip_through_bvh_and_vmd() {
    let model = human();
    let song_path = song("groove_44.mid");
    let (timeline, used, beats_s) = preset_dance(&model, &song_path, 14);
    let mut performer = linear(&model, &timeline);
    let seconds = beats_s.last().unwrap() + 1.0;
    let recording = export::record(&mut performer, FPS, seconds);
    let dir = tempfile::tempdir().unwrap();
    let bvh_path = dir.path().join("presets.bvh");
    bvh::save_bvh(&bvh_path, &recording).unwrap();
    let vmd_path = dir.path().join("presets.vmd");
    let rig = Rig::standard(&model.skeleton).unwrap();
    vmd::save_vmd(&vmd_path, &recording, &rig).unwrap();
    let settings = import::ImportSettings {
        beats_s: Some(beats_s.clone()),
        ..import::ImportSettings::default()
    };
    for path in [&bvh_path, &vmd_path] {
        let clip = clip::load(path, &model.skeleton).unwrap();
        assert!(
            clip.unknown.is_empty() || path == &vmd_path,
            "{:?}",
            clip.unknown
        );
        let imported = import::import(&clip, &model.skeleton, &model.pool, &settings);
        assert_eq!(imported.key_poses.len(), used.len(), "{}", path.display());
        let distinct: std::collections::BTreeSet<&str> = used.iter().copied().collect();
        assert_eq!(
            imported.postures.len(),
            distinct.len(),
            "{}",
            path.display()
        );
        for (k, preset) in imported.key_poses.iter().zip(&used) {
            let want = model
                .pool
                .get(preset)
                .unwrap()
                .to_pose(&model.skeleton, 1.0);
            let got = imported.postures[k.posture].to_pose(&model.skeleton, 1.0);
            let gap = pose_gap(&model, &got, &want);
            assert!(
                gap <= 0.02,
                "{}: {preset} at {:.2} s off by {gap} rad",
                path.display(),
                k.time_s
            );
        }
        // Choreograph with them.
        let mut with_imports = model.clone();
        for p in &imported.postures {
            assert!(
                model.pool.get(&p.name).is_none(),
                "{} shadows a preset",
                p.name
            );
            with_imports.pool.insert(p.clone());
        }
        let danced = import::dance(&imported, &with_imports, "human", Some(&song_path));
        let text = danced.to_toml();
        let reread =
            Timeline::parse_checked(&text, Path::new("d.toml"), &with_imports.pool).unwrap();
        let mut performer = linear(&with_imports, &reread);
        let mut pose = Pose::rest(model.skeleton.len());
        for (k, preset) in imported.key_poses.iter().zip(&used) {
            performer.step_to(k.time_s);
            performer.write_pose(&mut pose);
            let want = model
                .pool
                .get(preset)
                .unwrap()
                .to_pose(&model.skeleton, 1.0);
            let gap = pose_gap(&model, &pose, &want);
            assert!(
                gap <= 0.02,
                "{}: danced {preset} at {:.2} s off by {gap} rad",
                path.display(),
                k.time_s
            );
        }
    }
}

/// Without a song, key poses are found at the motion's kinematic beats: an elastic dance's speed
/// dips near its song's beats.
#[test]
fn kinematic_beats_find_key_poses() {
    let model = human();
    let recording = dance(&model, "waltz_34.mid", 20.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("waltz.bvh");
    bvh::save_bvh(&path, &recording).unwrap();
    let clip = clip::load(&path, &model.skeleton).unwrap();
    let imported = import::import(
        &clip,
        &model.skeleton,
        &model.pool,
        &import::ImportSettings::default(),
    );
    assert!(
        imported.key_poses.len() >= 8,
        "{} key poses",
        imported.key_poses.len()
    );
    assert!(!imported.postures.is_empty());
    let names: Vec<&str> = imported.postures.iter().map(|p| p.name.as_str()).collect();
    assert!(names.iter().all(|n| n.starts_with("waltz_")), "{names:?}");
    let unique: std::collections::BTreeSet<&&str> = names.iter().collect();
    assert_eq!(unique.len(), names.len());
}

fn run(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(args)
        .current_dir(dir)
        .env("PIROUETTE_USER_DIR", dir.join("user"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Bad VMD and BVH input — truncated, wrong magic, unknown bones, NaN — ends with one line
/// `error: …` naming the file, exit status 1.
#[test]
fn bad_motion_files_are_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let model = human();
    let recording = dance(&model, "groove_44.mid", 2.0);
    let rig = Rig::standard(&recording.skeleton).unwrap();
    let good = vmd::write(&recording, &rig)
        .unwrap()
        .vmd
        .to_bytes()
        .unwrap();
    std::fs::write(d.join("truncated.vmd"), &good[..good.len() / 2]).unwrap();
    let mut magic = good.clone();
    magic[..9].copy_from_slice(b"NOT A VMD");
    std::fs::write(d.join("magic.vmd"), &magic).unwrap();
    let mut nan = good.clone();
    nan[54 + 15 + 4 + 12..54 + 15 + 4 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(d.join("nan.vmd"), &nan).unwrap();
    let hair = Vmd {
        model_name: "x".into(),
        bones: vec![pirouette::mmd::vmd::BoneKey {
            bone: "髪1".into(),
            frame: 0,
            translation: Vec3::ZERO,
            rotation: glam::Quat::IDENTITY,
            curves: pirouette::mmd::vmd::Curves::LINEAR,
        }],
        ik: Vec::new(),
    };
    std::fs::write(d.join("hair.vmd"), hair.to_bytes().unwrap()).unwrap();
    let bvh_text = bvh::write(&recording);
    std::fs::write(d.join("truncated.bvh"), &bvh_text[..bvh_text.len() / 2]).unwrap();
    std::fs::write(
        d.join("magic.bvh"),
        bvh_text.replacen("HIERARCHY", "HIERARCHX", 1),
    )
    .unwrap();
    let strange = bvh_text
        .lines()
        .map(|l| match l.trim_start().split_once(' ') {
            Some(("ROOT" | "JOINT", name)) => l.replace(name, &format!("bone_{}", name.len())),
            _ => l.to_owned(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(d.join("unknown.bvh"), strange).unwrap();
    let motion_start = bvh_text.find("Frame Time:").unwrap();
    let nan_bvh = format!(
        "{}{}",
        &bvh_text[..motion_start],
        bvh_text[motion_start..].replacen(" 0.0000", " nan", 1)
    );
    std::fs::write(d.join("nan.bvh"), nan_bvh).unwrap();
    let cases: [(&str, &[&str]); 8] = [
        ("truncated.vmd", &["truncated"]),
        ("magic.vmd", &["not a VMD"]),
        ("nan.vmd", &["non-finite"]),
        ("hair.vmd", &["髪1", "matches"]),
        ("truncated.bvh", &["file ends"]),
        ("magic.bvh", &["HIERARCHY"]),
        ("unknown.bvh", &["matches", "human"]),
        ("nan.bvh", &["nan"]),
    ];
    for (file, facts) in cases {
        let (code, _, stderr) = run(d, &["postures", "import", file, "--model", "human"]);
        assert_eq!(code, 1, "{file}: {stderr}");
        let line = stderr.trim_end();
        assert!(!line.contains('\n'), "{file}: more than one line: {stderr}");
        assert!(
            line.starts_with("error: ") && line.contains(file),
            "{file}: {line}"
        );
        for fact in facts {
            assert!(line.contains(fact), "{file}: {line} lacks {fact}");
        }
    }
}

/// `export -o x.vmd` (with and without `--pmx`) and `postures import … --as-dance` work from
/// the command line, and the dance they write names postures the user's pool now holds.
#[test]
fn command_line_export_and_import() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let song_path = song("waltz_34.mid");
    let song_arg = song_path.to_str().unwrap();
    let (code, stdout, stderr) = run(d, &["export", song_arg, "-o", "waltz.vmd"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("leg IK off") && stdout.contains("30 fps"),
        "{stdout}"
    );
    let pmx_arg = reference_pmx();
    let (code, stdout, stderr) = run(
        d,
        &[
            "export",
            song_arg,
            "--pmx",
            pmx_arg.to_str().unwrap(),
            "-o",
            "pmx.vmd",
        ],
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("reference.pmx"), "{stdout}");
    let (code, _, stderr) = run(d, &["export", song_arg, "--pmx", "x.pmx", "-o", "w.bvh"]);
    assert_eq!(code, 2, "a misplaced --pmx is a usage error");
    assert!(stderr.contains("--pmx"), "{stderr}");
    let (code, stdout, stderr) = run(
        d,
        &[
            "postures",
            "import",
            "waltz.vmd",
            "--model",
            "human",
            "--song",
            song_arg,
            "--as-dance",
            "dance.toml",
            "--json",
        ],
    );
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let names: Vec<&str> = v["postures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert!(!names.is_empty());
    let (code, stdout, stderr) = run(d, &["postures", "human", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    for n in &names {
        assert!(stdout.contains(n), "{n} not in the pool");
    }
    let (code, _, stderr) = run(
        d,
        &[
            "export",
            song_arg,
            "--dance",
            "dance.toml",
            "-o",
            "again.json",
        ],
    );
    assert_eq!(code, 0, "{stderr}");
}
