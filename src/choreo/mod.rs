//! Music → dance: mapping rules, the auto-choreographer, the scheduler that turns a score into a
//! keyframe [`timeline::Timeline`], and the metrics that judge a dance against its music.
//!
//! Touch this to add a stage of choreography. Nothing here knows about threads or devices: the
//! same code serves the headless export, the studio and the real-time engine.

pub mod auto;
pub mod floor;
pub mod footmetrics;
pub mod mapping;
pub mod metrics;
pub mod perform;
pub mod schedule;
pub mod stepping;
pub mod take;
pub mod timeline;

use crate::physics::elastic::JointDynamics;

/// How far ahead of its landing time a keyframe's target is sent for a joint with parameters `d`:
/// the 10–90 % rise time of its step response, so the pose arrives on the beat.
pub fn lead_s(d: &JointDynamics) -> f64 {
    d.rise_time_s()
}
