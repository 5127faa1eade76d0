//! Skinned glTF characters as models: rigs built in Blender (`tests/blender/make_rigs.py`) with
//! Mixamo, Rigify and VRM joint names, and a non-humanoid tail, import with their skeletons and
//! meshes, get posture pools beside them, and dance through the CLI like built-in models.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec3;
use pirouette::model::builtin;
use pirouette::model::gltf_import::{load, pool_path_for};
use pirouette::pose::Layer;

/// A copy of a test rig in a fresh folder (importing writes `postures/` beside the file).
fn rig(name: &str) -> PathBuf {
    // A folder of its own per call: tests run in parallel and may copy the same rig.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("pirouette-rig-{}-{call}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let to = dir.join(name);
    std::fs::copy(Path::new("tests/data/rigs").join(name), &to).unwrap();
    to
}

/// Mixamo, Rigify and VRM rigs import with every joint mapped to the human's, their bind pose as
/// rest, the human's presets meaning the same on them, a weighted mesh, and a pool file beside
/// them whose edits are read back.
#[test]
fn humanoid_rigs_import_with_the_human_presets_mapped_by_name() {
    let human = builtin::load("human").unwrap();
    for (file, hand, shoulder) in [
        (
            "mixamo_humanoid.glb",
            "mixamorig:LeftHand",
            "mixamorig:LeftArm",
        ),
        ("rigify_humanoid.glb", "DEF-hand.L", "DEF-upper_arm.L"),
        ("vrm_humanoid.glb", "J_Bip_L_Hand", "J_Bip_L_UpperArm"),
    ] {
        let path = rig(file);
        let c = load(&path, &human).unwrap();
        let s = &c.model.skeleton;
        assert_eq!(s.len(), 22, "{file}");
        assert_eq!(
            c.matched_human_joints, 22,
            "{file}: every joint is a human joint"
        );
        // Rest positions from the bind pose: T-pose, the left hand at +X, 1.41 m up.
        let h = s.find(hand).unwrap();
        let p = s.rest_positions()[h.index()];
        assert!(
            (p - Vec3::new(0.71, 1.41, 0.0)).length() < 1e-3,
            "{file}: hand at {p}"
        );
        // The human's presets came over, and mean the same: raising the left arm lifts the hand.
        assert!(
            c.model.pool.len() >= 20,
            "{file}: {} postures",
            c.model.pool.len()
        );
        let raise = c.model.pool.require("raise_left_arm").unwrap();
        assert!(
            raise
                .rotations
                .iter()
                .any(|(id, _)| s.joint(*id).name == shoulder)
        );
        let pose = c
            .model
            .pool
            .mix(
                s,
                &[Layer {
                    posture: "raise_left_arm".into(),
                    extent: 1.0,
                }],
            )
            .unwrap();
        let mut positions = vec![Vec3::ZERO; s.len()];
        let mut world = vec![glam::Quat::IDENTITY; s.len()];
        pose.forward_kinematics(s, &mut positions, &mut world);
        let lifted = positions[h.index()];
        assert!(lifted.y > p.y + 0.4, "{file}: raised hand at {lifted}");
        // Feet carry weight; the mesh came with weights for every vertex.
        assert!(s.ids().filter(|&id| s.joint(id).contact).count() >= 2);
        assert!(!c.mesh.indices.is_empty());
        assert_eq!(c.mesh.positions.len(), c.mesh.weights.len());
        assert!(
            c.mesh
                .joints
                .iter()
                .flatten()
                .all(|&j| usize::from(j) < s.len())
        );
        // The pool was saved beside the character, and is read back next time (edits stay).
        assert!(c.pool_path.is_file());
        assert_eq!(c.pool_path, pool_path_for(&path));
        let text = std::fs::read_to_string(&c.pool_path).unwrap();
        std::fs::write(
            &c.pool_path,
            text.replace("name = \"bow\"", "name = \"my_bow\""),
        )
        .unwrap();
        let again = load(&path, &human).unwrap();
        assert!(again.model.pool.get("my_bow").is_some() && again.model.pool.get("bow").is_none());
    }
}

/// A rig with no human joint names (a tail) gets the generic bend and twist postures.
#[test]
fn a_non_humanoid_rig_gets_generic_postures() {
    let human = builtin::load("human").unwrap();
    let c = load(&rig("tail.glb"), &human).unwrap();
    assert_eq!(c.model.skeleton.len(), 4);
    assert_eq!(c.matched_human_joints, 0);
    let names: Vec<&str> = c
        .model
        .pool
        .postures()
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    assert!(
        names.contains(&"bend") && names.contains(&"twist"),
        "{names:?}"
    );
}

/// The CLI takes a `.glb` wherever it takes a model name (`skeleton`, `postures`, `export` with the
/// rig's own joint names), and a file that is not a character fails with one line naming it.
#[test]
fn a_gltf_character_works_wherever_a_model_name_does() {
    let path = rig("mixamo_humanoid.glb");
    let bin = env!("CARGO_BIN_EXE_pirouette");
    let out = Command::new(bin)
        .args(["skeleton"])
        .arg(&path)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["joints"].as_array().unwrap().len(), 22);
    let out = Command::new(bin)
        .args(["postures"])
        .arg(&path)
        .arg("--json")
        .output()
        .unwrap();
    assert!(out.status.success());
    let bvh = path.with_extension("bvh");
    let out = Command::new(bin)
        .args(["export", "songs/groove_44.mid", "--model"])
        .arg(&path)
        .arg("-o")
        .arg(&bvh)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&bvh).unwrap();
    assert!(text.contains("mixamorig:LeftForeArm"));
    // Not a character: a clear one-line error naming the file.
    let bad = path.with_file_name("broken.glb");
    std::fs::write(&bad, b"not a glb at all").unwrap();
    let out = Command::new(bin)
        .args(["skeleton"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("error: ") && err.contains("broken.glb") && err.lines().count() == 1,
        "{err}"
    );
}
