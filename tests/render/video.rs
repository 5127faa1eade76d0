//! Filming a dance: to a folder of frames and to MP4 (H.264 + AAC through ffmpeg, which these
//! tests need), each frame the picture the renderer draws for that moment.

use glam::UVec2;
use pirouette::model::file::Model;
use pirouette::render::camera::FollowingCamera;
use pirouette::render::{Offscreen, Scene};

/// Fails the test with what to install unless ffmpeg can be run.
fn needs_ffmpeg() {
    assert!(
        pirouette::export::video::ffmpeg_available(),
        "needs ffmpeg (apt-get install ffmpeg)"
    );
}

/// ffprobe's `stream=ENTRIES` of `video`, a CSV line a stream.
fn probe_streams(video: &std::path::Path, entries: &str) -> String {
    let probe = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-of", "csv=p=0", "-show_entries"])
        .arg(format!("stream={entries}"))
        .arg(video)
        .output()
        .expect("ffprobe comes with ffmpeg");
    String::from_utf8_lossy(&probe.stdout).into_owned()
}

/// `video`'s pictures decoded by ffmpeg to raw `pix_fmt` bytes: those `select` (a `select`
/// filter's expression) keeps, the first of them, or else all of them.
fn decode(video: &std::path::Path, select: Option<&str>, pix_fmt: &str) -> Vec<u8> {
    let mut command = std::process::Command::new(pirouette::export::video::ffmpeg_command());
    command.args(["-v", "error", "-i"]).arg(video);
    if let Some(select) = select {
        command.args(["-vf", &format!("select={select}"), "-frames:v", "1"]);
    }
    let decoded = command
        .args(["-f", "rawvideo", "-pix_fmt", pix_fmt, "-"])
        .output()
        .unwrap();
    assert!(
        decoded.status.success(),
        "{}",
        String::from_utf8_lossy(&decoded.stderr)
    );
    decoded.stdout
}

/// Writes `seconds` of a mono tone of `frequency_hz` to `wav` (a song for the MP4 tests).
fn write_tone(wav: &std::path::Path, seconds: f64, frequency_hz: f64) -> std::io::Result<()> {
    let rate_hz = 44_100;
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: rate_hz,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(wav, spec).map_err(std::io::Error::other)?;
    for i in 0..(seconds * f64::from(rate_hz)) as u32 {
        let phase = std::f64::consts::TAU * frequency_hz * f64::from(i) / f64::from(rate_hz);
        w.write_sample((8000.0 * phase.sin()) as i16)
            .map_err(std::io::Error::other)?;
    }
    w.finalize().map_err(std::io::Error::other)
}

/// The human dancing to `groove_44.mid`, filmed from the front at `size` and `fps` with `samples`
/// per pixel: what the video tests film, and the frames the renderer draws for it on its own.
struct Filming {
    model: Model,
    timeline: pirouette::choreo::timeline::Timeline,
    film: pirouette::export::video::FilmSettings,
    target: Offscreen,
    size: UVec2,
}

impl Filming {
    fn new(size: UVec2, fps: f64, samples: u32) -> Self {
        let (_, model, timeline) = super::groove_dance();
        let target = Offscreen::new(&model.skeleton, size, samples, false)
            .unwrap_or_else(|e| panic!("needs a GPU adapter (CI installs lavapipe): {e}"));
        let film = pirouette::export::video::FilmSettings {
            fps,
            camera: pirouette::render::CameraPreset::Front,
            footprints: false,
        };
        Self {
            model,
            timeline,
            film,
            target,
            size,
        }
    }

    fn performer(&self) -> pirouette::choreo::perform::Performer {
        pirouette::choreo::perform::Performer::new(
            &self.model,
            &self.timeline,
            pirouette::choreo::perform::PerformerSettings::default(),
        )
        .unwrap()
    }

    /// Films `duration_s` of the dance into `writer`; returns the progress reports.
    fn film(
        &mut self,
        duration_s: f64,
        writer: &mut pirouette::export::video::VideoWriter,
    ) -> Vec<(u64, u64)> {
        let mut performer = self.performer();
        let mut reported = Vec::new();
        pirouette::export::video::render_dance(
            &mut performer,
            duration_s,
            self.film,
            &mut self.target,
            writer,
            |done, total| reported.push((done, total)),
        )
        .unwrap();
        reported
    }

    /// Frames `wanted` (indices) as the renderer draws those moments on its own, performed frame
    /// by frame from the start as the film is, the camera following the dancer as the film's does.
    fn drawn(&mut self, wanted: &[u64]) -> Vec<Vec<u8>> {
        let mut alone = self.performer();
        let mut following = FollowingCamera::new(self.film.camera, &self.model.skeleton);
        let floor_y_m = alone.settings().ground.map_or(0.0, |g| g.floor_y_m);
        alone.seek(0.0);
        let last = wanted.iter().copied().max().unwrap_or(0);
        let mut frames = Vec::new();
        for k in 0..=last {
            let time_s = k as f64 / self.film.fps;
            alone.step_to(time_s);
            following.follow(alone.body().positions(), time_s);
            if !wanted.contains(&k) {
                continue;
            }
            let camera = following.camera(&self.model.skeleton, self.size, time_s);
            let body = alone.body();
            let scene = Scene {
                positions: body.positions(),
                rotations: body.world_rotations(),
                floor_y_m,
            };
            frames.push(self.target.render(&scene, &camera).unwrap().to_vec());
        }
        frames
    }
}

/// Filming a dance to a folder of frames (the video export with its pipelined read-back) writes
/// every frame of the stretch once, in order: as many PNGs as `frame_count` says, the first the
/// pose at time 0 and the last the pose at the end, each as the renderer draws that moment alone.
#[test]
fn a_filmed_dance_has_every_frame_in_order() {
    use pirouette::export::video::{self, VideoWriter};

    let (fps, duration_s) = (10.0, 1.5);
    let size = UVec2::new(160, 90);
    let mut filming = Filming::new(size, fps, 1);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames/");
    let mut writer = VideoWriter::create(&out, size, fps, |wav| {
        std::fs::write(wav, b"not needed by this test")
    })
    .unwrap();
    let reported = filming.film(duration_s, &mut writer);
    let folder = writer.finish().unwrap();
    let total = video::frame_count(duration_s, fps);
    assert_eq!(total, 16);
    let frame = |k: u64| {
        let path = folder.join(format!("frame_{k:05}.png"));
        image::open(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .to_rgba8()
            .into_raw()
    };
    assert!(!folder.join(format!("frame_{total:05}.png")).exists());
    assert_eq!(reported.last(), Some(&(total, total)));
    let checked = [0, 7, total - 1];
    for (&k, expected) in checked.iter().zip(filming.drawn(&checked)) {
        assert!(
            frame(k) == expected,
            "frame {k} is not the dance at {} s",
            k as f64 / fps
        );
    }
    assert!(frame(0) != frame(total - 1), "the dancer moved");
}

/// Filming a dance to an MP4 (frames converted to YUV 4:2:0 for the encoder, the song as AAC)
/// gives an H.264 + AAC file of every frame, declaring the colours it holds (BT.601, limited
/// range); decoded again, a frame's planes are those the renderer's picture converts to (see
/// `yuv420`, tested against the standard), to within the encoder's loss.
#[test]
fn a_filmed_mp4_holds_the_frames_drawn() {
    use pirouette::export::video::{self, VideoWriter};

    needs_ffmpeg();
    let (fps, duration_s) = (10.0, 2.0);
    let size = UVec2::new(320, 180);
    let mut filming = Filming::new(size, fps, 4);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dance.mp4");
    // Three seconds of sound: `-shortest` ends the file with the pictures.
    let mut writer =
        VideoWriter::create(&out, size, fps, |wav| write_tone(wav, 3.0, 440.0)).unwrap();
    filming.film(duration_s, &mut writer);
    assert_eq!(writer.finish().unwrap(), out);
    let total = video::frame_count(duration_s, fps);

    let streams = probe_streams(
        &out,
        "codec_name,width,height,pix_fmt,color_range,color_space,nb_frames",
    );
    assert!(
        streams.contains(&format!("h264,320,180,yuv420p,tv,smpte170m,{total}")),
        "video stream: {streams}"
    );
    assert!(
        streams.lines().any(|l| l.starts_with("aac")),
        "audio stream: {streams}"
    );

    // Frame 12 decoded to its planes as stored, against the frame drawn for that moment.
    let k = 12;
    let decoded = decode(&out, Some(&format!("eq(n\\,{k})")), "yuv420p");
    let rgba = filming.drawn(&[k]).remove(0);
    let mut expected = vec![0; rgba.len() * 3 / 8];
    video::yuv420(&rgba, size, &mut expected);
    assert_eq!(decoded.len(), expected.len());
    let (w, h) = (size.x as usize, size.y as usize);
    let planes = [
        ("Y", 0..w * h),
        ("Cb", w * h..w * h * 5 / 4),
        ("Cr", w * h * 5 / 4..w * h * 3 / 2),
    ];
    // Mean signed (colours moved one way) and absolute (the encoder's loss) differences, levels.
    for (what, range) in planes {
        let n = range.len() as f64;
        let (mut signed, mut absolute) = (0.0, 0.0);
        for i in range {
            let d = f64::from(decoded[i]) - f64::from(expected[i]);
            signed += d;
            absolute += d.abs();
        }
        let (signed, absolute) = (signed / n, absolute / n);
        assert!(
            signed.abs() < 0.5 && absolute < 1.5,
            "decoded frame {k}: {what} {signed:+.2} on average, {absolute:.2} absolute"
        );
    }
}

/// The MP4's encoder settings are honoured: the same frames at a lower CRF (higher quality) make
/// a larger file, and a slower preset at the same CRF a smaller one.
#[test]
fn mp4_encoder_settings_change_the_file() {
    use pirouette::export::video::{H264Settings, VideoWriter, X264Preset};

    needs_ffmpeg();
    let size = UVec2::new(96, 64);
    let dir = tempfile::tempdir().unwrap();
    // Thirty frames of a moving pattern with some noise.
    let mut seed = 7u32;
    let frames: Vec<Vec<u8>> = (0..30)
        .map(|f| {
            let mut rgba = Vec::with_capacity((size.x * size.y * 4) as usize);
            for y in 0..size.y {
                for x in 0..size.x {
                    seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    let n = (seed >> 28) as u8;
                    let v = (((x + 2 * f) ^ y) * 4) as u8;
                    rgba.extend_from_slice(&[v.wrapping_add(n), v / 2, 255 - v, 255]);
                }
            }
            rgba
        })
        .collect();
    let size_of = |name: &str, preset, crf| {
        let out = dir.path().join(name);
        let h264 = H264Settings { preset, crf };
        let mut writer =
            VideoWriter::create_with(&out, size, 30.0, h264, |wav| write_tone(wav, 1.0, 440.0))
                .unwrap();
        for frame in &frames {
            writer.push(frame).unwrap();
        }
        std::fs::metadata(writer.finish().unwrap()).unwrap().len()
    };
    let fine = size_of("fine.mp4", X264Preset::Superfast, 12);
    let coarse = size_of("coarse.mp4", X264Preset::Superfast, 36);
    assert!(fine > 2 * coarse, "CRF 12: {fine} bytes, CRF 36: {coarse}");
    let slow = size_of("slow.mp4", X264Preset::Slow, 12);
    assert!(slow < fine, "slow: {slow} bytes, superfast: {fine}");
}

/// The song is synthesized beside the first frames: frames pushed while it is still being
/// written wait for the encoder, and the MP4 holds every one, in order, with the song. A song
/// that cannot be written fails the video, naming the file, and leaves nothing behind.
#[test]
fn frames_wait_for_a_slow_song_and_a_failed_song_fails_the_video() {
    use pirouette::export::video::VideoWriter;

    needs_ffmpeg();
    let size = UVec2::new(64, 32);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("slow.mp4");
    let mut writer = VideoWriter::create(&out, size, 10.0, |wav| {
        std::thread::sleep(std::time::Duration::from_millis(400));
        write_tone(wav, 3.0, 220.0)
    })
    .unwrap();
    // Frame k is a flat grey of level 40 + 6k.
    let grey = |k: u32| vec![(40 + 6 * k) as u8; (size.x * size.y * 4) as usize];
    for k in 0..20 {
        writer.push(&grey(k)).unwrap();
    }
    assert_eq!(writer.finish().unwrap(), out);
    let streams = probe_streams(&out, "codec_name,nb_frames");
    assert!(streams.contains("h264,20"), "video stream: {streams}");
    assert!(
        streams.lines().any(|l| l.starts_with("aac")),
        "audio stream: {streams}"
    );
    let decoded = decode(&out, None, "gray");
    let frame_bytes = (size.x * size.y) as usize;
    assert_eq!(decoded.len(), 20 * frame_bytes);
    for (k, frame) in decoded.chunks_exact(frame_bytes).enumerate() {
        let mean = frame.iter().map(|&v| f64::from(v)).sum::<f64>() / frame_bytes as f64;
        let want = 40.0 + 6.0 * k as f64;
        assert!(
            (mean - want).abs() < 2.0,
            "frame {k}: grey {mean:.1}, not {want}"
        );
    }

    let failed = dir.path().join("failed.mp4");
    let mut writer = VideoWriter::create(&failed, size, 10.0, |_| {
        Err(std::io::Error::other("no synth today"))
    })
    .unwrap();
    // The song fails at once: the next frame or the finish says so.
    let message = match writer.push(&grey(0)) {
        Err(e) => {
            drop(writer);
            e.to_string()
        }
        Ok(()) => writer.finish().unwrap_err().to_string(),
    };
    assert!(
        message.contains("failed.partial.wav") && message.contains("no synth today"),
        "{message}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["slow.mp4"], "files left behind");
}
