//! Soak benchmark: ten minutes of song time at 1 kHz on the audio clock; prints the share of late
//! steps (goal ≤ 0.1 %) and how far apart engine and audio are at the end (goal ≤ 1 ms). Run with
//! `cargo bench --features jack --bench soak` against `jackd -d dummy` (a real audio clock; CI
//! does), or without `jack` on the paced virtual device. `PIROUETTE_SOAK_S` shortens it. It
//! also says why the late steps were late (the engine thread woke late, or the audio clock jumped
//! ahead), how late a thread that does nothing but wake on the same grid was beside it (the
//! machine's floor), and how long the hypervisor held the vCPUs meanwhile (steal time). A
//! benchmark, not a test: the figures depend on the machine, and the project's timing goals are
//! measured in `benches/`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use pirouette::audio::sequence::{Sequence, TimedMessage};
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::timeline::{Keyframe, Timeline};
use pirouette::engine::{
    ClockSource, Engine, EngineCore, EngineSetup, LATE_AFTER_PERIODS, device_or_virtual_audio,
    raise_priority,
};
use pirouette::midi::keymap::KeyMap;
use pirouette::model::builtin;
use pirouette::pose::Layer;

fn main() {
    let seconds: f64 = std::env::var("PIROUETTE_SOAK_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(600.0);
    let model = Arc::new(builtin::load("human").unwrap());
    let names: Vec<String> = model
        .pool
        .postures()
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let beats = (seconds * 2.0) as usize;
    let timeline = Timeline {
        model: "human".into(),
        song: None,
        keyframes: (1..=beats)
            .map(|i| Keyframe {
                time_s: i as f64 * 0.5,
                send_s: i as f64 * 0.5 - 0.5,
                layers: vec![Layer {
                    posture: names[(i * 7) % names.len()].clone(),
                    extent: 0.9,
                }],
                style: None,
                source: "soak".into(),
            })
            .collect(),
        ..Default::default()
    };
    let mut messages = Vec::new();
    for i in 0..beats * 2 {
        let t = i as f64 * 0.25;
        let key = 48 + (i * 5 % 24) as u8;
        messages.push(TimedMessage {
            time_s: t,
            status: 0x90,
            data1: key,
            data2: 80,
        });
        messages.push(TimedMessage {
            time_s: t + 0.2,
            status: 0x80,
            data1: key,
            data2: 0,
        });
        messages.push(TimedMessage {
            time_s: t,
            status: 0x99,
            data1: if i % 2 == 0 { 36 } else { 42 },
            data2: 90,
        });
    }
    let sequence = Arc::new(Sequence::from_messages(messages, seconds));

    // The real device where the build has one that works (JACK), else the virtual one.
    let (clock, source, tx) = device_or_virtual_audio(Arc::clone(&sequence)).unwrap();
    let described = match &source {
        ClockSource::Audio(out) => out.description.clone(),
        _ => "virtual device".to_owned(),
    };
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
            sequence: Arc::clone(&sequence),
            rate_hz: 1000.0,
        },
        Arc::clone(&clock),
        Some((source, tx)),
    )
    .unwrap();
    let steal_before = steal_ms();
    let floor = Floor::start();
    engine.play();
    let mut last_report = 0.0;
    while clock.read().position_s < seconds - 0.5 {
        std::thread::sleep(Duration::from_millis(100));
        let s = engine.stats();
        if s.time_s - last_report >= 60.0 {
            last_report = s.time_s;
            eprintln!(
                "{:.0} s: {} steps, {} late, max step {:.1} µs",
                s.time_s, s.steps, s.late_steps, s.max_step_us
            );
        }
    }
    engine.pause();
    std::thread::sleep(Duration::from_millis(100));
    let s = engine.stats();
    let heard = clock.read().position_s;
    let late_share = s.late_steps as f64 / s.steps as f64;
    eprintln!(
        "{described}: {:.1} s, {} steps, {} late ({:.4} %), max step {:.1} µs; engine {:.4} s, audio {:.4} s",
        s.time_s,
        s.steps,
        s.late_steps,
        late_share * 100.0,
        s.max_step_us,
        s.time_s,
        heard
    );
    engine.stop();
    let floor_realtime = floor.realtime;
    let (floor_steps, floor_late) = floor.stop();
    let apart_ms = (s.time_s - heard).abs() * 1e3;
    println!(
        "soak/{seconds:.0}s ({described}): {} steps, {} late ({:.3} %, goal ≤ 0.1 %), engine and audio {apart_ms:.3} ms apart (goal ≤ 1 ms), max step {:.1} µs",
        s.steps,
        s.late_steps,
        late_share * 100.0,
        s.max_step_us
    );
    println!(
        "soak: of the late steps, {} came after the engine thread overslept by more than a period, {} after the audio clock jumped ahead, {} otherwise",
        s.late_after_oversleep,
        s.late_after_clock_jump,
        s.late_steps - s.late_after_oversleep - s.late_after_clock_jump
    );
    println!(
        "soak: the machine's floor — a thread beside the engine that does nothing but wake on the same 1 ms grid ({}): {floor_late} of {floor_steps} steps late ({:.3} %)",
        if floor_realtime {
            "SCHED_FIFO, as the engine"
        } else {
            "no real-time scheduling"
        },
        floor_late as f64 * 100.0 / floor_steps.max(1) as f64
    );
    if let (Some(before), Some(after)) = (steal_before, steal_ms()) {
        println!(
            "soak: the hypervisor held this machine's vCPUs for {} ms during the run (steal time, all CPUs)",
            after - before
        );
    }
}

/// What the machine alone makes late: a thread at the engine's priority that wakes on a 1 ms
/// grid of the monotonic clock and does nothing, counting the grid points it reaches more than
/// [`LATE_AFTER_PERIODS`] periods late (the engine's own test). Where this is as late as the
/// engine, the engine's late steps are the machine's (on a VM, the hypervisor's), not its own.
struct Floor {
    stop: Arc<AtomicBool>,
    realtime: bool,
    thread: std::thread::JoinHandle<(u64, u64)>,
}

impl Floor {
    fn start() -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let stop2 = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let realtime = raise_priority();
            let _ = ready_tx.send(realtime);
            let period = Duration::from_millis(1);
            let late_after = period.mul_f64(LATE_AFTER_PERIODS);
            let start = Instant::now();
            let (mut k, mut late) = (0u64, 0u64);
            while !stop2.load(Ordering::Relaxed) {
                let now = Instant::now();
                while start + period * (k as u32) <= now {
                    if now - (start + period * (k as u32)) > late_after {
                        late += 1;
                    }
                    k += 1;
                }
                std::thread::park_timeout(
                    (start + period * (k as u32)).saturating_duration_since(Instant::now()),
                );
            }
            (k, late)
        });
        let realtime = ready_rx.recv().unwrap_or(false);
        Self {
            stop,
            realtime,
            thread,
        }
    }

    /// Stops it: the grid points passed, and how many of them it reached late.
    fn stop(self) -> (u64, u64) {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.thread().unpark();
        self.thread.join().unwrap_or((0, 0))
    }
}

/// The machine's steal time so far (time the hypervisor ran something else while a vCPU wanted
/// to run), milliseconds summed over CPUs: the `steal` column of `/proc/stat`'s `cpu` line, in
/// clock ticks (USER_HZ, 100 a second on Linux). `None` where there is no such file.
fn steal_ms() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let ticks: u64 = stat
        .lines()
        .next()?
        .split_whitespace()
        .nth(8)?
        .parse()
        .ok()?;
    Some(ticks * 10)
}
