//! CPU-side tests of rendering: body meshes, camera framing and joint picking (no GPU needed).

use glam::{UVec2, Vec2, Vec3};

use super::camera::{Camera, CameraPreset, dance_bounds, pick, ray_sphere};
use super::mesh::{BodyMesh, PartKind, part_kind};
use crate::skeleton::{JointId, builtin};

/// Every built-in model gets a non-empty skin whose indices and joint references are in range.
#[test]
fn every_model_has_a_valid_skin() {
    for name in builtin::names() {
        let model = builtin::load(name).unwrap();
        let mesh = BodyMesh::new(&model.skeleton);
        let n = mesh.vertices.len() as u32;
        assert!(n > 100, "{name}: {n} vertices");
        assert!(
            mesh.capsule_indices
                .iter()
                .chain(&mesh.blade_indices)
                .all(|&i| i < n)
        );
        let joints = model.skeleton.len() as u32;
        for v in &mesh.vertices {
            assert!(v.joints.iter().all(|&j| j < joints), "{name}");
            assert!((0.0..=1.0).contains(&v.weight), "{name}");
            assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-3, "{name}");
        }
    }
}

/// Capsule triangles face outwards: each triangle's normal agrees with its vertices' normals.
#[test]
fn capsules_face_outwards() {
    let model = builtin::load("human").unwrap();
    let mesh = BodyMesh::new(&model.skeleton);
    let mut agree = 0;
    let mut total = 0;
    for tri in mesh.capsule_indices.chunks_exact(3) {
        let v: [_; 3] = std::array::from_fn(|k| mesh.vertices[tri[k] as usize]);
        let p = v.map(|v| Vec3::from(v.position));
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        if face.length() < 1e-9 {
            continue; // a degenerate triangle at a pole
        }
        total += 1;
        if face.dot(Vec3::from(v[0].normal)) > 0.0 {
            agree += 1;
        }
    }
    assert_eq!(agree, total);
}

/// The lily's petals and leaf blades are blades, its stem and leaf stalks capsules; the human has
/// no blades.
#[test]
fn blades_are_petals_and_leaves() {
    let lily = builtin::load("lily").unwrap().skeleton;
    let kind = |name| part_kind(&lily, lily.find(name).unwrap());
    assert_eq!(kind("petal_front"), PartKind::Blade);
    assert_eq!(kind("petal_front_tip"), PartKind::Blade);
    assert_eq!(kind("left_leaf_mid"), PartKind::Blade);
    assert_eq!(kind("left_leaf"), PartKind::Capsule);
    assert_eq!(kind("stem3"), PartKind::Capsule);
    let human = builtin::load("human").unwrap().skeleton;
    assert!(BodyMesh::new(&human).blade_indices.is_empty());
}

/// The drawn floor lies a sole's thickness below the physics floor: the human's heels are 3.5 cm
/// thick.
#[test]
fn sole_is_the_contact_radius() {
    let human = builtin::load("human").unwrap().skeleton;
    let sole = BodyMesh::new(&human).sole_m(&human);
    assert!((0.02..0.05).contains(&sole), "{sole}");
}

/// The framing camera sees the model and the room it dances in: every rest joint projects inside
/// the image, and so does every top corner of the dance box (raised arms, a bent stem).
#[test]
fn framing_sees_the_dance_bounds() {
    for name in builtin::names() {
        let skeleton = builtin::load(name).unwrap().skeleton;
        let size = UVec2::new(640, 360);
        for preset in [CameraPreset::Front, CameraPreset::Side, CameraPreset::Orbit] {
            for t in [0.0, 5.0, 13.0] {
                let camera = Camera::preset(preset, &skeleton, size, t);
                let (lo, hi) = dance_bounds(&skeleton);
                let corners = (0..4).map(|i| {
                    Vec3::new(
                        if i & 1 == 0 { lo.x } else { hi.x },
                        hi.y,
                        if i & 2 == 0 { lo.z } else { hi.z },
                    )
                });
                for point in corners.chain(skeleton.rest_positions().iter().copied()) {
                    let px = camera.project(point).expect("in front of the camera");
                    assert!(
                        (0.0..=640.0).contains(&px.x) && (0.0..=360.0).contains(&px.y),
                        "{name} {preset:?} t={t}: {point} at {px}"
                    );
                }
            }
        }
    }
}

/// A ray hits a sphere in front of it at the near surface, and misses one beside it.
#[test]
fn ray_sphere_hits_and_misses() {
    let t = ray_sphere(Vec3::ZERO, Vec3::Z, Vec3::new(0.0, 0.0, 5.0), 1.0).unwrap();
    assert!((t - 4.0).abs() < 1e-5);
    assert!(ray_sphere(Vec3::ZERO, Vec3::Z, Vec3::new(3.0, 0.0, 5.0), 1.0).is_none());
    assert!(ray_sphere(Vec3::ZERO, Vec3::Z, Vec3::new(0.0, 0.0, -5.0), 1.0).is_none());
}

/// Clicking where a joint is drawn picks that joint; clicking empty sky picks nothing; of two
/// joints on one ray the nearer wins.
#[test]
fn pick_finds_the_joint_under_the_cursor() {
    let skeleton = builtin::load("human").unwrap().skeleton;
    let camera = Camera::preset(CameraPreset::Front, &skeleton, UVec2::new(800, 600), 0.0);
    let positions = skeleton.rest_positions();
    let radii = vec![0.02; positions.len()];
    let hand = skeleton.find("left_wrist").unwrap();
    let at = camera.project(positions[hand.index()]).unwrap();
    assert_eq!(pick(&camera, at, positions, &radii), Some(hand));
    assert_eq!(pick(&camera, Vec2::new(5.0, 5.0), positions, &radii), None);
    let near = [Vec3::new(0.0, 1.0, 0.5), Vec3::new(0.0, 1.0, -0.5)];
    let camera_on_axis = Camera {
        target: Vec3::new(0.0, 1.0, 0.0),
        pitch_rad: 0.0,
        ..camera
    };
    let centre = Vec2::new(400.0, 300.0);
    assert_eq!(
        pick(&camera_on_axis, centre, &near, &[0.1, 0.1]),
        Some(JointId(0))
    );
}
