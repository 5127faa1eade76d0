//! Wind on a plant (paper §6): the lily's petal tips sway more than its stem base, and once the
//! wind stops the motion dies away as the damping says.

use glam::Vec3;

use pirouette::model::builtin;
use pirouette::physics::Body;
use pirouette::physics::wind::Wind;
use pirouette::pose::Pose;

/// Standard deviation over time of a joint's position (how much it sways), metres, or of any
/// other vector track about its mean.
fn sway(track: &[Vec3]) -> f32 {
    let mean = track.iter().copied().sum::<Vec3>() / track.len() as f32;
    (track.iter().map(|p| p.distance_squared(mean)).sum::<f32>() / track.len() as f32).sqrt()
}

/// Gusty wind makes every petal tip of the lily sway several times more than the stem base; after
/// the wind stops, the motion decays.
#[test]
fn lily_tips_sway_more_than_the_stem_and_settle_after_the_wind() {
    let model = builtin::load("lily").unwrap();
    let s = model.skeleton.clone();
    let rest = Pose::rest(s.len());
    let mut body = Body::new(s.clone(), model.joint_dynamics());
    body.wind = Wind::new(Vec3::new(1.0, 0.0, 0.3), 9.0, 0.8);
    let tips: Vec<usize> = s
        .ids()
        .filter(|&j| s.joint(j).name.starts_with("petal") && s.children(j).is_empty())
        .map(|j| j.index())
        .collect();
    assert!(tips.len() >= 5);
    let base = s.find("stem1").unwrap().index();
    let mut tip_tracks = vec![Vec::new(); tips.len()];
    let mut base_track = Vec::new();
    // 12 s of gusts at 1 kHz, sampled at 100 Hz after a 2 s start.
    for step in 0..12_000 {
        body.step(1e-3, &rest.rotations);
        if step >= 2000 && step % 10 == 0 {
            for (t, &j) in tip_tracks.iter_mut().zip(&tips) {
                t.push(body.positions()[j]);
            }
            base_track.push(body.positions()[base]);
        }
    }
    let base_sway = sway(&base_track);
    for (track, &j) in tip_tracks.iter().zip(&tips) {
        let tip_sway = sway(track);
        assert!(
            tip_sway > 3.0 * base_sway,
            "{}: tip sways {tip_sway} m, stem base {base_sway} m",
            s.joint(pirouette::skeleton::JointId(j as u16)).name
        );
    }
    // The wind stops: measure how far the flower is from rest in each second that follows.
    body.wind = Wind::default();
    let mut per_second = Vec::new();
    for _ in 0..6 {
        let mut worst = 0.0f32;
        for _ in 0..1000 {
            body.step(1e-3, &rest.rotations);
            let off = body
                .positions()
                .iter()
                .zip(s.rest_positions())
                .map(|(p, r)| p.distance(*r))
                .fold(0.0, f32::max);
            worst = worst.max(off);
        }
        per_second.push(worst);
    }
    assert!(
        per_second[0] > 0.01,
        "the wind moved the flower: {per_second:?}"
    );
    assert!(
        per_second[5] < 0.1 * per_second[0],
        "motion decays after the wind: {per_second:?}"
    );
    assert!(
        per_second.windows(2).all(|w| w[1] <= w[0] * 1.05),
        "decay is steady: {per_second:?}"
    );
}

/// The stem's direction (base to flower head) at every 10 ms of `seconds` of the lily performing
/// `timeline` in `wind`.
fn stem_track(
    model: &pirouette::model::file::Model,
    timeline: &pirouette::choreo::timeline::Timeline,
    wind: Wind,
    seconds: f64,
) -> Vec<Vec3> {
    use pirouette::choreo::perform::{Performer, PerformerSettings};
    let settings = PerformerSettings {
        wind,
        ..PerformerSettings::default()
    };
    let mut performer = Performer::new(model, timeline, settings).unwrap();
    let s = &model.skeleton;
    let (base, head) = (
        s.find("stem_base").unwrap().index(),
        s.find("head").unwrap().index(),
    );
    (1..=(seconds * 100.0) as usize)
        .map(|k| {
            performer.step_to(k as f64 * 0.01);
            let p = performer.positions();
            (p[head] - p[base]).normalize()
        })
        .collect()
}

/// Mean and largest angle between two direction tracks, degrees.
fn angles_deg(a: &[Vec3], b: &[Vec3]) -> (f32, f32) {
    let angles: Vec<f32> = a
        .iter()
        .zip(b)
        .map(|(x, y)| x.dot(*y).clamp(-1.0, 1.0).acos().to_degrees())
        .collect();
    let mean = angles.iter().sum::<f32>() / angles.len() as f32;
    (mean, angles.iter().copied().fold(0.0, f32::max))
}

/// The case, `export songs/groove_44.mid --model lily --wind 8`: the lean the wind adds to
/// the dancing stem (against the same dance in still air) stays within 1.5× the lean the same wind
/// gives the lily at rest; the tempo fit, which softens the joints to land on slow beats, must not
/// soften them against the wind.
#[test]
fn a_dancing_lily_leans_in_wind_as_one_at_rest() {
    use pirouette::choreo::plan::plan;
    use pirouette::choreo::timeline::Timeline;
    let model = builtin::load("lily").unwrap();
    let song = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("songs/groove_44.mid");
    let score = pirouette::midi::load_score(&song).unwrap();
    let dance = plan(&score, &model, Some(&song), None).unwrap().timeline;
    let still = Timeline {
        model: "lily".into(),
        song: None,
        keyframes: Vec::new(),
        ..Default::default()
    };
    let seconds = score.end_time_s().min(30.0);
    let wind = Wind::new(Vec3::X, 8.0, Wind::default().gustiness);
    let up = vec![Vec3::Y; (seconds * 100.0) as usize];
    let rest_in_wind = stem_track(&model, &still, wind, seconds);
    let dance_calm = stem_track(&model, &dance, Wind::default(), seconds);
    let dance_in_wind = stem_track(&model, &dance, wind, seconds);
    let (rest_mean, rest_max) = angles_deg(&rest_in_wind, &up);
    let (added_mean, added_max) = angles_deg(&dance_in_wind, &dance_calm);
    let (dance_mean, dance_max) = angles_deg(&dance_in_wind, &up);
    let (calm_mean, calm_max) = angles_deg(&dance_calm, &up);
    println!(
        "lean, mean/max degrees: at rest in wind {rest_mean:.1}/{rest_max:.1}; dancing in wind \
         {dance_mean:.1}/{dance_max:.1}, in still air {calm_mean:.1}/{calm_max:.1}; \
         the wind adds {added_mean:.1}/{added_max:.1} while dancing"
    );
    assert!(
        rest_mean > 0.5,
        "the wind bends the lily at rest: {rest_mean}°"
    );
    assert!(
        added_mean <= 1.5 * rest_mean && added_max <= 1.5 * rest_max,
        "wind adds {added_mean:.1}° (max {added_max:.1}°) dancing, {rest_mean:.1}° \
         (max {rest_max:.1}°) at rest"
    );
}

/// `--wind 8@4-8` on the dancing lily: the same dance as in still air until the wind starts, bent
/// while it blows, and after it stops the difference dies away (under a fifth of its size at the
/// stop within four seconds), as the joints' damping says, not at once and not never.
#[test]
fn a_wind_that_stops_lets_the_dance_settle_back() {
    use pirouette::choreo::plan::plan;
    let model = builtin::load("lily").unwrap();
    let song = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("songs/groove_44.mid");
    let score = pirouette::midi::load_score(&song).unwrap();
    let dance = plan(&score, &model, Some(&song), None).unwrap().timeline;
    let gust = Wind::new(Vec3::X, 8.0, Wind::default().gustiness).between(4.0, 8.0);
    let calm = stem_track(&model, &dance, Wind::default(), 12.0);
    let windy = stem_track(&model, &dance, gust, 12.0);
    // Track index k is time (k + 1) × 10 ms.
    let span = |from_s: f64, to_s: f64| {
        let (a, b) = ((from_s * 100.0) as usize, (to_s * 100.0) as usize);
        angles_deg(&windy[a..b], &calm[a..b])
    };
    let (before, _) = span(0.0, 3.99);
    let (blowing, _) = span(6.0, 8.0);
    let (just_after, _) = span(8.0, 8.5);
    let (later, _) = span(11.5, 12.0);
    println!(
        "added lean: before {before:.3}°, blowing {blowing:.2}°, after {just_after:.2}°, later {later:.3}°"
    );
    // 0.02° is the floor of an f32 arc cosine of two equal unit vectors.
    assert!(before < 0.05, "the wind blew before it started: {before}°");
    assert!(blowing > 1.0, "the wind did not blow: {blowing}°");
    assert!(
        just_after > 0.1 * blowing,
        "the sway stopped at once: {just_after}° after {blowing}°"
    );
    assert!(
        later < 0.2 * just_after,
        "the sway did not die away: {later}° after {just_after}°"
    );
}

/// In gusty wind the willow's strands bend like whips, not like spokes on a hinge: at the joint
/// above each strand's tip the strand bends back and forth at least four times as much as at its
/// bough (a strand swinging stiffly from its bough would bend there alone; before the strands were
/// tuned to hang, the ratio was 1.4; now it is 5 to 6), and the tips move more than 5 cm back and forth.
#[test]
fn willow_strand_tips_sway_more_than_their_roots() {
    let model = builtin::load("willow").unwrap();
    let s = model.skeleton.clone();
    let rest = Pose::rest(s.len());
    let mut body = Body::new(s.clone(), model.joint_dynamics());
    body.wind = Wind::new(Vec3::new(1.0, 0.0, 0.3), 8.0, 0.8);
    let strands: Vec<[usize; 5]> = s
        .joints()
        .iter()
        .filter(|j| j.name.contains("_strand_") && j.name.ends_with("_1"))
        .map(|j| {
            let stem = j.name.strip_suffix("_1").unwrap();
            std::array::from_fn(|k| s.find(&format!("{stem}_{}", k + 1)).unwrap().index())
        })
        .collect();
    assert_eq!(strands.len(), 8);
    let mut roots = vec![Vec::new(); strands.len()];
    let mut tips = vec![Vec::new(); strands.len()];
    let mut tip_positions = vec![Vec::new(); strands.len()];
    // 12 s of gusts at 1 kHz, sampled at 100 Hz after a 2 s start.
    for step in 0..12_000 {
        body.step(1e-3, &rest.rotations);
        if step >= 2000 && step % 10 == 0 {
            let angle = |i: usize| body.elastic.angle(i).as_vec3();
            for (k, strand) in strands.iter().enumerate() {
                roots[k].push(angle(strand[0]));
                tips[k].push(angle(strand[3]));
                tip_positions[k].push(body.positions()[strand[4]]);
            }
        }
    }
    for (k, strand) in strands.iter().enumerate() {
        let name = &s.joint(pirouette::skeleton::JointId(strand[0] as u16)).name;
        let (root, tip) = (sway(&roots[k]), sway(&tips[k]));
        let tip_m = sway(&tip_positions[k]);
        eprintln!(
            "{name}: bends {root:.3} rad at its bough, {tip:.3} rad above its tip; tip {tip_m:.3} m"
        );
        assert!(
            tip > 4.0 * root,
            "{name}: bends {tip} rad above its tip, {root} rad at its bough"
        );
        assert!(tip_m > 0.05, "{name}: the tip sways {tip_m} m");
    }
}
