//! Unit tests of the file helpers: line/column, "did you mean", and the atomic writer.

use super::*;

/// Line and column count from 1, across newlines.
#[test]
fn line_col_counts_from_one() {
    let text = "a = 1\nbb = 2\n";
    assert_eq!(line_col(text, 0), (1, 1));
    assert_eq!(line_col(text, 6), (2, 1));
    assert_eq!(line_col(text, 8), (2, 3));
}

/// A typo is matched to the nearest name; an unrelated word is not.
#[test]
fn nearest_suggests_typos_only() {
    let names = ["left_elbow", "right_elbow", "head"];
    assert_eq!(nearest("left_elbw", names).as_deref(), Some("left_elbow"));
    assert_eq!(nearest("pelvis", names), None);
    assert_eq!(edit_distance("humna", "human"), 1);
    assert_eq!(edit_distance("", "abc"), 3);
}

/// An atomic write replaces the file and leaves no temporary behind.
#[test]
fn write_atomic_replaces_and_cleans_up() {
    let dir = std::env::temp_dir().join(format!("pirouette-atomic-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    let path = dir.join("x.toml");
    write_atomic(&path, b"old").unwrap();
    write_atomic(&path, b"new").unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"new");
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    fs::remove_dir_all(&dir).unwrap();
}

/// A file written piece by piece (with a region filled in after a seek) replaces the target only
/// when committed; dropped before that, the old file stays and no temporary is left.
#[test]
fn atomic_file_commits_or_leaves_the_old_file() {
    use std::io::{Seek, SeekFrom};
    let dir = std::env::temp_dir().join(format!("pirouette-atomic-file-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    let path = dir.join("out.bin");
    write_atomic(&path, b"old").unwrap();
    let mut file = AtomicFile::create(&path).unwrap();
    file.write_all(b"head....tail").unwrap();
    drop(file);
    assert_eq!(fs::read(&path).unwrap(), b"old");
    let mut file = AtomicFile::create(&path).unwrap();
    file.write_all(b"head....tail").unwrap();
    file.seek(SeekFrom::Start(4)).unwrap();
    file.write_all(b"BODY").unwrap();
    assert_eq!(
        fs::read(&path).unwrap(),
        b"old",
        "not replaced before the commit"
    );
    file.commit().unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"headBODYtail");
    let names: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["out.bin"], "only the file itself is left");
    let _ = fs::remove_dir_all(&dir);
}
