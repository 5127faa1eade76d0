//! Tests of user pools: a saved posture comes back, and saving again replaces it.

use super::*;
use crate::model::builtin;
use crate::pose::Posture;

/// A saved user posture reloads with the same rotations, and saving again replaces it in place.
#[test]
fn user_pool_round_trip() {
    let model = builtin::load("human").unwrap();
    let s = &model.skeleton;
    let dir = std::env::temp_dir().join(format!("pirouette-pool-{}", std::process::id()));
    let path = path_for(&dir, "human");
    let _ = std::fs::remove_file(&path);
    let pose = model.pool.get("bow").unwrap().to_pose(s, 0.7);
    let posture = Posture::from_pose("my_bow", &pose, 1e-4);
    save_posture(&path, s, posture.clone()).unwrap();
    let pool = load(&path, s).unwrap();
    assert_eq!(pool.get("my_bow").unwrap().rotations, posture.rotations);
    let smaller = Posture::from_pose(
        "my_bow",
        &model.pool.get("bow").unwrap().to_pose(s, 0.2),
        1e-4,
    );
    save_posture(&path, s, smaller.clone()).unwrap();
    let pool = load(&path, s).unwrap();
    assert_eq!(pool.len(), 1);
    assert_eq!(pool.get("my_bow").unwrap().rotations, smaller.rotations);
    std::fs::remove_dir_all(&dir).unwrap();
}
