//! Tests of the port matching in `midi/live.rs` that need no MIDI system.

use super::{Listed, message, still_listed};

fn listed(name: &str, id: &str) -> Listed {
    Listed {
        name: name.to_string(),
        id: id.to_string(),
    }
}

/// A port still listed under its name and id is kept.
#[test]
fn same_name_and_id_is_the_same_port() {
    let ports = [listed("Keys:out", "20:0"), listed("Pads:out", "24:0")];
    assert!(still_listed(&ports, "Pads:out", "24:0"));
}

/// A port back under its name at another address (an ALSA replug) is another port.
#[test]
fn same_name_at_another_id_is_a_new_port() {
    let ports = [listed("Keys:out", "28:0")];
    assert!(!still_listed(&ports, "Keys:out", "20:0"));
}

/// A port no longer listed is gone, even when another port has its id now.
#[test]
fn a_port_not_listed_is_gone() {
    let ports = [listed("Pads:out", "20:0")];
    assert!(!still_listed(&ports, "Keys:out", "20:0"));
    assert!(!still_listed(&[], "Keys:out", "20:0"));
}

/// Channel messages keep their data bytes (7 bits each); system messages are dropped.
#[test]
fn channel_messages_are_kept_and_system_ones_dropped() {
    let on = message(1.5, &[0x90, 60, 0xFF]).unwrap();
    assert_eq!((on.bytes, on.len, on.t_recv_s), ([0x90, 60, 0x7F], 3, 1.5));
    let program = message(0.0, &[0xC2, 5]).unwrap();
    assert_eq!((program.bytes, program.len), ([0xC2, 5, 0], 2));
    assert_eq!(message(0.0, &[0xF8]), None);
    assert_eq!(message(0.0, &[]), None);
}
