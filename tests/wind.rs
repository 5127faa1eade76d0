//! Wind on a plant (paper §6): the lily's petal tips sway more than its stem base, and once the
//! wind stops the motion dies away as the damping says.

use glam::Vec3;

use pirouette::model::builtin;
use pirouette::physics::Body;
use pirouette::physics::wind::Wind;
use pirouette::pose::Pose;

/// Standard deviation over time of a joint's position (how much it sways), metres.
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
