//! CPU-side tests of rendering (no GPU needed): body meshes, camera framing, joint picking, the
//! shadow map's resolution, the sRGB fit and the floor's mesh.

use glam::{UVec2, Vec2, Vec3};

use super::camera::{Camera, CameraPreset, dance_balls, pick, ray_sphere};
use super::mesh::{BodyMesh, PartKind, part_kind};
use crate::model::builtin;
use crate::skeleton::JointId;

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
        assert!(
            face.length() > 1e-9,
            "no triangle without area (none at the poles)"
        );
        total += 1;
        if face.dot(Vec3::from(v[0].normal)) > 0.0 {
            agree += 1;
        }
    }
    assert_eq!(agree, total);
}

/// A bone's start cap is left out only where it would be hidden whatever the joint does: every
/// point of the ball it would round off (in every direction, as the bone turns about the joint)
/// lies inside the solid of the bone ending there (its tapered tube and end ball) or inside the
/// root's ball. The human loses most of its start caps (a third of its triangles).
#[test]
fn start_caps_are_left_out_only_inside_the_bone_before() {
    for name in builtin::names() {
        let model = builtin::load(name).unwrap();
        let skeleton = &model.skeleton;
        let mesh = BodyMesh::new(skeleton);
        let rest = skeleton.rest_positions();
        let mut dropped = 0;
        for id in skeleton.ids().skip(1) {
            let parent = skeleton.parent(id).unwrap();
            let centre = rest[parent.index()];
            if part_kind(skeleton, id) != PartKind::Capsule
                || (rest[id.index()] - centre).length() < 1e-6
            {
                continue;
            }
            let r0 = mesh.bone_radii_m[id.index()][0];
            if !mesh.ball_covers(skeleton, parent, r0) {
                continue;
            }
            dropped += 1;
            let inside = |x: Vec3| match skeleton.parent(parent) {
                None => (x - centre).length() <= mesh.joint_radii_m[parent.index()] + 1e-6,
                Some(g) => {
                    let a = rest[g.index()];
                    let [ra, rb] = mesh.bone_radii_m[parent.index()];
                    let ab = centre - a;
                    let t = ((x - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                    (x - (a + ab * t)).length() <= ra + (rb - ra) * t + 1e-6
                }
            };
            // Directions spread over the sphere (a Fibonacci lattice).
            for k in 0..400 {
                let z = 1.0 - 2.0 * (k as f32 + 0.5) / 400.0;
                let phi = k as f32 * 2.399_963;
                let rho = (1.0 - z * z).sqrt();
                let dir = Vec3::new(rho * phi.cos(), z, rho * phi.sin());
                let point = centre + dir * r0;
                let what = &skeleton.joint(id).name;
                assert!(
                    inside(point),
                    "{name}: {what}'s left-out cap shows at {point}"
                );
            }
        }
        if name == "human" {
            assert!(dropped >= 25, "human: {dropped} start caps left out");
        }
    }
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

/// The framing camera sees the model and the room it dances in: from every preset and time, every
/// rest joint projects inside the image, and so does the top and each side of every dance ball
/// (raised arms, a bent stem).
#[test]
fn framing_sees_the_dance_balls() {
    for name in builtin::names() {
        let skeleton = builtin::load(name).unwrap().skeleton;
        let size = UVec2::new(640, 360);
        for preset in [CameraPreset::Front, CameraPreset::Side, CameraPreset::Orbit] {
            for t in [0.0, 5.0, 13.0] {
                let camera = Camera::preset(preset, &skeleton, size, t);
                let side = (camera.target - camera.eye()).cross(Vec3::Y).normalize();
                let edges = dance_balls(&skeleton)
                    .into_iter()
                    .flat_map(|(c, r)| [c + Vec3::Y * r, c + side * r, c - side * r]);
                for point in edges.chain(skeleton.rest_positions().iter().copied()) {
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

/// The contact-shadow map is fine enough for the sharpest blob the lowest joint casts: 64 texels
/// for the human, 128 for the lily, a power of two from 32 to 128 for every model.
#[test]
fn the_shadow_map_is_as_fine_as_the_sharpest_contact_blob() {
    let px = |name: &str| {
        let model = builtin::load(name).unwrap();
        let size = model.skeleton.size_m().max(0.1);
        super::passes::ground::shadow_map_px(&model.skeleton, 0.9 * size + 0.6)
    };
    // The human stands on toes of a few centimetres; the lily on a stem of millimetres.
    assert_eq!(px("human"), 64);
    assert_eq!(px("lily"), 128);
    for name in builtin::names() {
        assert!([32, 64, 128].contains(&px(name)), "{name}: {}", px(name));
    }
}

/// The square-root fit of the sRGB curve the shaders use is within a quarter of an 8-bit step
/// of the standard curve, and clamps outside 0…1.
#[test]
fn the_srgb_fit_is_within_a_quarter_step_of_the_standard_curve() {
    let exact = |c: f32| {
        if c <= 0.003_130_8 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        }
    };
    let mut worst = 0f32;
    for i in 0..=10_000 {
        let c = i as f32 / 10_000.0;
        worst = worst.max((super::gpu::encode_srgb(c) - exact(c)).abs());
    }
    assert!(worst * 255.0 < 0.25, "{} of an 8-bit step", worst * 255.0);
    assert_eq!(super::gpu::encode_srgb(-1.0), 0.0);
    assert!((super::gpu::encode_srgb(2.0) - 1.0).abs() < 1e-4);
}

/// The floor's mesh covers every point short of its fade radius, flagged as shadowed exactly in
/// the inner square, and reaches little beyond the fade.
#[test]
fn the_floor_covers_everything_short_of_its_fade() {
    let (inner_m, fade_m) = (2.2, 5.5);
    let (vertices, indices) = super::passes::ground::ground_mesh(inner_m, fade_m);
    let inside = |p: glam::Vec2, [a, b, c]: [glam::Vec2; 3]| {
        let side = |u: glam::Vec2, v: glam::Vec2| (v - u).perp_dot(p - u);
        let (x, y, z) = (side(a, b), side(b, c), side(c, a));
        (x >= -1e-5 && y >= -1e-5 && z >= -1e-5) || (x <= 1e-5 && y <= 1e-5 && z <= 1e-5)
    };
    let triangles: Vec<([glam::Vec2; 3], f32)> = indices
        .chunks(3)
        .map(|t| {
            let v = |i: u32| vertices[i as usize];
            let corners = [0, 1, 2].map(|k| glam::Vec2::new(v(t[k])[0], v(t[k])[1]));
            // Every corner of a triangle carries the same flag: shadowed or not.
            assert_eq!(v(t[0])[2], v(t[1])[2]);
            assert_eq!(v(t[0])[2], v(t[2])[2]);
            (corners, v(t[0])[2])
        })
        .collect();
    // Points on a polar grid out to the fade radius: each on the floor, flagged as shadowed
    // exactly when it lies in the inner square.
    for r in 0..=40 {
        for a in 0..90 {
            let (sin, cos) = (a as f32 * 4f32.to_radians()).sin_cos();
            let p = glam::Vec2::new(cos, sin) * (fade_m * r as f32 / 40.0);
            let hits: Vec<f32> = triangles
                .iter()
                .filter(|(t, _)| inside(p, *t))
                .map(|&(_, flag)| flag)
                .collect();
            assert!(!hits.is_empty(), "{p} is not on the floor");
            let in_square = p.x.abs().max(p.y.abs()) < inner_m - 1e-3;
            let off_square = p.x.abs().max(p.y.abs()) > inner_m + 1e-3;
            if in_square {
                assert!(hits.iter().all(|&f| f == 1.0), "{p}");
            } else if off_square {
                assert!(hits.iter().all(|&f| f == 0.0), "{p}");
            }
        }
    }
    // Nothing reaches much beyond the fade (the polygon's corners).
    let far = vertices
        .iter()
        .map(|v| glam::Vec2::new(v[0], v[1]).length())
        .fold(0.0, f32::max);
    assert!(far < fade_m * 1.01, "{far}");
}

/// The human's, the lily's and the dog's bodies lie within their joints' balls and the bones
/// between them, as drawn, close up or tessellated for a video: [`BodyMesh::reach_radii_m`]
/// grows no ball, so their crop (and picture) is what it was. The rose's petals and leaves are
/// blades wider than their bones' tubes, so theirs grow; no ball ever shrinks.
#[test]
fn built_in_bodies_lie_within_their_joint_balls_and_bones() {
    for name in builtin::names() {
        let skeleton = builtin::load(name).unwrap().skeleton;
        for mesh in [
            BodyMesh::new(&skeleton),
            BodyMesh::for_view(&skeleton, 300.0),
        ] {
            let reach = mesh.reach_radii_m(&skeleton);
            for id in skeleton.ids() {
                let drawn = mesh.joint_radii_m[id.index()].max(skeleton.joint(id).radius_m);
                let joint = &skeleton.joint(id).name;
                let blade = name == "rose" && (joint.contains("petal") || joint.contains("leaf"));
                if blade {
                    assert!(reach[id.index()] >= drawn, "{name}: {joint}");
                } else {
                    assert_eq!(reach[id.index()], drawn, "{name}: {joint}");
                }
            }
        }
    }
}

/// Every vertex of `mesh` on `skeleton` posed at `positions`, `rotations`, moved as the vertex
/// shader moves it (the blend of its two joints' bone matrices).
fn skinned_positions(
    skeleton: &crate::skeleton::Skeleton,
    mesh: &BodyMesh,
    positions: &[Vec3],
    rotations: &[glam::Quat],
) -> Vec<Vec3> {
    let mut bones = vec![[0.0; 16]; skeleton.len()];
    super::mesh::bone_matrices(skeleton.rest_positions(), positions, rotations, &mut bones);
    mesh.vertices
        .iter()
        .map(|v| {
            let [a, b] = v
                .joints
                .map(|j| glam::Mat4::from_cols_array(&bones[j as usize]));
            (a * (1.0 - v.weight) + b * v.weight).transform_point3(Vec3::from(v.position))
        })
        .collect()
}

/// The pixels the body's bound gives hold every vertex of the skin seen from any side: the
/// built-in bodies, and an imported rig's own mesh, whose hands reach past its last joints, in
/// postures that raise and spread them.
#[test]
fn the_body_bound_holds_every_vertex_of_the_skin() {
    let human = builtin::load("human").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let rig = dir.path().join("mixamo_humanoid.glb");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/rigs/mixamo_humanoid.glb"),
        &rig,
    )
    .unwrap();
    let imported = crate::model::gltf_import::load(&rig, &human).unwrap();
    let rig_mesh = BodyMesh::from_skinned(&imported.model.skeleton, &imported.mesh);
    let mut bodies: Vec<(String, crate::model::file::Model, BodyMesh)> = builtin::names()
        .map(|name| {
            let model = builtin::load(name).unwrap();
            let mesh = BodyMesh::new(&model.skeleton);
            (name.to_owned(), model, mesh)
        })
        .collect();
    bodies.push(("mixamo rig".to_owned(), imported.model, rig_mesh));
    let size = UVec2::new(400, 300);
    for (name, model, mesh) in &bodies {
        let skeleton = &model.skeleton;
        let reach = mesh.reach_radii_m(skeleton);
        let mut postures: Vec<Vec<crate::pose::Layer>> = vec![Vec::new()];
        postures.extend(model.pool.postures().iter().map(|posture| {
            vec![crate::pose::Layer {
                posture: posture.name.clone(),
                extent: 1.0,
            }]
        }));
        for layers in &postures {
            let pose = model.pool.mix(skeleton, layers).unwrap();
            let posed = super::PosedJoints::new(skeleton, &pose);
            let skin = skinned_positions(skeleton, mesh, &posed.positions, &posed.rotations);
            for yaw_deg in [0.0f32, 20.0, 90.0, 200.0] {
                let camera = Camera::framing(skeleton, size, yaw_deg.to_radians());
                let (lo, hi) = super::camera::balls_rect_px(&camera, &posed.positions, &reach)
                    .expect("in front of the camera");
                for p in &skin {
                    let px = camera.project(*p).expect("in front of the camera");
                    assert!(
                        px.x >= lo.x as f32
                            && px.y >= lo.y as f32
                            && px.x <= hi.x as f32
                            && px.y <= hi.y as f32,
                        "{name} in {:?} from {yaw_deg}°: a vertex at {px} is outside {lo}..{hi}",
                        layers.first().map(|l| &l.posture)
                    );
                }
            }
        }
    }
}

/// The span of `points` in `camera`'s picture as shares of its width and height.
fn picture_span(camera: &Camera, points: &[Vec3]) -> Vec2 {
    let mut lo = Vec2::splat(f32::INFINITY);
    let mut hi = Vec2::splat(f32::NEG_INFINITY);
    for &p in points {
        let px = camera.project(p).expect("in front of the camera");
        lo = lo.min(px);
        hi = hi.max(px);
    }
    (hi - lo) / camera.viewport_px.as_vec2()
}

/// `pose` posed (forward kinematics from the root, as the pool mixes it) and set down as the dance
/// sets a body down: its lowest floor contact at the rest pose's height.
fn grounded(skeleton: &crate::skeleton::Skeleton, pose: &crate::pose::Pose) -> super::PosedJoints {
    let mut posed = super::PosedJoints::new(skeleton, pose);
    let rest = skeleton.rest_positions();
    let lowest = |p: &[Vec3]| {
        skeleton
            .contacts()
            .map(|c| p[c.index()].y)
            .fold(f32::INFINITY, f32::min)
    };
    let lift = lowest(rest) - lowest(&posed.positions);
    if lift.is_finite() {
        for p in &mut posed.positions {
            p.y += lift;
        }
    }
    posed
}

/// `render`'s default camera (the orbit) frames every built-in model alike, long and low or tall:
/// from every side of an orbit the body at rest spans 40–80 % of the picture's width or height
/// (whichever it fills more), from its widest side at least 55 %, on average over the orbit within
/// 1.4 times any other model's share; and every posture of its pool, set on the floor, stays
/// inside the picture. (The myriapod spanned 24–60 %, the others 66–75 %, before framing fitted
/// each model's silhouette.)
#[test]
fn the_orbit_frames_every_model_to_the_same_share() {
    let size = UVec2::new(640, 360);
    let orbit = |skeleton: &crate::skeleton::Skeleton, k: usize| {
        let time_s = k as f32 * super::camera::ORBIT_PERIOD_S / 12.0;
        Camera::preset(CameraPreset::Orbit, skeleton, size, time_s)
    };
    let mut failures = Vec::new();
    let mut means = Vec::new();
    for name in builtin::names() {
        let model = builtin::load(name).unwrap();
        let skeleton = &model.skeleton;
        let mesh = BodyMesh::new(skeleton);
        let rest = super::PosedJoints::rest(skeleton);
        let at_rest = skinned_positions(skeleton, &mesh, &rest.positions, &rest.rotations);
        let fills: Vec<f32> = (0..12)
            .map(|k| picture_span(&orbit(skeleton, k), &at_rest).max_element())
            .collect();
        eprintln!("{name}: fills {fills:.2?}");
        means.push((name, fills.iter().sum::<f32>() / fills.len() as f32));
        for (k, fill) in fills.iter().enumerate() {
            if !(0.4..=0.8).contains(fill) {
                failures.push(format!(
                    "{name}: {fill:.2} of the picture at {k}/12 of the orbit"
                ));
            }
        }
        let widest = fills.iter().copied().fold(0.0, f32::max);
        if widest < 0.55 {
            failures.push(format!("{name}: at most {widest:.2} of the picture"));
        }
        for posture in model.pool.postures() {
            let layers = [crate::pose::Layer {
                posture: posture.name.clone(),
                extent: 1.0,
            }];
            let pose = model.pool.mix(skeleton, &layers).unwrap();
            let posed = grounded(skeleton, &pose);
            let skin = skinned_positions(skeleton, &mesh, &posed.positions, &posed.rotations);
            for k in 0..12 {
                let camera = orbit(skeleton, k);
                let outside = skin.iter().find_map(|&p| {
                    let px = camera.project(p).expect("in front of the camera");
                    let inside = (0.0..=640.0).contains(&px.x) && (0.0..=360.0).contains(&px.y);
                    (!inside).then_some(px)
                });
                if let Some(px) = outside {
                    failures.push(format!(
                        "{name} in {} at {k}/12 of the orbit: a vertex at {px}",
                        posture.name
                    ));
                    break;
                }
            }
        }
    }
    let least = means.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    let most = means.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    if most.1 > 1.4 * least.1 {
        failures.push(format!("{most:.2?} on average, {least:.2?} only"));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A follow reaches a still goal without overshooting it, and the same times give the same path
/// whatever the frame rate: 30 and 240 updates a second agree at every shared instant.
#[test]
fn the_follow_settles_without_overshoot_at_any_frame_rate() {
    use super::camera::Follow;
    let goal = Vec2::new(1.0, -0.5);
    let run = |fps: u32| {
        let mut follow = Follow::new();
        follow.update(Vec2::ZERO, 0.0);
        (1..=3 * fps)
            .map(|k| follow.update(goal, f64::from(k) / f64::from(fps)))
            .collect::<Vec<_>>()
    };
    let slow = run(30);
    let fast = run(240);
    for (k, p) in slow.iter().enumerate() {
        assert!(
            (*p - fast[8 * k + 7]).length() < 1e-5,
            "{p} vs {}",
            fast[8 * k + 7]
        );
        // Along the way to the goal, never past it.
        assert!(p.x <= 1.0 + 1e-6 && p.y >= -0.5 - 1e-6, "{p}");
    }
    assert!((slow[slow.len() - 1] - goal).length() < 0.01);
    assert!(
        (slow[14] - goal).length() > 0.2,
        "half a second in it is still on its way"
    );
}

/// A follow jumps to its goal on its first update, after a long gap (a seek) and when time goes
/// back.
#[test]
fn the_follow_jumps_after_a_seek() {
    use super::camera::{FOLLOW_MAX_GAP_S, Follow};
    let mut follow = Follow::new();
    let a = Vec2::new(2.0, 1.0);
    assert_eq!(follow.update(a, 5.0), a);
    let b = Vec2::new(-1.0, 0.0);
    assert_ne!(follow.update(b, 5.1), b, "a short step follows smoothly");
    assert_eq!(follow.update(b, 5.1 + 2.0 * FOLLOW_MAX_GAP_S), b);
    assert_eq!(follow.update(a, 1.0), a);
}
