//! Unit tests of the import window's state: a motion file's key poses become postures, all
//! chosen at first; a file that is not a motion is one clear error naming it.

use super::*;

/// Only BVH and VMD files are motions, whatever the case of their extension.
#[test]
fn motions_are_told_by_their_extension() {
    assert!(is_motion_path(Path::new("dance.BVH")));
    assert!(is_motion_path(Path::new("a/b/dance.vmd")));
    assert!(!is_motion_path(Path::new("song.mid")));
    assert!(!is_motion_path(Path::new("noext")));
}
