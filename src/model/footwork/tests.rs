use std::path::Path;

use super::*;
use crate::model::builtin;
use crate::model::builtin::footwork;

fn parse(model: &str, text: &str) -> Result<Footwork, ModelFileError> {
    let skeleton = builtin::load(model).unwrap().skeleton;
    parse_footwork(text, Path::new("steps.toml"), &skeleton)
}

fn error(model: &str, text: &str) -> String {
    parse(model, text).unwrap_err().to_string()
}

/// The built-in vocabularies read, and hold every step the issue asks for.
#[test]
fn builtin_vocabularies_parse() {
    let human = footwork("human").unwrap();
    for name in [
        "weight_shift",
        "step_touch",
        "side_step",
        "forward_step",
        "back_step",
        "pivot_quarter",
        "pivot_half",
        "box_step",
        "jig_hop",
        "hop_step",
        "march",
        "kick",
        "heel_tap",
        "toe_tap",
        "bounce",
        "bounce_offbeat",
    ] {
        assert!(human.step(name).is_some(), "human lacks {name}");
    }
    assert_eq!(human.legs.len(), 2);
    assert_eq!(human.mirror_of, vec![1, 0]);
    let dog = footwork("quadruped").unwrap();
    for name in [
        "trot",
        "trot_forward",
        "prance",
        "prance_forward",
        "play_bow",
    ] {
        assert!(dog.step(name).is_some(), "the dog lacks {name}");
    }
    assert_eq!(dog.mirror_of, vec![1, 0, 3, 2]);
    let centipede = footwork("myriapod").unwrap();
    assert_eq!(centipede.legs.len(), 18);
    // Every leg steps exactly once in a wave.
    let wave = centipede.step("wave_forward").unwrap();
    let mut seen: Vec<usize> = wave.moves.iter().flat_map(|m| m.feet.clone()).collect();
    seen.sort();
    assert_eq!(seen, (0..18).collect::<Vec<_>>());
    for plant in ["lily", "rose", "willow"] {
        let model = builtin::load(plant).unwrap();
        assert!(model.footwork.is_none(), "{plant} stays rooted");
    }
}

/// Moves resolve to radians and leg indices, with the defaults filled in.
#[test]
fn moves_resolve() {
    let human = footwork("human").unwrap();
    let tap = human.step("heel_tap").unwrap();
    assert_eq!(tap.moves[0].feet, vec![0]);
    assert!((tap.moves[0].pitch_rad + 25f32.to_radians()).abs() < 1e-6);
    assert!(!tap.moves[0].weight && tap.moves[1].weight);
    assert_eq!(tap.moves[1].to, Vec2::ZERO);
    let jig = human.step("jig_hop").unwrap();
    assert_eq!(jig.moves[0].kind, MoveKind::Hop);
    assert_eq!(jig.moves[1].via, Some(Vec3::new(0.0, 0.2, 0.15)));
    assert_eq!(
        human.step("bounce_offbeat").unwrap().bounce_on,
        BounceOn::Offbeat
    );
    assert_eq!(
        human.step("weight_shift").unwrap().moves[1].kind,
        MoveKind::Shift
    );
    assert!((human.settings.max_turn_rad - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
}

/// Mirroring swaps the feet and turns, and negates sideways distances.
#[test]
fn mirroring_swaps_sides() {
    let human = footwork("human").unwrap();
    let touch = human.step("step_touch").unwrap().mirrored(&human.mirror_of);
    assert_eq!(touch.moves[0].feet, vec![1]);
    assert_eq!(touch.moves[0].to, Vec2::new(-0.3, 0.0));
    let pivot = human
        .step("pivot_quarter")
        .unwrap()
        .mirrored(&human.mirror_of);
    assert!(pivot.moves[0].turn_rad > 0.0);
}

/// Without `[[legs]]` the skeleton's own legs are used, named after their feet.
#[test]
fn legs_default_to_the_skeletons() {
    let f = parse(
        "human",
        "[[steps]]\nname = \"s\"\nbeats = 1\nmoves = [{ foot = \"left_ankle\", land = 0 }]\n",
    )
    .unwrap();
    assert_eq!(f.legs.len(), 2);
    assert_eq!(f.steps[0].moves[0].feet, vec![0]);
}

/// Mistakes are errors naming the file, line and column, with suggestions for misspelt names.
#[test]
fn errors_name_the_line() {
    let legs = "[[legs]]\nname = \"left\"\nfoot = \"left_ankle\"\n";
    let step =
        |moves: &str| format!("{legs}[[steps]]\nname = \"s\"\nbeats = 2\nmoves = [\n{moves}\n]\n");
    let cases = [
        (
            step("{ foot = \"lef\", land = 0 }"),
            "steps.toml:8:",
            "did you mean `left`",
        ),
        (
            step("{ foot = \"left\", land = 3 }"),
            "steps.toml:8:",
            "land 3 must lie in [0, 2]",
        ),
        (
            step("{ foot = \"left\", land = 0 },\n{ foot = \"left\", land = 0.5 }"),
            "steps.toml:9:",
            "lifts at beat",
        ),
        (
            step("{ foot = \"left\", land = 0, spin = 1 }"),
            "steps.toml:8:",
            "unknown field `spin`",
        ),
        (
            step("{ foot = \"left\", feet = [\"left\"], land = 0 }"),
            "steps.toml:8:",
            "not both",
        ),
        (
            step("{ foot = \"left\", land = 0, shift = true, to = [0.1, 0.0] }"),
            "steps.toml:8:",
            "a shift moves no foot",
        ),
        (
            step("{ foot = \"left\", land = 0, pitch = 80.0 }"),
            "steps.toml:8:",
            "pitch",
        ),
        (
            "[[legs]]\nname = \"left\"\nfoot = \"left_ankel\"\n".to_owned(),
            "steps.toml:3:",
            "did you mean `left_ankle`",
        ),
        (
            "[[legs]]\nname = \"left\"\nfoot = \"left_ankle\"\nhip = \"left_knee\"\n".to_owned(),
            "steps.toml:1:",
            "1 bones",
        ),
        (
            format!("{legs}[[steps]]\nname = \"s\"\nbeats = 0\n"),
            "steps.toml:6:",
            "beats 0",
        ),
        (
            format!("{legs}[[steps]]\nname = \"s\"\nbeats = 1\nbounce_on = \"up\"\n"),
            "steps.toml:7:",
            "bounce_on `up`",
        ),
        (
            format!(
                "{legs}[[steps]]\nname = \"s\"\nbeats = 1\n[[steps]]\nname = \"s\"\nbeats = 1\n"
            ),
            "steps.toml:7:",
            "duplicate step name `s`",
        ),
        (
            "[footwork]\nweight_shift = 2.0\n".to_owned(),
            "steps.toml:1:",
            "weight_shift 2 must lie in [0, 1]",
        ),
    ];
    for (text, place, message) in cases {
        let e = error("human", &text);
        assert!(e.contains(place) && e.contains(message), "{e}\nfor\n{text}");
    }
}
