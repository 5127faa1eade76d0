//! Live MIDI input through midir: connects to every input port (or those whose name contains a
//! filter), and keeps doing so as ports appear and disappear — [`LiveInputs::poll`] is called
//! every half second or so by whoever owns it (the engine's service loop, the CLI), so a keyboard
//! plugged in mid-show is picked up and one pulled out is let go, without a restart.
//!
//! Each message is stamped on arrival with the engine's monotonic clock (seconds since its
//! origin) and handed to the sink given at construction; midir calls the sink on its own thread.
//! ALSA is the backend by default on Linux; the `jack` feature makes it JACK.
//! Touch this for port selection and hot-plug behaviour.

use std::sync::Arc;
use std::time::Instant;

use midir::{Ignore, MidiInput, MidiInputConnection};

/// One message as received.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveMessage {
    /// When midir delivered it: seconds since the clock origin given to [`LiveInputs::new`].
    pub t_recv_s: f64,
    /// Status byte and up to two data bytes (missing ones 0).
    pub bytes: [u8; 3],
    /// How many of `bytes` the message had.
    pub len: u8,
}

/// Where received messages go (called on midir's thread).
pub type LiveSink = Arc<dyn Fn(LiveMessage) + Send + Sync>;

/// What changed at a poll.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PortChanges {
    /// Ports connected at this poll.
    pub connected: Vec<String>,
    /// Ports that went away.
    pub disconnected: Vec<String>,
    /// Ports that matched but could not be opened, with why.
    pub failed: Vec<String>,
}

impl PortChanges {
    /// Whether nothing changed.
    pub fn is_empty(&self) -> bool {
        self.connected.is_empty() && self.disconnected.is_empty() && self.failed.is_empty()
    }
}

/// Why live MIDI is unavailable.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The MIDI system (ALSA sequencer, JACK server) could not be reached.
    #[error("MIDI input unavailable ({backend}): {reason}")]
    Unavailable {
        /// ALSA or JACK.
        backend: &'static str,
        /// What midir said.
        reason: String,
    },
}

/// The backend this build uses.
pub const BACKEND: &str = if cfg!(feature = "jack") {
    "JACK"
} else {
    "ALSA"
};

/// Whether MIDI input that could not start is worth trying again: on JACK it failed because no
/// server runs yet, and one may start later; ALSA's sequencer is there or not (and every failed
/// open takes its time).
pub const RETRY_UNAVAILABLE: bool = cfg!(feature = "jack");

/// Client name our connections take; ports of clients with this prefix are never connected.
pub const CLIENT_NAME: &str = "pirouette";

/// The set of live input connections.
pub struct LiveInputs {
    filter: Option<String>,
    /// The client that lists ports (`None` only once dropped).
    scanner: Option<MidiInput>,
    connections: Vec<(String, MidiInputConnection<()>)>,
    sink: LiveSink,
    origin: Instant,
}

impl Drop for LiveInputs {
    /// After a JACK server died in this process, closing a JACK client crashes inside libjack
    /// (see [`crate::audio::output::device_lost_once`]): the connections are left open then,
    /// to go with the process.
    fn drop(&mut self) {
        if cfg!(feature = "jack") && crate::audio::output::device_lost_once() {
            for c in self.connections.drain(..) {
                std::mem::forget(c);
            }
            std::mem::forget(self.scanner.take());
        }
    }
}

impl std::fmt::Debug for LiveInputs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveInputs")
            .field("filter", &self.filter)
            .field("connected", &self.connected())
            .finish()
    }
}

impl LiveInputs {
    /// Opens the MIDI system (connecting nothing yet: call [`LiveInputs::poll`]). `filter`: only
    /// ports whose name contains it (case-insensitive); `origin`: the clock messages are stamped with.
    pub fn new(filter: Option<&str>, origin: Instant, sink: LiveSink) -> Result<Self, LiveError> {
        crate::audio::output::quiet_alsa();
        let scanner =
            MidiInput::new(&format!("{CLIENT_NAME}-scan")).map_err(|e| LiveError::Unavailable {
                backend: BACKEND,
                reason: e.to_string(),
            })?;
        Ok(Self {
            filter: filter.map(str::to_lowercase),
            scanner: Some(scanner),
            connections: Vec::new(),
            sink,
            origin,
        })
    }

    /// Names of the input ports there are now (whether connected or not).
    pub fn available(&self) -> Vec<String> {
        crate::audio::output::quiet_alsa();
        let Some(scanner) = &self.scanner else {
            return Vec::new();
        };
        scanner
            .ports()
            .iter()
            .filter_map(|p| scanner.port_name(p).ok())
            .filter(|n| !n.to_lowercase().starts_with(CLIENT_NAME))
            .collect()
    }

    /// Names of the ports connected.
    pub fn connected(&self) -> Vec<String> {
        self.connections.iter().map(|(n, _)| n.clone()).collect()
    }

    /// Connects ports that appeared (and match), lets go of ports that vanished.
    pub fn poll(&mut self) -> PortChanges {
        crate::audio::output::quiet_alsa();
        let mut changes = PortChanges::default();
        let Some(scanner) = &self.scanner else {
            return changes;
        };
        let ports = scanner.ports();
        let names: Vec<(String, usize)> = ports
            .iter()
            .enumerate()
            .filter_map(|(i, p)| scanner.port_name(p).ok().map(|n| (n, i)))
            .collect();
        self.connections.retain(|(name, _)| {
            let present = names.iter().any(|(n, _)| n == name);
            if !present {
                changes.disconnected.push(name.clone());
            }
            present
        });
        for (name, i) in &names {
            let lower = name.to_lowercase();
            if lower.starts_with(CLIENT_NAME)
                || self.filter.as_ref().is_some_and(|f| !lower.contains(f))
                || self.connections.iter().any(|(n, _)| n == name)
            {
                continue;
            }
            match self.connect(&ports[*i]) {
                Ok(conn) => {
                    self.connections.push((name.clone(), conn));
                    changes.connected.push(name.clone());
                }
                Err(e) => changes.failed.push(format!("{name}: {e}")),
            }
        }
        changes
    }

    fn connect(&self, port: &midir::MidiInputPort) -> Result<MidiInputConnection<()>, String> {
        let mut input = MidiInput::new(CLIENT_NAME).map_err(|e| e.to_string())?;
        input.ignore(Ignore::All);
        let sink = Arc::clone(&self.sink);
        let origin = self.origin;
        input
            .connect(
                port,
                "in",
                move |_stamp_us, bytes, _| {
                    let t_recv_s = origin.elapsed().as_secs_f64();
                    if let Some(m) = message(t_recv_s, bytes) {
                        sink(m);
                    }
                },
                (),
            )
            .map_err(|e| e.to_string())
    }
}

/// A channel message from raw bytes (system messages: `None`).
pub fn message(t_recv_s: f64, bytes: &[u8]) -> Option<LiveMessage> {
    let status = *bytes.first()?;
    if !(0x80..0xF0).contains(&status) {
        return None;
    }
    let len = if matches!(status & 0xF0, 0xC0 | 0xD0) {
        2
    } else {
        3
    };
    let mut b = [status, 0, 0];
    for (i, x) in bytes.iter().skip(1).take(len - 1).enumerate() {
        b[i + 1] = *x & 0x7F;
    }
    Some(LiveMessage {
        t_recv_s,
        bytes: b,
        len: len as u8,
    })
}
