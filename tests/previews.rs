//! Previews and loudness, through the binary as a user types them: `export` and `render` with
//! `--start` and `--duration` (seconds or bars) write just that stretch, with the motion the whole
//! song's export has there; and every WAV and every video's sound track is at −16 LUFS with its
//! peaks at most −1 dBFS, as the README says — measured here from the written file by this
//! file's own ITU-R BS.1770 meter (and ffmpeg's, where the sound is in an MP4), not by the code
//! that normalised it.
//!
//! Touch this when a range or the loudness target changes. Needs ffmpeg and a GPU adapter
//! (lavapipe) for the video case, as `tests/render.rs` does.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The README's loudness target, LUFS, and peak ceiling, dBFS.
const TARGET_LUFS: f64 = -16.0;
const CEILING_DB: f64 = -1.0;

fn pirouette(args: &[&str], soundfont: Option<&Path>) -> Output {
    let dir = temp_dir("user");
    let mut command = Command::new(env!("CARGO_BIN_EXE_pirouette"));
    command.args(args).env("PIROUETTE_USER_DIR", &dir);
    // A missing SoundFont means the built-in synth.
    command.env(
        "PIROUETTE_SOUNDFONT",
        soundfont.map_or_else(|| dir.join("none.sf2"), Path::to_owned),
    );
    command.output().expect("runs")
}

fn ok(args: &[&str], soundfont: Option<&Path>) -> String {
    let out = pirouette(args, soundfont);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pirouette-preview-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn song(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("songs")
        .join(name)
        .display()
        .to_string()
}

/// The frame lines of a JSON positions export.
fn json_frames(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    // The frames' lines, up to the root list that follows them.
    text.lines()
        .take_while(|l| !l.starts_with("],\"root\""))
        .filter(|l| l.starts_with('['))
        .map(|l| l.trim_end_matches(',').to_owned())
        .collect()
}

/// A preview — from a time, or from a bar for some bars — holds exactly the whole export's frames
/// of that stretch, the motion the same to the last digit (the dance is performed from the
/// start), and BVH, JSON and glTF previews hold the same number of frames.
#[test]
fn previews_are_the_whole_dance_cut() {
    let dir = temp_dir("cut");
    let groove = song("groove_44.mid");
    let whole = dir.join("whole.json");
    ok(
        &[
            "export",
            &groove,
            "--fps",
            "20",
            "-o",
            whole.to_str().unwrap(),
        ],
        None,
    );
    let all = json_frames(&whole);
    let score = pirouette::midi::load_score(Path::new(&groove)).unwrap();
    let bars = score.bars();

    // Seconds: frames at 12.5 s … 14.5 s, at 20 fps frames 250 to 290.
    let part = dir.join("part.json");
    let said = ok(
        &[
            "export",
            &groove,
            "--fps",
            "20",
            "--start",
            "12.5",
            "--duration",
            "2",
            "-o",
            part.to_str().unwrap(),
        ],
        None,
    );
    assert!(said.contains("41 frames"), "{said}");
    assert!(said.contains("12.50–14.50 s of"), "{said}");
    assert_eq!(json_frames(&part), all[250..=290]);

    // Bars: `--start 8b --duration 4b` is bars 9 to 12, from the downbeat of bar 9 to that of 13.
    let (from_s, to_s) = (bars[8].start_s, bars[12].start_s);
    let first = (from_s * 20.0 - 1e-9).ceil() as usize;
    let last = (to_s * 20.0 + 1e-9).floor() as usize;
    let mut counts = Vec::new();
    for ext in ["json", "bvh", "glb"] {
        let out = dir.join(format!("bars.{ext}"));
        let said = ok(
            &[
                "export",
                &groove,
                "--fps",
                "20",
                "--start",
                "8b",
                "--duration",
                "4b",
                "-o",
                out.to_str().unwrap(),
            ],
            None,
        );
        counts.push(said);
        if ext == "json" {
            assert_eq!(json_frames(&out), all[first..=last]);
        }
        if ext == "bvh" {
            let bvh = pirouette::export::bvh::load(&out).unwrap();
            assert_eq!(bvh.frame_count(), last - first + 1);
        }
        if ext == "glb" {
            let (doc, _, _) = gltf::import(&out).unwrap();
            let anim = doc.animations().next().unwrap();
            let input = anim.samplers().next().unwrap().input();
            assert_eq!(input.count(), last - first + 1);
        }
    }
    let frames = format!("{} frames", last - first + 1);
    for said in &counts {
        assert!(said.contains(&frames), "{said} (expected {frames})");
    }
}

/// The ITU-R BS.1770-4 K-weighting (a high shelf, then a high pass) at `rate_hz`, as the two
/// biquads' `(b, a)` coefficients, from the recommendation's analog prototypes.
fn k_weighting(rate_hz: f64) -> [([f64; 3], [f64; 3]); 2] {
    let k = (std::f64::consts::PI * 1_681.974_450_955_533 / rate_hz).tan();
    let q = 0.707_175_236_955_419_6;
    let vh = 10f64.powf(3.999_843_853_973_347 / 20.0);
    let vb = vh.powf(0.499_666_774_154_541_6);
    let a0 = 1.0 + k / q + k * k;
    let shelf = (
        [
            (vh + vb * k / q + k * k) / a0,
            2.0 * (k * k - vh) / a0,
            (vh - vb * k / q + k * k) / a0,
        ],
        [1.0, 2.0 * (k * k - 1.0) / a0, (1.0 - k / q + k * k) / a0],
    );
    let k = (std::f64::consts::PI * 38.135_470_876_024_44 / rate_hz).tan();
    let q = 0.500_327_037_323_877_3;
    let a0 = 1.0 + k / q + k * k;
    let high_pass = (
        [1.0, -2.0, 1.0],
        [1.0, 2.0 * (k * k - 1.0) / a0, (1.0 - k / q + k * k) / a0],
    );
    [shelf, high_pass]
}

/// Integrated loudness (LUFS, gated as BS.1770-4 says: 400 ms blocks every 100 ms, −70 LUFS
/// absolute and −10 LU relative gates) and sample peak (dBFS) of a stereo WAV.
fn measure_wav(path: &Path) -> (f64, f64) {
    let mut reader = hound::WavReader::open(path).unwrap();
    let spec = reader.spec();
    assert_eq!((spec.channels, spec.bits_per_sample), (2, 16));
    let samples: Vec<i16> = reader.samples::<i16>().map(Result::unwrap).collect();
    let peak = samples.iter().map(|s| s.unsigned_abs()).max().unwrap_or(0);
    let peak_db = 20.0 * (f64::from(peak) / 32768.0).log10();
    let rate = f64::from(spec.sample_rate);
    let filters = k_weighting(rate);
    // Per channel, the K-weighted signal squared.
    let mut squared = [Vec::new(), Vec::new()];
    for (c, out) in squared.iter_mut().enumerate() {
        let mut x: Vec<f64> = samples
            .iter()
            .skip(c)
            .step_by(2)
            .map(|&s| f64::from(s) / 32768.0)
            .collect();
        for (b, a) in filters {
            let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
            for v in &mut x {
                let y = b[0] * *v + b[1] * x1 + b[2] * x2 - a[1] * y1 - a[2] * y2;
                (x2, x1, y2, y1) = (x1, *v, y1, y);
                *v = y;
            }
        }
        *out = x.into_iter().map(|v| v * v).collect();
    }
    let (block, step) = ((0.4 * rate) as usize, (0.1 * rate) as usize);
    let frames = squared[0].len();
    let mut energies = Vec::new();
    let mut at = 0;
    while at + block <= frames {
        let e: f64 = squared
            .iter()
            .map(|ch| ch[at..at + block].iter().sum::<f64>() / block as f64)
            .sum();
        energies.push(e);
        at += step;
    }
    let loudness = |e: f64| -0.691 + 10.0 * e.log10();
    let gated = |threshold: f64| -> Vec<f64> {
        energies
            .iter()
            .copied()
            .filter(|&e| loudness(e) > threshold)
            .collect()
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let absolute = gated(-70.0);
    let relative = loudness(mean(&absolute)) - 10.0;
    let integrated = loudness(mean(&gated(relative)));
    (integrated, peak_db)
}

/// Checks that a sound measured at `integrated` LUFS with its sample peak at `peak_db` meets the
/// target: at most the ceiling, and at the target loudness unless the ceiling held it below.
fn assert_normalised(what: &str, integrated: f64, peak_db: f64) {
    assert!(
        peak_db <= CEILING_DB + 0.01,
        "{what}: sample peak {peak_db:.2} dBFS"
    );
    let at_target = (integrated - TARGET_LUFS).abs() <= 0.3;
    let held_by_ceiling = integrated < TARGET_LUFS && peak_db >= CEILING_DB - 0.6;
    assert!(
        at_target || held_by_ceiling,
        "{what}: {integrated:.2} LUFS, sample peak {peak_db:.2} dBFS"
    );
}

/// Bundled songs written as WAV — a quiet one raised, the loud one lowered, a preview by bars —
/// come out at −16 LUFS (or lower, held by the −1 dBFS ceiling), measured from the file; the
/// report says the same figures.
#[test]
fn wav_exports_are_at_the_stated_loudness() {
    let dir = temp_dir("wav");
    let timgm = Path::new("/usr/share/sounds/sf2/TimGM6mb.sf2");
    let soundfont = timgm.is_file().then_some(timgm);
    let cases: [(&str, &[&str]); 3] = [
        ("waltz_34.mid", &["--duration", "8"]),
        ("calm_and_loud.mid", &["--start", "40", "--duration", "8"]),
        ("jig_68.mid", &["--start", "4b", "--duration", "8b"]),
    ];
    for (name, range) in cases {
        for font in [None, soundfont] {
            let out = dir.join(format!("{name}.wav"));
            let song = song(name);
            let mut args = vec!["export", song.as_str()];
            args.extend(range);
            args.extend(["-o", out.to_str().unwrap()]);
            let said = ok(&args, font);
            let (integrated, peak_db) = measure_wav(&out);
            let what = format!("{name} {range:?} ({said})");
            assert_normalised(&what, integrated, peak_db);
            let reported: f64 = said
                .split(", ")
                .find_map(|part| part.strip_suffix(" LUFS"))
                .and_then(|n| n.parse().ok())
                .unwrap_or_else(|| panic!("{what}: no loudness reported"));
            assert!(
                (reported - integrated).abs() <= 0.2,
                "{what}: measured {integrated:.2} LUFS"
            );
        }
    }
}

/// A two-second preview of a video renders and encodes only its frames, and its sound track,
/// measured by ffmpeg's EBU R128 meter, is at the target too.
#[test]
fn a_video_preview_renders_its_frames_and_sounds_at_the_target() {
    assert!(
        pirouette::export::video::ffmpeg_available(),
        "needs ffmpeg (apt-get install ffmpeg)"
    );
    let dir = temp_dir("video");
    let out = dir.join("preview.mp4");
    let said = ok(
        &[
            "render",
            &song("calm_and_loud.mid"),
            "--start",
            "30",
            "--duration",
            "2",
            "--size",
            "96x54",
            "--fps",
            "10",
            "--msaa",
            "1",
            "-o",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(said.contains(": 21 frames 96x54"), "{said}");
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
        .arg(&out)
        .output()
        .expect("ffprobe comes with ffmpeg");
    assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "21");
    let meter = Command::new(pirouette::export::video::ffmpeg_command())
        .args(["-hide_banner", "-nostats", "-i"])
        .arg(&out)
        .args(["-af", "ebur128=peak=sample", "-f", "null", "-"])
        .output()
        .expect("ffmpeg runs");
    let log = String::from_utf8_lossy(&meter.stderr);
    let summary = &log[log.rfind("Summary:").expect("ebur128's summary")..];
    let number_after = |key: &str| -> f64 {
        let at = summary.find(key).unwrap() + key.len();
        summary[at..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let integrated = number_after("I:");
    let peak_db = number_after("Peak:");
    // AAC moves the peaks a little.
    assert!(
        peak_db <= CEILING_DB + 0.5,
        "sample peak {peak_db} dBFS: {summary}"
    );
    assert!(
        (integrated - TARGET_LUFS).abs() <= 1.0 || peak_db >= CEILING_DB - 1.0,
        "{integrated} LUFS: {summary}"
    );
}
