//! The studio driven headless with `egui_kittest`, as a user would: open a song and play it, drag
//! a joint and see the body follow, put a posture on a beat and find it in the saved dance, move
//! a slider and see the engine's dancer change. Sound off (the engine runs on the monotonic
//! clock), MIDI off, a temporary folder for the song copy and the user's files; no GPU needed
//! (the viewport draws its stick figure when there is no wgpu device).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::{Event, Modifiers, PointerButton, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use pirouette::choreo::perform::{Performer, PerformerSettings};
use pirouette::choreo::timeline::Timeline;
use pirouette::physics::wind::Wind;
use pirouette::studio::{AudioMode, StudioApp, StudioOptions};
use pirouette::studio::{Mode, Settings};

fn songs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("songs")
}

/// A studio on a copy of the groove (so saves land in a temporary folder).
fn studio(dir: &Path) -> Harness<'static, StudioApp> {
    for f in ["groove_44.mid", "groove_44.map.toml"] {
        std::fs::copy(songs_dir().join(f), dir.join(f)).unwrap();
    }
    let mut harness = harness(StudioOptions {
        song: Some(dir.join("groove_44.mid")),
        ..options(dir)
    });
    harness.run_steps(3);
    harness
}

/// Options for a silent studio without MIDI, with the human and its user folder in `dir`.
fn options(dir: &Path) -> StudioOptions {
    StudioOptions {
        model: Some("human".into()),
        audio: AudioMode::Off,
        user_dir: Some(dir.join("user/postures")),
        midi: false,
        ..StudioOptions::default()
    }
}

/// The studio on `options`, headless at 1280×800; kittest checks, whenever it settles, that
/// every widget has an accessible name.
fn harness(options: StudioOptions) -> Harness<'static, StudioApp> {
    let app = StudioApp::new(options, Settings::default(), None).unwrap();
    Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut StudioApp| app.ui(ui), app)
}

/// Steps the UI for `seconds` of real time.
fn run_for(harness: &mut Harness<'static, StudioApp>, seconds: f64) {
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    while Instant::now() < until {
        harness.step();
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn press(harness: &Harness<'static, StudioApp>, at: Pos2, pressed: bool) {
    harness.event(Event::PointerButton {
        pos: at,
        button: PointerButton::Primary,
        pressed,
        modifiers: Modifiers::NONE,
    });
}

/// The engine's pose against the same dance performed offline to the same time: the largest
/// joint angle between them, radians.
fn engine_vs_offline(app: &mut StudioApp) -> (f64, f32) {
    let frame = app.session.engine().latest().clone();
    let mut offline = Performer::new(
        app.session.model(),
        app.session.timeline(),
        app.session.performer_settings(),
    )
    .unwrap();
    offline.step_to(frame.time_s);
    (frame.time_s, frame.pose.max_angle_to(&offline.pose()))
}

/// Play plays the song (the clock runs, the engine steps, the dancer leaves the rest pose),
/// Space pauses, and a bundled song opens from the File menu at its start.
#[test]
fn opens_a_song_and_plays_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    assert_eq!(harness.state().session.song().unwrap().name(), "groove_44");
    let start = harness.state().session.position_s();

    harness.get_by_label("▶ Play").click();
    assert!(step_until(&mut harness, 10.0, |app| app
        .session
        .is_playing()));
    // Half a second of song and 300 engine steps, however slowly the machine gets there.
    assert!(
        step_until(&mut harness, 10.0, |app| app.session.position_s() - start
            > 0.5
            && app.session.stats().steps > 300),
        "the song moved only {} s ({:?})",
        harness.state().session.position_s() - start,
        harness.state().session.stats()
    );
    let app = harness.state_mut();
    assert!(app.session.is_playing());
    // The dancer is dancing: not at rest.
    let frame = app.session.engine().latest().clone();
    let rest = pirouette::pose::Pose::rest(frame.pose.rotations.len());
    assert!(frame.pose.max_angle_to(&rest) > 0.05);

    // Space pauses.
    harness.key_press(egui::Key::Space);
    harness.run_steps(2);
    assert!(!harness.state().session.is_playing());

    // Open another bundled song from the File menu.
    harness.get_by_label("File").click();
    harness.run_steps(2);
    harness.get_by_label("Bundled songs").hover();
    harness.run_steps(2);
    harness.get_by_label("waltz_34.mid").click();
    harness.run_steps(3);
    let app = harness.state();
    assert_eq!(app.session.song().unwrap().name(), "waltz_34");
    assert!(!app.session.timeline().keyframes.is_empty());
    assert_eq!(app.session.position_s(), 0.0);
}

/// Dragging the left wrist in the view switches to posing, brings the hand under the cursor
/// with the elbow following and the fixed hips still, and Ctrl+Z undoes it.
#[test]
fn dragging_a_joint_poses_the_body() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    let skeleton = harness.state().session.model().skeleton.clone();
    harness.run_steps(2);
    let app = harness.state();
    let rest_positions = skeleton.rest_positions().to_vec();
    let wrist = skeleton.find("left_wrist").unwrap();
    let start = app
        .viewport
        .screen_pos(rest_positions[wrist.index()])
        .unwrap();
    assert!(app.viewport.rect.contains(start));
    // What the cursor grabs there: a joint of the left hand.
    let hand = pirouette::studio::viewport::pick_near(
        &app.viewport.camera,
        glam::Vec2::new(
            start.x - app.viewport.rect.min.x,
            start.y - app.viewport.rect.min.y,
        ),
        &app.dance_positions(),
        &pirouette::studio::viewport::pick_radii_m(&skeleton),
    )
    .expect("a joint under the cursor");
    let name = &skeleton.joint(hand).name;
    assert!(name.starts_with("left_"), "grabbed {name}");
    let before = app.dance_positions();
    let start = app.viewport.screen_pos(before[hand.index()]).unwrap();

    harness.event(Event::PointerMoved(start));
    harness.step();
    press(&harness, start, true);
    harness.step();
    // Up and out (away from the body) by 57 points, a little at a time, then hold still while the body catches up.
    let goal = start + Vec2::new(35.0, -45.0);
    for i in 1..=30 {
        let p = start + (goal - start) * (i as f32 / 30.0);
        harness.event(Event::PointerMoved(p));
        harness.step();
    }
    for _ in 0..60 {
        harness.step();
    }
    let app = harness.state();
    assert_eq!(app.mode(), Mode::Pose);
    assert_eq!(app.editor.dragging(), Some(hand));
    let posed = app.editor.world(&skeleton).positions;
    let moved = posed[hand.index()].distance(before[hand.index()]);
    assert!(moved > 0.1, "the hand moved only {moved} m");
    let on_screen = app.viewport.screen_pos(posed[hand.index()]).unwrap();
    assert!(
        on_screen.distance(goal) < 12.0,
        "the hand is {} points from the cursor",
        on_screen.distance(goal)
    );
    // The fixed hips stayed; the elbow came along.
    assert!(posed[0].distance(before[0]) < 1e-3);
    let elbow = skeleton.find("left_elbow").unwrap();
    assert!(posed[elbow.index()].distance(before[elbow.index()]) > 0.02);
    press(&harness, goal, false);
    harness.run_steps(2);
    assert_eq!(harness.state().editor.dragging(), None);

    // Undo (Ctrl+Z) puts the hand back.
    harness.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    harness.run_steps(2);
    let undone = harness.state().editor.world(&skeleton).positions;
    assert!(undone[hand.index()].distance(before[hand.index()]) < 0.02);
}

/// A posture picked and clicked onto a beat of the keyframe lane becomes an override keyframe
/// there, Ctrl+S saves it, and the saved dance is the one the studio holds.
#[test]
fn a_posture_put_on_a_beat_is_in_the_saved_dance() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    harness.get_by_label("nod_head").click();
    harness.run_steps(2);
    assert_eq!(harness.state().postures.selected(), Some("nod_head"));
    let app = harness.state();
    let beat = app.session.song().unwrap().score.beats_s()[9];
    let at = Pos2::new(
        app.timeline.x_of(beat) + 3.0,
        app.timeline.keys_rect.center().y,
    );
    assert!(app.timeline.keys_rect.contains(at));
    harness.event(Event::PointerMoved(at));
    harness.step();
    press(&harness, at, true);
    harness.step();
    press(&harness, at, false);
    harness.run_steps(2);
    let app = harness.state();
    let k = app
        .session
        .timeline()
        .keyframes
        .iter()
        .find(|k| (k.time_s - beat).abs() < 1e-9)
        .expect("a keyframe on the beat");
    assert_eq!(k.layers[0].posture, "nod_head");
    assert_eq!(k.source, "override");
    assert!(app.session.dance_unsaved());

    harness.key_press_modifiers(Modifiers::COMMAND, egui::Key::S);
    harness.run_steps(2);
    let saved = Timeline::load(&dir.path().join("groove_44.dance.toml")).unwrap();
    let k = saved
        .keyframes
        .iter()
        .find(|k| (k.time_s - beat).abs() < 1e-6)
        .expect("the keyframe is in the saved file");
    assert_eq!(k.layers[0].posture, "nod_head");
    assert!(!harness.state().session.dance_unsaved());
    // The saved dance is what the studio opens next time.
    assert_eq!(
        saved.keyframes,
        harness.state().session.timeline().keyframes
    );
}

/// Without edits the engine dances exactly the offline performance; the wind slider moves the
/// dancer off it.
#[test]
fn a_wind_slider_reaches_the_engine() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    harness.get_by_label("▶ Play").click();
    assert!(step_until(&mut harness, 10.0, |app| app
        .session
        .engine()
        .latest()
        .time_s
        > 0.1));
    let (t, before) = engine_vs_offline(harness.state_mut());
    assert!(t > 0.1);
    assert!(
        before < 1e-5,
        "without edits the engine dances the offline performance ({before} rad apart)"
    );

    harness.get_by_label("Physics").click();
    harness.run_steps(2);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "strength")
        .set_value_accesskit(18.0);
    harness.run_steps(2);
    assert_eq!(harness.state().session.wind().strength_m_s, 18.0);
    // The push builds up as the elastic joints give: the largest swing off the calm dance over
    // the next second (sampled every 0.1 s).
    // (The session's settings now carry the wind: the calm reference is made without it.)
    let mut after = 0.0f32;
    for _ in 0..10 {
        run_for(&mut harness, 0.1);
        let app = harness.state_mut();
        let frame = app.session.engine().latest().clone();
        let calm = PerformerSettings {
            wind: Wind::default(),
            ..app.session.performer_settings()
        };
        let mut offline =
            Performer::new(app.session.model(), app.session.timeline(), calm).unwrap();
        offline.step_to(frame.time_s);
        after = after.max(frame.pose.max_angle_to(&offline.pose()));
    }
    assert!(
        after > 0.1,
        "with 18 m/s of wind the dancer should move off the calm performance ({after} rad)"
    );
}

/// Presses (or releases) `key` on the computer keyboard.
fn key(harness: &Harness<'static, StudioApp>, key: egui::Key, pressed: bool) {
    harness.event(Event::Key {
        key,
        physical_key: None,
        pressed,
        repeat: false,
        modifiers: Modifiers::NONE,
    });
}

/// Steps the UI until `done` holds, for at most `timeout_s` of real time (generous: a stalled
/// machine only makes it wait longer); returns whether it held.
fn step_until(
    harness: &mut Harness<'static, StudioApp>,
    timeout_s: f64,
    mut done: impl FnMut(&mut StudioApp) -> bool,
) -> bool {
    let until = Instant::now() + Duration::from_secs_f64(timeout_s);
    loop {
        harness.step();
        if done(harness.state_mut()) {
            return true;
        }
        if Instant::now() >= until {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Plays `note` on the computer keyboard (`key` down, then up, once the engine has it) and
/// returns the posture the engine says the press triggered, as the MIDI panel's activity shows it.
fn play(harness: &mut Harness<'static, StudioApp>, k: egui::Key, note: u8) -> Option<String> {
    let on = [0x90, note, 100];
    let seen = |app: &StudioApp| app.midi.activity.iter().filter(|a| a.bytes == on).count();
    let before = seen(harness.state());
    key(harness, k, true);
    assert!(
        step_until(harness, 10.0, |app| seen(app) > before),
        "the engine never received note {note}"
    );
    key(harness, k, false);
    assert!(
        step_until(harness, 10.0, |app| app
            .midi
            .activity
            .iter()
            .rev()
            .take_while(|a| a.bytes != on)
            .any(|a| a.bytes[0] & 0xF0 == 0x80 && a.bytes[1] == note)),
        "the engine never received the release of note {note}"
    );
    harness
        .state()
        .midi
        .activity
        .iter()
        .rev()
        .find(|a| a.bytes == on)
        .and_then(|a| a.posture.clone())
}

/// Presses the computer keyboard's A (middle C) and returns the posture the engine says it
/// triggered, as the MIDI panel's activity shows it.
fn play_middle_c(harness: &mut Harness<'static, StudioApp>) -> Option<String> {
    play(harness, egui::Key::A, 60)
}

/// The computer keyboard's A plays middle C, which the default key map binds to the pool's
/// first posture.
#[test]
fn the_computer_keyboard_plays_postures_while_dancing() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    harness.get_by_label("▶ Play").click();
    run_for(&mut harness, 0.2);
    // A = middle C, bound to the pool's first posture by the default key map.
    let seen = play_middle_c(&mut harness);
    let first = harness.state().session.model().pool.postures()[0]
        .name
        .clone();
    assert_eq!(seen.as_deref(), Some(first.as_str()));
}

/// `pirouette live` without `--headless`: the studio with no song (the keys drive the dancer
/// alone), the MIDI panel in front, and the `--keymap` file's bindings playing.
#[test]
fn live_mode_plays_the_given_key_map_without_a_song() {
    let dir = tempfile::tempdir().unwrap();
    let model = pirouette::model::builtin::load("human").unwrap();
    let star = model
        .pool
        .postures()
        .iter()
        .position(|p| p.name == "star")
        .expect("the human has a star");
    let mut keymap = pirouette::midi::keymap::KeyMap::default_for(&model.pool);
    keymap.bind(
        60,
        Some(pirouette::midi::keymap::KeyBinding {
            posture: star,
            extent: None,
        }),
    );
    let mut harness = harness(StudioOptions {
        live: true,
        keymap: Some(keymap),
        ..options(dir.path())
    });
    harness.run_steps(2);
    assert!(
        harness.state().session.song().is_none(),
        "no song: the keys alone"
    );
    assert_eq!(
        harness.state().settings.right_tab,
        pirouette::studio::settings::RightTab::Midi
    );
    // Middle C (the computer keyboard's A) plays the star the key map gives it, not the pool's
    // first posture.
    assert_eq!(play_middle_c(&mut harness).as_deref(), Some("star"));
}

/// At half tempo the song plays at half speed and the engine dances the timeline stretched to
/// match.
#[test]
fn half_tempo_plays_the_song_at_half_speed() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    let app = harness.state_mut();
    app.session.set_tempo_scale(0.5).unwrap();
    app.session.set_playing(true);
    // Timed from the moment the song is under way (its start can wait on a busy machine).
    assert!(step_until(&mut harness, 10.0, |app| app
        .session
        .position_s()
        > 0.0));
    let (started, song_from_s) = (Instant::now(), harness.state().session.position_s());
    run_for(&mut harness, 1.0);
    let app = harness.state_mut();
    let song_s = app.session.position_s() - song_from_s;
    let wall_s = started.elapsed().as_secs_f64();
    assert!(
        (song_s / wall_s - 0.5).abs() < 0.12,
        "{song_s} s of song in {wall_s} s"
    );
    // The engine dances the scaled timeline: a keyframe landing at song time t lands at 2t.
    let frame = app.session.engine().latest().clone();
    let scaled = pirouette::studio::session::scaled_timeline(app.session.timeline(), 0.5);
    let mut offline = Performer::new(
        app.session.model(),
        &scaled,
        app.session.performer_settings(),
    )
    .unwrap();
    offline.step_to(frame.time_s);
    assert!(frame.pose.max_angle_to(&offline.pose()) < 1e-5);
}

/// A posture saved from a pose lands in the user's pool file and the pool; renaming it renames
/// it in the file and the dance; presets cannot be renamed; deleting it drops its keyframes.
#[test]
fn postures_are_saved_renamed_and_deleted_in_the_users_pool() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    let app = harness.state_mut();
    let mut pose = pirouette::pose::Pose::rest(app.session.model().skeleton.len());
    let elbow = app.session.model().skeleton.find("left_elbow").unwrap();
    pose.rotations[elbow.index()] = glam::Vec3::new(0.0, 0.0, 1.2);
    let file = app.session.save_posture("my_bend", &pose).unwrap();
    assert!(app.session.model().pool.get("my_bend").is_some());
    let beat = app.session.song().unwrap().score.beats_s()[4];
    app.session
        .assign(
            beat,
            vec![pirouette::pose::Layer {
                posture: "my_bend".into(),
                extent: 1.0,
            }],
            None,
        )
        .unwrap();
    let on_disk = pirouette::model::user_pool::load(&file, &app.session.model().skeleton).unwrap();
    assert!(on_disk.get("my_bend").is_some());

    app.session.rename_posture("my_bend", "elbow_up").unwrap();
    let on_disk = pirouette::model::user_pool::load(&file, &app.session.model().skeleton).unwrap();
    assert!(on_disk.get("my_bend").is_none() && on_disk.get("elbow_up").is_some());
    assert!(
        app.session
            .timeline()
            .keyframes
            .iter()
            .any(|k| k.layers[0].posture == "elbow_up")
    );
    // Presets are not the user's to rename.
    assert!(app.session.rename_posture("raise_arms", "x").is_err());

    app.session.delete_posture("elbow_up").unwrap();
    assert!(app.session.model().pool.get("elbow_up").is_none());
    let on_disk = pirouette::model::user_pool::load(&file, &app.session.model().skeleton).unwrap();
    assert!(on_disk.get("elbow_up").is_none());
    assert!(
        app.session
            .timeline()
            .keyframes
            .iter()
            .all(|k| k.layers.iter().all(|l| l.posture != "elbow_up"))
    );
}

/// Regenerating keeps a manual keyframe; with it unsaved, opening another song asks first, and
/// "Discard edits" opens it and removes the recovery copy.
#[test]
fn regenerating_keeps_your_keyframes_and_unsaved_edits_are_guarded() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    let app = harness.state_mut();
    let beat = app.session.song().unwrap().score.beats_s()[6];
    let layers = vec![pirouette::pose::Layer {
        posture: "nod_head".into(),
        extent: 1.5,
    }];
    app.session.assign(beat, layers.clone(), None).unwrap();
    let end = app.session.song_end_s();
    app.session.regenerate(0.0..end).unwrap();
    let k = app
        .session
        .timeline()
        .keyframes
        .iter()
        .find(|k| (k.time_s - beat).abs() < 1e-9)
        .expect("the manual keyframe survives");
    assert_eq!(k.layers, layers);

    // Unsaved: opening another song asks first, and the recovery copy holds the edit.
    let recovery = app.autosave_now().unwrap();
    let copy = Timeline::load(&recovery).unwrap();
    assert!(
        copy.keyframes
            .iter()
            .any(|k| (k.time_s - beat).abs() < 1e-6)
    );
    let waltz = songs_dir().join("waltz_34.mid");
    app.request(pirouette::studio::Pending::OpenSong(waltz));
    assert!(app.confirm.is_some());
    assert_eq!(app.session.song().unwrap().name(), "groove_44");
    harness.run_steps(2);
    harness.get_by_label("Discard edits").click();
    harness.run_steps(3);
    let app = harness.state();
    assert_eq!(app.session.song().unwrap().name(), "waltz_34");
    assert!(!recovery.exists(), "discarding removes the recovery copy");
}

/// The text of every `.rs` file under `dir`, its folders included.
fn studio_sources(dir: &Path) -> Vec<String> {
    let mut sources = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources.extend(studio_sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            sources.push(std::fs::read_to_string(&path).unwrap());
        }
    }
    sources
}

/// Every character beyond ASCII in the studio's strings has a glyph in its fonts (egui shows a
/// missing one as a box, and panics on it in debug builds).
#[test]
fn every_character_the_studio_writes_has_a_glyph() {
    let sources = studio_sources(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src/studio"));
    assert!(sources.len() > 10, "{} studio files", sources.len());
    let mut chars: Vec<char> = Vec::new();
    for source in &sources {
        for line in source.lines() {
            let code = line.trim_start();
            if code.starts_with("//") {
                continue;
            }
            // Inside string literals only.
            for (i, part) in code.split('"').enumerate() {
                if i % 2 == 1 {
                    chars.extend(part.chars().filter(|c| !c.is_ascii()));
                }
            }
        }
    }
    chars.sort_unstable();
    chars.dedup();
    assert!(chars.len() > 10, "the studio's strings: {chars:?}");
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    harness.run_steps(1);
    let missing: Vec<char> = harness.ctx.fonts_mut(|f| {
        chars
            .iter()
            .copied()
            .filter(|&c| !f.has_glyph(&egui::FontId::proportional(14.0), c))
            .collect()
    });
    assert!(missing.is_empty(), "no glyph for {missing:?}");
}

/// The pool index of posture `name` on the session's model.
fn posture_index(app: &StudioApp, name: &str) -> usize {
    app.session
        .model()
        .pool
        .postures()
        .iter()
        .position(|p| p.name == name)
        .unwrap_or_else(|| panic!("no posture {name}"))
}

/// Learn, as a user binds a key: pick a posture, back to dancing, press Learn in the MIDI panel
/// and play a key; the key then plays that posture, and the key map file holds the binding.
#[test]
fn learn_binds_the_key_played_to_the_picked_posture() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    let nod = posture_index(harness.state(), "nod_head");
    let before = harness
        .state()
        .session
        .keymap()
        .binding(64)
        .map(|b| b.posture);
    assert_ne!(before, Some(nod), "E4 nods already");

    harness.get_by_label("▶ Play").click();
    harness.run_steps(2);
    // Picking a posture poses it: back to dancing, where the keys play.
    harness.get_by_label("nod_head").click();
    harness.run_steps(2);
    harness.get_by_label("💃 Dance").click();
    harness.run_steps(2);
    assert_eq!(harness.state().mode(), Mode::Dance);
    harness.get_by_label("MIDI").click();
    harness.run_steps(2);
    harness
        .get_by_label("🎹 Learn: bind a key to `nod_head`")
        .click();
    harness.run_steps(2);
    assert!(harness.state().midi.is_learning());

    // The computer keyboard's D is E4 (64).
    key(&harness, egui::Key::D, true);
    assert!(
        step_until(&mut harness, 10.0, |app| app
            .session
            .keymap()
            .binding(64)
            .map(|b| b.posture)
            == Some(nod)),
        "E4 was never bound to nod_head"
    );
    key(&harness, egui::Key::D, false);
    harness.run_steps(2);
    assert!(!harness.state().midi.is_learning(), "Learn binds one key");
    assert!(
        harness.get_all_by_label("E4").next().is_some(),
        "the key map lists E4"
    );

    // The engine plays it: E4 now nods.
    assert_eq!(
        play(&mut harness, egui::Key::D, 64).as_deref(),
        Some("nod_head")
    );
    // And it is saved, for the next run.
    let app = harness.state();
    let path = app.session.keymap_path();
    assert!(path.starts_with(dir.path()), "{}", path.display());
    let saved = pirouette::midi::keymap::KeyMap::load(&path, &app.session.model().pool).unwrap();
    assert_eq!(saved.binding(64).map(|b| b.posture), Some(nod));
}

/// Recording a take, as a user records one: Record in the MIDI panel, play two keys, Stop and
/// save; the take's `.mid` holds the notes played and its `.dance.toml` the postures they
/// triggered, where the panel said it would put them.
#[test]
fn a_take_recorded_in_the_midi_panel_holds_the_notes_and_postures_played() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = studio(dir.path());
    harness.get_by_label("▶ Play").click();
    harness.run_steps(2);
    harness.get_by_label("MIDI").click();
    harness.run_steps(2);
    let prefix = std::path::PathBuf::from(&harness.state().midi.take_prefix);
    assert!(prefix.starts_with(dir.path()), "{}", prefix.display());
    harness.get_by_label("⏺ Record").click();
    harness.run_steps(2);
    assert_eq!(harness.state().midi.recording_len(), Some(0));

    // A is middle C (60), D is E4 (64).
    let first = play(&mut harness, egui::Key::A, 60).expect("middle C plays a posture");
    let second = play(&mut harness, egui::Key::D, 64).expect("E4 plays a posture");
    assert!(
        step_until(&mut harness, 10.0, |app| app
            .midi
            .recording_len()
            .is_some_and(|n| n >= 4)),
        "the take has {:?} messages",
        harness.state().midi.recording_len()
    );
    harness.get_by_label("⏹ Stop and save").click();
    harness.run_steps(2);
    assert_eq!(harness.state().midi.recording_len(), None);

    // The MIDI file, read by midly: the two notes, in the order played.
    let mid = std::path::PathBuf::from(format!("{}.mid", prefix.display()));
    let bytes = std::fs::read(&mid).unwrap_or_else(|e| panic!("{}: {e}", mid.display()));
    let smf = midly::Smf::parse(&bytes).unwrap();
    let ons: Vec<u8> = smf
        .tracks
        .iter()
        .flatten()
        .filter_map(|e| match e.kind {
            midly::TrackEventKind::Midi {
                message: midly::MidiMessage::NoteOn { key, vel },
                ..
            } if vel > 0 => Some(key.as_int()),
            _ => None,
        })
        .collect();
    assert_eq!(ons, vec![60, 64], "the take's notes");
    // The dance: both postures, the first one first.
    let dance = Timeline::load(&prefix.with_extension("dance.toml")).unwrap();
    let played: Vec<&str> = dance
        .keyframes
        .iter()
        .flat_map(|k| k.layers.iter().map(|l| l.posture.as_str()))
        .collect();
    let at = |name: &str| played.iter().position(|p| *p == name);
    assert!(
        at(&first).is_some(),
        "{first} not in the take's dance {played:?}"
    );
    assert!(
        at(&second).is_some(),
        "{second} not in the take's dance {played:?}"
    );
    if first != second {
        assert!(at(&first) < at(&second), "{played:?}");
    }
}

/// Puts the picked posture `name` on beat `beat` by clicking the keyframe lane, as a user does;
/// returns the beat's time.
fn put_on_beat(harness: &mut Harness<'static, StudioApp>, name: &str, beat: usize) -> f64 {
    harness.get_by_label(name).click();
    harness.run_steps(2);
    let app = harness.state();
    let t = app.session.song().unwrap().score.beats_s()[beat];
    let at = Pos2::new(
        app.timeline.x_of(t) + 3.0,
        app.timeline.keys_rect.center().y,
    );
    harness.event(Event::PointerMoved(at));
    harness.step();
    press(harness, at, true);
    harness.step();
    press(harness, at, false);
    harness.run_steps(2);
    t
}

/// A studio on a copy of the groove whose timers run on `clock`.
fn studio_on_clock(dir: &Path, clock: &pirouette::studio::Clock) -> Harness<'static, StudioApp> {
    for f in ["groove_44.mid", "groove_44.map.toml"] {
        std::fs::copy(songs_dir().join(f), dir.join(f)).unwrap();
    }
    let mut harness = harness(StudioOptions {
        song: Some(dir.join("groove_44.mid")),
        clock: clock.clone(),
        ..options(dir)
    });
    harness.run_steps(3);
    harness
}

/// The 30 s recovery timer: after an edit, nothing is written 29 s on; 31 s on the recovery copy
/// holds the edit.
#[test]
fn an_edit_is_copied_for_recovery_30_s_later() {
    let dir = tempfile::tempdir().unwrap();
    let clock = pirouette::studio::Clock::manual();
    let mut harness = studio_on_clock(dir.path(), &clock);
    let recovery = pirouette::studio::recovery::recovery_path(&harness.state().session).unwrap();
    assert!(recovery.starts_with(dir.path()), "{}", recovery.display());
    let beat = put_on_beat(&mut harness, "nod_head", 9);
    assert!(harness.state().has_unsaved_edits());

    clock.advance(Duration::from_secs(29));
    harness.run_steps(3);
    assert!(!recovery.exists(), "a recovery copy before 30 s");

    clock.advance(Duration::from_secs(2));
    harness.run_steps(3);
    let copy = Timeline::load(&recovery).expect("the recovery copy after 30 s");
    let k = copy
        .keyframes
        .iter()
        .find(|k| (k.time_s - beat).abs() < 1e-6)
        .expect("the edit is in the recovery copy");
    assert_eq!(k.layers[0].posture, "nod_head");
}

/// The recovery timer writes nothing for a dance nobody edited, however long it runs.
#[test]
fn no_edit_no_recovery_copy() {
    let dir = tempfile::tempdir().unwrap();
    let clock = pirouette::studio::Clock::manual();
    let mut harness = studio_on_clock(dir.path(), &clock);
    let recovery = pirouette::studio::recovery::recovery_path(&harness.state().session).unwrap();
    for _ in 0..4 {
        clock.advance(Duration::from_secs(31));
        harness.run_steps(3);
    }
    assert!(!harness.state().has_unsaved_edits());
    assert!(!recovery.exists(), "a recovery copy with no edit");
}
