//! The files `tests/mmd/` checks VMD exports with: for a few dances, the VMD, the keys exactly as
//! the writer held them (`NAME.keys.json`), the dancer's joints as `pirouette export -o NAME.json`
//! writes them (`NAME.json`), and the rig the VMD was written for (`NAME.rig.json`: MMD's standard
//! bones on the dancer, from which `tests/mmd/make_pmx.py` writes a reference PMX). Given that PMX
//! (`--pmx FILE`), it writes the same for the human's dance retargeted onto the PMX's bones
//! (`pmx.*`).
//!
//! Run with `cargo run --release --example vmd_fixtures -- DIR [--pmx FILE]`.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::export::{self, json as json_export, vmd};
use pirouette::midi;
use pirouette::mmd::frame::{self, FPS};
use pirouette::mmd::pmx;
use pirouette::mmd::rig::Rig;
use pirouette::model::{Model, builtin, gltf_import};

/// The dances written: a name, the song, and the model.
const DANCES: [(&str, &str, &str); 3] = [
    ("human_groove", "songs/groove_44.mid", "human"),
    ("human_waltz", "songs/waltz_34.mid", "human"),
    (
        "mixamo_jig",
        "songs/jig_68.mid",
        "tests/data/rigs/mixamo_humanoid.glb",
    ),
];

fn model(name: &str) -> Model {
    if name.ends_with(".glb") {
        let human = builtin::load("human").expect("the human is built in");
        let scratch = std::env::temp_dir().join(format!("vmd-fixtures-{}", std::process::id()));
        std::fs::create_dir_all(&scratch).expect("a scratch folder");
        let copy = scratch.join(Path::new(name).file_name().expect("a file name"));
        std::fs::copy(name, &copy).expect("the glTF character");
        return gltf_import::load(&copy, &human)
            .expect("the glTF character imports")
            .model;
    }
    builtin::load(name).expect("a built-in model")
}

fn keys_json(v: &pirouette::mmd::vmd::Vmd) -> Value {
    json!({
        "model_name": v.model_name,
        "bones": v.bones.iter().map(|k| json!({
            "name": k.bone,
            "frame": k.frame,
            "translation": k.translation.to_array(),
            "rotation": k.rotation.to_array(),
            "interpolation": k.curves.to_bytes().to_vec(),
        })).collect::<Vec<_>>(),
        "ik": v.ik.iter().map(|s| json!({
            "frame": s.frame,
            "visible": s.visible,
            "bones": s.bones.iter().map(|(n, on)| json!([n, on])).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn rig_json(rig: &Rig, skeleton: &pirouette::skeleton::Skeleton) -> Value {
    json!({
        "model_name": rig.model_name,
        "bones": rig.bones.iter().map(|b| json!({
            "name": b.name,
            "parent": b.parent.map_or(-1, |p| p as i64),
            "position": frame::position_to_mmd(b.rest_m).to_array(),
            "joint": b.rest_joint.map(|j| skeleton.joint(j).name.clone()),
        })).collect::<Vec<_>>(),
        "ik": rig.ik.iter().map(|c| json!({
            "bone": c.bone,
            "target": c.target,
            "loops": c.loops,
            "limit_rad": c.limit_rad,
            // Back in MMD's frame: X and Y turn the other way.
            "links": c.links.iter().map(|(b, limit)| json!({
                "bone": b,
                "limit": limit.map(|(lo, hi)| [[-hi.x, -hi.y, lo.z], [-lo.x, -lo.y, hi.z]]),
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn write_dance(dir: &Path, name: &str, song: &str, model: &Model, pmx: Option<&Path>) {
    let score = midi::load_score(Path::new(song)).expect("a bundled song");
    let timeline = plan(&score, model, Some(Path::new(song)), None)
        .expect("a plan")
        .timeline;
    let mut performer =
        Performer::new(model, &timeline, PerformerSettings::default()).expect("a performer");
    let recording = export::record(&mut performer, FPS, score.end_time_s());
    let rig = match pmx {
        Some(path) => Rig::from_pmx(&pmx::load(path).expect("the PMX"), &recording.skeleton),
        None => Rig::standard(&recording.skeleton),
    }
    .expect("a humanoid rig");
    let written = vmd::write(&recording, &rig).expect("a VMD");
    let bytes = written.vmd.to_bytes().expect("VMD bytes");
    std::fs::write(dir.join(format!("{name}.vmd")), bytes).expect("write the VMD");
    let keys = serde_json::to_string(&keys_json(&written.vmd)).expect("JSON");
    std::fs::write(dir.join(format!("{name}.keys.json")), keys).expect("write the keys");
    json_export::save_json(&dir.join(format!("{name}.json")), &recording).expect("write joints");
    if pmx.is_none() {
        let rig = serde_json::to_string_pretty(&rig_json(&rig, &recording.skeleton)).expect("JSON");
        std::fs::write(dir.join(format!("{name}.rig.json")), rig).expect("write the rig");
    }
    println!(
        "{name}: {} frames, {} keys on {} bones ({:.1} % of frames), replay {:.2} mm RMS, {:.2} mm max",
        written.frames,
        written.keys,
        written.keyed_bones,
        100.0 * written.keyed_fraction,
        1000.0 * written.rms_error_m,
        1000.0 * written.max_error_m
    );
}

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().expect("usage: vmd_fixtures DIR [--pmx FILE]"));
    let pmx = match (args.next().as_deref(), args.next()) {
        (Some("--pmx"), Some(file)) => Some(PathBuf::from(file)),
        _ => None,
    };
    std::fs::create_dir_all(&dir).expect("the output folder");
    match &pmx {
        Some(file) => write_dance(&dir, "pmx", DANCES[0].1, &model("human"), Some(file)),
        None => {
            for (name, song, model_name) in DANCES {
                write_dance(&dir, name, song, &model(model_name), None);
            }
        }
    }
}
