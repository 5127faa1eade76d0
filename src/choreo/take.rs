//! Recording a live take: the messages a performer played (the engine's [`LogRecord`]s) written
//! as a MIDI file and as an editable dance (a keyframe at every change of the live layers, over
//! the song's own dance when there is one).
//!
//! Touch this to change what a take keeps. Everything is placed at the song time the engine
//! integrated it at ([`LogRecord::song_s`]), so a take over a song sits where it was played, and
//! the live layers are replayed through the engine's own [`EngineCore`], so what the take holds
//! (sustain pedal included) is what the audience saw. Step keys are replayed through
//! [`LiveSteps`] as the engine's service placed them, so the take's timeline carries the steps
//! (with a beat grid long enough for them) and plays back stepping the same. Used by `pirouette live --record` and the
//! studio's MIDI panel.

use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::live_steps::LiveSteps;
use super::perform::{Performer, PerformerSettings};
use super::timeline::{Keyframe, Timeline};
use crate::engine::{EngineCore, LiveEffect, LogRecord};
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

/// Writes a take played without a song's dance under it: [`write_take_over`] with none.
pub fn write_take(
    prefix: &Path,
    records: &[LogRecord],
    model: &Model,
    keymap: &KeyMap,
) -> io::Result<TakeFiles> {
    write_take_over(prefix, records, model, keymap, None)
}

/// Writes `PREFIX.mid` (the messages at their song times, 120 BPM, 480 ticks a beat) and
/// `PREFIX.dance.toml`, both atomically. The dance is `dance` (the song's, as the engine played
/// it) with the live layers on top: each of its keyframes gains the layers held when it is sent,
/// and each change of the live layers (a press, a release, the pedal coming up) adds a keyframe
/// holding the song's layers then and the live ones, sent at the song time the engine integrated
/// it and landing one rise time later.
pub fn write_take_over(
    prefix: &Path,
    records: &[LogRecord],
    model: &Model,
    keymap: &KeyMap,
    dance: Option<&Timeline>,
) -> io::Result<TakeFiles> {
    let song_times = song_times(records);
    let mid = PathBuf::from(format!("{}.mid", prefix.display()));
    crate::fsutil::write_atomic(&mid, &midi_bytes(records, &song_times)?)?;

    let (changes, presses) = live_changes(records, &song_times, model, keymap)?;
    let rise_s = model.dynamics.rise_time_s();
    let mut timeline = Timeline {
        model: model.skeleton.name().to_owned(),
        song: dance.and_then(|d| d.song.clone()),
        keyframes: layered(dance.map_or(&[][..], |d| &d.keyframes), &changes, rise_s),
        ..Default::default()
    };
    if let Some(d) = dance {
        timeline.steps.clone_from(&d.steps);
        timeline.beats_s.clone_from(&d.beats_s);
        timeline.phrases_s.clone_from(&d.phrases_s);
    }
    if !presses.is_empty()
        && let Some(mut live) = LiveSteps::new(
            model,
            &timeline,
            PerformerSettings::default().stage,
            keymap.tempo_bpm,
        )
    {
        for &(press_s, step) in &presses {
            live.press(step, press_s);
        }
        live.write_steps(&mut timeline);
    }
    timeline.sort();
    let dance_path = PathBuf::from(format!("{}.dance.toml", prefix.display()));
    timeline.save(&dance_path)?;
    Ok(TakeFiles {
        midi: mid,
        dance: dance_path,
        keyframes: timeline.keyframes.len(),
    })
}

/// Each record's song time: where the engine was when it integrated it (a record never
/// integrated, as when the engine was paused, takes the one before it).
fn song_times(records: &[LogRecord]) -> Vec<f64> {
    let mut last_s = records
        .iter()
        .map(|r| r.song_s)
        .find(|s| s.is_finite())
        .unwrap_or(0.0);
    records
        .iter()
        .map(|r| {
            if r.song_s.is_finite() {
                last_s = r.song_s.max(0.0);
            }
            last_s
        })
        .collect()
}

/// The messages as a one-track MIDI file, each at its song time (960 ticks a second). A jump
/// back in the song (a seek, a loop) puts what follows at the time it left off.
fn midi_bytes(records: &[LogRecord], song_times: &[f64]) -> io::Result<Vec<u8>> {
    let mut events = Vec::new();
    let mut last_tick = 0u64;
    for (r, &song_s) in records.iter().zip(song_times) {
        let tick = (song_s * 960.0).round() as u64;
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
    Ok(bytes)
}

/// A change of the live layers: its song time and the layers then.
type LayerChange = (f64, Vec<Layer>);

/// A step key pressed: its song time and the step (an index into the footwork's steps).
type StepPress = (f64, usize);

/// The live layers after every message that changed them, with its song time, and every step key
/// pressed (its song time, the step): the records replayed through an [`EngineCore`] of their
/// own, so the key map, the sustain pedal and all notes off hold and release exactly as they did
/// in the engine.
fn live_changes(
    records: &[LogRecord],
    song_times: &[f64],
    model: &Model,
    keymap: &KeyMap,
) -> io::Result<(Vec<LayerChange>, Vec<StepPress>)> {
    let still = Timeline {
        model: model.skeleton.name().to_owned(),
        song: None,
        keyframes: Vec::new(),
        ..Default::default()
    };
    let performer = Performer::new(model, &still, PerformerSettings::default())
        .map_err(|e| io::Error::other(format!("cannot replay the take: {e}")))?;
    let mut core = EngineCore::new(Arc::new(model.clone()), Box::new(performer), keymap.clone());
    let mut held: Vec<(usize, f32)> = Vec::new();
    let mut changes = Vec::new();
    let mut presses = Vec::new();
    for (r, &song_s) in records.iter().zip(song_times) {
        if let LiveEffect::Step(step) = core.midi(r.bytes) {
            presses.push((song_s, step));
        }
        let now: Vec<(usize, f32)> = core.live_postures().collect();
        if now != held {
            let layers = now
                .iter()
                .map(|&(p, extent)| Layer {
                    posture: model.pool.postures()[p].name.clone(),
                    extent,
                })
                .collect();
            changes.push((song_s, layers));
            held = now;
        }
    }
    Ok((changes, presses))
}

/// The song's keyframes (sorted by send time) with the live layers held at each added on top,
/// and a keyframe at each live change holding the song's layers and style then.
fn layered(song: &[Keyframe], changes: &[(f64, Vec<Layer>)], rise_s: f64) -> Vec<Keyframe> {
    let mut out = Vec::with_capacity(song.len() + changes.len());
    let (mut i, mut j) = (0, 0);
    let mut song_now: Option<&Keyframe> = None;
    let mut live_now: &[Layer] = &[];
    while i < song.len() || j < changes.len() {
        let song_first = j == changes.len() || (i < song.len() && song[i].send_s <= changes[j].0);
        if song_first {
            let k = &song[i];
            i += 1;
            song_now = Some(k);
            let mut k = k.clone();
            k.layers.extend(live_now.iter().cloned());
            out.push(k);
        } else {
            let (send_s, layers) = &changes[j];
            j += 1;
            live_now = layers;
            let mut mix: Vec<Layer> = song_now.map_or_else(Vec::new, |k| k.layers.clone());
            mix.extend(layers.iter().cloned());
            out.push(Keyframe {
                time_s: send_s + rise_s,
                send_s: *send_s,
                layers: mix,
                style: song_now.and_then(|k| k.style),
                source: "live".into(),
            });
        }
    }
    out
}

fn message_len(status: u8) -> usize {
    if matches!(status & 0xF0, 0xC0 | 0xD0) {
        2
    } else {
        3
    }
}

#[cfg(test)]
mod tests;
