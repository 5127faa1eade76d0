//! Performing dances headlessly and taking them elsewhere: `pirouette export` is deterministic, BVH
//! survives a round trip, exports streamed as they are performed are byte for byte the exports of
//! the whole recording and hold a few blocks of frames at a time, never the whole dance, the
//! dancer stands on the floor without sliding, the linear baseline hits its keyframes, and the
//! elastic dance lands on the beat (Beat Alignment Score) more smoothly (RMS jerk) than the linear
//! baseline on every song longer than 10 s — the test songs and `songs/`.
//!
//! Touch this when the performer, grounding or a motion export changes what a dance looks like.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::{Vec2, Vec3};
use pirouette::choreo::perform::{Interp, Performer, PerformerSettings};
use pirouette::choreo::timeline::{Keyframe, Timeline};
use pirouette::choreo::{metrics, plan};
use pirouette::export::{self, Frames, bvh, gltf, json};
use pirouette::midi::{self, Score};
use pirouette::model::builtin;
use pirouette::model::file::Model;
use pirouette::pose::Layer;

const FPS: f64 = 60.0;

/// The system allocator, counting the allocations of threads that ask it to, and the bytes
/// they hold (allocated less freed, on that thread) at most.
struct CountingAllocator;

thread_local! {
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    static HELD_BYTES: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
    static PEAK_BYTES: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counters are
// thread-local cells that never allocate.
#[allow(unsafe_code)]
unsafe impl std::alloc::GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
            let held = HELD_BYTES.with(|h| {
                h.set(h.get() + layout.size() as isize);
                h.get()
            });
            PEAK_BYTES.with(|p| p.set(p.get().max(held)));
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { std::alloc::System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        if COUNTING.with(|c| c.get()) {
            HELD_BYTES.with(|h| h.set(h.get() - layout.size() as isize));
        }
        // SAFETY: `ptr` came from `alloc` above, i.e. from the system allocator.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Allocations made on this thread while running `f`.
fn allocations_in(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|a| a.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|a| a.get())
}

/// The most bytes this thread's allocations made while running `f` held at once.
fn peak_bytes_in(f: impl FnOnce()) -> usize {
    HELD_BYTES.with(|h| h.set(0));
    PEAK_BYTES.with(|p| p.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    PEAK_BYTES.with(|p| p.get()).max(0) as usize
}

fn pirouette(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pirouette"))
        .args(args)
        .env("PIROUETTE_USER_DIR", temp_dir("user"))
        .output()
        .expect("runs")
}

fn ok(args: &[&str]) -> Output {
    let out = pirouette(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pirouette-export-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn human() -> Model {
    builtin::load("human").unwrap()
}

fn song(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/midi")
        .join(name)
}

/// Every song the dance tests cover: the test MIDI files, midly's assets and `songs/*.mid`
/// (scanned, so songs added later are covered too), with their scores.
fn all_songs() -> Vec<(PathBuf, Score)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    for dir in ["tests/data/midi", "tests/data/midi/peer-midly", "songs"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
            if ["mid", "midi", "rmi"].contains(&ext.to_ascii_lowercase().as_str()) {
                paths.push(path);
            }
        }
    }
    paths.sort();
    paths
        .into_iter()
        .filter_map(|p| midi::load_score(&p).ok().map(|s| (p, s)))
        .collect()
}

/// A dance with one pose mix on every beat, each target sent on its beat (as the measurement in
/// `docs/design.md`, *Landing on the beat*, does): postures and extents drawn from the pool by a fixed pseudo-random sequence.
fn on_beat_dance(score: &Score, model: &Model) -> Timeline {
    let names: Vec<&str> = model
        .pool
        .postures()
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut draw = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut keyframes = Vec::with_capacity(score.beats_s().len());
    let pick = |u: f64| names[(u * names.len() as f64) as usize % names.len()].to_owned();
    for &time_s in score.beats_s() {
        let mut layers = vec![Layer {
            posture: pick(draw()),
            extent: 0.6 + 0.6 * draw() as f32,
        }];
        if draw() < 0.4 {
            layers.push(Layer {
                posture: pick(draw()),
                extent: 0.4 + 0.4 * draw() as f32,
            });
        }
        keyframes.push(Keyframe {
            time_s,
            send_s: time_s,
            layers,
            style: None,
            source: "test: on the beat".into(),
        });
    }
    Timeline {
        model: model.skeleton.name().to_owned(),
        song: None,
        keyframes,
        ..Default::default()
    }
}

fn save_dance(timeline: &Timeline, name: &str) -> PathBuf {
    let path = temp_dir("dances").join(format!("{name}.toml"));
    timeline.save(&path).unwrap();
    path
}

fn record(model: &Model, timeline: &Timeline, interp: Interp, end_s: f64) -> export::Recording {
    let settings = PerformerSettings {
        interp,
        ..PerformerSettings::default()
    };
    let mut performer = Performer::new(model, timeline, settings).unwrap();
    export::record(&mut performer, FPS, end_s)
}

/// Two exports of the same song and dance are byte-identical, as BVH and as JSON, from a dance
/// file and from the scheduler.
#[test]
fn export_is_deterministic() {
    let dir = temp_dir("determinism");
    let midi = song("music21_k525short.mid");
    let score = midi::load_score(&midi).unwrap();
    let dance = save_dance(&on_beat_dance(&score, &human()), "k525");
    let (midi, dance) = (midi.to_str().unwrap(), dance.to_str().unwrap());
    for (ext, extra) in [
        ("bvh", vec!["--dance", dance]),
        ("json", vec!["--dance", dance, "--fps", "30"]),
        ("bvh", vec!["--interp", "linear", "--dance", dance]),
        ("bvh", vec![]),
    ] {
        let files: Vec<Vec<u8>> = (0..2)
            .map(|i| {
                let out = dir.join(format!("{i}.{ext}"));
                let mut args = vec!["export", midi, "-o", out.to_str().unwrap()];
                args.extend(&extra);
                ok(&args);
                std::fs::read(&out).unwrap()
            })
            .collect();
        assert!(!files[0].is_empty());
        assert!(files[0] == files[1], "{ext} {extra:?} differs between runs");
    }
}

/// A BVH export parses back with the skeleton's hierarchy (every joint, its parent and rest offset
/// in centimetres), one frame per sample of the whole song, and forward kinematics of its frames
/// gives the exported joint positions within 1 mm.
#[test]
fn bvh_round_trip() {
    let dir = temp_dir("round-trip");
    let midi = song("music21_test06.mid");
    let model = human();
    let score = midi::load_score(&midi).unwrap();
    let dance = save_dance(&on_beat_dance(&score, &model), "test06");
    let (bvh_out, json_out) = (dir.join("d.bvh"), dir.join("d.json"));
    for out in [&bvh_out, &json_out] {
        ok(&[
            "export",
            midi.to_str().unwrap(),
            "--dance",
            dance.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
    }
    let file = bvh::load(&bvh_out).unwrap();
    let s = &model.skeleton;
    assert_eq!(file.joints.len(), s.len());
    for (id, j) in s.ids().zip(&file.joints) {
        assert_eq!(j.name, s.joint(id).name);
        assert_eq!(j.parent, s.parent(id).map(|p| p.index()));
        let expected = if id.index() == 0 {
            Vec3::ZERO
        } else {
            s.joint(id).rest_offset
        };
        assert!(
            (j.offset.as_vec3() - expected * 100.0).length() < 1e-3,
            "{}",
            j.name
        );
        assert_eq!(
            j.end_site.is_some(),
            s.children(id).is_empty(),
            "{}",
            j.name
        );
    }
    let frames = (score.end_time_s() * FPS).floor() as usize + 1;
    assert_eq!(file.frame_count(), frames);
    assert!((file.fps() - FPS).abs() < 1e-3);
    let positions = file.positions(0.01);
    let exported = json::read(&json_out).unwrap();
    assert_eq!(exported.positions.len(), positions.len());
    let worst = positions
        .iter()
        .zip(&exported.positions)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0f32, f32::max);
    assert!(
        worst < 1e-3,
        "BVH FK is {worst} m from the exported positions"
    );
    // And against the library's own recording, before any text formatting.
    let recording = record(
        &model,
        &on_beat_dance(&score, &model),
        Interp::Elastic,
        score.end_time_s(),
    );
    let worst = positions
        .iter()
        .zip(&recording.positions)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-3, "BVH FK is {worst} m from the performance");
}

/// `pirouette score` reads BVH and JSON exports and reports the same beat alignment and jerk as
/// the library computes on the performance.
#[test]
fn score_reads_exports() {
    let dir = temp_dir("score");
    let midi = song("music21_test06.mid");
    let model = human();
    let score = midi::load_score(&midi).unwrap();
    let timeline = on_beat_dance(&score, &model);
    let dance = save_dance(&timeline, "test06-score");
    let recording = record(&model, &timeline, Interp::Elastic, score.end_time_s());
    let n = recording.joint_count();
    let bas = metrics::beat_alignment_score(&recording.positions, n, FPS, score.beats_s()).unwrap();
    let jerk = metrics::rms_jerk(&recording.positions, n, FPS);
    for ext in ["bvh", "json"] {
        let out = dir.join(format!("d.{ext}"));
        ok(&[
            "export",
            midi.to_str().unwrap(),
            "--dance",
            dance.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let printed = ok(&[
            "score",
            out.to_str().unwrap(),
            midi.to_str().unwrap(),
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&printed.stdout).unwrap();
        let got_bas = v["bas"].as_f64().unwrap();
        let got_jerk = v["rms_jerk_m_s3"].as_f64().unwrap();
        assert!(
            (got_bas - bas).abs() < 0.02,
            "{ext}: BAS {got_bas} vs {bas}"
        );
        assert!(
            (got_jerk - jerk).abs() < 0.02 * jerk,
            "{ext}: jerk {got_jerk} vs {jerk}"
        );
        assert_eq!(v["beats"], 64);
        let text = ok(&["score", out.to_str().unwrap(), midi.to_str().unwrap()]);
        assert!(String::from_utf8_lossy(&text.stdout).contains("beat alignment score"));
    }
}

/// An output of no format export writes is a usage error: one line naming the file, status 2.
#[test]
fn unknown_export_format_is_an_error() {
    let out = pirouette(&[
        "export",
        song("music21_test01.mid").to_str().unwrap(),
        "-o",
        "x.fbx",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("error: x.fbx: unknown export format") && err.lines().count() == 1,
        "{err}"
    );
}

/// Horizontal travel of every contact over each stretch it stays planted, and the lowest point of
/// the body at every frame (the highest only over frames it stands, not mid-hop), over a whole
/// performance sampled at 60 fps. A stepping dancer's contacts are its feet's, planted while the
/// floor plan stands them.
fn grounding_figures(model: &Model, timeline: &Timeline, end_s: f64) -> (f32, f32, f32) {
    let mut performer = Performer::new(model, timeline, PerformerSettings::default()).unwrap();
    let contacts: Vec<(usize, usize)> = match (performer.ground(), performer.footing()) {
        (Some(ground), _) => ground
            .contacts()
            .iter()
            .enumerate()
            .map(|(i, c)| (i, c.index()))
            .collect(),
        (None, Some(footing)) => footing
            .legs()
            .iter()
            .enumerate()
            .flat_map(|(i, leg)| leg.contacts().iter().map(move |c| (i, c.index())))
            .collect(),
        (None, None) => panic!("the human stands on something"),
    };
    let mut anchor: Vec<Option<Vec2>> = vec![None; contacts.len()];
    let (mut slide, mut lowest, mut highest) = (0.0f32, f32::INFINITY, f32::NEG_INFINITY);
    for f in 0..=(end_s * FPS) as usize {
        performer.step_to(f as f64 / FPS);
        let positions = performer.positions();
        let low = positions.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        lowest = lowest.min(low);
        // A hop leaves the floor on purpose: the body stands only while a foot is planted.
        let hopping = performer
            .stance()
            .is_some_and(|(stance, _)| stance.feet.iter().all(|f| !f.planted));
        if !hopping {
            highest = highest.max(low);
        }
        for (k, &(i, c)) in contacts.iter().enumerate() {
            let planted = match (performer.ground(), performer.stance()) {
                (Some(ground), _) => ground.is_planted(i),
                (None, Some((stance, _))) => stance.feet[i].planted,
                (None, None) => false,
            };
            let here = Vec2::new(positions[c].x, positions[c].z);
            if planted {
                let start = *anchor[k].get_or_insert(here);
                slide = slide.max((here - start).length());
            } else {
                anchor[k] = None;
            }
        }
    }
    (slide, lowest, highest)
}

/// Over whole dances of real songs (on the beat, and as the scheduler plans them) the human's
/// lowest point stays within 2 cm of the floor and a planted contact moves less than 1 cm while
/// it stays planted.
#[test]
fn the_dancer_stands_on_the_floor() {
    let model = human();
    for name in [
        "music21_k525short.mid",
        "peer-midly/Levels.mid",
        "music21_test07.mid",
    ] {
        let path = song(name);
        let score = midi::load_score(&path).unwrap();
        let planned = pirouette::choreo::plan::plan(&score, &model, Some(&path), None)
            .unwrap()
            .timeline;
        for (kind, timeline) in [
            ("on the beat", on_beat_dance(&score, &model)),
            ("planned", planned),
        ] {
            let (slide, lowest, highest) = grounding_figures(&model, &timeline, score.end_time_s());
            eprintln!(
                "{name} ({kind}): planted contacts slid at most {:.1} mm; lowest point {:.1}…{:.1} mm",
                slide * 1e3,
                lowest * 1e3,
                highest * 1e3
            );
            assert!(
                slide < 0.01,
                "{name} ({kind}): a planted contact slid {slide} m"
            );
            assert!(
                lowest > -0.02 && highest < 0.02,
                "{name} ({kind}): lowest point {lowest}…{highest}"
            );
        }
    }
}

/// Exports written as they are performed — BVH, JSON, `.glb` and `.gltf`, from the start and
/// from a later frame, over more frames than a writer holds at once — are byte for byte what the
/// writers make of the whole recording of the same frames.
#[test]
fn streamed_exports_are_the_recorded_exports() {
    let dir = temp_dir("streamed");
    let model = human();
    let score = midi::load_score(&song("music21_k525short.mid")).unwrap();
    let timeline = on_beat_dance(&score, &model);
    let performer = || Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
    let mesh = pirouette::render::mesh::BodyMesh::new(&model.skeleton).to_skinned();
    // 100 fps over the song: about 5 000 frames, over one writer block.
    for frames in [
        Frames::whole(100.0, score.end_time_s()),
        Frames::between(100.0, 7.3, 9.0),
    ] {
        let recording = export::record_frames(&mut performer(), frames);
        assert_eq!(recording.frame_count() as u64, frames.count);
        let path = |ext: &str| dir.join(format!("{}.{ext}", frames.first));
        bvh::export(&path("bvh"), &mut performer(), frames).unwrap();
        assert!(std::fs::read(path("bvh")).unwrap() == bvh::write(&recording).into_bytes());
        json::export(&path("json"), &mut performer(), frames).unwrap();
        assert!(std::fs::read(path("json")).unwrap() == json::write(&recording).into_bytes());
        gltf::export(&path("glb"), &mut performer(), frames, &mesh).unwrap();
        assert!(std::fs::read(path("glb")).unwrap() == gltf::to_glb(&recording, &mesh));
        gltf::export(&path("gltf"), &mut performer(), frames, &mesh).unwrap();
        assert!(
            std::fs::read(path("gltf")).unwrap()
                == gltf::to_gltf_text(&recording, &mesh).into_bytes()
        );
        // The saves of a whole recording write the same files.
        bvh::save_bvh(&path("saved.bvh"), &recording).unwrap();
        assert!(std::fs::read(path("saved.bvh")).unwrap() == std::fs::read(path("bvh")).unwrap());
        gltf::save_gltf(&path("saved.gltf"), &recording, &mesh).unwrap();
        assert!(std::fs::read(path("saved.gltf")).unwrap() == std::fs::read(path("gltf")).unwrap());
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "scratch files left behind: {left:?}");
}

/// Exporting holds a few blocks of frames at a time, not the dance: every format's export of
/// 36 000 frames holds under a third of what their recording would, and no more than an export
/// of a quarter as many frames.
#[test]
fn exports_hold_a_few_blocks_not_the_dance() {
    let dir = temp_dir("memory");
    let model = human();
    let score = midi::load_score(&song("music21_k525short.mid")).unwrap();
    let timeline = on_beat_dance(&score, &model);
    let mesh = pirouette::render::mesh::BodyMesh::new(&model.skeleton).to_skinned();
    let n = model.skeleton.len();
    // A high frame rate makes many frames of a short song (the memory grows with frames).
    let fps = 36_000.0 / score.end_time_s();
    let peak = |frames: Frames, ext: &str| {
        let mut performer =
            Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
        let path = dir.join(format!("{}.{ext}", frames.count));
        peak_bytes_in(|| match ext {
            "bvh" => bvh::export(&path, &mut performer, frames).unwrap(),
            "json" => json::export(&path, &mut performer, frames).unwrap(),
            _ => gltf::export(&path, &mut performer, frames, &mesh).unwrap(),
        })
    };
    let long = Frames::whole(fps, score.end_time_s());
    let short = Frames::whole(fps / 4.0, score.end_time_s());
    let recording_bytes = long.count as usize * (n * 24 + 12);
    for ext in ["bvh", "json", "glb", "gltf"] {
        let (long_peak, short_peak) = (peak(long, ext), peak(short, ext));
        assert!(
            long_peak < recording_bytes / 3,
            "{ext}: {long_peak} bytes held at most, for {recording_bytes} of recording"
        );
        assert!(
            long_peak <= short_peak + (1 << 20),
            "{ext}: {long_peak} bytes held for {} frames, {short_peak} for {}",
            long.count,
            short.count
        );
    }
}

/// Performing allocates nothing once constructed: elastic (with wind, styles and the tempo fit)
/// and linear, grounded, through a whole song.
#[test]
fn performing_allocates_nothing() {
    let model = human();
    let score = midi::load_score(&song("music21_k525short.mid")).unwrap();
    let mut timeline = on_beat_dance(&score, &model);
    for (i, k) in timeline.keyframes.iter_mut().enumerate() {
        k.style = pirouette::physics::elastic::Style::ALL.get(i % 7).copied();
    }
    for interp in [Interp::Elastic, Interp::Linear] {
        let settings = PerformerSettings {
            interp,
            wind: pirouette::physics::wind::Wind::new(Vec3::X, 3.0, 0.5),
            ..PerformerSettings::default()
        };
        let mut performer = Performer::new(&model, &timeline, settings).unwrap();
        let mut pose = performer.pose();
        let count = allocations_in(|| {
            for f in 0..=(score.end_time_s() * FPS) as usize {
                performer.step_to(f as f64 / FPS);
                performer.write_pose(&mut pose);
            }
        });
        assert_eq!(count, 0, "{interp:?}: {count} allocations while performing");
    }
}

/// Bending the knees lowers the hips (by over 10 cm) while the feet stay on the floor, unmoved.
#[test]
fn bending_knees_lowers_the_hips() {
    let model = human();
    let timeline = Timeline {
        model: "human".into(),
        song: None,
        keyframes: vec![Keyframe {
            time_s: 0.5,
            send_s: 0.0,
            layers: vec![Layer {
                posture: "bend_knees".into(),
                extent: 1.0,
            }],
            style: None,
            source: String::new(),
        }],
        ..Default::default()
    };
    let mut performer = Performer::new(&model, &timeline, PerformerSettings::default()).unwrap();
    let s = &model.skeleton;
    let hips = s.find("hips").unwrap().index();
    let heel = s.find("right_heel").unwrap().index();
    let (hips_rest, heel_rest) = (performer.positions()[hips], performer.positions()[heel]);
    performer.step_to(3.0);
    let (hips_now, heel_now) = (performer.positions()[hips], performer.positions()[heel]);
    assert!(
        hips_now.y < hips_rest.y - 0.1,
        "hips {hips_rest} → {hips_now}"
    );
    assert!(
        heel_now.y.abs() < 2e-3 && (heel_now - heel_rest).length() < 5e-3,
        "heel {heel_rest} → {heel_now}"
    );
}

/// The linear baseline passes through each keyframe's pose exactly at its landing time, over a
/// whole song (beats at 120 BPM fall on the 1 ms step grid).
#[test]
fn linear_hits_every_keyframe() {
    let model = human();
    let score = midi::load_score(&song("music21_test06.mid")).unwrap();
    let timeline = on_beat_dance(&score, &model);
    let settings = PerformerSettings {
        interp: Interp::Linear,
        ..PerformerSettings::default()
    };
    let mut performer = Performer::new(&model, &timeline, settings).unwrap();
    for k in &timeline.keyframes {
        performer.step_to(k.time_s);
        let expected = model.pool.mix(&model.skeleton, &k.layers).unwrap();
        assert_eq!(
            performer.pose().rotations,
            expected.rotations,
            "keyframe at {} s",
            k.time_s
        );
    }
}

/// On every song longer than 10 s the dance `pirouette export` makes (the song's own mapping, else
/// the auto-choreographer, through the scheduler) has a Beat Alignment Score of at least 0.30 and
/// at most half the RMS jerk of the linear baseline over the same keyframes. The steps are taken
/// out: they move the feet and the root alike under both, so they would only blur what the
/// elastic model does (tests/stepping.rs judges the stepping dance, BAS included).
#[test]
fn elastic_lands_on_the_beat_smoothly() {
    let model = human();
    let songs: Vec<(PathBuf, Score)> = all_songs()
        .into_iter()
        .filter(|(_, s)| s.end_time_s() > 10.0)
        .collect();
    assert!(songs.len() >= 15, "only {} songs over 10 s", songs.len());
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
    let results: Vec<(String, f64, f64, f64, f64)> = std::thread::scope(|scope| {
        let chunks: Vec<_> = songs
            .chunks(songs.len().div_ceil(threads))
            .map(|chunk| {
                let model = &model;
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|(path, score)| {
                            let stepping =
                                plan::plan(score, model, Some(path), None).unwrap().timeline;
                            let timeline = Timeline {
                                steps: Vec::new(),
                                ..stepping
                            };
                            let measure = |interp| {
                                let r = record(model, &timeline, interp, score.end_time_s());
                                let n = r.joint_count();
                                let bas = metrics::beat_alignment_score(
                                    &r.positions,
                                    n,
                                    FPS,
                                    score.beats_s(),
                                );
                                (bas.unwrap_or(0.0), metrics::rms_jerk(&r.positions, n, FPS))
                            };
                            let (bas, jerk) = measure(Interp::Elastic);
                            let (linear_bas, linear_jerk) = measure(Interp::Linear);
                            let name = path.file_name().unwrap().to_string_lossy().into_owned();
                            (name, bas, jerk, linear_bas, linear_jerk)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        chunks.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    let mut failures = Vec::new();
    for (name, bas, jerk, linear_bas, linear_jerk) in &results {
        let ratio = jerk / linear_jerk;
        eprintln!(
            "{name:<24} BAS {bas:.3} (linear {linear_bas:.3})  RMS jerk {jerk:7.1} m/s³ = {ratio:.2}× linear {linear_jerk:.1}"
        );
        if *bas < 0.30 || ratio > 0.5 {
            failures.push(format!("{name}: BAS {bas:.3}, jerk {ratio:.2}× linear"));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
