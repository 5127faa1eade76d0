//! Snapshot tests of the renderer: a fixed pose seen by a fixed camera, rendered offscreen and
//! compared with a stored image in `tests/data/snapshots/`, one per kind of body (a human of
//! capsules, a lily of tubes and petals, a quadruped, a rose; the human again with joint balls),
//! and a test that the comparison rejects the human with one hand moved 5 cm.
//!
//! Tolerance ([`compare`]): a pixel differs when one of its channels is more than
//! [`CHANNEL_TOLERANCE`] (of 255) off, and it is displaced when, besides, no pixel of the other
//! picture within one pixel of it has its colour. Another rasteriser's rounding and edge coverage
//! differ in thin lines along edges, spread over the picture, and move an edge by a pixel at
//! most; a moved limb or a changed colour differs in a patch. So at most [`DIFFERING_SHARE`] of
//! all pixels may differ, the mean absolute channel difference must stay under
//! [`MEAN_TOLERANCE`], and no [`BLOCK_PX`]-square of the picture may hold more than
//! [`BLOCK_LIMIT`] displaced pixels (a hand moved 5 cm displaces 28 to 140 in one). Made on Mesa
//! lavapipe (what CI installs), where a picture comes out the same as its snapshot.
//! After a deliberate change of the look, rewrite the images with
//! `PIROUETTE_UPDATE_SNAPSHOTS=1 cargo test --test render` and look at every one. A failing test
//! writes what it saw to `target/snapshots/NAME.png`.

use std::path::PathBuf;

use glam::{UVec2, Vec3};
use pirouette::render::{Camera, Offscreen, Renderer, Scene, TextureTarget, required_limits};

use super::{HUMAN_POSE, SIZE, load, posed, read_texture, standing_floor_y_m};

/// A channel further off than this makes a pixel differ.
const CHANNEL_TOLERANCE: u8 = 24;
/// Share of pixels allowed to differ.
const DIFFERING_SHARE: f64 = 0.005;
/// Largest mean absolute channel difference.
const MEAN_TOLERANCE: f64 = 1.0;
/// Side of the squares in which displaced pixels are counted, pixels.
const BLOCK_PX: usize = 16;
/// Most displaced pixels allowed in any square of [`BLOCK_PX`].
const BLOCK_LIMIT: usize = 12;

/// How a picture differs from the stored one.
#[derive(Clone, Copy, Debug)]
struct Difference {
    /// Share of the pixels with a channel more than [`CHANNEL_TOLERANCE`] off.
    share: f64,
    /// Mean absolute channel difference, levels.
    mean: f64,
    /// The most displaced pixels (differing from every pixel around them in the other picture)
    /// in one square of [`BLOCK_PX`], and that square's top-left corner.
    densest: (usize, UVec2),
}

impl Difference {
    /// Whether the two pictures are the same within the tolerance.
    fn accepted(&self) -> bool {
        self.share <= DIFFERING_SHARE
            && self.mean <= MEAN_TOLERANCE
            && self.densest.0 <= BLOCK_LIMIT
    }
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (count, at) = self.densest;
        write!(
            f,
            "{:.2} % of pixels differ (allowed {:.2} %), mean difference {:.2} (allowed \
             {MEAN_TOLERANCE}), {count} displaced pixels in the {BLOCK_PX}-pixel square at \
             {at} (allowed {BLOCK_LIMIT})",
            100.0 * self.share,
            100.0 * DIFFERING_SHARE,
            self.mean,
        )
    }
}

/// How `seen` differs from `stored`, both RGBA pictures of `size` (alpha ignored).
fn compare(seen: &[u8], stored: &[u8], size: UVec2) -> Difference {
    let (w, h) = (size.x as usize, size.y as usize);
    assert_eq!(seen.len(), w * h * 4, "seen: not a picture of {size}");
    assert_eq!(stored.len(), w * h * 4, "stored: not a picture of {size}");
    let pixel = |picture: &[u8], x: usize, y: usize| {
        let i = 4 * (y * w + x);
        [picture[i], picture[i + 1], picture[i + 2]]
    };
    let distance = |a: [u8; 3], b: [u8; 3]| (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
    // Whether `picture`'s pixels around (x, y) are all further than the tolerance from `colour`.
    let unlike_around = |picture: &[u8], x: usize, y: usize, colour: [u8; 3]| {
        let (xs, ys) = (
            x.saturating_sub(1)..=(x + 1).min(w - 1),
            y.saturating_sub(1)..(y + 2).min(h),
        );
        ys.flat_map(|v| xs.clone().map(move |u| (u, v)))
            .all(|(u, v)| distance(pixel(picture, u, v), colour) > CHANNEL_TOLERANCE)
    };
    let mut differing = 0;
    let mut displaced = vec![0usize; w * h];
    let mut total_diff = 0u64;
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (pixel(seen, x, y), pixel(stored, x, y));
            total_diff += (0..3).map(|c| u64::from(a[c].abs_diff(b[c]))).sum::<u64>();
            if distance(a, b) > CHANNEL_TOLERANCE {
                differing += 1;
                displaced[y * w + x] =
                    usize::from(unlike_around(stored, x, y, a) || unlike_around(seen, x, y, b));
            }
        }
    }
    // Summed-area table: `sums[(y·(w+1)) + x]` counts displaced pixels above and left of (x, y).
    let mut sums = vec![0usize; (w + 1) * (h + 1)];
    for y in 0..h {
        let mut row = 0;
        for x in 0..w {
            row += displaced[y * w + x];
            sums[(y + 1) * (w + 1) + x + 1] = sums[y * (w + 1) + x + 1] + row;
        }
    }
    let at = |x: usize, y: usize| sums[y * (w + 1) + x];
    let block = BLOCK_PX.min(w).min(h);
    let mut densest = (0, UVec2::ZERO);
    for y in 0..=h - block {
        for x in 0..=w - block {
            let count = at(x + block, y + block) + at(x, y) - at(x + block, y) - at(x, y + block);
            if count > densest.0 {
                densest = (count, UVec2::new(x as u32, y as u32));
            }
        }
    }
    let pixels = w * h;
    Difference {
        share: differing as f64 / pixels as f64,
        mean: total_diff as f64 / (pixels * 3) as f64,
        densest,
    }
}

/// The stored snapshot `name`, as RGBA bytes.
fn stored_snapshot(name: &str) -> Vec<u8> {
    let stored = snapshot_path(name);
    let expected = image::open(&stored)
        .unwrap_or_else(|e| {
            panic!(
                "{}: cannot read the stored snapshot ({e}); make it with \
                 PIROUETTE_UPDATE_SNAPSHOTS=1",
                stored.display()
            )
        })
        .to_rgba8();
    assert_eq!(expected.dimensions(), (SIZE.x, SIZE.y), "{name}: size");
    expected.into_raw()
}

/// Where the stored snapshot `name` lives.
fn snapshot_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/snapshots")
        .join(format!("{name}.png"))
}

/// How a snapshot is rendered.
#[derive(Clone, Copy, PartialEq)]
enum Via {
    /// [`Offscreen`] on the default adapter (lavapipe in CI).
    Offscreen,
    /// The studio's [`TextureTarget`] on an OpenGL device (no view formats: the bytes are
    /// copied out of the sRGB texture), read back through the texture egui would sample.
    StudioViewOnGl,
}

/// A snapshot to draw: a model in postures, seen from a yaw.
#[derive(Clone, Copy)]
struct Shot<'a> {
    /// A built-in model's name or a test rig's file name (see [`load`]).
    model: &'a str,
    /// Postures and their extents.
    postures: &'a [(&'a str, f32)],
    /// The camera's yaw, degrees.
    yaw_deg: f32,
    /// Whether the joints are drawn as balls.
    joints: bool,
}

/// Renders `shot` through `via`; returns the picture and the adapter that drew it.
fn render(via: Via, shot: Shot<'_>) -> (Vec<u8>, String) {
    let (model, body) = load(shot.model);
    let skeleton = &model.skeleton;
    let posed = posed(&model, shot.postures);
    let floor_y_m = standing_floor_y_m(skeleton, &posed);
    let camera = Camera::framing(skeleton, SIZE, shot.yaw_deg.to_radians());
    match via {
        Via::Offscreen => {
            let mut target = match Offscreen::with_mesh(skeleton, body, SIZE, 4, shot.joints) {
                Ok(t) => t,
                Err(e) => panic!("snapshot tests need a GPU adapter (CI installs lavapipe): {e}"),
            };
            let rgba = target
                .render(&posed.scene(floor_y_m), &camera)
                .unwrap()
                .to_vec();
            (rgba, target.adapter().to_owned())
        }
        Via::StudioViewOnGl => {
            studio_view_on_gl(skeleton, &posed.scene(floor_y_m), &camera, shot.joints)
        }
    }
}

/// Renders `shot` offscreen and compares it with the stored snapshot `name`.
fn snapshot(name: &str, model: &str, postures: &[(&str, f32)], yaw_deg: f32, joints: bool) {
    let shot = Shot {
        model,
        postures,
        yaw_deg,
        joints,
    };
    snapshot_via(Via::Offscreen, name, shot);
}

/// Renders `shot` through `via` and compares it with the stored snapshot `name` (or, with
/// `PIROUETTE_UPDATE_SNAPSHOTS` set, stores it as that snapshot).
fn snapshot_via(via: Via, name: &str, shot: Shot<'_>) {
    let (rgba, adapter) = render(via, shot);
    if std::env::var_os("PIROUETTE_UPDATE_SNAPSHOTS").is_some() {
        let stored = snapshot_path(name);
        std::fs::create_dir_all(stored.parent().unwrap()).unwrap();
        image::save_buffer(
            &stored,
            &rgba,
            SIZE.x,
            SIZE.y,
            image::ExtendedColorType::Rgba8,
        )
        .unwrap();
        eprintln!("{name}: wrote {} on {adapter}", stored.display());
        return;
    }
    let difference = compare(&rgba, &stored_snapshot(name), SIZE);
    if !difference.accepted() {
        let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/snapshots");
        std::fs::create_dir_all(&out).unwrap();
        let seen = out.join(format!("{name}.png"));
        image::save_buffer(
            &seen,
            &rgba,
            SIZE.x,
            SIZE.y,
            image::ExtendedColorType::Rgba8,
        )
        .unwrap();
        panic!(
            "{name}: {difference}; rendered on {adapter}; what was seen: {}",
            seen.display()
        );
    }
}

/// Renders `scene` as the studio's viewport does, on an OpenGL adapter (Mesa's llvmpipe in CI),
/// and reads back the bytes egui would show.
fn studio_view_on_gl(
    skeleton: &pirouette::skeleton::Skeleton,
    scene: &Scene<'_>,
    camera: &Camera,
    joints: bool,
) -> (Vec<u8>, String) {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = wgpu::Backends::GL;
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))
        .unwrap_or_else(|e| panic!("no OpenGL adapter (CI installs Mesa's libgl1-mesa-dri): {e}"));
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: required_limits(&adapter),
        ..Default::default()
    }))
    .unwrap();
    assert!(Renderer::supported_by(&device));
    let mut renderer = Renderer::new(
        &device,
        skeleton,
        TextureTarget::renderer_settings(4, joints),
    );
    let target = TextureTarget::new(&device, SIZE, 4);
    target.render(&device, &queue, &mut renderer, scene, camera);
    let rgba = read_texture(&device, &queue, target.texture());
    let info = adapter.get_info();
    (rgba, format!("{} on {:?}", info.name, info.backend))
}

/// The studio's viewport on OpenGL (the `WGPU_BACKEND=gl` path, where textures cannot be viewed
/// in another format) shows what the offscreen renderer draws: the human snapshot again.
#[test]
fn human_snapshot_through_the_studio_view_on_gl() {
    snapshot_via(Via::StudioViewOnGl, "human", HUMAN_SHOT);
}

/// The human snapshot's shot: [`HUMAN_POSE`] seen three-quarter front.
const HUMAN_SHOT: Shot<'static> = Shot {
    model: "human",
    postures: HUMAN_POSE,
    yaw_deg: 30.0,
    joints: false,
};

/// The human, arms raised halfway and knees bent, seen three-quarter front.
#[test]
fn human_snapshot() {
    snapshot_via(Via::Offscreen, "human", HUMAN_SHOT);
}

/// The human in a star, from the front, with its joints drawn as balls for posing.
#[test]
fn human_joints_snapshot() {
    snapshot("human_joints", "human", &[("star", 1.0)], 0.0, true);
}

/// The lily with open petals and raised leaves, three-quarter front.
#[test]
fn lily_snapshot() {
    snapshot(
        "lily",
        "lily",
        &[("petals_open", 1.0), ("leaves_up", 0.7), ("sway_left", 0.5)],
        25.0,
        false,
    );
}

/// The dog in a play bow, from its left side and a little in front.
#[test]
fn quadruped_snapshot() {
    snapshot(
        "quadruped",
        "quadruped",
        &[("play_bow", 1.0), ("wag_left", 1.0)],
        60.0,
        false,
    );
}

/// The rose in full bloom, three-quarter front.
#[test]
fn rose_snapshot() {
    snapshot("rose", "rose", &[("full_bloom", 1.0)], 30.0, false);
}

/// An imported rig (Mixamo names, built in Blender) drawn with its own box mesh, skinned: the
/// human's "star" preset retargeted onto it.
#[test]
fn imported_rig_snapshot() {
    snapshot(
        "mixamo_rig",
        "mixamo_humanoid.glb",
        &[("star", 1.0)],
        20.0,
        false,
    );
}

/// The joints `root` and every joint beyond it, in the skeleton of `model`.
fn subtree(skeleton: &pirouette::skeleton::Skeleton, root: &str) -> Vec<usize> {
    let root = skeleton
        .find(root)
        .unwrap_or_else(|| panic!("no joint {root}"));
    skeleton
        .ids()
        .filter(|&id| {
            let mut at = Some(id);
            while let Some(j) = at {
                if j == root {
                    return true;
                }
                at = skeleton.parent(j);
            }
            false
        })
        .map(|id| id.index())
        .collect()
}

/// The comparison the snapshots use rejects the human snapshot's pose with one hand moved 5 cm:
/// either hand (the wrist and every joint beyond it) shifted up or across the picture, while the
/// same pose unmoved passes.
#[test]
fn a_hand_moved_5_cm_fails_the_human_snapshot() {
    let (model, body) = load(HUMAN_SHOT.model);
    let skeleton = &model.skeleton;
    let posed = posed(&model, HUMAN_SHOT.postures);
    let floor_y_m = standing_floor_y_m(skeleton, &posed);
    let camera = Camera::framing(skeleton, SIZE, HUMAN_SHOT.yaw_deg.to_radians());
    let mut target = Offscreen::with_mesh(skeleton, body, SIZE, 4, HUMAN_SHOT.joints)
        .unwrap_or_else(|e| panic!("needs a GPU adapter (CI installs lavapipe): {e}"));
    let stored = stored_snapshot("human");
    let unmoved = target.render(&posed.scene(floor_y_m), &camera).unwrap();
    let difference = compare(unmoved, &stored, SIZE);
    assert!(difference.accepted(), "unmoved: {difference}");
    let right = (camera.target - camera.eye()).cross(Vec3::Y).normalize();
    for side in ["left", "right"] {
        let hand = subtree(skeleton, &format!("{side}_wrist"));
        for (towards, direction) in [("up", Vec3::Y), ("across", right)] {
            let mut moved = posed.clone();
            for &i in &hand {
                moved.positions[i] += 0.05 * direction;
            }
            let rgba = target.render(&moved.scene(floor_y_m), &camera).unwrap();
            let difference = compare(rgba, &stored, SIZE);
            assert!(
                !difference.accepted(),
                "the {side} hand moved 5 cm {towards} passes: {difference}"
            );
        }
    }
}

/// The comparison forgives an edge moved by one pixel, as another rasteriser's coverage moves
/// it, and rejects the same square moved by six pixels, as a hand moved 5 cm moves: a bright
/// 12-pixel square on the background, drawn three times.
#[test]
fn the_comparison_forgives_an_edge_moved_a_pixel_but_not_six() {
    let square_at = |x0: usize| {
        let mut rgba = [20u8, 22, 28, 255].repeat((SIZE.x * SIZE.y) as usize);
        for y in 140..152 {
            for x in x0..x0 + 12 {
                let i = 4 * (y * SIZE.x as usize + x);
                rgba[i..i + 3].copy_from_slice(&[230, 180, 150]);
            }
        }
        rgba
    };
    let stored = square_at(200);
    let by_one = compare(&square_at(201), &stored, SIZE);
    assert!(by_one.accepted(), "moved a pixel: {by_one}");
    assert_eq!(by_one.densest.0, 0, "moved a pixel: {by_one}");
    let by_six = compare(&square_at(206), &stored, SIZE);
    assert!(!by_six.accepted(), "moved six pixels: {by_six}");
}
