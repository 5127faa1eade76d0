//! Snapshot tests of the renderer: a fixed pose seen by a fixed camera, rendered offscreen and
//! compared with a stored image in `tests/data/snapshots/`, one per kind of body (a human of
//! capsules, a lily of tubes and petals, a quadruped, a rose; the human again with joint balls).
//!
//! Tolerance: a pixel differs when one of its channels is more than 24 (of 255) off; at most
//! 0.5 % of pixels may differ, and the mean absolute channel difference must stay under 1.0 —
//! room for another rasteriser's rounding and edge coverage, not for a moved limb or a changed
//! colour. Made on Mesa lavapipe (what CI installs); a machine without any adapter fails here with
//! a message saying what to install. After a deliberate change of the look, rewrite the images
//! with `PIROUETTE_UPDATE_SNAPSHOTS=1 cargo test --test render` and look at every one. A failing
//! test writes what it saw to `target/snapshots/NAME.png`.

use std::path::PathBuf;

use glam::UVec2;
use pirouette::model::file::Model;
use pirouette::model::{builtin, gltf_import};
use pirouette::pose::Layer;
use pirouette::render::mesh::BodyMesh;
use pirouette::render::offscreen::FRAMES_IN_FLIGHT;
use pirouette::render::{
    Camera, Offscreen, PosedJoints, Renderer, Scene, TextureTarget, required_limits,
};
use pirouette::skeleton::Skeleton;
use pirouette::studio::viewport::window_depth_format;

const SIZE: UVec2 = UVec2::new(400, 300);
/// A channel further off than this makes a pixel differ.
const CHANNEL_TOLERANCE: u8 = 24;
/// Share of pixels allowed to differ.
const DIFFERING_SHARE: f64 = 0.005;
/// Largest mean absolute channel difference.
const MEAN_TOLERANCE: f64 = 1.0;

/// A built-in model with its procedural body, or a test rig (`*.glb` in `tests/data/rigs/`,
/// imported from a copy in a temporary folder) with its own skinned mesh.
fn load(model: &str) -> (Model, BodyMesh) {
    if model.ends_with(".glb") {
        let dir = std::env::temp_dir().join(format!("pirouette-snap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let copy = dir.join(model);
        std::fs::copy(
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("tests/data/rigs")
                .join(model),
            &copy,
        )
        .unwrap();
        let human = builtin::load("human").unwrap();
        let c = gltf_import::load(&copy, &human).unwrap();
        let body = BodyMesh::from_skinned(&c.model.skeleton, &c.mesh);
        (c.model, body)
    } else {
        let m = builtin::load(model).unwrap();
        let body = BodyMesh::new(&m.skeleton);
        (m, body)
    }
}

/// `model`'s joints in its postures layered at their extents.
fn posed(model: &Model, postures: &[(&str, f32)]) -> PosedJoints {
    let layers: Vec<Layer> = postures
        .iter()
        .map(|&(posture, extent)| Layer {
            posture: posture.to_owned(),
            extent,
        })
        .collect();
    PosedJoints::new(
        &model.skeleton,
        &model.pool.mix(&model.skeleton, &layers).unwrap(),
    )
}

/// The floor height that stands `posed` on its lowest contact joint, as grounding would.
fn standing_floor_y_m(skeleton: &Skeleton, posed: &PosedJoints) -> f32 {
    skeleton
        .contacts()
        .map(|c| posed.positions[c.index()].y)
        .fold(f32::INFINITY, f32::min)
}

/// How a snapshot is rendered.
#[derive(Clone, Copy, PartialEq)]
enum Via {
    /// [`Offscreen`] on the default adapter (lavapipe in CI).
    Offscreen,
    /// The studio's [`TextureTarget`] on an OpenGL device (no view formats: the bytes are
    /// copied out of the sRGB texture), read back through the texture egui would sample.
    StudioViewOnGl,
}

fn snapshot(name: &str, model: &str, postures: &[(&str, f32)], yaw_deg: f32, joints: bool) {
    snapshot_via(Via::Offscreen, name, model, postures, yaw_deg, joints);
}

fn snapshot_via(
    via: Via,
    name: &str,
    model: &str,
    postures: &[(&str, f32)],
    yaw_deg: f32,
    joints: bool,
) {
    let (model, body) = load(model);
    let skeleton = &model.skeleton;
    let posed = posed(&model, postures);
    let floor_y_m = standing_floor_y_m(skeleton, &posed);
    let camera = Camera::framing(skeleton, SIZE, yaw_deg.to_radians());
    let (rgba, adapter) = match via {
        Via::Offscreen => {
            let mut target = match Offscreen::with_mesh(skeleton, body, SIZE, 4, joints) {
                Ok(t) => t,
                Err(e) => panic!("snapshot tests need a GPU adapter (CI installs lavapipe): {e}"),
            };
            let rgba = target
                .render(&posed.scene(floor_y_m), &camera)
                .unwrap()
                .to_vec();
            (rgba, target.adapter().to_owned())
        }
        Via::StudioViewOnGl => {
            studio_view_on_gl(skeleton, &posed.scene(floor_y_m), &camera, joints)
        }
    };
    let stored = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/snapshots")
        .join(format!("{name}.png"));
    if std::env::var_os("PIROUETTE_UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(stored.parent().unwrap()).unwrap();
        image::save_buffer(
            &stored,
            &rgba,
            SIZE.x,
            SIZE.y,
            image::ExtendedColorType::Rgba8,
        )
        .unwrap();
        eprintln!("{name}: wrote {} on {adapter}", stored.display());
        return;
    }
    let expected = image::open(&stored)
        .unwrap_or_else(|e| {
            panic!(
                "{}: cannot read the stored snapshot ({e}); make it with \
                 PIROUETTE_UPDATE_SNAPSHOTS=1",
                stored.display()
            )
        })
        .to_rgba8();
    assert_eq!(expected.dimensions(), (SIZE.x, SIZE.y), "{name}: size");
    let mut differing = 0usize;
    let mut total_diff = 0u64;
    for (a, b) in rgba.chunks_exact(4).zip(expected.as_raw().chunks_exact(4)) {
        let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
        total_diff += (0..3).map(|c| u64::from(a[c].abs_diff(b[c]))).sum::<u64>();
        if d > CHANNEL_TOLERANCE {
            differing += 1;
        }
    }
    let pixels = (SIZE.x * SIZE.y) as usize;
    let share = differing as f64 / pixels as f64;
    let mean = total_diff as f64 / (pixels * 3) as f64;
    if share > DIFFERING_SHARE || mean > MEAN_TOLERANCE {
        let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/snapshots");
        std::fs::create_dir_all(&out).unwrap();
        let seen = out.join(format!("{name}.png"));
        image::save_buffer(
            &seen,
            &rgba,
            SIZE.x,
            SIZE.y,
            image::ExtendedColorType::Rgba8,
        )
        .unwrap();
        panic!(
            "{name}: {:.2} % of pixels differ (allowed {:.2} %), mean difference {mean:.2} \
             (allowed {MEAN_TOLERANCE}); rendered on {}; what was seen: {}",
            100.0 * share,
            100.0 * DIFFERING_SHARE,
            adapter,
            seen.display()
        );
    }
}

/// Renders `scene` as the studio's viewport does, on an OpenGL adapter (Mesa's llvmpipe in CI),
/// and reads back the bytes egui would show.
fn studio_view_on_gl(
    skeleton: &pirouette::skeleton::Skeleton,
    scene: &Scene<'_>,
    camera: &Camera,
    joints: bool,
) -> (Vec<u8>, String) {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = wgpu::Backends::GL;
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))
        .unwrap_or_else(|e| panic!("no OpenGL adapter (CI installs Mesa's libgl1-mesa-dri): {e}"));
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: required_limits(&adapter),
        ..Default::default()
    }))
    .unwrap();
    assert!(Renderer::supported_by(&device));
    let mut renderer = Renderer::new(
        &device,
        skeleton,
        TextureTarget::renderer_settings(4, joints),
    );
    let target = TextureTarget::new(&device, SIZE, 4);
    target.render(&device, &queue, &mut renderer, scene, camera);
    let rgba = read_texture(&device, &queue, target.texture());
    let info = adapter.get_info();
    (rgba, format!("{} on {:?}", info.name, info.backend))
}

/// The bytes of a 2-D texture of 4-byte texels, rows top first.
fn read_texture(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Vec<u8> {
    let size = texture.size();
    let row = (size.width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
        * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(row * size.height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        size,
    );
    queue.submit([encoder.finish()]);
    buffer
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let mapped = buffer.slice(..).get_mapped_range().unwrap();
    mapped
        .chunks_exact(row as usize)
        .flat_map(|r| &r[..(size.width * 4) as usize])
        .copied()
        .collect()
}

/// The studio's viewport on OpenGL (the `WGPU_BACKEND=gl` path, where textures cannot be viewed
/// in another format) shows what the offscreen renderer draws: the human snapshot again.
#[test]
fn human_snapshot_through_the_studio_view_on_gl() {
    snapshot_via(
        Via::StudioViewOnGl,
        "human",
        "human",
        HUMAN_POSE,
        30.0,
        false,
    );
}

/// The human snapshot's pose: arms raised halfway, knees bent, torso twisted.
const HUMAN_POSE: &[(&str, f32)] = &[
    ("raise_arms", 0.6),
    ("bend_knees", 0.5),
    ("twist_torso", 0.4),
];

/// The human, arms raised halfway and knees bent, seen three-quarter front.
#[test]
fn human_snapshot() {
    snapshot("human", "human", HUMAN_POSE, 30.0, false);
}

/// The human in a star, from the front, with its joints drawn as balls for posing.
#[test]
fn human_joints_snapshot() {
    snapshot("human_joints", "human", &[("star", 1.0)], 0.0, true);
}

/// The lily with open petals and raised leaves, three-quarter front.
#[test]
fn lily_snapshot() {
    snapshot(
        "lily",
        "lily",
        &[("petals_open", 1.0), ("leaves_up", 0.7), ("sway_left", 0.5)],
        25.0,
        false,
    );
}

/// The dog in a play bow, from its left side and a little in front.
#[test]
fn quadruped_snapshot() {
    snapshot(
        "quadruped",
        "quadruped",
        &[("play_bow", 1.0), ("wag_left", 1.0)],
        60.0,
        false,
    );
}

/// The rose in full bloom, three-quarter front.
#[test]
fn rose_snapshot() {
    snapshot("rose", "rose", &[("full_bloom", 1.0)], 30.0, false);
}

/// An imported rig (Mixamo names, built in Blender) drawn with its own box mesh, skinned: the
/// human's "star" preset retargeted onto it.
#[test]
fn imported_rig_snapshot() {
    snapshot(
        "mixamo_rig",
        "mixamo_humanoid.glb",
        &[("star", 1.0)],
        20.0,
        false,
    );
}

/// The contact shadow (drawn into its map, then sampled by the floor) darkens the floor beside
/// the feet: a patch 9 cm out from each contact joint is well under the brightness of the same
/// floor 1 m further out.
#[test]
fn the_contact_shadow_darkens_the_floor_beside_the_feet() {
    let (model, body) = load("human");
    let skeleton = &model.skeleton;
    let pose = model.pool.mix(skeleton, &[]).unwrap();
    let posed = PosedJoints::new(skeleton, &pose);
    let floor_y_m = standing_floor_y_m(skeleton, &posed);
    let camera = Camera::framing(skeleton, SIZE, 0.0);
    let mut target = Offscreen::with_mesh(skeleton, body, SIZE, 1, false)
        .unwrap_or_else(|e| panic!("needs a GPU adapter (CI installs lavapipe): {e}"));
    let ground_y_m = floor_y_m - target.renderer().mesh().sole_m(skeleton);
    let rgba = target
        .render(&posed.scene(floor_y_m), &camera)
        .unwrap()
        .to_vec();
    // Mean brightness of the 7×7 pixels around where `point` is seen.
    let brightness = |point: glam::Vec3| {
        let px = camera.project(point).expect("in front of the camera");
        let (cx, cy) = (px.x.round() as i64, px.y.round() as i64);
        let mut sum = 0.0;
        for y in cy - 3..=cy + 3 {
            for x in cx - 3..=cx + 3 {
                assert!(x >= 0 && y >= 0 && x < i64::from(SIZE.x) && y < i64::from(SIZE.y));
                let i = ((y as u32 * SIZE.x + x as u32) * 4) as usize;
                sum += rgba[i..i + 3].iter().map(|&c| f64::from(c)).sum::<f64>() / 3.0;
            }
        }
        sum / 49.0
    };
    let root_x = posed.positions[skeleton.root().index()].x;
    let mut checked = 0;
    for c in skeleton.contacts() {
        let p = posed.positions[c.index()];
        let out = (p.x - root_x).signum();
        let beside = brightness(glam::Vec3::new(p.x + 0.09 * out, ground_y_m, p.z));
        let away = brightness(glam::Vec3::new(p.x + 1.09 * out, ground_y_m, p.z));
        let name = &skeleton.joint(c).name;
        assert!(
            beside < 0.8 * away,
            "{name}: the floor beside it is {beside:.1}, 1 m further out {away:.1}: no shadow"
        );
        checked += 1;
    }
    assert!(checked >= 2, "the human stands on at least two contacts");
}

/// Frames rendered through the pipelined read-back (the video export's) come back one call late,
/// in order, each the same bytes as the frame rendered and waited for on its own: four poses of
/// a dance, each different from the one before.
#[test]
fn pipelined_frames_match_frames_rendered_one_at_a_time() {
    let (model, body) = load("human");
    let skeleton = &model.skeleton;
    let postures = ["jump_ready", "raise_arms", "bend_waist", "lean_left"];
    let poses: Vec<PosedJoints> = postures
        .iter()
        .map(|name| {
            let layer = Layer {
                posture: (*name).to_owned(),
                extent: 1.0,
            };
            let pose = model.pool.mix(skeleton, &[layer]).unwrap();
            PosedJoints::new(skeleton, &pose)
        })
        .collect();
    let camera = Camera::framing(skeleton, SIZE, 20f32.to_radians());
    let mut target = Offscreen::with_mesh(skeleton, body, SIZE, 1, false)
        .unwrap_or_else(|e| panic!("needs a GPU adapter (CI installs lavapipe): {e}"));
    let one_at_a_time: Vec<Vec<u8>> = poses
        .iter()
        .map(|p| target.render(&p.scene(0.0), &camera).unwrap().to_vec())
        .collect();
    for pair in one_at_a_time.windows(2) {
        assert_ne!(pair[0], pair[1], "the test's poses look different");
    }
    let mut pipelined = Vec::new();
    for p in &poses {
        if let Some(rgba) = target.render_pipelined(&p.scene(0.0), &camera).unwrap() {
            pipelined.push(rgba.to_vec());
        }
    }
    assert_eq!(pipelined.len(), poses.len() - FRAMES_IN_FLIGHT);
    while let Some(rgba) = target.finish_pipelined().unwrap() {
        pipelined.push(rgba.to_vec());
    }
    assert_eq!(pipelined.len(), poses.len());
    for (k, (a, b)) in pipelined.iter().zip(&one_at_a_time).enumerate() {
        assert!(a == b, "frame {k} ({}) differs", postures[k]);
    }
}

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
        let song = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("songs/groove_44.mid");
        let score = pirouette::midi::load_score(&song).unwrap();
        let model = builtin::load("human").unwrap();
        let timeline = pirouette::choreo::plan::plan(&score, &model, Some(&song), None)
            .unwrap()
            .timeline;
        let target = Offscreen::new(&model.skeleton, size, samples, false)
            .unwrap_or_else(|e| panic!("needs a GPU adapter (CI installs lavapipe): {e}"));
        let film = pirouette::export::video::FilmSettings {
            fps,
            camera: pirouette::render::CameraPreset::Front,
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
    /// by frame from the start as the film is.
    fn drawn(&mut self, wanted: &[u64]) -> Vec<Vec<u8>> {
        let mut alone = self.performer();
        let floor_y_m = alone.settings().ground.map_or(0.0, |g| g.floor_y_m);
        alone.seek(0.0);
        let last = wanted.iter().copied().max().unwrap_or(0);
        let mut frames = Vec::new();
        for k in 0..=last {
            let time_s = k as f64 / self.film.fps;
            alone.step_to(time_s);
            if !wanted.contains(&k) {
                continue;
            }
            let camera = Camera::preset(
                self.film.camera,
                &self.model.skeleton,
                self.size,
                time_s as f32,
            );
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

/// The window's clear colour in [`studio_frame`]: magenta, which nothing in the scene is.
const WINDOW_CLEAR: wgpu::Color = wgpu::Color {
    r: 1.0,
    g: 0.0,
    b: 1.0,
    a: 1.0,
};

/// One frame of an egui window of `SIZE` showing `viewport` over all of it, drawn the way eframe
/// draws the studio's window: egui's pass (cleared to [`WINDOW_CLEAR`], with a depth buffer of
/// [`window_depth_format`] that egui does not clear: it starts at 0, the nearest, which hides
/// everything drawn unless the view resets its rectangle) into a `Bgra8Unorm` texture, X11's
/// usual window format. Returns the window's bytes (BGRA) and whether the view came as a paint
/// callback.
fn studio_frame(
    rs: &eframe::egui_wgpu::RenderState,
    viewport: &mut pirouette::studio::viewport::Viewport,
    scene: &pirouette::studio::viewport::ViewScene<'_>,
) -> (Vec<u8>, bool) {
    let ctx = egui::Context::default();
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(SIZE.x as f32, SIZE.y as f32),
        )),
        ..Default::default()
    };
    let output = ctx.run_ui(input, |ui| {
        egui::CentralPanel::no_frame().show(ui, |ui| {
            viewport.show(ui, Some(rs), scene);
        });
    });
    let callback = output
        .shapes
        .iter()
        .any(|s| matches!(s.shape, egui::Shape::Callback(_)));
    let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);
    let screen = eframe::egui_wgpu::ScreenDescriptor {
        size_in_pixels: [SIZE.x, SIZE.y],
        pixels_per_point: output.pixels_per_point,
    };
    let texture = |label, format| {
        rs.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: SIZE.x,
                height: SIZE.y,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    };
    let window = texture("window", rs.target_format);
    let depth = texture("window depth", window_depth_format());
    let (window_view, depth_view) = (
        window.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    let mut renderer = rs.renderer.write();
    let mut textures = output.textures_delta;
    for (id, deltas) in &textures.set {
        for delta in deltas {
            renderer.update_texture(&rs.device, &rs.queue, *id, delta);
        }
    }
    let mut encoder = rs.device.create_command_encoder(&Default::default());
    let user = renderer.update_buffers(&rs.device, &rs.queue, &mut encoder, &jobs, &screen);
    {
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &window_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(WINDOW_CLEAR),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            })
            .forget_lifetime();
        renderer.render(&mut pass, &jobs, &screen);
    }
    rs.queue.submit(user.into_iter().chain([encoder.finish()]));
    for id in &textures.free {
        renderer.free_texture(id);
    }
    textures.clear();
    drop(renderer);
    (read_texture(&rs.device, &rs.queue, &window), callback)
}

/// The studio's 3-D view drawn straight into the window's egui pass (a paint callback, as the
/// studio draws it at one sample a pixel and full resolution) is the picture the view draws into
/// a texture of its own and egui shows as an image: every channel of every pixel within one
/// level, the background filled in where the window was cleared, the body there.
#[test]
fn the_view_drawn_in_the_window_is_the_view_drawn_as_an_image() {
    use pirouette::studio::viewport::{ViewScene, Viewport};
    let mut setup = eframe::egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.device_descriptor = std::sync::Arc::new(|adapter| wgpu::DeviceDescriptor {
        required_limits: required_limits(adapter),
        ..Default::default()
    });
    // egui's renderer as the studio's window has it: a depth buffer, no dithering, and (made
    // again for it) X11's window format.
    let options = eframe::egui_wgpu::RendererOptions {
        depth_stencil_format: Some(window_depth_format()),
        dithering: false,
        ..Default::default()
    };
    let mut rs = egui_kittest::wgpu::create_render_state(
        eframe::egui_wgpu::WgpuSetup::CreateNew(setup),
        options,
    );
    rs.target_format = wgpu::TextureFormat::Bgra8Unorm;
    rs.renderer = std::sync::Arc::new(egui::mutex::RwLock::new(eframe::egui_wgpu::Renderer::new(
        &rs.device,
        rs.target_format,
        options,
    )));

    let (model, _) = load("human");
    let skeleton = &model.skeleton;
    let posed = posed(&model, HUMAN_POSE);
    let fixed = [skeleton.root()];
    let scene = ViewScene {
        skeleton,
        positions: &posed.positions,
        rotations: &posed.rotations,
        floor_y_m: standing_floor_y_m(skeleton, &posed),
        fixed: &fixed,
        dragging: None,
        interactive: false,
        fix_key: false,
    };
    let draw = |window_depth| {
        let mut viewport = Viewport::default();
        viewport.window_depth = window_depth;
        viewport.look_from(skeleton, 0.5);
        studio_frame(&rs, &mut viewport, &scene)
    };
    let (image, as_image) = draw(None);
    let (window, as_callback) = draw(Some(window_depth_format()));
    assert!(
        !as_image && as_callback,
        "the two ways were not the ones asked for"
    );

    let worst = image
        .iter()
        .zip(&window)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap();
    let differing = image
        .chunks_exact(4)
        .zip(window.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        worst <= 1,
        "drawn in the window, {differing} pixels differ from the image, by up to {worst} levels"
    );
    // The top-left corner is above the floor's horizon: the background, not the window's clear.
    let [r, g, b] = pirouette::render::renderer::BACKGROUND
        .map(|c| (pirouette::render::renderer::encode_srgb(c) * 255.0).round() as i16);
    let corner = &window[..4];
    let (cb, cg, cr) = (corner[0] as i16, corner[1] as i16, corner[2] as i16);
    assert!(
        (cr - r).abs() <= 1 && (cg - g).abs() <= 1 && (cb - b).abs() <= 1,
        "the view's corner is {corner:?} (BGRA), not the background {:?}",
        [b, g, r]
    );
    let magenta = window
        .chunks_exact(4)
        .filter(|p| p[0] > 200 && p[1] < 50 && p[2] > 200)
        .count();
    assert_eq!(magenta, 0, "the window's clear shows through the view");
    // The body: warm pixels, red well above blue, a good share of the picture.
    let body = window
        .chunks_exact(4)
        .filter(|p| i16::from(p[2]) > i16::from(p[0]) + 40)
        .count();
    assert!(
        body > (SIZE.x * SIZE.y / 50) as usize,
        "only {body} pixels of skin in the view"
    );
}
