//! Live MIDI input through midir: connects to every input port (or those whose name contains a
//! filter), and keeps doing so as ports appear and disappear — [`LiveInputs::poll`] is called
//! every quarter to half second by whoever owns it (the CLI, the studio's MIDI panel), and at once
//! when [`LiveInputs::ports_changed`] says so, so a keyboard plugged in mid-show is picked up and
//! one pulled out is let go, without a restart.
//!
//! A port is matched by name and by identity: midir's id where it is more than the name (ALSA's
//! client:port address) and, on JACK, whether the port still feeds our connection. A keyboard
//! pulled out and plugged back in between two scans is then a new port, connected again, rather
//! than a dead connection kept under a live name (JACK's part is in `live/jack_watch.rs`).
//!
//! Each message is stamped on arrival with the engine's monotonic clock (seconds since its
//! origin) and handed to the sink given at construction; midir calls the sink on its own thread.
//! ALSA is the backend by default on Linux; the `jack` feature makes it JACK.
//! Touch this for port selection and hot-plug behaviour.

use std::sync::Arc;
use std::time::Instant;

use midir::{Ignore, MidiInput, MidiInputConnection};

#[cfg(feature = "jack")]
mod jack_watch;
#[cfg(test)]
mod tests;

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

/// One input connected.
struct Connected {
    /// The port's name.
    name: String,
    /// midir's id of the port when it was connected.
    id: String,
    /// Our port receiving from it (JACK: `client:in`), while the backend can say whether the two
    /// are still connected.
    receiver: Option<String>,
    /// Whether the backend has shown the two connected yet (JACK shows a connection from a
    /// later cycle, which a loaded machine can delay): until then, "not connected" is not news.
    confirmed: bool,
    /// When it was connected.
    since: Instant,
    connection: MidiInputConnection<()>,
}

/// Seconds a connection may stay unconfirmed before it is matched by name and id only (rather
/// than taken for dead, or connected again at every scan, where the check cannot work).
const CONFIRM_S: f64 = 2.0;

/// A port as a scan lists it.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Listed {
    /// Its name.
    name: String,
    /// midir's id of it (JACK: the name again; ALSA: its client:port address).
    id: String,
}

/// Whether a port connected as `name` with id `id` is still among `listed`: under the same name
/// and the same id (a port that came back at another address is another port).
fn still_listed(listed: &[Listed], name: &str, id: &str) -> bool {
    listed.iter().any(|l| l.name == name && l.id == id)
}

/// The set of live input connections.
pub struct LiveInputs {
    filter: Option<String>,
    /// The client that lists ports (`None` only once dropped).
    scanner: Option<MidiInput>,
    connections: Vec<Connected>,
    sink: LiveSink,
    origin: Instant,
    /// Connections made so far: each takes a client name of its own (JACK), so that its port's
    /// name is known.
    serial: u32,
    /// Port-graph notifications and connection checks (`None`: no JACK server answered).
    #[cfg(feature = "jack")]
    watch: Option<jack_watch::PortWatch>,
}

impl Drop for LiveInputs {
    /// After a JACK server died in this process, closing a JACK client crashes inside libjack
    /// (see [`crate::audio::output::device_lost_once`]): the connections are left open then,
    /// to go with the process.
    fn drop(&mut self) {
        if cfg!(feature = "jack") && crate::audio::output::device_lost_once() {
            for c in self.connections.drain(..) {
                std::mem::forget(c.connection);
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
            serial: 0,
            #[cfg(feature = "jack")]
            watch: jack_watch::PortWatch::new(&format!("{CLIENT_NAME}-watch")),
        })
    }

    /// Whether ports came, went or were reconnected since the last [`LiveInputs::poll`], so that
    /// one is due now (JACK says so as it happens; on ALSA this is always false and the owner's
    /// regular scan finds the changes).
    pub fn ports_changed(&self) -> bool {
        #[cfg(feature = "jack")]
        if let Some(watch) = &self.watch {
            return watch.changed();
        }
        false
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
        self.connections.iter().map(|c| c.name.clone()).collect()
    }

    /// Connects ports that appeared (and match), lets go of ports that vanished. A port that
    /// vanished and came back under its name since the last poll is reported gone and connected.
    pub fn poll(&mut self) -> PortChanges {
        crate::audio::output::quiet_alsa();
        let mut changes = PortChanges::default();
        #[cfg(feature = "jack")]
        if let Some(watch) = &self.watch {
            watch.take_changed();
        }
        let Some(scanner) = &self.scanner else {
            return changes;
        };
        let ports = scanner.ports();
        let listed: Vec<(Listed, usize)> = ports
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let name = scanner.port_name(p).ok()?;
                Some((Listed { name, id: p.id() }, i))
            })
            .collect();
        let names: Vec<Listed> = listed.iter().map(|(l, _)| l.clone()).collect();
        let (mut kept, gone): (Vec<Connected>, Vec<Connected>) =
            std::mem::take(&mut self.connections)
                .into_iter()
                .partition(|c| still_listed(&names, &c.name, &c.id) && self.still_fed(c));
        for c in &mut kept {
            self.confirm(c);
        }
        self.connections = kept;
        for c in gone {
            changes.disconnected.push(c.name);
        }
        for (port, i) in &listed {
            let lower = port.name.to_lowercase();
            if lower.starts_with(CLIENT_NAME)
                || self.filter.as_ref().is_some_and(|f| !lower.contains(f))
                || self.connections.iter().any(|c| c.name == port.name)
            {
                continue;
            }
            match self.connect(&ports[*i]) {
                Ok((connection, receiver)) => {
                    let mut c = Connected {
                        name: port.name.clone(),
                        id: port.id.clone(),
                        receiver,
                        confirmed: false,
                        since: Instant::now(),
                        connection,
                    };
                    self.confirm(&mut c);
                    self.connections.push(c);
                    changes.connected.push(port.name.clone());
                }
                Err(e) => changes.failed.push(format!("{}: {e}", port.name)),
            }
        }
        changes
    }

    /// Whether `c` still receives from its port, as far as the backend can tell (JACK: our port
    /// is still connected to it, once it was seen to be; elsewhere, and when JACK cannot say,
    /// taken as yes).
    fn still_fed(&self, c: &Connected) -> bool {
        !c.confirmed || self.feeds(c) != Some(false)
    }

    /// Marks `c` confirmed when the backend shows it connected, or gives up checking it after
    /// [`CONFIRM_S`].
    fn confirm(&self, c: &mut Connected) {
        if c.confirmed || c.receiver.is_none() {
            return;
        }
        if self.feeds(c) == Some(true) {
            c.confirmed = true;
        } else if c.since.elapsed().as_secs_f64() > CONFIRM_S {
            c.receiver = None;
        }
    }

    /// Whether `c`'s port is connected to its receiver (`None`: the backend cannot say).
    fn feeds(&self, c: &Connected) -> Option<bool> {
        let receiver = c.receiver.as_deref()?;
        #[cfg(feature = "jack")]
        if let Some(watch) = &self.watch {
            return watch.feeds(&c.name, receiver);
        }
        let _ = receiver;
        None
    }

    /// Connects to `port` through a client of its own; the connection and the full name of the
    /// port receiving from it (JACK; `None` elsewhere).
    fn connect(
        &mut self,
        port: &midir::MidiInputPort,
    ) -> Result<(MidiInputConnection<()>, Option<String>), String> {
        self.serial += 1;
        let client = if cfg!(feature = "jack") {
            format!("{CLIENT_NAME}-{}-{}", std::process::id(), self.serial)
        } else {
            CLIENT_NAME.to_string()
        };
        let mut input = MidiInput::new(&client).map_err(|e| e.to_string())?;
        input.ignore(Ignore::All);
        let sink = Arc::clone(&self.sink);
        let origin = self.origin;
        let connection = input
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
            .map_err(|e| e.to_string())?;
        let receiver = cfg!(feature = "jack").then(|| format!("{client}:in"));
        Ok((connection, receiver))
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
