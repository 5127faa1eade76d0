//! The real-time contract: nothing allocates in the engine's step, in live message handling, in
//! the audio callback, or in the running engine threads. A counting global allocator (this test
//! binary only) counts every allocation of every thread, so the binary runs without libtest's
//! harness (`harness = false` in Cargo.toml), its `main` the only thread besides the engine's:
//! libtest's main thread, waiting on the test's thread, allocates now and then (4 allocations in a
//! quarter of the runs, 26 000 beside a busy process), which read as the engine's.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use pirouette::audio::clock::PlaybackClock;
use pirouette::audio::output::{AudioCommand, Callback};
use pirouette::audio::player::Player;
use pirouette::audio::sequence::{Sequence, TimedMessage};
use pirouette::audio::synth::Synth;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::timeline::{Keyframe, Timeline};
use pirouette::engine::virtual_audio::VirtualAudio;
use pirouette::engine::{ClockSource, Engine, EngineCore, EngineSetup};
use pirouette::midi::keymap::KeyMap;
use pirouette::midi::live::message;
use pirouette::model::builtin;
use pirouette::pose::{Layer, Pose};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator, only counting.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count() -> u64 {
    ALLOCATIONS.load(Ordering::SeqCst)
}

fn timeline(model: &pirouette::model::file::Model, seconds: usize) -> Timeline {
    let names: Vec<String> = model
        .pool
        .postures()
        .iter()
        .map(|p| p.name.clone())
        .collect();
    Timeline {
        model: "human".into(),
        song: None,
        keyframes: (1..=seconds * 2)
            .map(|i| Keyframe {
                time_s: i as f64 * 0.5,
                send_s: i as f64 * 0.5 - 0.5,
                layers: vec![Layer {
                    posture: names[(i * 5) % names.len()].clone(),
                    extent: 0.8,
                }],
                style: None,
                source: "test".into(),
            })
            .collect(),
    }
}

fn song(seconds: usize) -> Arc<Sequence> {
    let mut messages = Vec::new();
    for i in 0..seconds * 4 {
        let t = i as f64 * 0.25;
        messages.push(TimedMessage {
            time_s: t,
            status: 0x90,
            data1: 60 + (i % 12) as u8,
            data2: 90,
        });
        messages.push(TimedMessage {
            time_s: t + 0.2,
            status: 0x80,
            data1: 60 + (i % 12) as u8,
            data2: 0,
        });
        messages.push(TimedMessage {
            time_s: t,
            status: 0x99,
            data1: 36,
            data2: 100,
        });
    }
    Arc::new(Sequence::from_messages(messages, seconds as f64))
}

fn main() {
    nothing_allocates_in_the_real_time_paths();
    println!("test nothing_allocates_in_the_real_time_paths ... ok");
}

fn nothing_allocates_in_the_real_time_paths() {
    // The counter sees allocations (so a zero below means something).
    let probe = count();
    let v = std::hint::black_box(vec![1u8; 16]);
    drop(v);
    assert!(count() >= probe + 2);

    let model = Arc::new(builtin::load("human").unwrap());
    let tl = timeline(&model, 8);
    let performer = Box::new(Performer::new(&model, &tl, PerformerSettings::default()).unwrap());
    let spare = Box::new(Performer::new(&model, &tl, PerformerSettings::default()).unwrap());
    let mut core = EngineCore::new(
        Arc::clone(&model),
        performer,
        KeyMap::default_for(&model.pool),
    );
    let held = Pose::rest(model.skeleton.len());
    let mut broken = Pose::rest(model.skeleton.len());
    broken.rotations[3].x = f32::NAN;
    let mut pose = Pose::rest(model.skeleton.len());
    // Warm up (lazy statics, first-use paths).
    for _ in 0..10 {
        core.step();
    }
    core.midi([0x90, 60, 100]);
    core.midi([0x80, 60, 0]);

    // 1. The core: steps, live messages of every kind, a performer swap, a held pose.
    let before = count();
    let mut spare = Some(spare);
    let mut swapped_out = None;
    for i in 0..4000u32 {
        match i % 100 {
            0 => {
                core.midi([0x90, 60 + (i / 100 % 24) as u8, 40 + (i % 80) as u8]);
            }
            20 => {
                core.midi([0xB0, 64, 127]);
            }
            30 => {
                core.midi([0x80, 60 + (i / 100 % 24) as u8, 0]);
            }
            40 => {
                core.midi([0xB0, 64, 0]);
            }
            50 => {
                core.midi([0xB0, 1, (i % 128) as u8]);
                core.midi([0xB0, 74, ((i / 3) % 128) as u8]);
            }
            60 => {
                core.midi([0xE0, 0, (i % 128) as u8]);
            }
            70 if i == 1470 => core.hold_pose(Some(&held)),
            70 if i == 1970 => core.hold_pose(None),
            _ => {}
        }
        if i == 2500 {
            swapped_out = Some(core.replace_performer(spare.take().unwrap()));
        }
        // A NaN pose let go of: the elastic model's NaN guard resets its joints.
        if i == 3000 {
            core.hold_pose(Some(&broken));
        }
        if i == 3001 {
            core.hold_pose(None);
        }
        core.step();
        core.write_pose(&mut pose);
    }
    let core_allocations = count() - before;
    assert!(
        core.performer().body().elastic.stats().nan_resets > 0,
        "the NaN guard's path was taken"
    );
    drop(swapped_out);

    // 2. The audio callback: rendering, live notes, seeks, pause and play.
    let clock = Arc::new(PlaybackClock::new(48_000));
    let (tx, rx) = crossbeam_channel::bounded(64);
    let player = Player::new(Synth::builtin(48_000), song(8), 48_000);
    let mut callback = Callback::new(player, Arc::clone(&clock), rx);
    let mut data = vec![0.0f32; 512];
    tx.send(AudioCommand::SetPlaying(true)).unwrap();
    callback.process(&mut data, 2, 0);
    let before = count();
    for i in 0..2000u32 {
        match i % 250 {
            10 => tx.try_send(AudioCommand::Live([0x90, 72, 100])).unwrap(),
            50 => tx
                .try_send(AudioCommand::Seek {
                    time_s: f64::from(i % 7),
                    epoch: u64::from(i),
                })
                .unwrap(),
            90 => tx.try_send(AudioCommand::SetPlaying(false)).unwrap(),
            120 => tx.try_send(AudioCommand::SetPlaying(true)).unwrap(),
            _ => {}
        }
        callback.process(&mut data, 2, 1_000_000);
    }
    let audio_allocations = count() - before;

    // 3. The running engine: real-time thread, service thread and virtual device together.
    let clock = Arc::new(PlaybackClock::new(48_000));
    let (tx, rx) = crossbeam_channel::bounded(1024);
    let player = Player::new(Synth::builtin(48_000), song(4), 48_000);
    let device = VirtualAudio::start(
        Callback::new(player, Arc::clone(&clock), rx),
        256,
        2_000_000,
        None,
    )
    .unwrap();
    let performer = Box::new(
        Performer::new(&model, &timeline(&model, 4), PerformerSettings::default()).unwrap(),
    );
    let core = EngineCore::new(
        Arc::clone(&model),
        performer,
        KeyMap::default_for(&model.pool),
    );
    let engine = Engine::start(
        EngineSetup {
            core,
            sequence: song(4),
            rate_hz: 1000.0,
        },
        Arc::clone(&clock),
        Some((ClockSource::Virtual(device), tx)),
    )
    .unwrap();
    let sender = engine.sender();
    engine.play();
    // Let the service thread finish its checkpoints (a 4 s song) and everything settle.
    std::thread::sleep(Duration::from_millis(500));
    let steps_before = engine.stats().steps;
    let before = count();
    for i in 0..60u8 {
        let m = message(
            clock.now_s(),
            &[if i % 2 == 0 { 0x90 } else { 0x80 }, 60 + i / 2 % 24, 100],
        )
        .unwrap();
        sender.live(m);
        std::thread::sleep(Duration::from_millis(5));
        while engine.log().try_recv().is_ok() {}
    }
    let engine_allocations = count() - before;
    let steps = engine.stats().steps - steps_before;
    engine.stop();

    assert_eq!(
        core_allocations, 0,
        "allocations in 4000 core steps with live messages"
    );
    assert_eq!(audio_allocations, 0, "allocations in 2000 audio callbacks");
    assert!(steps > 250, "the engine ran ({steps} steps in ~0.3 s)");
    assert_eq!(
        engine_allocations, 0,
        "allocations while the engine ran {steps} steps"
    );
}
