//! Recording a live take: the messages a performer played (the engine's [`LogRecord`]s) written
//! as a MIDI file and as an editable dance (a keyframe at every press and release).
//!
//! Touch this to change what a take keeps. Used by `pirouette live --record` and the studio's
//! MIDI panel.

use std::collections::BTreeMap;
use std::io;
use std::path::{Path, PathBuf};

use super::timeline::{Keyframe, Timeline};
use crate::engine::LogRecord;
use crate::midi::keymap::KeyMap;
use crate::model::file::Model;
use crate::pose::Layer;

/// What [`write_take`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct TakeFiles {
    /// The messages, `PREFIX.mid`.
    pub midi: PathBuf,
    /// The postures triggered, `PREFIX.dance.toml`.
    pub dance: PathBuf,
    /// Keyframes in the dance.
    pub keyframes: usize,
}

/// Writes `PREFIX.mid` (the messages, 120 BPM, 480 ticks a beat) and `PREFIX.dance.toml` (a
/// keyframe at every press and release: the postures held then, sent when integrated and landing
/// one rise time later), both atomically.
pub fn write_take(
    prefix: &Path,
    records: &[LogRecord],
    model: &Model,
    keymap: &KeyMap,
) -> io::Result<TakeFiles> {
    let t0 = records.first().map_or(0.0, |r| r.t_recv_s);
    let mid = PathBuf::from(format!("{}.mid", prefix.display()));
    let mut events = Vec::new();
    let mut last_tick = 0u64;
    for r in records {
        let tick = ((r.t_recv_s - t0).max(0.0) * 960.0).round() as u64;
        let delta = (tick - last_tick.min(tick)) as u32;
        last_tick = tick.max(last_tick);
        if let Ok(midly::live::LiveEvent::Midi { channel, message }) =
            midly::live::LiveEvent::parse(&r.bytes[..message_len(r.bytes[0])])
        {
            events.push(midly::TrackEvent {
                delta: delta.into(),
                kind: midly::TrackEventKind::Midi { channel, message },
            });
        }
    }
    events.push(midly::TrackEvent {
        delta: 0.into(),
        kind: midly::TrackEventKind::Meta(midly::MetaMessage::EndOfTrack),
    });
    let smf = midly::Smf {
        header: midly::Header::new(
            midly::Format::SingleTrack,
            midly::Timing::Metrical(480.into()),
        ),
        tracks: vec![events],
    };
    let mut bytes = Vec::new();
    smf.write_std(&mut bytes)
        .map_err(|e| io::Error::other(format!("cannot encode the take: {e}")))?;
    crate::fsutil::write_atomic(&mid, &bytes)?;

    let rise_s = model.dynamics.rise_time_s();
    let mut held: BTreeMap<u8, (usize, f32, u64)> = BTreeMap::new();
    let mut keyframes = Vec::new();
    for (i, r) in records.iter().enumerate() {
        let [status, key, vel] = r.bytes;
        let changed = match status & 0xF0 {
            0x90 if vel > 0 => match keymap.binding(key) {
                Some(b) => {
                    held.insert(key, (b.posture, keymap.extent(b, vel), i as u64));
                    true
                }
                None => false,
            },
            0x80 | 0x90 => held.remove(&key).is_some(),
            _ => false,
        };
        if changed {
            let mut layers: Vec<(u64, Layer)> = held
                .values()
                .map(|&(p, e, order)| {
                    (
                        order,
                        Layer {
                            posture: model.pool.postures()[p].name.clone(),
                            extent: e,
                        },
                    )
                })
                .collect();
            layers.sort_by_key(|l| l.0);
            let send_s = (r.t_applied_s - t0).max(0.0);
            keyframes.push(Keyframe {
                time_s: send_s + rise_s,
                send_s,
                layers: layers.into_iter().map(|l| l.1).collect(),
                style: None,
                source: "live".into(),
            });
        }
    }
    let timeline = Timeline {
        model: model.skeleton.name().to_owned(),
        song: None,
        keyframes,
    };
    let dance = PathBuf::from(format!("{}.dance.toml", prefix.display()));
    timeline.save(&dance)?;
    Ok(TakeFiles {
        midi: mid,
        dance,
        keyframes: timeline.keyframes.len(),
    })
}

fn message_len(status: u8) -> usize {
    if matches!(status & 0xF0, 0xC0 | 0xD0) {
        2
    } else {
        3
    }
}
