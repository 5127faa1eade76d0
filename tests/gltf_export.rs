//! glTF export: the file reads back (gltf crate) with every joint a node of the skin, one
//! animation covering the whole dance, and the animation's node transforms reproducing the
//! recorded joint positions at every frame. (The Khronos validator runs in CI, `.ci/run`.)
//!
//! Touch this when glTF export writes something new.

use std::path::Path;

use glam::{Mat4, Quat, Vec3};
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::export::gltf::to_glb;
use pirouette::export::record;
use pirouette::midi;
use pirouette::model::builtin;

/// For the human, the lily and the dog, a GLB export reads back with every joint a node of the
/// skin and one animation whose node transforms reproduce the recorded joint positions.
#[test]
fn glb_animation_reproduces_the_recorded_positions() {
    for model_name in ["human", "lily", "quadruped"] {
        let song = Path::new("songs/waltz_34.mid");
        let score = midi::load_score(song).unwrap();
        let model = builtin::load(model_name).unwrap();
        let timeline = plan(&score, &model, Some(song), None).unwrap().timeline;
        let mut performer =
            Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
        let recording = record(&mut performer, 30.0, 8.0);
        let glb = to_glb(
            &recording,
            &pirouette::render::mesh::BodyMesh::new(&recording.skeleton).to_skinned(),
        );
        let (doc, buffers, _) = gltf::import_slice(&glb).unwrap();
        let n = recording.joint_count();
        let frames = recording.frame_count();

        let skin = doc.skins().next().expect("a skin");
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        assert_eq!(
            joints,
            (0..n).collect::<Vec<_>>(),
            "{model_name}: every joint in the skin"
        );
        for (id, node) in recording.skeleton.ids().zip(doc.nodes()) {
            assert_eq!(
                node.name(),
                Some(recording.skeleton.joint(id).name.as_str())
            );
        }
        let mesh = doc.meshes().next().expect("a mesh");
        let prim = mesh.primitives().next().unwrap();
        assert!(
            prim.get(&gltf::Semantic::Joints(0)).is_some()
                && prim.get(&gltf::Semantic::Weights(0)).is_some()
        );

        // Every node's translation (rest offset) and, per frame, the animated rotations and root
        // translation; forward kinematics from them must give the recorded positions.
        let anim = doc.animations().next().expect("an animation");
        let mut rotations = vec![vec![Quat::IDENTITY; n]; frames];
        let mut root_track = vec![Vec3::ZERO; frames];
        let mut times = Vec::new();
        for channel in anim.channels() {
            let reader = channel.reader(|b| Some(&buffers[b.index()]));
            times = reader.read_inputs().unwrap().collect();
            let node = channel.target().node().index();
            match reader.read_outputs().unwrap() {
                gltf::animation::util::ReadOutputs::Rotations(r) => {
                    for (f, q) in r.into_f32().enumerate() {
                        rotations[f][node] = Quat::from_array(q);
                    }
                }
                gltf::animation::util::ReadOutputs::Translations(t) => {
                    assert_eq!(node, 0, "only the root translates");
                    for (f, p) in t.enumerate() {
                        root_track[f] = Vec3::from_array(p);
                    }
                }
                _ => panic!("unexpected channel on node {node}"),
            }
        }
        assert_eq!(times.len(), frames, "{model_name}: one key per frame");
        assert!((times[frames - 1] as f64 - (frames - 1) as f64 / 30.0).abs() < 1e-4);
        let offsets: Vec<Vec3> = doc
            .nodes()
            .take(n)
            .map(|node| Vec3::from_array(node.transform().decomposed().0))
            .collect();
        let mut worst = 0.0f32;
        for f in 0..frames {
            let mut world = vec![Mat4::IDENTITY; n];
            for id in recording.skeleton.ids() {
                let i = id.index();
                let t = if i == 0 { root_track[f] } else { offsets[i] };
                let local = Mat4::from_rotation_translation(rotations[f][i], t);
                world[i] = match recording.skeleton.parent(id) {
                    Some(p) => world[p.index()] * local,
                    None => local,
                };
                let p = world[i].w_axis.truncate();
                worst = worst.max(p.distance(recording.frame_positions(f)[i]));
            }
        }
        assert!(
            worst < 1e-4,
            "{model_name}: glTF positions off by {worst} m"
        );
    }
}
