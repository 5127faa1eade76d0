//! Unit tests of the scheduler on synthetic scores: beats and early notes, collisions, cycles and
//! mirroring, runs, repeats, sections, overrides, send times and regeneration.

use std::path::Path;

use midly::num::{u4, u7, u15, u24, u28};
use midly::{Format, Header, MetaMessage, MidiMessage, Smf, Timing, TrackEvent, TrackEventKind};

use super::*;
use crate::choreo::grid::{Grid, phrases_of};
use crate::choreo::lead_s;
use crate::choreo::mapping::{EnergyRange, Extent, Override, Repeats, Rule};
use crate::choreo::send::keyframe_lead_s;
use crate::midi::{Channel, DrumKind, parse_score};
use crate::model::builtin;

const TPQ: u64 = 480;

/// A note: start and length in quarter notes, channel index (0–15), key, velocity.
type N = (f64, f64, u8, u8, u8);

/// A 120 BPM score in `numerator/4` with `notes` (a rest ends each song exactly where its last
/// note ends).
fn score(numerator: u8, notes: &[N]) -> Score {
    let mut events: Vec<(u64, TrackEventKind<'static>)> = vec![
        (
            0,
            TrackEventKind::Meta(MetaMessage::Tempo(u24::new(500_000))),
        ),
        (
            0,
            TrackEventKind::Meta(MetaMessage::TimeSignature(numerator, 2, 24, 8)),
        ),
    ];
    for &(start, len, ch, key, vel) in notes {
        let on = (start * TPQ as f64) as u64;
        let off = on + (len * TPQ as f64) as u64;
        let midi = |message| TrackEventKind::Midi {
            channel: u4::new(ch),
            message,
        };
        events.push((
            on,
            midi(MidiMessage::NoteOn {
                key: u7::new(key),
                vel: u7::new(vel),
            }),
        ));
        events.push((
            off,
            midi(MidiMessage::NoteOff {
                key: u7::new(key),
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
        Timing::Metrical(u15::new(TPQ as u16)),
    ));
    smf.tracks.push(track);
    let mut bytes = Vec::new();
    smf.write_std(&mut bytes).unwrap();
    parse_score(&bytes, Path::new("synthetic.mid")).unwrap()
}

/// One note on every beat for `beats` beats, key 60, velocity 100.
fn steady(beats: usize) -> Vec<N> {
    (0..beats).map(|b| (b as f64, 1.0, 0, 60, 100)).collect()
}

fn human() -> Model {
    builtin::load("human").unwrap()
}

fn mix(names: &[&str]) -> Vec<Layer> {
    names
        .iter()
        .map(|n| Layer {
            posture: (*n).to_owned(),
            extent: 1.0,
        })
        .collect()
}

fn beat_rule(moves: &[&[&str]]) -> Rule {
    Rule::new(
        Event::Beat {
            every: 1,
            offset: 0,
        },
        moves.iter().map(|m| mix(m)).collect(),
    )
}

fn names(t: &Timeline) -> Vec<String> {
    t.keyframes
        .iter()
        .map(|k| {
            k.layers
                .iter()
                .map(|l| l.posture.as_str())
                .collect::<Vec<_>>()
                .join("+")
        })
        .collect()
}

fn rules(list: Vec<Rule>) -> MappingRules {
    MappingRules {
        rules: list,
        ..MappingRules::default()
    }
}

/// A note in the last quarter of a beat belongs to the next beat; nothing belongs past the grid.
#[test]
fn early_notes_belong_to_the_next_beat() {
    let grid = Grid::new(&score(4, &steady(4)));
    assert_eq!(grid.slot_of(0.0), Some(0));
    assert_eq!(grid.slot_of(0.3), Some(0));
    assert_eq!(grid.slot_of(0.4), Some(1));
    assert_eq!(grid.slot_of(1.6), Some(3));
    assert_eq!(grid.slot_of(1.9), None);
}

/// On a shared beat the higher priority wins; with equal priority the rule listed first.
#[test]
fn priority_wins_a_beat() {
    let s = score(4, &steady(8));
    let m = human();
    let mut down = Rule::new(
        Event::Downbeat {
            every: 1,
            offset: 0,
        },
        vec![mix(&["star"])],
    );
    down.priority = 5;
    let t = schedule(&s, &m, &rules(vec![beat_rule(&[&["bow"]]), down.clone()])).unwrap();
    assert_eq!(
        names(&t),
        ["star", "bow", "bow", "bow", "star", "bow", "bow", "bow"]
    );
    down.priority = 0;
    let t = schedule(&s, &m, &rules(vec![beat_rule(&[&["bow"]]), down])).unwrap();
    assert!(names(&t).iter().all(|n| n == "bow"));
}

/// One keyframe per beat by default; `snap = false` with `per_beat = 2` adds an off-beat one
/// at the note itself.
#[test]
fn per_beat_and_snap_add_off_beat_keyframes() {
    let mut notes = steady(4);
    notes.push((1.5, 0.25, 0, 84, 90));
    let s = score(4, &notes);
    let m = human();
    let high = |snap: bool, per_beat: u32| Rule {
        snap,
        per_beat,
        priority: -1,
        ..Rule::new(
            Event::Note {
                channel: None,
                pitch: [80, 127],
                min_velocity: 1,
            },
            vec![mix(&["shrug"])],
        )
    };
    let t = schedule(&s, &m, &rules(vec![beat_rule(&[&["bow"]]), high(true, 1)])).unwrap();
    assert_eq!(t.keyframes.len(), 4);
    let t = schedule(&s, &m, &rules(vec![beat_rule(&[&["bow"]]), high(false, 2)])).unwrap();
    assert_eq!(t.keyframes.len(), 5);
    let off = t
        .keyframes
        .iter()
        .find(|k| k.layers[0].posture == "shrug")
        .unwrap();
    assert!((off.time_s - 0.75).abs() < 1e-9, "{}", off.time_s);
}

/// A cycle takes its mixes in turn; `mirror_alternate` mirrors every other pass through it.
#[test]
fn cycles_turn_and_mirror_on_alternate_passes() {
    let s = score(4, &steady(6));
    let m = human();
    let mut r = beat_rule(&[&["raise_left_arm"], &["bow"]]);
    r.mirror_alternate = true;
    let t = schedule(&s, &m, &rules(vec![r])).unwrap();
    assert_eq!(
        names(&t),
        [
            "raise_left_arm",
            "bow",
            "raise_right_arm",
            "bow",
            "raise_left_arm",
            "bow"
        ]
    );
}

/// With `max_run`, a run that would be too long takes another mix of its rule, or the rest pose.
#[test]
fn max_run_varies_long_runs() {
    let s = score(4, &steady(7));
    let m = human();
    let mut one = rules(vec![beat_rule(&[&["bow"]])]);
    one.max_run = Some(2);
    let t = schedule(&s, &m, &one).unwrap();
    assert_eq!(names(&t), ["bow", "bow", "", "bow", "bow", "", "bow"]);
    assert!(t.keyframes[2].source.ends_with("varied"));
    // A mirrored twin counts as another posture.
    let mut sided = rules(vec![beat_rule(&[&["raise_left_arm"]])]);
    sided.max_run = Some(3);
    let t = schedule(&s, &m, &sided).unwrap();
    assert_eq!(names(&t)[3], "raise_right_arm");
}

/// Repeated bars copy their original's keyframes, mirrored on every other repeat.
#[test]
fn repeats_copy_and_mirror() {
    // Bar 1: a melody; bars 2 and 3 repeat it (other velocities do not matter).
    let bar: Vec<N> = vec![
        (0.0, 1.0, 0, 60, 100),
        (1.0, 1.0, 0, 62, 90),
        (2.0, 2.0, 0, 64, 80),
    ];
    let mut notes = Vec::new();
    for b in 0..3 {
        for &(t, l, c, k, v) in &bar {
            notes.push((t + 4.0 * b as f64, l, c, k, v - 10 * b as u8));
        }
    }
    let s = score(4, &notes);
    assert_eq!(s.repeated_bars(), [None, Some(0), Some(0)]);
    let m = human();
    let mut r = rules(vec![beat_rule(&[
        &["raise_left_arm"],
        &["bow"],
        &["lean_left"],
        &["shrug"],
    ])]);
    r.repeats = Repeats {
        copy: true,
        mirror_alternate: true,
    };
    let t = schedule(&s, &m, &r).unwrap();
    let n = names(&t);
    assert_eq!(&n[0..4], ["raise_left_arm", "bow", "lean_left", "shrug"]);
    assert_eq!(&n[4..8], ["raise_right_arm", "bow", "lean_right", "shrug"]);
    assert_eq!(&n[8..12], &n[0..4]);
    assert!(t.keyframes[5].source.contains("repeat of bar 1, mirrored"));
}

/// Sections restyle keyframes whose rule sets no style and scale their extents; a rule's own
/// style wins, and `normal` keeps the model's parameters.
#[test]
fn sections_restyle_and_rescale() {
    // Bar 1 quiet (one soft note per beat), bar 2 loud (three loud notes per beat).
    let mut notes: Vec<N> = (0..4).map(|b| (b as f64, 1.0, 0, 60, 30)).collect();
    for b in 4..8 {
        for key in [60, 64, 67] {
            notes.push((b as f64, 1.0, 0, key, 120));
        }
    }
    let s = score(4, &notes);
    let energy = s.bar_energy();
    assert!(energy[0] < 0.5 && energy[1] > 2.5, "{energy:?}");
    let m = human();
    let mut r = rules(vec![beat_rule(&[&["bow"]])]);
    r.sections = vec![
        Section {
            energy: EnergyRange {
                min: None,
                max: Some(1.0),
            },
            style: Some(StyleChoice::Styled(Style::Clumsy)),
            extent_scale: 0.5,
        },
        Section {
            energy: EnergyRange {
                min: Some(2.0),
                max: None,
            },
            style: Some(StyleChoice::Styled(Style::Brisk)),
            extent_scale: 1.5,
        },
    ];
    let t = schedule(&s, &m, &r).unwrap();
    assert_eq!(t.keyframes[0].style, Some(Style::Clumsy));
    assert_eq!(t.keyframes[0].layers[0].extent, 0.5);
    assert_eq!(t.keyframes[4].style, Some(Style::Brisk));
    assert_eq!(t.keyframes[4].layers[0].extent, 1.5);
    r.rules[0].style = Some(StyleChoice::Normal);
    let t = schedule(&s, &m, &r).unwrap();
    assert!(t.keyframes.iter().all(|k| k.style.is_none()));
}

/// `bar` rules pick a beat of every Nth bar; `bars` limits any rule to a stretch of bars.
#[test]
fn bar_rules_and_bar_ranges() {
    let s = score(4, &steady(16));
    let m = human();
    let r = Rule::new(
        Event::Bar {
            every: 2,
            offset: 1,
            beat: 3,
        },
        vec![mix(&["star"])],
    );
    let t = schedule(&s, &m, &rules(vec![r])).unwrap();
    let times: Vec<f64> = t.keyframes.iter().map(|k| k.time_s).collect();
    assert_eq!(times, [3.0, 7.0]);
    let mut b = beat_rule(&[&["bow"]]);
    b.bars = Some([2, 3]);
    let t = schedule(&s, &m, &rules(vec![b])).unwrap();
    assert_eq!(t.keyframes.len(), 8);
    assert_eq!(t.keyframes[0].time_s, 2.0);
}

/// Overrides replace what lands on their beat; one outside the song is an error naming it.
#[test]
fn overrides_replace_and_check_range() {
    let s = score(4, &steady(8));
    let m = human();
    let mut r = rules(vec![beat_rule(&[&["bow"]])]);
    r.overrides = vec![
        Override {
            at: OverrideTime::Beat { bar: 2, beat: 2 },
            layers: mix(&["star"]),
            style: Some(StyleChoice::Styled(Style::Crazy)),
        },
        Override {
            at: OverrideTime::Time(0.1),
            layers: Vec::new(),
            style: None,
        },
    ];
    let t = schedule(&s, &m, &r).unwrap();
    assert_eq!(t.keyframes.len(), 8);
    let star = &t.keyframes[5];
    assert_eq!((star.time_s, star.source.as_str()), (2.5, OVERRIDE_SOURCE));
    assert_eq!(star.style, Some(Style::Crazy));
    assert!(t.keyframes[0].layers.is_empty() && t.keyframes[0].time_s == 0.1);
    r.overrides[0].at = OverrideTime::Beat { bar: 3, beat: 1 };
    let e = schedule(&s, &m, &r).unwrap_err().to_string();
    assert_eq!(
        e,
        "override 1 lands at bar 3, beat 1, but the song has 2 bars"
    );
    r.overrides[0].at = OverrideTime::Beat { bar: 1, beat: 5 };
    let e = schedule(&s, &m, &r).unwrap_err().to_string();
    assert!(e.ends_with("bar 1 has 4 beats"), "{e}");
}

/// Targets are sent when the previous keyframe lands (at most the longest lead the tempo fit can
/// fill, from the slowest moved joint's rise time under the keyframe's style), never before 0 nor
/// before the previous keyframe's send time.
#[test]
fn send_times_lead_and_keep_order() {
    let s = score(4, &steady(8));
    let m = human();
    let mut r = rules(vec![beat_rule(&[&["bow"]])]);
    r.rules[0].style = Some(StyleChoice::Styled(Style::Clumsy));
    let t = schedule(&s, &m, &r).unwrap();
    let lead = lead_s(&m.dynamics.styled(Style::Clumsy));
    assert!(lead > 0.5, "clumsy is slower than a beat: {lead}");
    let mut previous = 0.0;
    for k in &t.keyframes {
        assert!(k.send_s >= previous && k.send_s <= k.time_s && k.send_s >= 0.0);
        previous = k.send_s;
    }
    for pair in t.keyframes.windows(2) {
        assert!((pair[1].send_s - pair[0].time_s).abs() < 1e-6, "{pair:?}");
    }
    // A long pause: the lead stops at what the slowest fitted response can fill.
    let cap = lead * crate::choreo::perform::MAX_TEMPO_FIT_SCALE
        / crate::choreo::perform::DEFAULT_TEMPO_FIT;
    let mut paused = t.keyframes[..2].to_vec();
    paused[1].time_s = paused[0].time_s + 10.0;
    assign_send_times(&mut paused, &m, &[true, true]);
    assert!(
        (paused[1].send_s - (paused[1].time_s - cap)).abs() < 1e-6,
        "{paused:?}"
    );
    // The myriapod's body segments are slower than its antennae: a posture moving both leads by
    // the segments' rise time.
    let bug = builtin::load("myriapod").unwrap();
    let joint = |name: &str| bug.joint_dynamics()[bug.skeleton.find(name).unwrap().index()];
    let (segment, antenna) = (lead_s(&joint("seg8")), lead_s(&joint("left_antenna")));
    assert!(segment > antenna * 1.1, "{segment} vs {antenna}");
    let scorpion = keyframe_lead_s(&bug, &mix(&["scorpion"]), None);
    assert!(
        (scorpion - segment).abs() < 1e-12,
        "{scorpion} vs {segment}"
    );
    let spread = keyframe_lead_s(&bug, &mix(&["antennae_spread"]), None);
    assert!((spread - antenna).abs() < 1e-12, "{spread} vs {antenna}");
    let styled = keyframe_lead_s(&m, &mix(&["bow"]), Some(Style::Brisk));
    assert!((styled - lead_s(&m.dynamics.styled(Style::Brisk))).abs() < 1e-12);
}

/// Mirror twins (which mirrored cycles and repeats use) come from left/right names, else from
/// the mirrored rotations; symmetric postures have none.
#[test]
fn mirror_twins() {
    let mirror_twin = |m: &Model, name: &str| m.pool.mirror_twin(&m.skeleton, name);
    let m = human();
    assert_eq!(
        mirror_twin(&m, "raise_left_arm").as_deref(),
        Some("raise_right_arm")
    );
    assert_eq!(mirror_twin(&m, "raise_arms"), None);
    assert_eq!(mirror_twin(&m, "no_such"), None);
    let bug = builtin::load("myriapod").unwrap();
    assert_eq!(
        mirror_twin(&bug, "wave_phase_0").as_deref(),
        Some("wave_phase_2")
    );
}

/// Phrases start at bar 1 and wherever repetition starts, stops or jumps.
#[test]
fn phrases_split_where_repetition_changes() {
    let p = phrases_of(&[None, None, Some(0), Some(1), None, Some(0), Some(0)]);
    let starts: Vec<(usize, usize, bool)> = p
        .iter()
        .map(|p| (p.first_bar, p.bars, p.repeated))
        .collect();
    assert_eq!(
        starts,
        [
            (0, 2, false),
            (2, 2, true),
            (4, 1, false),
            (5, 1, true),
            (6, 1, true)
        ]
    );
}

/// Note, drum, phrase and section events fire where the score says, with note filters applied.
#[test]
fn events_follow_the_score() {
    let mut notes = steady(8);
    notes.push((2.0, 0.5, 9, 38, 100)); // a snare on beat 3
    notes.push((5.0, 0.5, 3, 84, 20)); // a soft high note on channel 4
    let s = score(4, &notes);
    let m = human();
    let snare = Rule {
        priority: 5,
        ..Rule::new(
            Event::Drum {
                kind: DrumKind::Snare,
                min_velocity: 1,
            },
            vec![mix(&["clap"])],
        )
    };
    let high = |channel: Option<Channel>, min_velocity: u8| Rule {
        priority: 5,
        ..Rule::new(
            Event::Note {
                channel,
                pitch: [80, 127],
                min_velocity,
            },
            vec![mix(&["shrug"])],
        )
    };
    let t = schedule(
        &s,
        &m,
        &rules(vec![beat_rule(&[&["bow"]]), snare, high(None, 1)]),
    )
    .unwrap();
    assert_eq!(names(&t)[2], "clap");
    assert_eq!(names(&t)[5], "shrug");
    for (channel, min_velocity) in [(Channel::new(0), 1), (None, 30)] {
        let t = schedule(
            &s,
            &m,
            &rules(vec![beat_rule(&[&["bow"]]), high(channel, min_velocity)]),
        )
        .unwrap();
        assert_eq!(names(&t)[5], "bow");
    }
    let phrase = Rule {
        priority: 5,
        ..Rule::new(Event::Phrase { repeated: None }, vec![mix(&["star"])])
    };
    let section = Rule {
        priority: 6,
        extent: Extent::Constant(0.5),
        ..Rule::new(
            Event::Section {
                energy: EnergyRange {
                    min: Some(0.0),
                    max: None,
                },
            },
            vec![mix(&["bow"])],
        )
    };
    let t = schedule(&s, &m, &rules(vec![phrase.clone()])).unwrap();
    assert_eq!(t.keyframes.len(), 1);
    let t = schedule(&s, &m, &rules(vec![phrase, section])).unwrap();
    assert_eq!(t.keyframes[0].layers[0].extent, 0.5);
}

/// Regenerating a range keeps keyframes outside it and overrides inside it (which also keep new
/// keyframes off their beat), and re-plans the rest.
#[test]
fn regenerate_keeps_overrides() {
    let s = score(4, &steady(8));
    let m = human();
    let mut r = rules(vec![beat_rule(&[&["bow"]])]);
    r.overrides = vec![Override {
        at: OverrideTime::Beat { bar: 1, beat: 3 },
        layers: mix(&["star"]),
        style: None,
    }];
    let old = schedule(&s, &m, &r).unwrap();
    let other = rules(vec![beat_rule(&[&["shrug"]])]);
    let t = regenerate(&old, 0.5..2.5, &s, &m, Some(&other)).unwrap();
    assert_eq!(
        names(&t),
        [
            "bow", "shrug", "star", "shrug", "shrug", "bow", "bow", "bow"
        ]
    );
    assert_eq!(t.keyframes[2].source, OVERRIDE_SOURCE);
    let mut previous = 0.0;
    for k in &t.keyframes {
        assert!(k.send_s >= previous && k.send_s <= k.time_s);
        previous = k.send_s;
    }
    // Without rules, the auto-choreographer's.
    let auto = regenerate(&old, 0.0..10.0, &s, &m, None).unwrap();
    assert!(
        auto.keyframes
            .iter()
            .any(|k| k.source.starts_with("auto: "))
    );
    assert!(auto.keyframes.iter().any(|k| k.source == OVERRIDE_SOURCE));
}

/// Total rotation sums the joints of the layered mix and scales with extent.
#[test]
fn total_rotation_scales_with_extent() {
    let m = human();
    let one = total_rotation_rad(&m, &mix(&["raise_arms"]));
    assert!((one - 5.2).abs() < 1e-4, "{one}");
    let half = total_rotation_rad(
        &m,
        &[Layer {
            posture: "raise_arms".into(),
            extent: 0.5,
        }],
    );
    assert!((half - 2.6).abs() < 1e-4);
}
