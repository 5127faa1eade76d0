//! The real-time contract: nothing allocates or frees in the engine's step, in live message
//! handling, in the audio callback, or in the running engine threads, even when the service thread
//! has fallen behind. A counting global allocator (this test binary only) counts every allocation
//! and free of every thread, and apart those of a thread that marks itself watched, so the binary
//! runs without libtest's harness (`harness = false` in Cargo.toml), its `main` the only thread
//! besides the engine's: libtest's main thread, waiting on the test's thread, allocates now and
//! then, which would read as the engine's.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use pirouette::audio::clock::PlaybackClock;
use pirouette::audio::output::{AudioCommand, Callback};
use pirouette::audio::player::Player;
use pirouette::audio::sequence::{Sequence, TimedMessage};
use pirouette::audio::synth::Synth;
use pirouette::choreo::floor::Stage;
use pirouette::choreo::live_steps::LiveSteps;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::timeline::{Keyframe, Timeline};
use pirouette::engine::virtual_audio::VirtualAudio;
use pirouette::engine::{
    ClockSource, Command, Engine, EngineCore, EngineSetup, GRAVE_SLOTS, ManualEngine,
    REQUEST_CAPACITY,
};
use pirouette::midi::keymap::KeyMap;
use pirouette::midi::live::message;
use pirouette::model::builtin;
use pirouette::pose::{Layer, Pose};

struct Counting;

/// Allocations and frees of every thread.
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
/// Allocations (and reallocations) of watched threads.
static WATCHED_ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
/// Frees of watched threads.
static WATCHED_FREES: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Whether this thread is watched: it stands for the real-time thread (a `const` cell with
    /// nothing to drop, so reading it neither allocates nor fails while the thread ends).
    static WATCHED: Cell<bool> = const { Cell::new(false) };
}

fn watched() -> bool {
    WATCHED.with(Cell::get)
}

// SAFETY: forwards to the system allocator, only counting.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        if watched() {
            WATCHED_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        if watched() {
            WATCHED_FREES.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        if watched() {
            WATCHED_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count() -> u64 {
    ALLOCATIONS.load(Ordering::SeqCst)
}

/// Runs `f` as the real-time thread would: watched, its allocations and frees counted apart.
fn as_real_time<T>(f: impl FnOnce() -> T) -> T {
    WATCHED.with(|w| w.set(true));
    let out = f();
    WATCHED.with(|w| w.set(false));
    out
}

/// Allocations and frees of watched threads so far.
fn watched_counts() -> (u64, u64) {
    (
        WATCHED_ALLOCATIONS.load(Ordering::SeqCst),
        WATCHED_FREES.load(Ordering::SeqCst),
    )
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
        ..Default::default()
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
    the_real_time_loop_frees_nothing_when_the_service_falls_behind();
    println!("test the_real_time_loop_frees_nothing_when_the_service_falls_behind ... ok");
    a_step_key_allocates_nothing_on_the_real_time_loop();
    println!("test a_step_key_allocates_nothing_on_the_real_time_loop ... ok");
}

/// A manual engine stepping `core` at 1 kHz over a 4-second song, on a 48 kHz playback clock of
/// its own (returned too, for stamping live messages).
fn manual_engine(core: EngineCore) -> (ManualEngine, Arc<PlaybackClock>) {
    let clock = Arc::new(PlaybackClock::new(48_000));
    let manual = ManualEngine::new(
        EngineSetup {
            core,
            sequence: song(4),
            rate_hz: 1000.0,
        },
        Arc::clone(&clock),
    );
    (manual, clock)
}

/// Nothing allocates in 4000 core steps with live messages of every kind, in 2000 audio
/// callbacks with seeks and pauses, or while the running engine's threads take 60 live keys.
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

/// With the service thread stopped, its queue full and its graveyard filled, the real-time loop
/// takes every kind of box-carrying command and request-making command without allocating or
/// freeing: the boxes it lets go of wait in the graveyard (one slot each, taken by their
/// senders), the commands beyond the slots and the requests beyond the queue are refused on
/// the senders' side and counted, and once the service runs again every slot comes back.
fn the_real_time_loop_frees_nothing_when_the_service_falls_behind() {
    let model = Arc::new(builtin::load("human").unwrap());
    let tl = timeline(&model, 4);
    let new_dance = || Box::new(Performer::new(&model, &tl, PerformerSettings::default()).unwrap());
    let core = EngineCore::new(
        Arc::clone(&model),
        new_dance(),
        KeyMap::default_for(&model.pool),
    );
    let (mut manual, _) = manual_engine(core);
    let keymap = KeyMap::default_for(&model.pool);
    let pose = Pose::rest(model.skeleton.len());
    // Warm up (first-use paths), then loop a bar: the loop start is asked of the service.
    manual.engine().play();
    for _ in 0..5 {
        std::thread::sleep(Duration::from_millis(2));
        as_real_time(|| manual.tick());
    }
    manual.engine().set_loop(Some((1.0, 3.0)));
    as_real_time(|| manual.tick());

    // The service's queue fills: one request is waiting (the loop start), the rest of the
    // capacity goes to seeks, and ten more seeks and a new dance find it full.
    let before = manual.engine().stats();
    for _ in 0..REQUEST_CAPACITY + 10 {
        manual.engine().seek(0.5);
    }
    manual.engine().load_performer(*new_dance());
    let refused_requests = 10 + 1 + 1;

    // Box-carrying commands: more than there are grave slots. Four new dances among them each
    // make the real-time loop ask for the loop start again, into the full queue.
    let extra = 40;
    let dances: Vec<Box<Performer>> = (0..4).map(|_| new_dance()).collect();
    let mut dances = dances.into_iter();
    let (allocs_before, frees_before) = watched_counts();
    let steps_before = manual.engine().stats().steps;
    for i in 0..GRAVE_SLOTS + extra {
        let command = match i {
            10 | 50 | 90 | 130 => Command::Replace {
                performer: dances.next().unwrap(),
                time_s: 0.0,
                epoch: None,
            },
            i if i % 2 == 0 => Command::KeyMap(Box::new(keymap.clone())),
            _ => Command::HoldPose(Some(Box::new(pose.clone()))),
        };
        manual.engine().send(command);
        if i % 16 == 0 {
            std::thread::sleep(Duration::from_millis(1));
            as_real_time(|| manual.tick());
        }
    }
    manual.engine().send(Command::HoldPose(None));
    for _ in 0..20 {
        std::thread::sleep(Duration::from_millis(1));
        as_real_time(|| manual.tick());
    }
    let (allocs, frees) = watched_counts();
    let after = manual.engine().stats();
    assert!(
        after.steps > steps_before + 20,
        "the loop stepped ({} steps)",
        after.steps - steps_before
    );
    assert_eq!(
        (allocs - allocs_before, frees - frees_before),
        (0, 0),
        "allocations and frees on the real-time loop with the service stopped"
    );
    assert_eq!(
        after.dropped - before.dropped,
        extra as u64,
        "the commands beyond the grave slots were refused and counted"
    );
    assert_eq!(
        after.dropped_requests - before.dropped_requests,
        refused_requests + 4,
        "every request the full queue refused was counted, the real-time loop's too"
    );

    // The service runs two rounds: the first frees what was buried (every slot comes back) and
    // serves the loop start, the second a seek; each performer sent takes a slot again.
    assert!(manual.serve());
    assert!(manual.serve());
    let (allocs_before, frees_before) = watched_counts();
    as_real_time(|| manual.tick());
    for _ in 0..GRAVE_SLOTS - 2 {
        manual
            .engine()
            .send(Command::KeyMap(Box::new(keymap.clone())));
    }
    assert_eq!(
        manual.engine().stats().dropped,
        after.dropped,
        "every slot but the two performers' came back"
    );
    manual
        .engine()
        .send(Command::KeyMap(Box::new(keymap.clone())));
    assert_eq!(manual.engine().stats().dropped, after.dropped + 1);
    for _ in 0..5 {
        std::thread::sleep(Duration::from_millis(1));
        as_real_time(|| manual.tick());
    }
    assert_eq!(
        watched_counts(),
        (allocs_before, frees_before),
        "allocations or frees on the real-time loop taking the seek and the key maps"
    );
    assert_ne!(manual.engine().stats().epoch, 0, "the seek was taken");
}

/// A step key pressed on a running (manually stepped) engine: the real-time loop asks the
/// service for the step, takes the floor plan it lays, swaps it in and steps on it, allocating
/// and freeing nothing; the dancer then travels sideways.
fn a_step_key_allocates_nothing_on_the_real_time_loop() {
    let model = Arc::new(builtin::load("human").unwrap());
    let tl = timeline(&model, 4);
    let keymap = KeyMap::parse_with(
        "[[steps]]\nkey = 48\nstep = \"side_step\"\n",
        std::path::Path::new("steps.toml"),
        &model.pool,
        model.footwork.as_deref(),
    )
    .unwrap();
    let mut performer =
        Box::new(Performer::new(&model, &tl, PerformerSettings::default()).unwrap());
    assert!(performer.stand_on_feet(&model));
    let core = EngineCore::new(Arc::clone(&model), performer, keymap.clone());
    let (mut manual, clock) = manual_engine(core);
    let live = LiveSteps::new(&model, &tl, Stage::default(), keymap.tempo_bpm).unwrap();
    manual.engine().set_live_steps(live);
    while manual.serve() {}
    manual.engine().play();
    for _ in 0..5 {
        std::thread::sleep(Duration::from_millis(2));
        as_real_time(|| manual.tick());
    }
    let start = manual.engine().latest().pose.root_translation;
    let sender = manual.engine().sender();
    let (allocs_before, frees_before) = watched_counts();
    sender.live(message(clock.now_s(), &[0x90, 48, 100]).unwrap());
    as_real_time(|| manual.tick());
    let asked = watched_counts();
    // The service lays the plan (allocating, off the real-time loop) and sends it.
    assert!(manual.serve());
    let mut moved = 0.0f32;
    let until = std::time::Instant::now() + Duration::from_millis(2200);
    while std::time::Instant::now() < until {
        std::thread::sleep(Duration::from_millis(1));
        as_real_time(|| manual.tick());
        let now = manual.engine().latest().pose.root_translation;
        moved = moved.max(glam::Vec2::new(now.x - start.x, now.z - start.z).length());
    }
    assert_eq!(
        asked,
        (allocs_before, frees_before),
        "allocations or frees on the real-time loop taking a step key"
    );
    assert_eq!(
        watched_counts(),
        (allocs_before, frees_before),
        "allocations or frees on the real-time loop swapping in the live floor plan"
    );
    assert!(moved > 0.15, "the dancer stepped aside ({moved} m)");
    // The old plan went back through the graveyard and is freed by the service.
    while manual.serve() {}
}
