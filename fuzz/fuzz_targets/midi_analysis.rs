//! Fuzz target: a MIDI file from arbitrary bytes, read and analysed as `pirouette analyze` does
//! (container, tracks, tempo map, beat grid, bars, energy, repeats, drums, the JSON). Any panic,
//! hang or runaway allocation is a finding; a clean error is not.
//!
//! Touch this when the score gains an analysis entry point (add its call here). Choreography is
//! `midi_choreography`'s: it costs a thousand times more per input, and this target must stay fast
//! enough to try millions of inputs a run. Run it as fuzz/README.md says.

#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use pirouette::midi;

fuzz_target!(|data: &[u8]| {
    let Ok(score) = midi::parse_score(data, Path::new("fuzz.mid")) else {
        return;
    };
    let _ = score.bars();
    let _ = score.beat_energy();
    let _ = score.bar_energy();
    let _ = score.repeated_bars();
    let _ = score.drum_kind_counts();
    let _ = score.analysis_json();
});
