//! Tests of key maps: the default layout, key names, and the file format's round trip and errors.

use super::*;
use crate::model::builtin;

/// The default layout maps the pool in order onto two octaves from middle C, velocity to extent
/// 0.4–1.6.
#[test]
fn default_layout_covers_two_octaves_from_middle_c() {
    let model = builtin::load("human").unwrap();
    let map = KeyMap::default_for(&model.pool);
    let n = model.pool.len().min(DEFAULT_KEY_SPAN);
    for k in 0..n {
        assert_eq!(map.binding(60 + k as u8).unwrap().posture, k);
    }
    assert_eq!(map.binding(59), None);
    assert_eq!(map.binding(60 + n as u8), None);
    assert_eq!(map.bindings().count(), n);
    // A small pool fills only its share of the two octaves.
    let lily = builtin::load("lily").unwrap();
    assert_eq!(
        KeyMap::default_for(&lily.pool).bindings().count(),
        lily.pool.len().min(24)
    );
    let b = map.binding(60).unwrap();
    assert!((map.extent(b, 127) - 1.6).abs() < 1e-6);
    assert!((map.extent(b, 1) - 0.4).abs() < 1e-6);
}

/// Key names parse (sharps, flats, octave −1) and every key number's name reads back as it.
#[test]
fn key_names() {
    assert_eq!(parse_key_name("C4"), Some(60));
    assert_eq!(parse_key_name("F#3"), Some(54));
    assert_eq!(parse_key_name("Bb5"), Some(82));
    assert_eq!(parse_key_name("C-1"), Some(0));
    assert_eq!(parse_key_name("H2"), None);
    for k in 0..=127 {
        assert_eq!(parse_key_name(&key_name(k)), Some(k));
    }
}

/// A key-map file reads back as written, and a misspelt posture's error names its line and a fix.
#[test]
fn file_round_trips_and_errors_name_the_line() {
    let model = builtin::load("human").unwrap();
    let path = Path::new("keys.toml");
    let text = "first_key = 0\n[[keys]]\nkey = \"D4\"\nposture = \"bow\"\nextent = 1.5\n";
    let map = KeyMap::parse(text, path, &model.pool).unwrap();
    let bow = model
        .pool
        .postures()
        .iter()
        .position(|p| p.name == "bow")
        .unwrap();
    assert_eq!(
        map.binding(62),
        Some(KeyBinding {
            posture: bow,
            extent: Some(1.5)
        })
    );
    assert_eq!(map.bindings().count(), 1);
    let back = KeyMap::parse(&map.to_toml(&model.pool), path, &model.pool).unwrap();
    assert_eq!(back, map);
    let err =
        KeyMap::parse("[[keys]]\nkey = 61\nposture = \"bwo\"\n", path, &model.pool).unwrap_err();
    let msg = err.to_string();
    assert!(msg.starts_with("keys.toml:3:"), "{msg}");
    assert!(msg.contains("did you mean `bow`"), "{msg}");
}

/// `[[steps]]` binds keys to the model's steps (in place of a posture), `tempo_bpm` sets the live
/// beat, both read back from `to_toml`, and a misspelt step names its line and the nearest step.
#[test]
fn step_keys_bind_steps_and_round_trip() {
    let model = builtin::load("human").unwrap();
    let footwork = model.footwork.as_deref();
    let path = Path::new("steps.toml");
    let text = "tempo_bpm = 96.0\n\n[[steps]]\nkey = 60\nstep = \"side_step\"\n\n[[steps]]\nkey = \"C3\"\nstep = \"box_step\"\n";
    let map = KeyMap::parse_with(text, path, &model.pool, footwork).unwrap();
    let fw = footwork.unwrap();
    assert_eq!(map.step_binding(60), fw.step_index("side_step"));
    assert_eq!(map.step_binding(48), fw.step_index("box_step"));
    assert_eq!(
        map.binding(60),
        None,
        "the step replaced the default posture"
    );
    assert_eq!(map.binding(61).map(|b| b.posture), Some(1));
    assert_eq!(map.tempo_bpm, 96.0);
    let back = KeyMap::parse_with(&map.to_toml(&model.pool), path, &model.pool, footwork).unwrap();
    assert_eq!(back, map);

    let bad = "[[steps]]\nkey = 50\nstep = \"side_stpe\"\n";
    let e = KeyMap::parse_with(bad, path, &model.pool, footwork)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("steps.toml:3:"), "{e}");
    assert!(e.contains("did you mean `side_step`"), "{e}");
    let e = KeyMap::parse(text, path, &model.pool)
        .unwrap_err()
        .to_string();
    assert!(e.contains("this model has no steps"), "{e}");
}
