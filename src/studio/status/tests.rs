use std::time::Duration;

use super::{age_text, audio_brief};

/// With no sound device the status bar says so briefly, the error left for the tooltip.
#[test]
fn no_device_is_said_briefly() {
    let why = "no sound device (ALSA): no audio output device on Alsa";
    assert_eq!(audio_brief(why), "no sound device (ALSA)");
    assert_eq!(audio_brief("sound off"), "sound off");
}

/// Ages read in the unit that suits them.
#[test]
fn ages_read_in_a_fitting_unit() {
    assert_eq!(age_text(Duration::from_secs(40)), "40 s");
    assert_eq!(age_text(Duration::from_secs(600)), "10 min");
    assert_eq!(age_text(Duration::from_secs(3 * 3600)), "3 h");
    assert_eq!(age_text(Duration::from_secs(3 * 86_400)), "3 days");
}
