//! Dancers dance with their feet (issue 21), judged as `pirouette score` judges an export: every
//! bundled song and every file of `tests/data/midi/` (the shared MIDI files) longer than 20 s, planned as `pirouette
//! export` plans it (the song's mapping, else the auto-choreographer), performed, sampled at
//! 60 fps, and measured — foot skate, PFC, foot travel, the hips on the stage, the Beat Alignment
//! Score, touchdowns on the beat, no foot below the floor. The dog and the centipede step too.
//!
//! Touch this when a footwork promise in the README changes; the bounds below are the README's.

use std::path::{Path, PathBuf};

use glam::Vec3;

use pirouette::choreo::metrics;
use pirouette::choreo::metrics::feet::{self, Feet};
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::plan::plan;
use pirouette::export::record;
use pirouette::midi;
use pirouette::model::builtin;
use pirouette::skeleton::{JointId, Skeleton};

const FPS: f64 = 60.0;

/// The most of its near-floor frames a foot joint may slide in.
const MAX_SKATE: f64 = 0.02;
/// The most PFC may be (the AIST++ dancers score 1.33).
const MAX_PFC: f64 = 1.0;
/// Least foot travel on every song, and on average, metres a minute.
const MIN_TRAVEL: f64 = 10.0;
const MIN_MEAN_TRAVEL: f64 = 20.0;
/// Half the stage's side, metres.
const STAGE_HALF_M: f32 = 2.0;
/// Least Beat Alignment Score.
const MIN_BAS: f64 = 0.30;
/// Least share of touchdowns within 50 ms of a beat.
const MIN_ON_BEAT: f64 = 0.8;
/// Lowest a foot joint may go, metres.
const LOWEST_M: f64 = -0.01;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// What one song's dance measured.
#[derive(Debug)]
struct Judged {
    song: String,
    seconds: f64,
    skate: f64,
    pfc: f64,
    travel: f64,
    hips_m: f32,
    bas: f64,
    on_beat: f64,
    touchdowns: usize,
    lowest_m: f64,
}

/// Dances `song` with `model` as the export does and measures it.
fn judge(model: &str, song: &Path) -> Judged {
    let m = builtin::load(model).unwrap();
    let score = midi::load_score(song).unwrap();
    let timeline = plan(&score, &m, Some(song), None).unwrap().timeline;
    assert!(
        !timeline.steps.is_empty(),
        "{}: {model} takes no steps",
        song.display()
    );
    let mut performer = Performer::new(&m, &timeline, PerformerSettings::default()).unwrap();
    let seconds = score.end_time_s();
    let recording = record(&mut performer, FPS, seconds);
    let n = m.skeleton.len();
    let positions: Vec<Vec3> = (0..recording.frame_count())
        .flat_map(|f| recording.frame_positions(f).to_vec())
        .collect();
    let names: Vec<&str> = m
        .skeleton
        .joints()
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    let found = Feet::find(&names).expect("a legged model has feet");
    let skate = feet::skate_ratio(&positions, n, FPS, &found.contacts).unwrap_or(0.0);
    let pfc = found.pfc.map_or(0.0, |joints| {
        feet::pfc(
            &feet::resample(&positions, n, FPS, feet::PFC_FPS),
            n,
            joints,
        )
    });
    let travel = feet::foot_travel_m_per_min(&positions, n, FPS, &found.ankles);
    let hips_m = (0..recording.frame_count())
        .map(|f| {
            let p = positions[f * n];
            p.x.abs().max(p.z.abs())
        })
        .fold(0.0f32, f32::max);
    let bas = metrics::beat_alignment_score(&positions, n, FPS, score.beats_s()).unwrap_or(0.0);
    // A foot is its ankle (or paw) with the contacts below it on its side.
    let mut downs = Vec::new();
    for &ankle in &found.ankles {
        let foot: Vec<usize> = std::iter::once(ankle)
            .chain(
                found
                    .contacts
                    .iter()
                    .copied()
                    .filter(|&c| below(&m.skeleton, ankle, c)),
            )
            .collect();
        downs.extend(feet::touchdowns_s(&positions, n, FPS, &foot, 0.0));
    }
    let on_beat = feet::share_near_beats(&downs, score.beats_s(), 0.05).unwrap_or(0.0);
    let lowest_m = feet::lowest_m(&positions, n, &found.contacts);
    Judged {
        song: song.file_name().unwrap().to_string_lossy().into_owned(),
        seconds,
        skate,
        pfc,
        travel,
        hips_m,
        bas,
        on_beat,
        touchdowns: downs.len(),
        lowest_m,
    }
}

/// Whether joint `j` hangs below joint `ancestor` (or is it).
fn below(skeleton: &Skeleton, ancestor: usize, j: usize) -> bool {
    let mut at = Some(JointId(j as u16));
    while let Some(id) = at {
        if id.index() == ancestor {
            return true;
        }
        at = skeleton.parent(id);
    }
    false
}

/// Every bundled song, and every MIDI file of `tests/data/midi` (the shared files, with their
/// `peer-midly` folder) longer than 20 s.
fn songs() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["songs", "tests/data/midi", "tests/data/midi/peer-midly"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "mid" || e == "rmi"))
            .collect();
        files.sort();
        for f in files {
            let long = midi::load_score(&f).is_ok_and(|s| s.end_time_s() > 20.0);
            if dir == "songs" || long {
                out.push(f);
            }
        }
    }
    out
}

/// The human steps every song within every bound of the issue: no skating, PFC under the
/// AIST++ dancers', travel, the stage, the beat, the floor.
#[test]
fn the_human_dances_with_its_feet_on_every_song() {
    let songs = songs();
    assert!(songs.len() >= 8, "the songs are there: {songs:?}");
    let judged: Vec<Judged> = songs.iter().map(|s| judge("human", s)).collect();
    for j in &judged {
        println!("{j:?}");
    }
    for j in &judged {
        let at = &j.song;
        assert!(j.skate <= MAX_SKATE, "{at}: foot skate {:.4}", j.skate);
        assert!(j.pfc <= MAX_PFC, "{at}: PFC {:.4}", j.pfc);
        assert!(j.travel >= MIN_TRAVEL, "{at}: travel {:.1} m/min", j.travel);
        assert!(j.hips_m <= STAGE_HALF_M, "{at}: hips {:.2} m out", j.hips_m);
        assert!(j.bas >= MIN_BAS, "{at}: BAS {:.3}", j.bas);
        assert!(
            j.touchdowns as f64 >= j.seconds / 2.0,
            "{at}: only {} touchdowns in {:.0} s",
            j.touchdowns,
            j.seconds
        );
        assert!(
            j.on_beat >= MIN_ON_BEAT,
            "{at}: on the beat {:.2}",
            j.on_beat
        );
        assert!(
            j.lowest_m >= LOWEST_M,
            "{at}: a foot at {:.4} m",
            j.lowest_m
        );
    }
    let mean = judged.iter().map(|j| j.travel).sum::<f64>() / judged.len() as f64;
    assert!(mean >= MIN_MEAN_TRAVEL, "mean travel {mean:.1} m/min");
}

/// The dog and the centipede step on every bundled song without their paws or feet skating, and
/// never through the floor.
#[test]
fn the_dog_and_the_centipede_step_without_skating() {
    for model in ["quadruped", "myriapod"] {
        for song in songs()
            .iter()
            .filter(|s| s.starts_with(root().join("songs")))
        {
            let j = judge(model, song);
            println!("{model} {j:?}");
            let at = format!("{model} on {}", j.song);
            assert!(j.skate <= MAX_SKATE, "{at}: foot skate {:.4}", j.skate);
            assert!(j.travel >= 1.0, "{at}: travel {:.1} m/min", j.travel);
            assert!(j.hips_m <= STAGE_HALF_M, "{at}: hips {:.2} m out", j.hips_m);
            assert!(
                j.lowest_m >= LOWEST_M,
                "{at}: a foot at {:.4} m",
                j.lowest_m
            );
        }
    }
}

/// The export carries the stepping dancer's root: its translation travels and its rotation turns.
#[test]
fn exports_carry_the_travelling_turning_root() {
    let m = builtin::load("human").unwrap();
    let song = root().join("songs/groove_44.mid");
    let score = midi::load_score(&song).unwrap();
    let timeline = plan(&score, &m, Some(&song), None).unwrap().timeline;
    let mut performer = Performer::new(&m, &timeline, PerformerSettings::default()).unwrap();
    let recording = record(&mut performer, 30.0, 40.0);
    let (mut travelled, mut turned) = (0.0f32, 0.0f32);
    let first = recording.pose(0);
    for f in 1..recording.frame_count() {
        let pose = recording.pose(f);
        let flat = (pose.root_translation - first.root_translation) * Vec3::new(1.0, 0.0, 1.0);
        travelled = travelled.max(flat.length());
        let q = glam::Quat::from_scaled_axis(pose.rotations[0]);
        let forward = q * Vec3::Z;
        turned = turned.max(forward.x.atan2(forward.z).abs());
    }
    assert!(travelled >= 0.5, "the root travels {travelled:.2} m");
    assert!(turned >= 1.0, "the root turns {turned:.2} rad");
}

/// `--stage` sets the floor the dancer travels: on a 2 m × 2 m stage the hips stay within a
/// metre of its centre all song (on the default 4 m they go further), and a stage given wrongly
/// is one clear line.
#[test]
fn the_stage_is_what_export_is_told() {
    let dir = tempfile::TempDir::new().unwrap();
    let bin = env!("CARGO_BIN_EXE_pirouette");
    let song = root().join("songs/groove_44.mid");
    let hips_reach = |stage: &str| {
        let out = dir.path().join(format!("{stage}.json"));
        let status = std::process::Command::new(bin)
            .args([
                "export",
                song.to_str().unwrap(),
                "--fps",
                "20",
                "--stage",
                stage,
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(status.status.success(), "{status:?}");
        let positions = pirouette::export::json::read(&out).unwrap();
        let n = positions.joints.len();
        positions
            .positions
            .chunks(n)
            .map(|frame| frame[0].x.abs().max(frame[0].z.abs()))
            .fold(0.0f32, f32::max)
    };
    let small = hips_reach("2x2");
    let large = hips_reach("4x4");
    assert!(small <= 1.0, "hips {small:.2} m out on a 2 m stage");
    assert!(
        large > small,
        "the 4 m stage lets the dancer go further ({large:.2} m)"
    );
    let bad = std::process::Command::new(bin)
        .args(["export", song.to_str().unwrap(), "--stage", "4", "-o"])
        .arg(dir.path().join("x.json"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: --stage 4:") && err.lines().count() == 1,
        "{err}"
    );
}

/// The floor plan `floor_plan_of` gives (what the studio draws the footprints from) is the one
/// the performer dances.
#[test]
fn the_floor_plan_alone_is_the_performers() {
    let m = builtin::load("human").unwrap();
    let song = root().join("songs/waltz_34.mid");
    let score = midi::load_score(&song).unwrap();
    let timeline = plan(&score, &m, Some(&song), None).unwrap().timeline;
    let settings = PerformerSettings::default();
    let performer = Performer::new(&m, &timeline, settings).unwrap();
    let alone = pirouette::choreo::perform::floor_plan_of(&m, &timeline, &settings)
        .unwrap()
        .expect("the human steps the waltz");
    let danced = performer.floor_plan().unwrap();
    assert!(!alone.landings().is_empty());
    assert_eq!(&alone, danced);
}
