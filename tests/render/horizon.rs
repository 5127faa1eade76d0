//! The floor's far edge is a level line across the picture, for every built-in model framed as
//! `pirouette render` frames it, from every preset: each column's topmost floor pixel lies within
//! a pixel of every other's. (The floor used to fade with the distance from its centre, a circle
//! that perspective draws as an arch peaking behind the model: a notch in the middle of every
//! frame.) The body is left out, so that every column shows the edge.

use glam::UVec2;
use pirouette::model::builtin;
use pirouette::render::mesh::BodyMesh;
use pirouette::render::renderer::{BACKGROUND, encode_srgb};
use pirouette::render::{Camera, CameraPreset, Offscreen, PosedJoints};

use super::standing_floor_y_m;

/// The pictures' size: `pirouette render`'s default 16:9, at three eighths.
const SIZE: UVec2 = UVec2::new(480, 270);

/// A channel further than this from the background's makes a pixel the floor's.
const FLOOR_LEVELS: u8 = 3;

/// The row of the topmost pixel of each column of `rgba` (`SIZE`) that differs from the
/// background by more than [`FLOOR_LEVELS`], if any.
fn far_edge_rows(rgba: &[u8]) -> Vec<Option<usize>> {
    let (w, h) = (SIZE.x as usize, SIZE.y as usize);
    let background = BACKGROUND.map(|c| (255.0 * encode_srgb(c)).round() as u8);
    (0..w)
        .map(|x| {
            (0..h).find(|&y| {
                let i = 4 * (y * w + x);
                (0..3).any(|c| rgba[i + c].abs_diff(background[c]) > FLOOR_LEVELS)
            })
        })
        .collect()
}

/// Every built-in model's floor, seen from the orbit (two moments), the front and the side,
/// ends in a far edge whose height varies by at most one pixel across the picture.
#[test]
fn the_floors_far_edge_is_level() {
    for name in builtin::names() {
        let model = builtin::load(name).unwrap();
        let skeleton = &model.skeleton;
        // The floor alone: a body of one empty triangle still casts its joints' shadow.
        let mut mesh = BodyMesh::new(skeleton);
        mesh.capsule_indices = vec![0, 0, 0];
        mesh.blade_indices = vec![0, 0, 0];
        let mut target = Offscreen::with_mesh(skeleton, mesh, SIZE, 1, false)
            .unwrap_or_else(|e| panic!("needs a GPU adapter (CI installs lavapipe): {e}"));
        let posed = PosedJoints::rest(skeleton);
        let floor_y_m = standing_floor_y_m(skeleton, &posed);
        for (preset, time_s) in [
            (CameraPreset::Orbit, 0.0),
            (CameraPreset::Orbit, 7.0),
            (CameraPreset::Front, 0.0),
            (CameraPreset::Side, 0.0),
        ] {
            let camera = Camera::preset(preset, skeleton, SIZE, time_s);
            let rgba = target.render(&posed.scene(floor_y_m), &camera).unwrap();
            let rows = far_edge_rows(rgba);
            let found: Vec<usize> = rows.iter().flatten().copied().collect();
            assert_eq!(
                found.len(),
                rows.len(),
                "{name} {preset:?} at {time_s} s: some columns show no floor"
            );
            let (top, bottom) = (found.iter().min().unwrap(), found.iter().max().unwrap());
            if bottom - top > 1 {
                let out =
                    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/snapshots");
                std::fs::create_dir_all(&out).unwrap();
                let seen = out.join(format!("horizon_{name}_{preset:?}_{time_s}.png"));
                image::save_buffer(&seen, rgba, SIZE.x, SIZE.y, image::ExtendedColorType::Rgba8)
                    .unwrap();
            }
            assert!(
                bottom - top <= 1,
                "{name} {preset:?} at {time_s} s: the far edge runs from row {top} to row \
                 {bottom}: {rows:?}"
            );
        }
    }
}
