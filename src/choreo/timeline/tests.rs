//! Unit tests of the keyframe timeline: its file round trip, layers, styles and errors.

use super::*;

/// A timeline survives a save/load round trip, sorted by send time.
#[test]
fn round_trip() {
    let t = Timeline {
        model: "human".into(),
        song: Some(PathBuf::from("songs/a.mid")),
        keyframes: vec![
            Keyframe {
                time_s: 2.0,
                send_s: 1.8,
                layers: vec![Layer {
                    posture: "bow".into(),
                    extent: 0.5,
                }],
                style: Some(Style::Brisk),
                source: "override".into(),
            },
            Keyframe {
                time_s: 1.0,
                send_s: 0.75,
                layers: vec![
                    Layer {
                        posture: "raise_arms".into(),
                        extent: 1.0,
                    },
                    Layer {
                        posture: "bend_knees".into(),
                        extent: 1.25,
                    },
                ],
                style: None,
                source: String::new(),
            },
        ],
        ..Default::default()
    };
    let back = Timeline::parse(&t.to_toml(), Path::new("t.toml")).unwrap();
    let mut sorted = t.clone();
    sorted.sort();
    assert_eq!(back, sorted);
}

/// Bad keyframes are errors naming the line: extent out of range, send after landing, style typo.
#[test]
fn errors_name_the_line() {
    let bad = "model = \"human\"\n[[keyframes]]\ntime_s = 1.0\npostures = [\"bow:3\"]\n";
    let e = Timeline::parse(bad, Path::new("d.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("d.toml:4:") && e.contains("between 0 and 2"),
        "{e}"
    );
    let late = "model = \"human\"\n\n[[keyframes]]\ntime_s = 1.0\nsend_s = 2.0\npostures = []\n";
    let e = Timeline::parse(late, Path::new("d.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("d.toml:") && e.contains("send_s"), "{e}");
    let style = "model = \"human\"\n[[keyframes]]\ntime_s = 1.0\npostures = []\nstyle = \"brsk\"\n";
    let e = Timeline::parse(style, Path::new("d.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("did you mean `brisk`"), "{e}");
}
