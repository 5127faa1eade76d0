//! `studio --measure SECONDS`: frame intervals and the studio's own CPU time per frame, gathered
//! while playing with vsync off, and the time to the first frame.
//!
//! Touch this to change what `--measure` reports (docs/performance.md says how the studio's
//! figures are taken).

use std::time::{Duration, Instant};

/// Frame times gathered for `--measure`.
#[derive(Clone, Debug)]
pub struct Measure {
    seconds: f64,
    start: Option<Instant>,
    last: Option<Instant>,
    intervals_ms: Vec<f64>,
    work_ms: Vec<f64>,
}

/// What `--measure` found: frame intervals (vsync off, so the time a whole frame takes), the
/// CPU time of the UI and 3-D view per frame, and the time to the first frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameFigures {
    /// Frames measured.
    pub frames: usize,
    /// Mean frame interval, ms.
    pub mean_ms: f64,
    /// 95th percentile frame interval, ms.
    pub p95_ms: f64,
    /// Mean CPU time in the studio's own code per frame, ms.
    pub work_ms: f64,
    /// From start to the first frame, s.
    pub first_frame_s: f64,
}

/// Seconds of warm-up (shader compilation, thumbnails) before frames are counted.
const WARM_UP_S: f64 = 1.0;

impl Measure {
    /// Measures for `seconds` after the warm-up.
    pub fn new(seconds: f64) -> Measure {
        Measure {
            seconds,
            start: None,
            last: None,
            intervals_ms: Vec::new(),
            work_ms: Vec::new(),
        }
    }

    /// A frame ended at `now` after `work_ms` of the studio's own work; returns the figures
    /// once the measured time is over.
    pub fn frame(
        &mut self,
        now: Instant,
        work_ms: f64,
        first_frame_s: f64,
    ) -> Option<FrameFigures> {
        let start = *self
            .start
            .get_or_insert(now + Duration::from_secs_f64(WARM_UP_S));
        if now >= start {
            if let Some(last) = self.last {
                self.intervals_ms.push((now - last).as_secs_f64() * 1000.0);
                self.work_ms.push(work_ms);
            }
            self.last = Some(now);
        }
        (now >= start + Duration::from_secs_f64(self.seconds)).then(|| self.figures(first_frame_s))
    }

    fn figures(&self, first_frame_s: f64) -> FrameFigures {
        let mut v = self.intervals_ms.clone();
        v.sort_by(f64::total_cmp);
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let p95 = v
            .get(((v.len() as f64 - 1.0) * 0.95).round() as usize)
            .copied()
            .unwrap_or(0.0);
        FrameFigures {
            frames: v.len(),
            mean_ms: mean,
            p95_ms: p95,
            work_ms: self.work_ms.iter().sum::<f64>() / self.work_ms.len().max(1) as f64,
            first_frame_s,
        }
    }
}

impl FrameFigures {
    /// The line `--measure` prints, for a view of `size` points.
    pub fn summary(&self, size: egui::Vec2) -> String {
        format!(
            "{} frames at {}: frame interval mean {:.2} ms, p95 {:.2} ms ({:.0} fps); \
             studio CPU work {:.2} ms a frame; first frame {:.2} s after start",
            self.frames,
            size,
            self.mean_ms,
            self.p95_ms,
            1000.0 / self.mean_ms.max(1e-6),
            self.work_ms,
            self.first_frame_s
        )
    }
}
