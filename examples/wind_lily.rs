//! A lily in a gusty wind (paper §6): prints how far the stem base and a petal tip sway each
//! second, then how the flower settles once the wind stops.
//!
//! Run with `cargo run --release --example wind_lily`.

use glam::Vec3;
use pirouette::model::builtin;
use pirouette::physics::Body;
use pirouette::physics::wind::Wind;
use pirouette::pose::Pose;

fn main() {
    let model = builtin::load("lily").expect("the lily is built in");
    let skeleton = model.skeleton.clone();
    let rest = Pose::rest(skeleton.len());
    let (base, tip) = (
        skeleton.find("stem1").unwrap().index(),
        skeleton.find("petal_front_tip").unwrap().index(),
    );
    let mut body = Body::new(skeleton.clone(), model.joint_dynamics());
    println!("second  wind     stem1 off rest   petal tip off rest");
    for second in 0..10 {
        body.wind = if second < 6 {
            Wind::new(Vec3::X, 9.0, 0.8)
        } else {
            Wind::default()
        };
        let (mut base_max, mut tip_max) = (0.0f32, 0.0f32);
        for _ in 0..1000 {
            body.step(1e-3, &rest.rotations);
            base_max =
                base_max.max(body.positions()[base].distance(skeleton.rest_positions()[base]));
            tip_max = tip_max.max(body.positions()[tip].distance(skeleton.rest_positions()[tip]));
        }
        let wind = if second < 6 { "9 m/s " } else { "calm  " };
        println!(
            "{second:>6}  {wind}  {:>10.1} mm   {:>14.1} mm",
            base_max * 1e3,
            tip_max * 1e3
        );
    }
}
