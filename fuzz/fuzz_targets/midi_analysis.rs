//! Fuzz target: a MIDI file from arbitrary bytes, read and analysed as `pirouette analyze` and the
//! auto-choreographer do. Any panic, hang or runaway allocation is a finding; a clean error is not.
//!
//! Touch this when the score gains an analysis entry point (add its call here). Run with
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run midi_analysis` from `fuzz/` (see fuzz/README.md).

#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pirouette::choreo::{auto, schedule};
use pirouette::midi;
use pirouette::model::builtin;
use pirouette::model::file::Model;

fn human() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| builtin::load("human").expect("the human is built in"))
}

fuzz_target!(|data: &[u8]| {
    let Ok(score) = midi::parse_score(data, Path::new("fuzz.mid")) else {
        return;
    };
    let _ = score.bars();
    let _ = score.beat_energy();
    let _ = score.repeated_bars();
    let _ = score.drum_kind_counts();
    let _ = score.analysis_json();
    let _ = schedule::phrases(&score);
    let _ = schedule::bar_energy(&score);
    let rules = auto::choreograph(&score, human());
    let _ = schedule::schedule(&score, human(), &rules);
});
