//! MIDI-in → integrator latency: messages stamped as midir stamps them, sent to a running engine
//! as a MIDI callback sends them, and the time until the step that first integrates each one.
//! Prints p50 / p99 / max. Run with `cargo bench --bench latency` (add `--features jack` with a
//! JACK server running to clock the engine by a real audio device instead of the virtual one).
//! For the full path through a real MIDI client see `tests/live_jack.rs`.

use std::sync::Arc;
use std::time::Duration;

use pirouette::audio::sequence::Sequence;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::timeline::Timeline;
use pirouette::engine::{ClockSource, Engine, EngineCore, EngineSetup, device_or_virtual_audio};
use pirouette::midi::keymap::KeyMap;
use pirouette::midi::live::message;
use pirouette::model::builtin;

const MESSAGES: usize = 4000;

fn main() {
    // `cargo bench` passes `--bench`; nothing to parse.
    let model = Arc::new(builtin::load("human").unwrap());
    let timeline = Timeline {
        model: "human".into(),
        song: None,
        keyframes: Vec::new(),
        ..Default::default()
    };
    let sequence = Arc::new(Sequence::empty());
    let (clock, source, tx) = device_or_virtual_audio(Arc::clone(&sequence)).unwrap();
    let described = match &source {
        ClockSource::Audio(o) => o.description.clone(),
        _ => "virtual 256-frame device".into(),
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
            sequence,
            rate_hz: 1000.0,
        },
        Arc::clone(&clock),
        Some((source, tx)),
    )
    .unwrap();
    engine.play();
    std::thread::sleep(Duration::from_millis(300));
    let sender = engine.sender();
    let mut seed: u32 = 12345;
    let mut latencies = Vec::with_capacity(MESSAGES);
    for i in 0..MESSAGES {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        // 1–6 ms apart, at every phase of the 1 ms step.
        std::thread::sleep(Duration::from_micros(1000 + u64::from(seed >> 8) % 5000));
        let key = 60 + (i / 2 % 24) as u8;
        let bytes = if i % 2 == 0 {
            [0x90, key, 100]
        } else {
            [0x80, key, 0]
        };
        sender.live(message(clock.now_s(), &bytes).unwrap());
        while let Ok(r) = engine.log().try_recv() {
            latencies.push(r.t_applied_s - r.t_recv_s);
        }
    }
    std::thread::sleep(Duration::from_millis(20));
    while let Ok(r) = engine.log().try_recv() {
        latencies.push(r.t_applied_s - r.t_recv_s);
    }
    let stats = engine.stats();
    engine.stop();
    latencies.sort_by(f64::total_cmp);
    let q = |p: f64| latencies[((latencies.len() - 1) as f64 * p).round() as usize] * 1e3;
    println!(
        "latency/midi_to_integrator ({described}, {} messages): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; {} steps, {} late",
        latencies.len(),
        q(0.5),
        q(0.99),
        latencies.last().copied().unwrap_or(0.0) * 1e3,
        stats.steps,
        stats.late_steps
    );
}
