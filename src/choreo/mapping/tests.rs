//! Unit tests of the mapping format: the documented example, round trips, and errors that name
//! the line with a suggestion.

use super::*;
use crate::model::builtin;
use crate::model::file::Model;

/// The TOML example of `format.rs`'s module docs, taken from the source so that docs and tests
/// agree.
fn doc_example() -> String {
    let source = include_str!("format.rs");
    let mut inside = false;
    let mut out = String::new();
    for line in source.lines() {
        let Some(doc) = line.strip_prefix("//!") else {
            continue;
        };
        let doc = doc.strip_prefix(' ').unwrap_or(doc);
        if doc.starts_with("```toml") {
            inside = true;
        } else if doc.starts_with("```") && inside {
            break;
        } else if inside {
            out.push_str(doc);
            out.push('\n');
        }
    }
    out
}

fn human() -> Model {
    builtin::load("human").unwrap()
}

fn error(text: &str) -> String {
    MappingRules::parse(text, Path::new("m.map.toml"), Some(&human()))
        .unwrap_err()
        .to_string()
}

/// The documented example parses against the human's pool, with every kind of rule in it.
#[test]
fn doc_example_parses() {
    let text = doc_example();
    assert!(text.contains("[[overrides]]"), "{text}");
    let rules = MappingRules::parse(&text, Path::new("doc.map.toml"), Some(&human())).unwrap();
    let kinds: Vec<&str> = rules.rules.iter().map(|r| r.event.kind_name()).collect();
    for kind in EVENT_KINDS {
        assert!(kinds.contains(&kind), "{kind} missing from {kinds:?}");
    }
    assert_eq!(rules.max_run, Some(4));
    assert!(rules.repeats.copy && rules.repeats.mirror_alternate);
    assert_eq!(rules.sections.len(), 2);
    assert_eq!(rules.rules[0].moves.len(), 3);
    assert_eq!(rules.rules[0].moves[1].len(), 2);
    assert_eq!(
        rules.rules[0].extent,
        Extent::Velocity { range: [0.8, 1.3] }
    );
    assert_eq!(
        rules.overrides[0].at,
        OverrideTime::Beat { bar: 9, beat: 1 }
    );
    assert!(rules.overrides[1].layers.is_empty());
    let note = &rules.rules[2];
    assert_eq!(
        note.event,
        Event::Note {
            channel: Channel::new(0),
            pitch: [72, 127],
            min_velocity: 40
        }
    );
    assert_eq!(note.bars, Some([9, 16]));
    let last = rules.rules.last().unwrap();
    assert!(!last.snap);
    assert_eq!(last.per_beat, 2);
}

/// Rules written out read back equal, and writing them again gives the same text.
#[test]
fn round_trip() {
    let rules = MappingRules::parse(&doc_example(), Path::new("doc.map.toml"), None).unwrap();
    let text = rules.to_toml();
    let back = MappingRules::parse(&text, Path::new("back.map.toml"), Some(&human())).unwrap();
    assert_eq!(back, rules);
    assert_eq!(back.to_toml(), text);
}

/// A misspelt posture is an error at its line and column, suggesting the pool's nearest name.
#[test]
fn posture_typo_names_line_and_suggests() {
    let text = "[[rules]]\non = \"beat\"\npostures = [\"raise_arm\"]\n";
    let e = error(text);
    assert!(e.starts_with("m.map.toml:3:13:"), "{e}");
    assert!(e.contains("did you mean `raise_arms`"), "{e}");
    let cycle = "[[rules]]\non = \"beat\"\ncycle = [\"bow\", \"star + bend_kneez:0.5\"]\n";
    let e = error(cycle);
    assert!(
        e.starts_with("m.map.toml:3:") && e.contains("`bend_knees`"),
        "{e}"
    );
    let other = "model = \"lily\"\n[[rules]]\non = \"beat\"\npostures = [\"petals_open\"]\n";
    let e = error(other);
    assert!(e.contains("for model `lily`, not `human`"), "{e}");
    // Without a model, names are not checked.
    MappingRules::parse(text, Path::new("m.map.toml"), None).unwrap();
}

/// Keys that do not fit the rule's event, unknown events, styles and drum kinds are errors that
/// name the line; so are contradictory or out-of-range settings.
#[test]
fn bad_rules_name_the_line() {
    let cases: [(&str, &str, &str); 12] = [
        (
            "[[rules]]\non = \"beat\"\npitch = [1, 2]\npostures = []\n",
            ":3:",
            "`pitch` does not apply",
        ),
        (
            "[[rules]]\non = \"downbeet\"\npostures = []\n",
            ":2:",
            "did you mean `downbeat`",
        ),
        (
            "[[rules]]\non = \"beat\"\npostures = []\nstyle = \"brsk\"\n",
            ":4:",
            "did you mean `brisk`",
        ),
        (
            "[[rules]]\non = \"drum\"\nkind = \"snar\"\npostures = []\n",
            ":3:",
            "did you mean `snare`",
        ),
        (
            "[[rules]]\non = \"drum\"\npostures = []\n",
            ":1:",
            "needs `kind`",
        ),
        (
            "[[rules]]\non = \"note\"\nchannel = 17\npostures = []\n",
            ":3:",
            "channel must be 1–16",
        ),
        (
            "[[rules]]\non = \"note\"\npitch = [80, 60]\npostures = []\n",
            ":3:",
            "lowest first",
        ),
        (
            "[[rules]]\non = \"beat\"\npostures = [\"bow\"]\ncycle = [\"star\"]\n",
            ":4:",
            "not both",
        ),
        ("[[rules]]\non = \"beat\"\n", ":1:", "needs `postures`"),
        (
            "[[rules]]\non = \"beat\"\npostures = []\nvelocity_range = [0.1, 1.0]\n",
            ":4:",
            "needs `extent = \"velocity\"`",
        ),
        (
            "[[rules]]\non = \"beat\"\npostures = []\nevery = 0\n",
            ":4:",
            "every must be at least 1",
        ),
        (
            "[[rules]]\nname = \"override\"\non = \"beat\"\npostures = []\n",
            ":2:",
            "reserved",
        ),
    ];
    for (text, at, message) in cases {
        let e = error(text);
        assert!(
            e.starts_with("m.map.toml") && e.contains(at) && e.contains(message),
            "{text:?}: {e}"
        );
    }
}

/// Overrides land at a bar and beat or at a time, never both; unknown keys anywhere are errors.
#[test]
fn bad_overrides_and_keys_name_the_line() {
    let both = "[[overrides]]\nbar = 2\ntime_s = 1.0\npostures = []\n";
    assert!(error(both).contains(":3:") && error(both).contains("not both"));
    let none = "[[overrides]]\npostures = [\"bow\"]\n";
    assert!(error(none).contains("needs `bar`"));
    let zero = "[[overrides]]\nbar = 0\npostures = []\n";
    assert!(error(zero).contains(":2:") && error(zero).contains("from 1"));
    let typo = "max_rn = 3\n";
    let e = error(typo);
    assert!(
        e.starts_with("m.map.toml:1:") && e.contains("max_rn"),
        "{e}"
    );
    let section = "[[sections]]\nmin_energy = 3.0\nmax_energy = 1.0\n";
    assert!(error(section).contains("above max_energy"));
}

/// A song's mapping is `NAME.map.toml` beside it; a mix writes and reads back with ` + `.
#[test]
fn paths_and_mixes() {
    assert_eq!(
        mapping_path_for(Path::new("songs/waltz_34.mid")),
        PathBuf::from("songs/waltz_34.map.toml")
    );
    assert_eq!(find_mapping(Path::new("no/such/song.mid")), None);
    let mix = parse_mix("star + bend_knees:0.5").unwrap();
    assert_eq!(mix.len(), 2);
    assert_eq!(format_mix(&mix), "star + bend_knees:0.5");
    assert!(parse_mix("").is_err());
    assert_eq!(parse_drum_kind("hi_hat"), Ok(DrumKind::HiHat));
    assert_eq!(parse_drum_kind("hihat"), Ok(DrumKind::HiHat));
    assert_eq!(drum_kind_name(DrumKind::OtherPercussion), "other");
}

/// Velocity extents map 0 and 127 onto the range's ends; energy ranges include their ends.
#[test]
fn extents_and_energy_ranges() {
    let e = Extent::Velocity { range: [0.5, 1.5] };
    assert_eq!(e.factor(0), 0.5);
    assert_eq!(e.factor(127), 1.5);
    assert_eq!(Extent::Constant(1.2).factor(3), 1.2);
    let r = EnergyRange {
        min: Some(1.0),
        max: Some(2.0),
    };
    assert!(r.contains(1.0) && r.contains(2.0) && !r.contains(2.01));
    assert!(EnergyRange::default().contains(0.0));
}

/// `check_postures` names the rule (by number and name) or override that uses an unknown posture.
#[test]
fn check_postures_names_the_place() {
    let pool = human().pool;
    let mut rules = MappingRules::default();
    rules.rules.push(Rule {
        name: Some("arms".into()),
        ..Rule::new(
            Event::Beat {
                every: 1,
                offset: 0,
            },
            vec![vec![Layer {
                posture: "raise_armz".into(),
                extent: 1.0,
            }]],
        )
    });
    let e = rules.check_postures(&pool).unwrap_err().to_string();
    assert!(
        e.starts_with("rule 1 (arms):") && e.contains("raise_arms"),
        "{e}"
    );
}

/// Every event kind reads back from its name, `EVENT_KINDS` lists the names in order, and every
/// filter key belongs to some kind; a key a kind does not take is refused with the kind's keys.
#[test]
fn event_kinds_know_their_keys() {
    for (i, kind) in EventKind::ALL.into_iter().enumerate() {
        assert_eq!(EventKind::from_name(kind.name()), Some(kind));
        assert_eq!(EVENT_KINDS[i], kind.name());
    }
    assert_eq!(EventKind::from_name("bars"), None);
    let keys = [
        FilterKey::Every,
        FilterKey::Offset,
        FilterKey::Beat,
        FilterKey::Channel,
        FilterKey::Pitch,
        FilterKey::MinVelocity,
        FilterKey::Kind,
        FilterKey::Repeated,
        FilterKey::MinEnergy,
        FilterKey::MaxEnergy,
    ];
    for key in keys {
        assert!(
            EventKind::ALL.iter().any(|k| k.keys().contains(&key)),
            "{key:?} belongs to no kind"
        );
    }
    let e = error("[[rules]]\non = \"drum\"\nkind = \"snare\"\npitch = [1, 2]\npostures = []\n");
    assert!(
        e.contains(":4:")
            && e.contains(
                "`pitch` does not apply to `on = \"drum\"` (it takes kind, min_velocity)"
            ),
        "{e}"
    );
}

/// Step rules read back as written, and a misspelt step is an error at its line with the nearest
/// name, as is a step rule for a model that does not step.
#[test]
fn step_rules_round_trip_and_name_their_errors() {
    let text = "[[steps]]\nname = \"verse\"\nsteps = \"step_touch | box_step\"\nbars = [1, 8]\nmax_energy = 2.0\nmirror_alternate = false\n";
    let rules = MappingRules::parse(text, Path::new("m.map.toml"), Some(&human())).unwrap();
    assert_eq!(rules.steps.len(), 1);
    let s = &rules.steps[0];
    assert_eq!(s.steps, ["step_touch", "box_step"]);
    assert_eq!(
        (s.bars, s.energy.max, s.mirror_alternate),
        (Some([1, 8]), Some(2.0), false)
    );
    let back =
        MappingRules::parse(&rules.to_toml(), Path::new("m.map.toml"), Some(&human())).unwrap();
    assert_eq!(back, rules);
    let err = error("\n[[steps]]\nsteps = \"step_tuoch\"\n");
    assert!(err.starts_with("m.map.toml:3:"), "{err}");
    assert!(
        err.contains("unknown step `step_tuoch`") && err.contains("did you mean `step_touch`?"),
        "{err}"
    );
    let lily = builtin::load("lily").unwrap();
    let err = MappingRules::parse(text, Path::new("m.map.toml"), Some(&lily))
        .unwrap_err()
        .to_string();
    assert!(err.contains("has no steps"), "{err}");
}
