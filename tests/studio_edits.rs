//! The studio driven headless with `egui_kittest` where a person leans on it (issue 20): opening
//! a song and quitting leaves the song, its rules and the disk as they were; a recovery copy is
//! offered back; a bundled song's edits are saved in the user's folder; a keyframe is deleted
//! from its menu and dragged at an ordinary speed; Play after clicking a posture dances. Sound
//! off, MIDI off, every file in a temporary folder; no GPU needed.

use std::path::{Path, PathBuf};
use std::time::Duration;

use egui::{Event, Modifiers, PointerButton, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use pirouette::choreo::timeline::Timeline;
use pirouette::studio::{Action, AudioMode, Clock, Mode, Pending, Settings, StudioApp};
use pirouette::studio::{StudioOptions, recovery};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Options for a silent studio without MIDI on `song`, everything the user owns in `dir/user`.
fn options(dir: &Path, song: PathBuf, clock: &Clock) -> StudioOptions {
    StudioOptions {
        song: Some(song),
        model: Some("human".into()),
        audio: AudioMode::Off,
        user_dir: Some(dir.join("user")),
        midi: false,
        clock: clock.clone(),
        ..StudioOptions::default()
    }
}

/// The studio `app`, headless at 1280×800; kittest checks, whenever it settles, that every
/// widget has an accessible name.
fn harness(app: StudioApp) -> Harness<'static, StudioApp> {
    let mut harness = Harness::builder()
        .with_size(Vec2::new(1280.0, 800.0))
        .build_ui_state(|ui, app: &mut StudioApp| app.ui(ui), app);
    harness.run_steps(3);
    harness
}

/// A studio on a copy of the groove in `dir`, its timers on `clock`.
fn groove(dir: &Path, clock: &Clock) -> Harness<'static, StudioApp> {
    for f in ["groove_44.mid", "groove_44.map.toml"] {
        std::fs::copy(repo().join("songs").join(f), dir.join(f)).unwrap();
    }
    let app = StudioApp::new(
        options(dir, dir.join("groove_44.mid"), clock),
        Settings::default(),
        None,
    )
    .unwrap();
    harness(app)
}

/// Every file under `dir`, with its length, sorted.
fn files(dir: &Path) -> Vec<(PathBuf, u64)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let meta = e.metadata().unwrap();
            if meta.is_dir() {
                stack.push(e.path());
            } else {
                out.push((e.path(), meta.len()));
            }
        }
    }
    out.sort();
    out
}

fn press(harness: &Harness<'static, StudioApp>, at: Pos2, button: PointerButton, pressed: bool) {
    harness.event(Event::PointerButton {
        pos: at,
        button,
        pressed,
        modifiers: Modifiers::NONE,
    });
}

/// Opening each shared song, looking at its rules, waiting past the recovery interval and
/// quitting: the title has no "•", no rule changed (the loud section's ≥ 1.3 × median bound
/// included), nothing asks about unsaved edits, and no file appeared or changed.
#[test]
fn opening_a_song_and_quitting_changes_nothing() {
    for name in ["Sandstorm.mid", "CrabRave.mid"] {
        let dir = tempfile::tempdir().unwrap();
        let song = dir.path().join(name);
        std::fs::copy(repo().join("tests/data/midi/peer-midly").join(name), &song).unwrap();
        let before = files(dir.path());
        let clock = Clock::manual();
        let app = StudioApp::new(
            options(dir.path(), song.clone(), &clock),
            Settings::default(),
            None,
        )
        .unwrap();
        let rules = app.session.rules().clone();
        assert!(
            rules.rules.iter().any(|r| matches!(
                r.event,
                pirouette::choreo::mapping::Event::Section { energy } if energy.min.is_some_and(|m| m > 1.0)
            )),
            "{name}: the automatic rules have a loud-section rule above 1.0"
        );
        let mut harness = harness(app);
        // The mapping rules panel is on show; scroll through it as a reader would.
        harness.run_steps(5);
        clock.advance(Duration::from_secs(31));
        harness.run_steps(3);
        let app = harness.state_mut();
        assert!(!app.has_unsaved_edits(), "{name}: opening it edited it");
        assert_eq!(
            app.session.rules(),
            &rules,
            "{name}: drawing changed a rule"
        );
        assert!(
            harness.query_by_label_contains("•").is_none(),
            "{name}: the title marks unsaved edits"
        );
        harness.state_mut().apply(Action::Request(Pending::Quit));
        harness.run_steps(2);
        assert!(harness.state().confirm.is_none(), "{name}: quitting asks");
        drop(harness);
        assert_eq!(
            files(dir.path()),
            before,
            "{name}: files appeared or changed"
        );
    }
}

/// An edit left unsaved by a killed studio is offered back when the song opens again:
/// "Restore the edits" brings the keyframe back as an unsaved edit; the copy is in the user's
/// folder, not beside the song. Opening once more and choosing "Discard them" removes it.
#[test]
fn a_recovery_copy_is_offered_back_on_open() {
    let dir = tempfile::tempdir().unwrap();
    let clock = Clock::manual();
    let mut studio = groove(dir.path(), &clock);
    let app = studio.state_mut();
    let beat = app.session.song().unwrap().score.beats_s()[7];
    let layers = vec![pirouette::pose::Layer {
        posture: "nod_head".into(),
        extent: 1.5,
    }];
    app.session.assign(beat, layers, None).unwrap();
    clock.advance(Duration::from_secs(31));
    studio.run_steps(3);
    let copy = recovery::recovery_path(&studio.state().session).unwrap();
    assert!(copy.is_file(), "no recovery copy after 31 s");
    assert!(
        copy.starts_with(dir.path().join("user")),
        "{}",
        copy.display()
    );
    // Killed: nothing saved, nothing removed.
    drop(studio);

    let has_beat = |t: &Timeline| t.keyframes.iter().any(|k| (k.time_s - beat).abs() < 1e-6);
    let reopen = || {
        let app = StudioApp::new(
            options(dir.path(), dir.path().join("groove_44.mid"), &clock),
            Settings::default(),
            None,
        )
        .unwrap();
        harness(app)
    };
    let mut studio = reopen();
    assert!(!has_beat(studio.state().session.timeline()));
    studio.get_by_label("Restore the edits").click();
    studio.run_steps(3);
    let app = studio.state();
    assert!(has_beat(app.session.timeline()), "the edit is back");
    assert!(app.has_unsaved_edits(), "restored edits are unsaved");
    drop(studio);

    let mut studio = reopen();
    studio.get_by_label("Discard them").click();
    studio.run_steps(3);
    assert!(!has_beat(studio.state().session.timeline()));
    assert!(!copy.exists(), "discarding removes the recovery copy");
    assert!(studio.state().offer_recovery.is_none());
}

/// The first run's bundled groove: Ctrl+S after an edit saves the dance and rules in the user's
/// folder (`user/songs/`), leaves `songs/` untouched, and the next run opens the user's dance.
#[test]
fn a_bundled_songs_edits_are_saved_in_the_users_folder() {
    let dir = tempfile::tempdir().unwrap();
    let bundled = repo().join("songs");
    let before = files(&bundled);
    let clock = Clock::manual();
    let open = || {
        let mut o = options(dir.path(), PathBuf::new(), &clock);
        o.song = None;
        harness(StudioApp::new(o, Settings::default(), None).unwrap())
    };
    let mut harness = open();
    let app = harness.state_mut();
    assert_eq!(app.session.song().unwrap().name(), "groove_44");
    let beat = app.session.song().unwrap().score.beats_s()[5];
    let layers = vec![pirouette::pose::Layer {
        posture: "nod_head".into(),
        extent: 1.2,
    }];
    app.session.assign(beat, layers, None).unwrap();
    harness.event(Event::Key {
        key: egui::Key::S,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers: Modifiers::COMMAND,
    });
    harness.run_steps(3);
    let app = harness.state();
    assert!(!app.has_unsaved_edits(), "{:?}", app.notice());
    let mine = dir.path().join("user/songs");
    assert!(mine.join("groove_44.dance.toml").is_file());
    assert!(mine.join("groove_44.map.toml").is_file());
    assert_eq!(files(&bundled), before, "saving wrote into songs/");
    drop(harness);

    let harness = open();
    let t = harness.state().session.timeline();
    assert!(t.keyframes.iter().any(|k| (k.time_s - beat).abs() < 1e-6));
    assert_eq!(harness.state().mode(), Mode::Dance);
}

/// A keyframe of the groove drawn well inside the lane, with no other within 12 points:
/// its index, time and where its diamond is.
fn lone_keyframe(app: &StudioApp, after_s: f64) -> (usize, f64, Pos2) {
    let keys = &app.session.timeline().keyframes;
    let lane = app.timeline.keys_rect;
    let x = |t: f64| app.timeline.x_of(t);
    (0..keys.len())
        .find(|&i| {
            let t = keys[i].time_s;
            t > after_s
                && x(t) > lane.min.x + 40.0
                && x(t) < lane.max.x - 200.0
                && keys
                    .iter()
                    .enumerate()
                    .all(|(j, k)| j == i || (x(k.time_s) - x(t)).abs() > 12.0)
        })
        .map(|i| {
            (
                i,
                keys[i].time_s,
                Pos2::new(x(keys[i].time_s), lane.center().y),
            )
        })
        .expect("a lone keyframe in view")
}

/// How many keyframes land within 1 ms of `t`.
fn landing_at(app: &StudioApp, t: f64) -> usize {
    let keys = &app.session.timeline().keyframes;
    keys.iter().filter(|k| (k.time_s - t).abs() < 1e-3).count()
}

/// Right-clicking a keyframe opens its menu; moving to "Delete keyframe" and clicking it (the
/// pointer long off the diamond) deletes that keyframe, and only it.
#[test]
fn a_keyframe_is_deleted_from_its_menu() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    let (_, t, at) = lone_keyframe(harness.state(), 1.0);
    let count = harness.state().session.timeline().keyframes.len();
    let here = landing_at(harness.state(), t);
    harness.event(Event::PointerMoved(at));
    harness.step();
    press(&harness, at, PointerButton::Secondary, true);
    harness.step();
    press(&harness, at, PointerButton::Secondary, false);
    harness.run_steps(2);
    // Away from the diamond, onto the item, as a hand goes.
    let item = harness.get_by_label("Delete keyframe").rect().center();
    for k in 1..=4 {
        let p = at + (Pos2::new(item.x, item.y) - at) * (k as f32 / 4.0);
        harness.event(Event::PointerMoved(p));
        harness.step();
    }
    harness.get_by_label("Delete keyframe").click();
    harness.run_steps(3);
    let app = harness.state();
    assert_eq!(app.session.timeline().keyframes.len(), count - 1);
    assert_eq!(landing_at(app, t), here - 1, "another keyframe went");
    assert!(app.has_unsaved_edits());
}

/// An ordinary fast drag (press, three quick moves, release — no pause) moves the keyframe
/// pressed to the beat it is dropped on; no other keyframe moves.
#[test]
fn a_keyframe_moves_with_an_ordinary_fast_drag() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    let (_, t, at) = lone_keyframe(harness.state(), 1.0);
    let app = harness.state();
    let beats = app.session.song().unwrap().score.beats_s().to_vec();
    let b = beats.partition_point(|&b| b < t - 1e-6);
    let target = beats[b + 3];
    let to = Pos2::new(app.timeline.x_of(target), at.y);
    let (here, there) = (landing_at(app, t), landing_at(app, target));
    harness.event(Event::PointerMoved(at));
    harness.step();
    press(&harness, at, PointerButton::Primary, true);
    harness.step();
    for k in 1..=3 {
        harness.event(Event::PointerMoved(at + (to - at) * (k as f32 / 3.0)));
        harness.step();
    }
    press(&harness, to, PointerButton::Primary, false);
    harness.run_steps(3);
    let app = harness.state();
    assert_eq!(landing_at(app, t), here - 1, "the keyframe stayed put");
    assert_eq!(landing_at(app, target), there + 1, "{:?}", app.notice());
}

/// Clicks the first posture of the Postures tab's grid (in view without scrolling); returns
/// its name.
fn click_first_posture(harness: &mut Harness<'static, StudioApp>) -> String {
    let name = harness.state().session.model().pool.postures()[0]
        .name
        .clone();
    harness.get_by_label(&name).click();
    harness.run_steps(3);
    assert_eq!(
        harness.state().postures.pick().name.as_deref(),
        Some(name.as_str())
    );
    name
}

/// Clicking a posture poses it and says so in the status bar; Play then dances: the mode is
/// back to Dance, no pose is held, and the dancer's pose changes as the song plays.
#[test]
fn play_after_clicking_a_posture_dances() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    click_first_posture(&mut harness);
    let app = harness.state();
    assert_eq!(app.mode(), Mode::Pose);
    assert!(
        app.notice().is_some_and(|n| n.contains("Pose mode")),
        "{:?}",
        app.notice()
    );

    harness.get_by_label("▶ Play").click();
    harness.run_steps(2);
    assert_eq!(harness.state().mode(), Mode::Dance);
    assert!(!harness.state().session.is_holding());
    let start = std::time::Instant::now();
    let first = harness.state_mut().session.engine().latest().clone();
    let mut moved = 0.0f32;
    while start.elapsed() < Duration::from_secs(20) && moved < 0.05 {
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
        let now = harness.state_mut().session.engine().latest().clone();
        if now.time_s > first.time_s + 0.5 {
            moved = now.pose.max_angle_to(&first.pose);
        }
    }
    assert!(moved >= 0.05, "the dancer stayed frozen ({moved} rad)");
}

/// The top Extent slider changes the pose being edited when its top layer is the posture
/// picked.
#[test]
fn the_extent_slider_changes_the_current_pose() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    click_first_posture(&mut harness);
    let before = harness.state().editor.pose.clone();
    // The left panel's first slider: Extent, over the grid.
    let slider = harness
        .query_all_by_role(egui::accesskit::Role::Slider)
        .map(|n| n.rect())
        .filter(|r| r.max.x < 400.0)
        .min_by(|a, b| a.min.y.total_cmp(&b.min.y))
        .unwrap();
    let (from, to) = (
        slider.center(),
        Pos2::new(slider.min.x + 2.0, slider.center().y),
    );
    harness.event(Event::PointerMoved(from));
    harness.step();
    press(&harness, from, PointerButton::Primary, true);
    harness.step();
    harness.event(Event::PointerMoved(to));
    harness.step();
    press(&harness, to, PointerButton::Primary, false);
    harness.run_steps(3);
    let app = harness.state();
    assert!(
        app.editor.layers.last().is_some_and(|l| l.extent < 0.5),
        "{slider:?} {:?} {:?}",
        app.editor.layers,
        app.postures.pick()
    );
    assert!(app.editor.pose.max_angle_to(&before) > 0.05);
}

/// A long status-bar message is shown whole (wrapped, inside the window), not cut off.
#[test]
fn a_long_message_is_not_cut_off() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    let text = format!(
        "saved {} and {}",
        "/a/long/folder/".repeat(8),
        "x".repeat(60)
    );
    harness.state_mut().notify(text.clone());
    harness.run_steps(3);
    let r = harness.get_by_label(&text).rect();
    assert!(r.max.x <= 1280.0 && r.min.x >= 0.0, "{r:?}");
}

/// Typing an unknown posture into a rule's moves marks that field with why, and changes no
/// rule.
#[test]
fn an_unknown_posture_is_marked_at_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    let rules = harness.state().session.rules().clone();
    let first = pirouette::studio::panels::mapping::moves_text(&rules.rules[0]);
    harness
        .query_all_by_role(egui::accesskit::Role::TextInput)
        .find(|n| n.value().as_deref() == Some(first.as_str()))
        .expect("the first rule's moves field")
        .click();
    harness.run_steps(2);
    harness.key_press(egui::Key::End);
    harness.event(Event::Text(" + no_such_posture".into()));
    harness.run_steps(2);
    harness.key_press(egui::Key::Enter);
    harness.run_steps(3);
    // The status bar says it, and so does a mark under the field, in the right panel.
    assert!(
        harness
            .query_all_by_label_contains("no_such_posture")
            .any(|n| n.rect().min.x > 900.0 && n.rect().max.y < 700.0),
        "no mark at the field"
    );
    assert_eq!(harness.state().session.rules(), &rules);
}

/// File → Import motion…: a BVH of the groove's dance opens the import window with the postures
/// its key poses became (at the song's beats); Preview poses one on the dancer; Add puts the
/// chosen ones in the user's pool file and the pool at once.
#[test]
fn a_motion_is_imported_as_postures_with_a_preview() {
    use pirouette::choreo::perform::{Performer, PerformerSettings};
    let dir = tempfile::tempdir().unwrap();
    let clock = Clock::manual();
    let mut harness = groove(dir.path(), &clock);
    // The motion: eight seconds of the groove danced by the human, as BVH.
    let bvh = dir.path().join("groove_moves.bvh");
    {
        let app = harness.state();
        let model = app.session.model().clone();
        let mut performer =
            Performer::new(&model, app.session.timeline(), PerformerSettings::default()).unwrap();
        let recording = pirouette::export::record(&mut performer, 30.0, 8.0);
        pirouette::export::bvh::save_bvh(&bvh, &recording).unwrap();
    }
    harness.state_mut().apply(Action::ImportMotion(bvh.clone()));
    harness.run_steps(3);
    let found: Vec<String> = {
        let window = harness
            .state()
            .motion_import
            .as_ref()
            .expect("the import window opens");
        window.postures().iter().map(|p| p.name.clone()).collect()
    };
    assert!(found.len() >= 2, "{found:?}");
    assert!(
        found
            .iter()
            .all(|n| harness.state().session.model().pool.get(n).is_none())
    );

    harness.get_by_label(&found[0]).rect(); // listed by name
    let preview = harness
        .get_all_by_label("Preview")
        .next()
        .unwrap()
        .rect()
        .center();
    press(&harness, preview, PointerButton::Primary, true);
    press(&harness, preview, PointerButton::Primary, false);
    harness.run_steps(3);
    assert_eq!(
        harness.state().mode(),
        Mode::Pose,
        "{:?}",
        harness.state().notice()
    );
    assert!(
        harness
            .state()
            .notice()
            .is_some_and(|n| n.contains(&found[0]))
    );

    harness
        .get_by_label(&format!("Add {} to my postures", found.len()))
        .click();
    harness.run_steps(3);
    let app = harness.state();
    assert!(app.motion_import.is_none(), "the window closes");
    for name in &found {
        assert!(
            app.session.model().pool.get(name).is_some(),
            "{name} in the pool"
        );
    }
    let file = pirouette::model::user_pool::path_for(&dir.path().join("user"), "human");
    let pool = std::fs::read_to_string(&file).unwrap();
    assert!(found.iter().all(|n| pool.contains(n.as_str())), "{pool}");
}

/// Sends `bytes` to the studio's engine the way a connected keyboard does (the live input's
/// sender), stamped on the engine's clock.
fn play_controller(harness: &mut Harness<'static, StudioApp>, bytes: [u8; 3]) {
    let session = &mut harness.state_mut().session;
    let t_s = session.clock_origin().elapsed().as_secs_f64();
    let message = pirouette::midi::live::message(t_s, &bytes).unwrap();
    session.engine().sender().live(message);
}

/// Steps the studio until a label with `text` shows (the engine publishes on its own thread),
/// at most 10 s; panics with the panel's live lines if it never does.
fn wait_for_label(harness: &mut Harness<'static, StudioApp>, text: &str) {
    let start = std::time::Instant::now();
    while harness.query_by_label(text).is_none() {
        if start.elapsed() > Duration::from_secs(10) {
            let shown: Vec<String> = harness
                .query_all_by_label_contains(" · live ")
                .filter_map(|n| n.accesskit_node().label())
                .collect();
            panic!("no label {text:?}; the panel shows {shown:?}");
        }
        harness.step();
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The Physics panel shows what is live: the mod wheel, CC 74 and pitch bend, played while
/// paused, show beside the sliders' own settings with the controller named, the sliders stay
/// the user's, and reset all controllers (CC 121) shows the settings live again.
#[test]
fn the_physics_panel_shows_the_controllers_live_values() {
    use pirouette::engine::core::controller_scale;
    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    harness.get_by_label("Physics").click();
    harness.run_steps(3);
    let as_set = [
        "stiffness ×1.00 · live ×1.00 (as set)",
        "damping ×1.00 · live ×1.00 (as set)",
        "wind calm · live calm (as set)",
    ];
    for text in as_set {
        wait_for_label(&mut harness, text);
    }

    play_controller(&mut harness, [0xB0, 1, 127]);
    play_controller(&mut harness, [0xB0, 74, 0]);
    play_controller(&mut harness, [0xE0, 0x7F, 0x7F]);
    let wind_max_m_s = harness.state().session.keymap().wind_max_m_s;
    let bent_m_s = wind_max_m_s * (8191.0 / 8192.0);
    let live = [
        format!(
            "stiffness ×1.00 · live ×{:.2} (mod wheel)",
            controller_scale(127)
        ),
        format!("damping ×1.00 · live ×{:.2} (CC 74)", controller_scale(0)),
        format!("wind calm · live {bent_m_s:.1} m/s towards +X (pitch bend)"),
    ];
    for text in &live {
        wait_for_label(&mut harness, text);
    }
    assert_eq!(
        harness.state().session.live_scales(),
        pirouette::studio::session::LiveScales::NONE,
        "the controllers moved the user's own settings"
    );

    play_controller(&mut harness, [0xB0, 121, 0]);
    for text in as_set {
        wait_for_label(&mut harness, text);
    }
}

/// Every widget on every tab has an accessible name, so a screen reader and kittest's queries by
/// label reach it: both modes, each left tab (one joint's own parameters and a layer shown), and
/// each right tab with a rule of every event kind, an extent from velocity and energy bounds set.
#[test]
fn every_widget_on_every_tab_has_an_accessible_name() {
    use pirouette::choreo::mapping::{EVENT_KINDS, EnergyRange, Event, Extent};
    use pirouette::studio::panels::mapping::default_event;

    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    let mut rules = harness.state().session.rules().rules.clone();
    let template = rules[0].clone();
    for kind in EVENT_KINDS {
        let mut rule = template.clone();
        rule.event = match default_event(kind) {
            Event::Section { .. } => Event::Section {
                energy: EnergyRange {
                    min: Some(0.2),
                    max: None,
                },
            },
            event => event,
        };
        rule.extent = Extent::Velocity { range: [0.5, 1.5] };
        rules.push(rule);
    }
    harness.state_mut().session.set_rules(rules).unwrap();
    click_first_posture(&mut harness);

    for mode in ["💃 Dance", "✋ Pose"] {
        harness.get_by_label(mode).click();
        harness.run_steps(2);
        for tab in ["Models", "Postures", "Physics"] {
            harness.get_by_label(tab).click();
            harness.run_steps(2);
            if tab == "Physics" && mode == "💃 Dance" {
                harness.get_by_label("its own parameters").click();
                harness.run_steps(2);
            }
            for right in ["Mapping rules", "MIDI"] {
                harness.get_by_label(right).click();
                harness.run_steps(2);
                let unnamed = harness.unnamed_widgets();
                assert!(unnamed.is_empty(), "{mode}, {tab}, {right}: {unnamed:#?}");
            }
        }
    }
    // The widgets checked were on screen: the one joint's own sliders beside every joint's, and
    // the rules' fields and buttons, each named after its rule.
    assert_eq!(harness.query_all_by_label("Inertia m").count(), 4);
    harness.get_by_label("Mapping rules").click();
    harness.run_steps(2);
    for name in [
        "energy from",
        "energy from: no bound",
        "extent high",
        "keys to",
        "min velocity",
        "3 priority",
        "move rule 2 down",
    ] {
        assert!(
            harness.query_all_by_label_contains(name).next().is_some(),
            "no {name}"
        );
    }
}

/// A step put on the playhead's beat from the timeline's step row joins the session's dance, and
/// the dancer's floor plan lands a foot within it; Mirror and Delete then change and take it off.
#[test]
fn a_step_is_put_on_the_playheads_beat() {
    let dir = tempfile::tempdir().unwrap();
    let mut harness = groove(dir.path(), &Clock::manual());
    harness.state_mut().session.seek(4.0);
    harness.state_mut().timeline.steps.pick = Some("side_step".to_owned());
    harness.run_steps(2);
    harness.get_by_label("Add step at playhead beat").click();
    harness.run_steps(2);
    let app = harness.state_mut();
    let timeline = app.session.timeline().clone();
    let beat = timeline.beat_index(4.0).expect("the groove has beats");
    let beat_s = timeline.beats_s[beat];
    let index = timeline
        .steps
        .iter()
        .position(|s| s.time_s == beat_s)
        .expect("a step on the playhead's beat");
    assert_eq!(timeline.steps[index].step, "side_step");
    assert!(!timeline.steps[index].mirror);
    assert!(app.session.dance_unsaved());
    let until_s = timeline.beats_s[beat + 2];
    let plan = app.session.floor_plan().expect("the human steps");
    assert!(
        plan.landings()
            .iter()
            .any(|l| l.time_s > beat_s && l.time_s <= until_s + 1e-9),
        "no foot lands between {beat_s:.2} s and {until_s:.2} s"
    );
    harness.get_by_label("Mirror step").click();
    harness.run_steps(2);
    assert!(harness.state().session.timeline().steps[index].mirror);
    let before = harness.state().session.timeline().steps.len();
    harness.get_by_label("Delete step").click();
    harness.run_steps(2);
    let after = harness.state().session.timeline();
    assert_eq!(after.steps.len(), before - 1);
    assert!(after.steps.iter().all(|s| s.time_s != beat_s));
}
