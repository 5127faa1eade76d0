//! The JACK side of hot-plug (the `jack` build): a client of our own that JACK tells when a port
//! registers, unregisters, is renamed or its connections change, and that can ask whether a
//! source port still feeds one of our input ports.
//!
//! midir names JACK ports by name only, so a keyboard that vanishes and comes back under the same
//! name between two scans looks unchanged, while the connection to the old port is dead. Touch
//! this for how such a replug is seen: [`PortWatch::take_changed`] says a scan is due at once,
//! [`PortWatch::feeds`] says whether a connection still holds.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Sets the flag on every change to the port graph (called on JACK's notification thread).
struct Notice(Arc<AtomicBool>);

impl jack::NotificationHandler for Notice {
    fn port_registration(&mut self, _: &jack::Client, _port_id: jack::PortId, _registered: bool) {
        self.0.store(true, Ordering::Release);
    }

    fn port_rename(
        &mut self,
        _: &jack::Client,
        _port_id: jack::PortId,
        _old_name: &str,
        _new_name: &str,
    ) -> jack::Control {
        self.0.store(true, Ordering::Release);
        jack::Control::Continue
    }

    fn ports_connected(
        &mut self,
        _: &jack::Client,
        _port_id_a: jack::PortId,
        _port_id_b: jack::PortId,
        _are_connected: bool,
    ) {
        self.0.store(true, Ordering::Release);
    }
}

/// A JACK client watching the port graph.
pub(super) struct PortWatch {
    /// `None` only once dropped.
    client: Option<jack::AsyncClient<Notice, ()>>,
    changed: Arc<AtomicBool>,
}

impl PortWatch {
    /// Opens and activates the watching client (`None` when no JACK server answers).
    pub(super) fn new(client_name: &str) -> Option<Self> {
        let (client, _status) =
            jack::Client::new(client_name, jack::ClientOptions::NO_START_SERVER).ok()?;
        let changed = Arc::new(AtomicBool::new(false));
        let client = client
            .activate_async(Notice(Arc::clone(&changed)), ())
            .ok()?;
        Some(Self {
            client: Some(client),
            changed,
        })
    }

    /// Whether the port graph changed since the last [`PortWatch::take_changed`].
    pub(super) fn changed(&self) -> bool {
        self.changed.load(Ordering::Acquire)
    }

    /// As [`PortWatch::changed`], and clears it (before a scan, so that a change during the
    /// scan calls for another).
    pub(super) fn take_changed(&self) -> bool {
        self.changed.swap(false, Ordering::AcqRel)
    }

    /// Whether the port `source` (full name) is connected to our port `receiver`; `None` when
    /// JACK cannot say (no such port, the server gone).
    pub(super) fn feeds(&self, source: &str, receiver: &str) -> Option<bool> {
        if crate::audio::output::device_lost_once() {
            return None;
        }
        let client = self.client.as_ref()?.as_client();
        client.port_by_name(receiver)?;
        client.port_by_name(source)?.is_connected_to(receiver).ok()
    }
}

impl Drop for PortWatch {
    /// After a JACK server died in this process, closing a JACK client crashes inside libjack
    /// (see [`crate::audio::output::device_lost_once`]): the client is left open then.
    fn drop(&mut self) {
        if crate::audio::output::device_lost_once() {
            std::mem::forget(self.client.take());
        }
    }
}
