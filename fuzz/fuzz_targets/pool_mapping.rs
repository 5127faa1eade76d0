//! Fuzz target: the text formats people edit by hand — user posture pools, model files, mapping
//! rules, dance timelines (`*.dance.toml`) and key maps — parsed from arbitrary text. Each parser
//! must return a value or an error naming a line; any panic or hang is a finding.
//!
//! Touch this when a new hand-edited file format appears (add its parser to the match). The first
//! byte picks the parser, the rest is the file's text.

#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pirouette::choreo::mapping::MappingRules;
use pirouette::choreo::timeline::Timeline;
use pirouette::midi::keymap::KeyMap;
use pirouette::model::user_pool;
use pirouette::model::builtin;
use pirouette::model::file::{self, Model};

fn human() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| builtin::load("human").expect("the human is built in"))
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let path = Path::new("fuzz.toml");
    let model = human();
    match which % 5 {
        0 => {
            let _ = user_pool::parse(text, path, &model.skeleton);
        }
        1 => {
            let _ = file::parse_model(text, path);
        }
        2 => {
            let _ = MappingRules::parse(text, path, Some(model));
            let _ = MappingRules::parse(text, path, None);
        }
        3 => {
            if let Ok(timeline) = Timeline::parse_checked(text, path, &model.pool) {
                // What parses must write back to a file that parses to the same dance.
                let again = Timeline::parse(&timeline.to_toml(), path).expect("re-parses");
                assert_eq!(again.keyframes.len(), timeline.keyframes.len());
            }
        }
        _ => {
            let _ = KeyMap::parse(text, path, &model.pool);
        }
    }
});
