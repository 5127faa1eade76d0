//! MIDI out to an external synth (midir): the song's messages sent as the listener reaches them,
//! and the keys played live, so a hardware or software synth plays the song in step with the
//! dance. Touch this for how the port is chosen or what a jump (seek, loop wrap, pause) sends.
//!
//! [`MidiFollower`] is the plain part: given readings of the playback clock it says which
//! messages fall due (a message at song time `t` goes out once the position heard passes `t`, so
//! the external synth sounds when the internal one would be heard). On a jump (a new epoch) it
//! sends *all notes off* (CC 123) on every channel and then the programs, controllers and bends
//! the song set before the new position ([`Sequence::chase`]); on pause, all notes off. The thread
//! that polls it lives in [`crate::engine`]; [`MidiOut`] is the connection.

use std::sync::Arc;

use midir::{MidiOutput, MidiOutputConnection, MidiOutputPort};

use super::live::{BACKEND, CLIENT_NAME};
use crate::audio::clock::ClockReading;
use crate::audio::sequence::Sequence;

/// Why no MIDI output could be opened.
#[derive(Debug, thiserror::Error)]
pub enum MidiOutError {
    /// The MIDI system (ALSA sequencer, JACK server) could not be reached.
    #[error("MIDI output unavailable ({backend}): {reason}")]
    Unavailable {
        /// ALSA or JACK.
        backend: &'static str,
        /// What midir said.
        reason: String,
    },
    /// No output port's name contains the one asked for.
    #[error("no MIDI output port matches `{wanted}` (there are: {available})")]
    NoPort {
        /// The substring asked for.
        wanted: String,
        /// The ports there are, comma-separated (or "none").
        available: String,
    },
    /// The port was found but would not connect.
    #[error("MIDI output `{port}`: {reason}")]
    Connect {
        /// The port.
        port: String,
        /// What midir said.
        reason: String,
    },
}

/// A connection to an external synth's MIDI input.
pub struct MidiOut {
    port: String,
    connection: MidiOutputConnection,
}

impl std::fmt::Debug for MidiOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MidiOut").field("port", &self.port).finish()
    }
}

/// A client kept open to list the output ports again and again (a panel polling for ports).
pub struct OutputPorts {
    /// `None` only once dropped.
    client: Option<MidiOutput>,
}

impl std::fmt::Debug for OutputPorts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OutputPorts").finish_non_exhaustive()
    }
}

impl OutputPorts {
    /// Opens the MIDI system.
    pub fn new() -> Result<Self, MidiOutError> {
        Ok(Self {
            client: Some(open_client()?),
        })
    }

    /// Names of the output ports there are now (ours left out).
    pub fn names(&self) -> Vec<String> {
        self.client.as_ref().map(port_names).unwrap_or_default()
    }
}

impl Drop for OutputPorts {
    /// As [`crate::midi::live::LiveInputs`]: after a JACK server died in this process, closing
    /// a client crashes in libjack, so it is left open.
    fn drop(&mut self) {
        if cfg!(feature = "jack") && crate::audio::output::device_lost_once() {
            std::mem::forget(self.client.take());
        }
    }
}

fn open_client() -> Result<MidiOutput, MidiOutError> {
    MidiOutput::new(&format!("{CLIENT_NAME}-out")).map_err(|e| MidiOutError::Unavailable {
        backend: BACKEND,
        reason: e.to_string(),
    })
}

/// The output ports there are now with their names, ours left out.
fn ports(output: &MidiOutput) -> Vec<(MidiOutputPort, String)> {
    output
        .ports()
        .into_iter()
        .filter_map(|p| Some((output.port_name(&p).ok()?, p)))
        .filter(|(n, _)| !n.to_lowercase().starts_with(CLIENT_NAME))
        .map(|(n, p)| (p, n))
        .collect()
}

fn port_names(output: &MidiOutput) -> Vec<String> {
    ports(output).into_iter().map(|(_, n)| n).collect()
}

impl MidiOut {
    /// Connects to the first output port whose name contains `wanted` (case-insensitive).
    pub fn connect(wanted: &str) -> Result<Self, MidiOutError> {
        let output = open_client()?;
        let needle = wanted.to_lowercase();
        let found = ports(&output)
            .into_iter()
            .find(|(_, name)| name.to_lowercase().contains(&needle));
        let Some((port, name)) = found else {
            let names = port_names(&output);
            return Err(MidiOutError::NoPort {
                wanted: wanted.to_owned(),
                available: if names.is_empty() {
                    "none".into()
                } else {
                    names.join(", ")
                },
            });
        };
        let connection = output
            .connect(&port, "song")
            .map_err(|e| MidiOutError::Connect {
                port: name.clone(),
                reason: e.to_string(),
            })?;
        Ok(Self {
            port: name,
            connection,
        })
    }

    /// The port's name.
    pub fn port(&self) -> &str {
        &self.port
    }

    /// Sends one message (a failed send is dropped: the synth may have gone).
    pub fn send(&mut self, bytes: &[u8]) {
        let _ = self.connection.send(bytes);
    }

    /// All notes off on every channel.
    pub fn all_notes_off(&mut self) {
        all_notes_off(&mut |b: &[u8]| self.send(b));
    }
}

/// Follows the playback clock through a song and says which messages fall due. Plain struct:
/// whoever owns it polls it (the engine's MIDI-out thread, or a test) and sends what it gives.
#[derive(Debug)]
pub struct MidiFollower {
    sequence: Arc<Sequence>,
    /// Index of the next message to send.
    cursor: usize,
    /// The epoch followed (`None` before the first reading).
    epoch: Option<u64>,
    playing: bool,
}

impl MidiFollower {
    /// Follows `sequence` from before its start.
    pub fn new(sequence: Arc<Sequence>) -> Self {
        Self {
            sequence,
            cursor: 0,
            epoch: None,
            playing: false,
        }
    }

    /// Sends (through `send`) what `reading` makes due: on a new epoch, all notes off and the
    /// channel state at the new position; on pause, all notes off; while playing, every message
    /// before the position not sent yet, in order.
    pub fn follow(&mut self, reading: ClockReading, send: &mut impl FnMut(&[u8])) {
        if self.epoch != Some(reading.epoch) {
            if self.epoch.is_some() {
                all_notes_off(send);
            }
            self.epoch = Some(reading.epoch);
            self.cursor = self.sequence.index_at(reading.position_s);
            self.sequence
                .chase(self.cursor, |m| send(&[m.status, m.data1, m.data2]));
        }
        if self.playing && !reading.playing {
            all_notes_off(send);
        }
        self.playing = reading.playing;
        if !reading.playing {
            return;
        }
        let messages = self.sequence.messages();
        while let Some(m) = messages.get(self.cursor)
            && m.time_s < reading.position_s
        {
            send(&[m.status, m.data1, m.data2]);
            self.cursor += 1;
        }
    }

    /// Song seconds from `reading` (already followed) until the next message falls due, or
    /// `None` while none can (paused, a jump not followed yet, the song's messages all sent).
    pub fn until_next_s(&self, reading: ClockReading) -> Option<f64> {
        if !reading.playing || self.epoch != Some(reading.epoch) {
            return None;
        }
        let next = self.sequence.messages().get(self.cursor)?;
        Some(next.time_s - reading.position_s)
    }
}

fn all_notes_off(send: &mut impl FnMut(&[u8])) {
    for channel in 0..16u8 {
        send(&[0xB0 | channel, 123, 0]);
    }
}

#[cfg(test)]
mod tests;
