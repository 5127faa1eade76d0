//! Music → dance: mapping rules, the auto-choreographer, the scheduler that turns a score into a
//! keyframe [`timeline::Timeline`], and the metrics that judge a dance against its music.
//!
//! Touch this to add a stage of choreography. Nothing here knows about threads or devices: the
//! same code serves the headless export, the studio and the real-time engine. The modules:
//! [`mapping`] (the rules and their file), [`auto`] (rules written for a song), [`grid`] (beats
//! and phrases as the scheduler sees them), [`send`] (when targets go out), [`schedule`] (rules →
//! keyframes), [`plan`] (a song's rules found and scheduled), [`timeline`] and [`perform`]
//! (keyframes played on a body), [`live_steps`] (steps keyed live), [`take`] (a live take
//! recorded), [`metrics`].

pub mod auto;
pub mod floor;
pub mod grid;
pub mod live_steps;
pub mod mapping;
pub mod metrics;
pub mod perform;
pub mod plan;
pub mod schedule;
pub mod send;
pub mod take;
pub mod timeline;

use crate::physics::elastic::JointDynamics;

/// How far ahead of its landing time a keyframe's target is sent for a joint with parameters `d`:
/// the 10–90 % rise time of its step response, so the pose arrives on the beat.
pub fn lead_s(d: &JointDynamics) -> f64 {
    d.rise_time_s()
}
