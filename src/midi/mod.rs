//! MIDI input: files read with midly into an owned, tempo-resolved score.
