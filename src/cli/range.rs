//! `--start` and `--duration`, as `export` and `render` take them: which stretch of a song to
//! write, in seconds (`12.5`) or bars (`8b`, counted from the song's start: `8b` is where the
//! ninth bar begins; `2.5b` halfway through the third).
//!
//! Touch this when a range gains another unit. A mistake in either (a malformed time, a start
//! past the song's end, a bar the song does not have) is a usage error.

use clap::Args;

use pirouette::midi::Score;

use super::usage;

/// Which stretch of the song to write.
#[derive(Args, Debug, Clone, Default)]
pub struct RangeArgs {
    /// Begin this far into the song: seconds (`12.5`) or bars (`8b`: where bar 9 begins). The
    /// dance is still performed from the song's start, so the motion there is the real one; only
    /// the range is written.
    #[arg(long, value_name = "TIME")]
    pub start: Option<String>,
    /// Write this much of the song: seconds (`2`) or bars (`4b`) (default: to the end).
    #[arg(long, value_name = "TIME")]
    pub duration: Option<String>,
}

/// A stretch of a song, seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SongRange {
    /// Where it starts.
    pub start_s: f64,
    /// Where it ends (at most the song's end).
    pub end_s: f64,
    /// The song's length.
    pub song_s: f64,
}

impl SongRange {
    /// Whether the range runs to the song's end.
    pub fn reaches_end(&self) -> bool {
        self.end_s >= self.song_s - 1e-9
    }

    /// Whether the range is the whole song.
    pub fn is_whole(&self) -> bool {
        self.start_s <= 0.0 && self.reaches_end()
    }

    /// How the range reads in a report: `(12.00 s)` for a whole song, else
    /// `(8.00–10.00 s of 79.45 s)`.
    pub fn describe(&self) -> String {
        if self.is_whole() {
            format!("({:.2} s)", self.song_s)
        } else {
            format!(
                "({:.2}–{:.2} s of {:.2} s)",
                self.start_s, self.end_s, self.song_s
            )
        }
    }
}

/// A time as given: seconds or bars.
#[derive(Clone, Copy, Debug, PartialEq)]
enum SongTime {
    Seconds(f64),
    Bars(f64),
}

/// Parses `12.5` (seconds) or `8b` (bars), for `option`'s messages.
fn parse(option: &str, text: &str) -> anyhow::Result<SongTime> {
    let trimmed = text.trim();
    let (number, bars) = match trimmed.strip_suffix(['b', 'B']) {
        Some(n) => (n, true),
        None => (trimmed.strip_suffix('s').unwrap_or(trimmed), false),
    };
    let Some(value) = number
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v >= 0.0)
    else {
        usage!("{option} {text}: give seconds (`12.5`) or bars with a `b` (`8b`), at least 0");
    };
    Ok(if bars {
        SongTime::Bars(value)
    } else {
        SongTime::Seconds(value)
    })
}

impl RangeArgs {
    /// The stretch of `score` these arguments name (the whole song without them).
    pub fn resolve(&self, score: &Score) -> anyhow::Result<SongRange> {
        let song_s = score.end_time_s();
        let bars = Bars(score.bars());
        let start_s = match &self.start {
            None => 0.0,
            Some(text) => match parse("--start", text)? {
                SongTime::Seconds(s) => s,
                SongTime::Bars(b) => match bars.time_s(b) {
                    Some(s) => s,
                    None => usage!("--start {text}: the song has {} bars", bars.0.len()),
                },
            },
        };
        if start_s > 0.0 && start_s >= song_s {
            usage!(
                "--start {}: the song is {song_s:.2} s long",
                self.start.as_deref().unwrap_or_default()
            );
        }
        let end_s = match &self.duration {
            None => song_s,
            Some(text) => match parse("--duration", text)? {
                SongTime::Seconds(d) | SongTime::Bars(d) if d <= 0.0 => {
                    usage!("--duration {text}: give a length above 0")
                }
                SongTime::Seconds(d) => start_s + d,
                SongTime::Bars(d) => bars.time_s(bars.position(start_s) + d).unwrap_or(song_s),
            },
        };
        Ok(SongRange {
            start_s,
            end_s: end_s.min(song_s),
            song_s,
        })
    }
}

/// A song's bars, to turn bar counts into seconds and back.
struct Bars(Vec<pirouette::midi::Bar>);

impl Bars {
    /// Seconds at `position` bars from the start (`2.5`: halfway through the third bar), if the
    /// song has that many.
    fn time_s(&self, position: f64) -> Option<f64> {
        if position <= 0.0 {
            return Some(0.0);
        }
        let i = position.floor() as usize;
        let fraction = position - position.floor();
        match self.0.get(i) {
            Some(bar) => Some(bar.start_s + fraction * (bar.end_s - bar.start_s)),
            None if i == self.0.len() && fraction == 0.0 => self.0.last().map(|b| b.end_s),
            None => None,
        }
    }

    /// How many bars from the start `time_s` is (fractions within a bar by time).
    fn position(&self, time_s: f64) -> f64 {
        for (i, bar) in self.0.iter().enumerate() {
            if time_s < bar.end_s {
                let length = (bar.end_s - bar.start_s).max(1e-9);
                return i as f64 + ((time_s - bar.start_s) / length).clamp(0.0, 1.0);
            }
        }
        self.0.len() as f64
    }
}
