//! Fuzz target: a MIDI file from arbitrary bytes, danced by the human as `pirouette choreograph`
//! does with no mapping file: phrases, the auto-choreographer's rules, the scheduler. Any panic,
//! hang or runaway allocation is a finding; a clean error is not. Bytes that do not parse are
//! `midi_analysis`'s concern and return at once.
//!
//! Touch this when choreography gains a stage that reads the score (add its call here). Run it as
//! fuzz/README.md says.

#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pirouette::choreo::{auto, grid, schedule};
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
    let _ = grid::phrases(&score);
    let rules = auto::choreograph(&score, human());
    let _ = schedule::schedule(&score, human(), &rules);
});
