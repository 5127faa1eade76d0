//! Choreography end to end: the auto-choreographer and the scheduler on the real MIDI files of
//! `tests/data/midi/` and on synthetic scores, for every built-in model; mapping files (errors,
//! round trips, overrides, the song's own `.map.toml`); the bundled songs' mappings; and
//! `pirouette choreograph` as a user types it.
//!
//! Touch this when the choreography promises something new. The promises: downbeats move more
//! than off-beats, no posture more than 4 times in a row, repeated bars repeat their moves
//! (mirrored on alternate repeats), high notes move the upper body and low notes the lower, loud
//! sections dance brisker than calm ones, targets are sent one rise time before their beat, and
//! overrides win.

use std::path::{Path, PathBuf};
use std::process::Command;

use midly::num::{u4, u7, u15, u24, u28};
use midly::{Format, Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent, TrackEventKind};

use pirouette::choreo::auto::{self, classify};
use pirouette::choreo::lead_s;
use pirouette::choreo::mapping::{MappingRules, OVERRIDE_SOURCE, mapping_path_for};
use pirouette::choreo::plan::{Plan, plan};
use pirouette::choreo::schedule::{schedule, total_rotation_rad};
use pirouette::choreo::timeline::{Keyframe, Timeline};
use pirouette::midi::{self, Score};
use pirouette::model::builtin;
use pirouette::model::file::Model;
use pirouette::physics::elastic::Style;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn data(name: &str) -> PathBuf {
    root().join("tests/data/midi").join(name)
}

fn load(name: &str) -> Score {
    midi::load_score(&data(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Every real MIDI file that reads (the damaged one reads partially).
fn real_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in [data(""), data("peer-midly")] {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
            if ext == "mid" || ext == "rmi" {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

fn models() -> Vec<(&'static str, Model)> {
    builtin::names()
        .map(|n| (n, builtin::load(n).unwrap()))
        .collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pirouette-choreo-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn auto_timeline(score: &Score, model: &Model) -> Timeline {
    schedule(score, model, &auto::choreograph(score, model)).unwrap()
}

fn posture_names(k: &Keyframe) -> Vec<&str> {
    let mut names: Vec<&str> = k.layers.iter().map(|l| l.posture.as_str()).collect();
    names.sort_unstable();
    names
}

/// A note: start and length in quarter notes, channel index (0–15), key, velocity.
type N = (f64, f64, u8, u8, u8);

/// A synthetic 120 BPM score in 4/4 with `notes`, 480 ticks per quarter.
fn synthetic(notes: &[N]) -> Score {
    const TPQ: f64 = 480.0;
    let mut events: Vec<(u64, TrackEventKind<'static>)> = vec![
        (
            0,
            TrackEventKind::Meta(MetaMessage::Tempo(u24::new(500_000))),
        ),
        (
            0,
            TrackEventKind::Meta(MetaMessage::TimeSignature(4, 2, 24, 8)),
        ),
    ];
    for &(start, len, ch, key, vel) in notes {
        let on = (start * TPQ) as u64;
        let off = on + (len * TPQ) as u64;
        let midi = |message| TrackEventKind::Midi {
            channel: u4::new(ch),
            message,
        };
        let (key, vel) = (u7::new(key), u7::new(vel));
        events.push((on, midi(MidiMessage::NoteOn { key, vel })));
        events.push((
            off,
            midi(MidiMessage::NoteOff {
                key,
                vel: u7::new(0),
            }),
        ));
    }
    events.sort_by_key(|e| e.0);
    let mut last = 0;
    let mut track: Vec<TrackEvent<'static>> = events
        .into_iter()
        .map(|(tick, kind)| {
            let delta = u28::new((tick - last) as u32);
            last = tick;
            TrackEvent { delta, kind }
        })
        .collect();
    track.push(TrackEvent {
        delta: u28::new(0),
        kind: TrackEventKind::Meta(MetaMessage::EndOfTrack),
    });
    let mut smf = Smf::new(Header::new(
        Format::SingleTrack,
        Timing::Metrical(u15::new(480)),
    ));
    smf.tracks.push(track);
    let mut bytes = Vec::new();
    smf.write_std(&mut bytes).unwrap();
    midi::parse_score(&bytes, Path::new("synthetic.mid")).unwrap()
}

/// `bars` bars of a melody in one register: a note on every beat from `keys`, cycling.
fn melody(bars: usize, keys: &[u8], velocity: u8) -> Vec<N> {
    (0..bars * 4)
        .map(|b| (b as f64, 1.0, 0, keys[b % keys.len()], velocity))
        .collect()
}

/// Checks the invariants every timeline keeps; `what` names it in messages.
fn check_valid(t: &Timeline, model: &Model, score: &Score, what: &str) {
    t.check_postures(&model.pool)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let mut previous: Option<&Keyframe> = None;
    for k in &t.keyframes {
        assert!(
            k.time_s.is_finite() && k.send_s >= 0.0 && k.send_s <= k.time_s,
            "{what}: {k:?}"
        );
        assert!(
            k.layers.iter().all(|l| (0.0..=2.0).contains(&l.extent)),
            "{what}: {k:?}"
        );
        if let Some(p) = previous {
            assert!(
                p.send_s <= k.send_s && p.time_s < k.time_s,
                "{what}: {p:?} then {k:?}"
            );
        }
        previous = Some(k);
    }
    // At most one keyframe per beat: auto rules never ask for more.
    let beats = score.beats_s();
    let mut per_beat = vec![0; beats.len()];
    for k in &t.keyframes {
        if let Some(i) = beats.iter().position(|&b| (b - k.time_s).abs() < 1e-9) {
            per_beat[i] += 1;
        }
    }
    assert!(
        per_beat.iter().all(|&n| n <= 1),
        "{what}: two keyframes on a beat"
    );
    let back = Timeline::parse(&t.to_toml(), Path::new("dance.toml")).unwrap();
    assert_eq!(&back, t, "{what}: the timeline does not survive its file");
}

/// Every model gets a valid timeline for every real file: postures from its pool, sorted,
/// send times in `[0, time_s]`, at most one keyframe per beat, and a file that reads back equal.
#[test]
fn every_model_gets_a_valid_timeline() {
    let files = real_files();
    assert!(files.len() >= 20, "{files:?}");
    for (name, model) in models() {
        for path in &files {
            let score = midi::load_score(path).unwrap();
            let t = auto_timeline(&score, &model);
            let what = format!("{name} on {}", path.display());
            check_valid(&t, &model, &score, &what);
            if score.beats_s().len() > 4 {
                assert!(
                    t.keyframes.len() * 2 >= score.beats_s().len(),
                    "{what}: too few keyframes"
                );
            }
        }
    }
}

/// Downbeat keyframes have a larger total rotation than off-beat ones, on average, for every
/// model and real songs of several kinds.
#[test]
fn downbeats_move_more_than_off_beats() {
    for file in [
        "music21_test06.mid",
        "music21_test03.mid",
        "music21_k525short.mid",
        "peer-midly/CrabRave.mid",
        "peer-midly/Clementi.mid",
    ] {
        let score = load(file);
        for (name, model) in models() {
            let t = auto_timeline(&score, &model);
            let (mut down, mut off) = (Vec::new(), Vec::new());
            for k in &t.keyframes {
                let r = total_rotation_rad(&model, &k.layers);
                let on_downbeat = score
                    .downbeats_s()
                    .iter()
                    .any(|&d| (d - k.time_s).abs() < 1e-9);
                if on_downbeat {
                    down.push(r)
                } else {
                    off.push(r)
                }
            }
            let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
            assert!(!down.is_empty() && !off.is_empty(), "{name} on {file}");
            assert!(
                mean(&down) > 1.2 * mean(&off),
                "{name} on {file}: downbeats {} vs off-beats {}",
                mean(&down),
                mean(&off)
            );
        }
    }
}

/// No posture (mix) comes more than 4 times in a row, for every model and every real file.
#[test]
fn no_posture_more_than_four_times_in_a_row() {
    for path in real_files() {
        let score = midi::load_score(&path).unwrap();
        for (name, model) in models() {
            let t = auto_timeline(&score, &model);
            let mut run = 0;
            for (i, k) in t.keyframes.iter().enumerate() {
                run = if i > 0 && posture_names(&t.keyframes[i - 1]) == posture_names(k) {
                    run + 1
                } else {
                    1
                };
                assert!(
                    run <= 4,
                    "{name} on {}: {:?} 5 times by {} s",
                    path.display(),
                    k.layers,
                    k.time_s
                );
            }
        }
    }
}

/// Bars that repeat an earlier bar get its postures on the same beats, mirrored on every other
/// repeat (a posture with a twin turns into it; a symmetric one stays), for every model.
#[test]
fn repeated_bars_repeat_moves_mirrored_on_alternate_repeats() {
    let mut mirrored_somewhere = false;
    for file in [
        "music21_test10.mid",
        "music21_test03.mid",
        "peer-midly/Clementi.mid",
        "music21_test18.mid",
    ] {
        let score = load(file);
        let bars = score.bars();
        let repeated = score.repeated_bars();
        assert!(
            repeated.iter().any(Option::is_some),
            "{file} repeats nothing"
        );
        for (name, model) in models() {
            let t = auto_timeline(&score, &model);
            let in_bar = |b: usize| -> Vec<&Keyframe> {
                t.keyframes
                    .iter()
                    .filter(|k| {
                        k.time_s >= bars[b].start_s - 1e-9 && k.time_s < bars[b].end_s - 1e-9
                    })
                    .collect()
            };
            let mut repeats = vec![0usize; bars.len()];
            for b in 0..bars.len() {
                let Some(a) = repeated[b] else { continue };
                repeats[a] += 1;
                let mirror = repeats[a] % 2 == 1;
                let (original, copy) = (in_bar(a), in_bar(b));
                let what = format!("{name} on {file}, bar {} repeating bar {}", b + 1, a + 1);
                if bars[b].beat_count < bars[a].beat_count {
                    continue;
                }
                assert_eq!(original.len(), copy.len(), "{what}");
                for (o, c) in original.iter().zip(&copy) {
                    let beat = |k: &Keyframe, bar: usize| {
                        score
                            .beats_s()
                            .iter()
                            .position(|&s| (s - k.time_s).abs() < 1e-9)
                            .unwrap()
                            - bars[bar].first_beat
                    };
                    assert_eq!(beat(o, a), beat(c, b), "{what}");
                    assert_eq!(o.layers.len(), c.layers.len(), "{what}");
                    for (lo, lc) in o.layers.iter().zip(&c.layers) {
                        let expected = if mirror {
                            model
                                .pool
                                .mirror_twin(&model.skeleton, &lo.posture)
                                .unwrap_or_else(|| lo.posture.clone())
                        } else {
                            lo.posture.clone()
                        };
                        assert_eq!(lc.posture, expected, "{what} at {} s", c.time_s);
                        assert_eq!(lc.extent, lo.extent, "{what}");
                        mirrored_somewhere |= lc.posture != lo.posture;
                    }
                }
            }
        }
    }
    assert!(mirrored_somewhere, "no repeat was ever mirrored");
}

/// High-register notes pick upper-body postures and low-register notes lower-body ones, on
/// synthetic melodies, for every model (and for the human, arms high and legs low).
#[test]
fn high_notes_move_the_upper_body_and_low_notes_the_lower() {
    let high = synthetic(&melody(8, &[84, 88, 91, 86], 90));
    let low = synthetic(&melody(8, &[36, 40, 43, 38], 90));
    for (name, model) in models() {
        let classes = classify(&model);
        let height = |k: &Keyframe| {
            let hs: Vec<f32> = k
                .layers
                .iter()
                .filter_map(|l| classes.profile(&l.posture))
                .map(|p| p.height)
                .collect();
            hs.iter().sum::<f32>() / hs.len().max(1) as f32
        };
        let from = |t: &Timeline, source: &str| -> Vec<Keyframe> {
            t.keyframes
                .iter()
                .filter(|k| k.source.starts_with(source))
                .cloned()
                .collect()
        };
        let (th, tl) = (auto_timeline(&high, &model), auto_timeline(&low, &model));
        let (up, down) = (from(&th, "auto: high notes"), from(&tl, "auto: low notes"));
        assert!(!up.is_empty() && !down.is_empty(), "{name}");
        assert!(
            from(&th, "auto: low notes").is_empty() && from(&tl, "auto: high notes").is_empty()
        );
        for k in &up {
            for l in &k.layers {
                assert!(
                    classes.upper.contains(&l.posture),
                    "{name}: {} is not upper",
                    l.posture
                );
            }
        }
        for k in &down {
            for l in &k.layers {
                assert!(
                    classes.lower.contains(&l.posture),
                    "{name}: {} is not lower",
                    l.posture
                );
            }
        }
        let mean = |ks: &[Keyframe]| ks.iter().map(height).sum::<f32>() / ks.len() as f32;
        let heights = classes.profiles.iter().map(|p| p.height);
        let range = heights.clone().fold(f32::MIN, f32::max) - heights.fold(f32::MAX, f32::min);
        assert!(
            mean(&up) - mean(&down) > 0.4 * range,
            "{name}: {} vs {} (pool heights span {range})",
            mean(&up),
            mean(&down)
        );
        if name == "human" {
            let legs = ["hip", "knee", "ankle", "toe"];
            let moves = |k: &Keyframe, parts: &[&str]| {
                k.layers.iter().any(|l| {
                    model
                        .pool
                        .get(&l.posture)
                        .unwrap()
                        .joint_names(&model.skeleton)
                        .iter()
                        .any(|j| parts.iter().any(|p| j.contains(p)))
                })
            };
            assert!(
                up.iter().all(|k| !moves(k, &legs)),
                "high notes moved the legs"
            );
            assert!(down.iter().filter(|k| moves(k, &legs)).count() * 2 > down.len());
        }
    }
}

/// Loud sections dance brisker (shorter rise time) than calm ones: quiet bars, medium bars and
/// loud bars in one synthetic song, for every model.
#[test]
fn loud_sections_dance_brisker_than_calm_ones() {
    let mut notes = melody(4, &[60, 62, 64, 65], 30);
    for b in 16..32 {
        notes.push((b as f64, 1.0, 0, 60 + (b % 5) as u8, 100));
    }
    for b in 32..48 {
        for key in [55, 60, 64] {
            notes.push((b as f64, 1.0, 0, key, 120));
        }
    }
    let score = synthetic(&notes);
    let bars = score.bars();
    for (name, model) in models() {
        let t = auto_timeline(&score, &model);
        let rise = |style: Option<Style>| {
            lead_s(&style.map_or(model.dynamics, |s| model.dynamics.styled(s)))
        };
        let in_bars = |from: usize, to: usize| -> Vec<&Keyframe> {
            t.keyframes
                .iter()
                .filter(|k| k.time_s >= bars[from].start_s && k.time_s < bars[to].end_s)
                .collect()
        };
        let calm = in_bars(0, 3);
        let loud = in_bars(8, 11);
        assert!(
            calm.iter().all(|k| k.style == Some(Style::Clumsy)),
            "{name}: {calm:?}"
        );
        assert!(
            loud.iter().all(|k| k.style == Some(Style::Brisk)),
            "{name}: {loud:?}"
        );
        assert!(rise(Some(Style::Brisk)) < rise(None) && rise(None) < rise(Some(Style::Clumsy)));
        let size = |ks: &[&Keyframe]| {
            ks.iter()
                .map(|k| total_rotation_rad(&model, &k.layers))
                .sum::<f32>()
                / ks.len() as f32
        };
        assert!(
            size(&loud) > size(&calm),
            "{name}: loud moves are not bigger"
        );
    }
}

/// Each target is sent when the previous keyframe lands (capped at the longest lead the tempo fit
/// can fill), never before the previous send time; and once sent, the performer fits its joints'
/// stiffness so that their rise time is the tempo-fit fraction of that lead — the target goes one
/// (fitted) rise time ahead of its beat.
#[test]
fn send_precedes_time_by_the_rise_time() {
    use pirouette::choreo::perform::{
        DEFAULT_TEMPO_FIT, MAX_TEMPO_FIT_SCALE, Performer, PerformerSettings, style_rise_fraction,
    };
    let score = load("peer-midly/CrabRave.mid");
    for (name, model) in models() {
        let t = auto_timeline(&score, &model);
        let dynamics = model.joint_dynamics();
        let (mut previous_send, mut previous_landing) = (0.0f64, 0.0f64);
        let mut previous_joints: Vec<usize> = Vec::new();
        for k in &t.keyframes {
            let mut joints: Vec<usize> = k
                .layers
                .iter()
                .flat_map(|l| {
                    model
                        .pool
                        .get(&l.posture)
                        .unwrap()
                        .rotations
                        .iter()
                        .map(|(id, _)| id.index())
                })
                .collect();
            if joints.is_empty() {
                joints = previous_joints.clone();
            }
            let rise = joints
                .iter()
                .map(|&j| lead_s(&k.style.map_or(dynamics[j], |s| dynamics[j].styled(s))))
                .fold(0.0f64, f64::max);
            assert!(rise > 0.05 && rise < 2.0, "{name}: rise {rise}");
            let longest = rise * MAX_TEMPO_FIT_SCALE / DEFAULT_TEMPO_FIT;
            let lead = (k.time_s - previous_landing).min(longest);
            let expected = (k.time_s - lead).max(previous_send).max(0.0);
            assert!(
                (k.send_s - expected).abs() < 1e-6,
                "{name}: {k:?}, expected {expected}"
            );
            previous_send = k.send_s;
            previous_landing = k.time_s;
            previous_joints = joints;
        }
        // The performer fits the response to the lead: check a few keyframes of the human.
        if name != "human" {
            continue;
        }
        let mut performer = Performer::new(&model, &t, PerformerSettings::default()).unwrap();
        let reference = model.dynamics;
        for k in t.keyframes.iter().skip(4).step_by(9).take(6) {
            performer.step_to(k.send_s + 0.002);
            let lead = k.time_s - k.send_s;
            let styled = k.style.map_or(reference, |s| reference.styled(s));
            let scale_wanted =
                styled.rise_time_s() / (DEFAULT_TEMPO_FIT * style_rise_fraction(k.style) * lead);
            if !(1.0 / MAX_TEMPO_FIT_SCALE..=MAX_TEMPO_FIT_SCALE).contains(&scale_wanted) {
                continue;
            }
            let hips = performer.body().elastic.dynamics(0);
            let fitted = hips.rise_time_s();
            let expected = DEFAULT_TEMPO_FIT * style_rise_fraction(k.style) * lead;
            assert!(
                (fitted - expected).abs() < 0.01 * expected,
                "rise {fitted} vs {expected} for {k:?}"
            );
        }
    }
}

const MAPPING: &str = r#"model = "human"

[[rules]]
name = "every beat"
on = "beat"
cycle = ["bow", "shrug"]

[[rules]]
name = "downbeats"
on = "downbeat"
postures = ["star"]
priority = 10

[[overrides]]
bar = 3
beat = 1
postures = ["raise_arms:1.3"]

[[overrides]]
bar = 2
beat = 3
postures = ["jump_ready", "nod_head:0.5"]
style = "crazy"

[[overrides]]
time_s = 12.25
postures = []
"#;

/// Overrides win over every rule on their beat, at bar/beat or at a time; the rest follow the rules.
#[test]
fn overrides_win() {
    let model = builtin::load("human").unwrap();
    let rules = MappingRules::parse(MAPPING, Path::new("m.map.toml"), Some(&model)).unwrap();
    let score = load("music21_test06.mid");
    let t = schedule(&score, &model, &rules).unwrap();
    let at = |time_s: f64| {
        t.keyframes
            .iter()
            .filter(|k| (k.time_s - time_s).abs() < 1e-9)
            .collect::<Vec<_>>()
    };
    let bar3 = score.bars()[2].start_s;
    let bar2_beat3 = score.beats_s()[score.bars()[1].first_beat + 2];
    let k = at(bar3);
    assert_eq!(k.len(), 1);
    assert_eq!(
        (k[0].source.as_str(), posture_names(k[0])),
        (OVERRIDE_SOURCE, vec!["raise_arms"])
    );
    assert_eq!(k[0].layers[0].extent, 1.3);
    let k = at(bar2_beat3);
    assert_eq!(posture_names(k[0]), ["jump_ready", "nod_head"]);
    assert_eq!(k[0].style, Some(Style::Crazy));
    let rest = at(12.25);
    assert!(rest.len() == 1 && rest[0].layers.is_empty());
    assert!(
        at(12.0).is_empty(),
        "the beat of the time override keeps no rule keyframe"
    );
    assert_eq!(posture_names(at(score.bars()[1].start_s)[0]), ["star"]);
    assert_eq!(
        t.keyframes
            .iter()
            .filter(|k| k.source == OVERRIDE_SOURCE)
            .count(),
        3
    );
}

/// Mapping file errors name the file, line and column, with a suggestion for a misspelt posture,
/// through `plan` as through the CLI.
#[test]
fn mapping_errors_name_file_and_line() {
    let dir = temp_dir("errors");
    let path = dir.join("bad.map.toml");
    std::fs::write(
        &path,
        "[[rules]]\non = \"beat\"\n\n[[rules]]\non = \"downbeat\"\npostures = [\"jump_redy\"]\n",
    )
    .unwrap();
    let model = builtin::load("human").unwrap();
    let score = load("music21_test06.mid");
    let e = plan(&score, &model, None, Some(&path))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("{}:1:1:", path.display())) && e.contains("needs `postures`"),
        "{e}"
    );
    std::fs::write(
        &path,
        "[[rules]]\non = \"downbeat\"\npostures = [\"jump_redy\"]\n",
    )
    .unwrap();
    let e = plan(&score, &model, None, Some(&path))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with(&format!("{}:3:13:", path.display())), "{e}");
    assert!(e.contains("did you mean `jump_ready`"), "{e}");
    let out = Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args([
            "choreograph",
            data("music21_test06.mid").to_str().unwrap(),
            "--mapping",
            path.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with("error: ")
            && stderr.contains("bad.map.toml:3:13:")
            && stderr.lines().count() == 1,
        "{stderr}"
    );
}

/// A `.map.toml` written by the auto-choreographer loads back to the same rules, and schedules to
/// the same dance, for every model.
#[test]
fn auto_mapping_round_trips() {
    let dir = temp_dir("round-trip");
    for file in [
        "peer-midly/CrabRave.mid",
        "music21_test03.mid",
        "music21_test14.mid",
    ] {
        let score = load(file);
        for (name, model) in models() {
            let rules = auto::choreograph(&score, &model);
            let path = dir.join(format!("{name}.map.toml"));
            rules.save(&path).unwrap();
            let back = MappingRules::load(&path, Some(&model)).unwrap();
            assert_eq!(back, rules, "{name} on {file}");
            assert_eq!(
                schedule(&score, &model, &back).unwrap(),
                schedule(&score, &model, &rules).unwrap()
            );
        }
    }
}

/// `plan` takes the song's own `NAME.map.toml` when there is one, and the auto-choreographer's
/// rules otherwise, and says which; the timeline names its song.
#[test]
fn plan_finds_the_songs_mapping() {
    let dir = temp_dir("plan");
    let song = dir.join("tune.mid");
    std::fs::copy(data("music21_test06.mid"), &song).unwrap();
    let model = builtin::load("human").unwrap();
    let score = midi::load_score(&song).unwrap();
    let Plan {
        timeline: t,
        rules,
        mapping,
    } = plan(&score, &model, Some(&song), None).unwrap();
    assert_eq!(mapping, None);
    assert!(
        rules
            .rules
            .iter()
            .all(|r| r.name.as_deref().is_some_and(|n| n.starts_with("auto: ")))
    );
    assert_eq!(t.song.as_deref(), Some(song.as_path()));
    std::fs::write(mapping_path_for(&song), MAPPING).unwrap();
    let Plan {
        timeline: t,
        rules,
        mapping,
    } = plan(&score, &model, Some(&song), None).unwrap();
    assert_eq!(mapping, Some(mapping_path_for(&song)));
    assert_eq!(rules.rules[0].name.as_deref(), Some("every beat"));
    assert!(t.keyframes.iter().any(|k| k.source == "downbeats"));
}

/// `pirouette choreograph` writes a DANCE.toml that `Timeline::load` reads (postures from the
/// model's pool) and the rules it used; the written rules, given back, make the same dance.
#[test]
fn cli_writes_a_dance_that_loads() {
    let dir = temp_dir("cli");
    let dance = dir.join("dance.toml");
    let rules = dir.join("rules.map.toml");
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_pirouette"))
            .args(args)
            .env("PIROUETTE_USER_DIR", dir.join("user"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let song = data("peer-midly/CrabRave.mid");
    let song = song.to_str().unwrap();
    let json = run(&[
        "choreograph",
        song,
        "--model",
        "quadruped",
        "-o",
        dance.to_str().unwrap(),
        "--write-mapping",
        rules.to_str().unwrap(),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["model"], "quadruped");
    assert!(v["mapping"].is_null());
    let t = Timeline::load(&dance).unwrap();
    assert_eq!(t.model, "quadruped");
    assert_eq!(t.song.as_deref(), Some(Path::new(song)));
    assert_eq!(v["keyframes"].as_u64().unwrap() as usize, t.keyframes.len());
    let quadruped = builtin::load("quadruped").unwrap();
    t.check_postures(&quadruped.pool).unwrap();
    assert!(!t.keyframes.is_empty());
    let again = dir.join("again.toml");
    let summary = run(&[
        "choreograph",
        song,
        "--model",
        "quadruped",
        "--mapping",
        rules.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
    ]);
    assert!(
        summary.contains("rules.map.toml") && summary.contains("keyframes:"),
        "{summary}"
    );
    assert_eq!(
        std::fs::read_to_string(&dance).unwrap(),
        std::fs::read_to_string(&again).unwrap()
    );
}

/// Every bundled song has a hand-tuned `NAME.map.toml` for the human that loads and schedules
/// into a valid dance using its own rules (each rule making at least one keyframe); the other
/// models, for which it is not, dance the song auto-choreographed.
#[test]
fn bundled_songs_have_mappings_that_schedule() {
    let dir = root().join("songs");
    let mut songs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("mid"))
        .collect();
    songs.sort();
    assert!(songs.len() >= 4, "{songs:?}");
    let human = builtin::load("human").unwrap();
    for song in songs {
        let what = song.display().to_string();
        let map = mapping_path_for(&song);
        assert!(map.is_file(), "{what} has no {}", map.display());
        let score = midi::load_score(&song).unwrap();
        let Plan {
            timeline: t, rules, ..
        } = plan(&score, &human, Some(&song), None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(rules, MappingRules::load(&map, Some(&human)).unwrap());
        check_valid_loosely(&t, &human, &what);
        for (i, rule) in rules.rules.iter().enumerate() {
            let label = rule.label(i);
            assert!(
                t.keyframes
                    .iter()
                    .any(|k| k.source == label || k.source.starts_with(&format!("{label},"))),
                "{what}: rule `{label}` makes no keyframe"
            );
        }
        // The other models dance these songs through the auto-choreographer: the song's mapping
        // says it is for the human.
        for (name, model) in models().into_iter().skip(1) {
            let Plan {
                timeline: t, rules, ..
            } = plan(&score, &model, Some(&song), None).unwrap();
            assert_eq!(rules, auto::choreograph(&score, &model), "{name} on {what}");
            check_valid(&t, &model, &score, &format!("{name} on {what}"));
        }
    }
}

/// The invariants of [`check_valid`] but the one-per-beat rule (hand-made rules may ask for more).
fn check_valid_loosely(t: &Timeline, model: &Model, what: &str) {
    t.check_postures(&model.pool)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(!t.keyframes.is_empty(), "{what}: no keyframes");
    for w in t.keyframes.windows(2) {
        assert!(
            w[0].send_s <= w[1].send_s && w[0].time_s <= w[1].time_s,
            "{what}: {w:?}"
        );
    }
    assert!(
        t.keyframes
            .iter()
            .all(|k| k.send_s >= 0.0 && k.send_s <= k.time_s)
    );
}
