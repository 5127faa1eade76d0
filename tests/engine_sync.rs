//! Pose and sound in step: the engine runs on the clock of a paced (virtual) audio device that
//! plays the song; seeking, looping and pausing must move the picture and the sound together.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;

use pirouette::audio::clock::PlaybackClock;
use pirouette::audio::sequence::{Sequence, TimedMessage};
use pirouette::audio::synth::Synth;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::timeline::{Keyframe, Timeline};
use pirouette::engine::virtual_audio::CapturedBuffer;
use pirouette::engine::{Engine, EngineCore, EngineSetup, engine_audio};
use pirouette::midi::keymap::KeyMap;
use pirouette::model::builtin;
use pirouette::model::file::Model;
use pirouette::pose::Layer;

const RATE: u32 = 48_000;
const BUFFER: usize = 256;

/// Notes sound only within [3.0, 3.2) s and [6.0, 6.2) s; silence elsewhere.
fn song() -> Arc<Sequence> {
    let note = |t: f64, on: bool| TimedMessage {
        time_s: t,
        status: if on { 0x90 } else { 0x80 },
        data1: 69,
        data2: if on { 110 } else { 0 },
    };
    Arc::new(Sequence::from_messages(
        vec![
            note(3.0, true),
            note(3.2, false),
            note(6.0, true),
            note(6.2, false),
        ],
        8.0,
    ))
}

fn timeline(model: &Model) -> Timeline {
    let names: Vec<String> = model
        .pool
        .postures()
        .iter()
        .map(|p| p.name.clone())
        .collect();
    Timeline {
        model: "human".into(),
        song: None,
        keyframes: (1..=16)
            .map(|i| Keyframe {
                time_s: i as f64 * 0.5,
                send_s: i as f64 * 0.5 - 0.5,
                layers: vec![Layer {
                    posture: names[(i * 3) % names.len()].clone(),
                    extent: 1.0,
                }],
                style: None,
                source: "test".into(),
            })
            .collect(),
        ..Default::default()
    }
}

struct Rig {
    engine: Engine,
    clock: Arc<PlaybackClock>,
    capture: Receiver<CapturedBuffer>,
    model: Arc<Model>,
    timeline: Timeline,
}

fn rig() -> Rig {
    let model = Arc::new(builtin::load("human").unwrap());
    let timeline = timeline(&model);
    let (ctx, capture) = crossbeam_channel::bounded(100_000);
    let (clock, device, tx) = engine_audio(
        song(),
        Synth::builtin(RATE),
        RATE,
        BUFFER,
        3_000_000,
        Some(ctx),
    )
    .unwrap();
    let performer =
        Box::new(Performer::new(&model, &timeline, PerformerSettings::default()).unwrap());
    let core = EngineCore::new(
        Arc::clone(&model),
        performer,
        KeyMap::default_for(&model.pool),
    );
    let engine = Engine::start(
        EngineSetup {
            core,
            sequence: song(),
            rate_hz: 1000.0,
        },
        Arc::clone(&clock),
        Some((device, tx)),
    )
    .unwrap();
    Rig {
        engine,
        clock,
        capture,
        model,
        timeline,
    }
}

/// Engine time minus clock position, read together, seconds.
fn offset_s(rig: &Rig) -> f64 {
    let clock = rig.clock.read().position_s;
    rig.engine.stats().time_s - clock
}

/// The pose the engine shows must be exactly the offline performance at the same time.
fn assert_pose_matches_offline(rig: &mut Rig) {
    let frame = rig.engine.latest().clone();
    let mut offline =
        Performer::new(&rig.model, &rig.timeline, PerformerSettings::default()).unwrap();
    offline.step_to(frame.time_s);
    assert_eq!(offline.time_s(), frame.time_s);
    assert_eq!(
        offline.pose().rotations,
        frame.pose.rotations,
        "pose at {} s",
        frame.time_s
    );
    // Positions come from the same rotations; the offline run updates them by another path
    // (feet only between samples), so they agree to float rounding.
    for (a, b) in offline.positions().iter().zip(&frame.positions) {
        assert!(a.distance(*b) < 1e-5, "{a} vs {b}");
    }
}

/// Whether the engine's newest pose is the offline performance's at its time (see
/// [`assert_pose_matches_offline`]).
fn pose_matches_offline(rig: &mut Rig) -> bool {
    let frame = rig.engine.latest().clone();
    let mut offline =
        Performer::new(&rig.model, &rig.timeline, PerformerSettings::default()).unwrap();
    offline.step_to(frame.time_s);
    offline.time_s() == frame.time_s && offline.pose().rotations == frame.pose.rotations
}

fn wait_until(what: &str, timeout: Duration, mut f: impl FnMut() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn in_step(rig: &Rig) {
    // One step of lead (1 ms) plus reading the two a moment apart. A stall of the machine can
    // hold the engine thread for a few ms at the moment of one reading, so up to five readings
    // 3 ms apart are taken: a real loss of step shows in every one of them.
    let mut offsets_ms = Vec::new();
    for _ in 0..5 {
        let off = offset_s(rig);
        if (-0.0015..=0.0025).contains(&off) {
            return;
        }
        offsets_ms.push(format!("{:.3}", off * 1e3));
        std::thread::sleep(Duration::from_millis(3));
    }
    panic!("engine − audio = {} ms", offsets_ms.join(", "));
}

/// Pose and sound stay in step through playing, a seek, a loop's wraps and a pause.
#[test]
fn seeking_looping_and_pausing_keep_pose_and_sound_in_step() {
    let mut rig = rig();
    rig.engine.play();
    std::thread::sleep(Duration::from_millis(300));
    in_step(&rig);
    assert!(rig.clock.read().position_s > 0.2);

    // Seek to just before the first note.
    let epoch_before = rig.engine.stats().epoch;
    let asked = Instant::now();
    rig.engine.seek(2.9);
    wait_until("the seek", Duration::from_secs(5), || {
        let s = rig.engine.stats();
        s.epoch != epoch_before && rig.clock.read().epoch == s.epoch
    });
    let epoch = rig.engine.stats().epoch;
    std::thread::sleep(Duration::from_millis(450));
    in_step(&rig);
    // At least the 450 ms waited past 2.9 s, at most the time since the seek was asked for (a
    // stall of the machine moves both ends, not the check).
    let pos = rig.clock.read().position_s;
    let since_asked_s = asked.elapsed().as_secs_f64();
    assert!(
        pos >= 3.2 && pos <= 2.9 + since_asked_s + 0.01,
        "position after seek {pos}, {since_asked_s:.3} s after it was asked for"
    );
    // The sound: silent from 2.9 s until the note at 3.0 s, sounding from it (as heard at the
    // song frames the buffers carry).
    let buffers: Vec<CapturedBuffer> = rig
        .capture
        .try_iter()
        .filter(|b| b.epoch == epoch && b.playing)
        .collect();
    let first = buffers.first().expect("buffers after the seek");
    assert!(
        (first.first_frame as f64 / f64::from(RATE) - 2.9).abs() < 0.002,
        "first frame {}",
        first.first_frame
    );
    for b in &buffers {
        let t0 = b.first_frame as f64 / f64::from(RATE);
        let t1 = t0 + BUFFER as f64 / f64::from(RATE);
        if t1 <= 3.0 {
            assert!(b.rms < 1e-5, "sound at {t0:.4} s before the note");
        } else if t0 >= 3.002 && t1 <= 3.2 {
            assert!(b.rms > 1e-3, "silence at {t0:.4} s during the note");
        }
    }
    assert_pose_matches_offline(&mut rig);

    // Pause: both stop where they are.
    rig.engine.pause();
    std::thread::sleep(Duration::from_millis(60));
    let (t_engine, t_clock) = (rig.engine.stats().time_s, rig.clock.read().position_s);
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(rig.engine.stats().time_s, t_engine, "the engine stopped");
    assert_eq!(rig.clock.read().position_s, t_clock, "the sound stopped");
    assert!(
        (t_engine - t_clock).abs() <= 0.0015,
        "paused apart: {t_engine} vs {t_clock}"
    );
    let _ = rig.capture.try_iter().count();
    std::thread::sleep(Duration::from_millis(50));
    assert!(
        rig.capture.try_iter().all(|b| !b.playing && b.rms < 1e-5),
        "silent while paused"
    );
    assert_pose_matches_offline(&mut rig);

    // Loop [5.8, 6.3) around the second note: play from the loop start.
    let epoch_paused = rig.engine.stats().epoch;
    rig.engine.seek(5.8);
    rig.engine.set_loop(Some((5.8, 6.3)));
    wait_until("the seek to the loop start", Duration::from_secs(5), || {
        let epoch = rig.engine.stats().epoch;
        epoch != epoch_paused && rig.clock.read().epoch == epoch
    });
    let _ = rig.capture.try_iter().count();
    let epoch_loop = rig.engine.stats().epoch;
    rig.engine.play();
    std::thread::sleep(Duration::from_millis(1600));
    let stats = rig.engine.stats();
    assert!(
        stats.epoch >= epoch_loop + 2,
        "looped at least twice (epochs {epoch_loop} → {})",
        stats.epoch
    );
    let pos = rig.clock.read().position_s;
    assert!((5.8..6.32).contains(&pos), "in the loop: {pos}");
    assert!(
        (5.8..6.32).contains(&stats.time_s),
        "engine in the loop: {}",
        stats.time_s
    );
    in_step(&rig);
    let buffers: Vec<CapturedBuffer> = rig.capture.try_iter().filter(|b| b.playing).collect();
    // The sound wraps by itself, sample-exactly: every buffer starts inside the loop (or at its
    // end, held, had a pass not been ready), and each follows the one before without a frame
    // lost or doubled: 256 frames on, less the loop's length where it wrapped.
    let (start, end) = (5.8 * f64::from(RATE), 6.3 * f64::from(RATE));
    for b in &buffers {
        let t0 = b.first_frame as f64 / f64::from(RATE);
        assert!((5.8..=6.3).contains(&t0), "sound outside the loop at {t0}");
    }
    let mut wraps = 0;
    for w in buffers.windows(2) {
        let next = w[0].first_frame + BUFFER as u64;
        if w[1].first_frame != next {
            // A wrap inside buffer w[0] (which already counts as the new pass's epoch).
            wraps += 1;
            assert!(
                next as f64 > end,
                "a jump at {} before the loop end",
                w[0].first_frame
            );
            assert_eq!(
                w[1].first_frame as f64,
                start + (next as f64 - end),
                "the wrap lost or doubled frames"
            );
        }
    }
    let mut passes: Vec<u64> = buffers.iter().map(|b| b.epoch).collect();
    passes.dedup();
    assert_eq!(
        passes.len(),
        wraps + 1,
        "an epoch for every pass, and a pass for every epoch"
    );
    assert!(wraps >= 2, "{wraps} wraps");
    // Every pass sounds the note: loud buffers in each epoch that played through 6.0 s.
    let mut epochs: Vec<u64> = buffers.iter().map(|b| b.epoch).collect();
    epochs.dedup();
    let full: Vec<u64> = epochs[..epochs.len() - 1].to_vec();
    assert!(full.len() >= 2);
    for e in full {
        assert!(
            buffers.iter().any(|b| b.epoch == e && b.rms > 1e-3),
            "pass {e} was silent"
        );
    }
    rig.engine.pause();
    std::thread::sleep(Duration::from_millis(60));
    assert_pose_matches_offline(&mut rig);
    rig.engine.stop();
}

/// An edited dance (here: another timeline) takes over where the song is, without a jump in the
/// sound: same epoch, and from then on the pose is the new dance's.
#[test]
fn a_new_dance_takes_over_without_a_jump() {
    let mut rig = rig();
    rig.engine.play();
    std::thread::sleep(Duration::from_millis(400));
    let epoch = rig.engine.stats().epoch;
    let mut edited = rig.timeline.clone();
    for k in &mut edited.keyframes {
        k.layers[0].extent = 0.5;
    }
    let performer = Performer::new(&rig.model, &edited, PerformerSettings::default()).unwrap();
    rig.engine.load_performer(performer);
    rig.timeline = edited;
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(rig.engine.stats().epoch, epoch, "no seek");
    assert_eq!(rig.clock.read().epoch, epoch, "the sound did not jump");
    in_step(&rig);
    rig.engine.pause();
    // The service prepares the new dance beside the engine: poll (a stall of the machine may
    // delay it) until the pose is the new dance's.
    wait_until("the new dance's pose", Duration::from_secs(5), || {
        pose_matches_offline(&mut rig)
    });
    assert_pose_matches_offline(&mut rig);
    rig.engine.stop();
}
