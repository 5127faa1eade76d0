//! The paper's §5.2 styles: the same move (the human raising both arms) under each preset of the
//! elastic parameters, with the derived natural frequency, damping ratio and overshoot.
//!
//! Run with `cargo run --release --example styles`.

use pirouette::model::builtin;
use pirouette::physics::Body;
use pirouette::physics::elastic::Style;

fn main() {
    let model = builtin::load("human").expect("the human is built in");
    let skeleton = model.skeleton.clone();
    let target = model
        .pool
        .get("raise_arms")
        .unwrap()
        .to_pose(&skeleton, 1.0);
    let shoulder = skeleton.find("left_shoulder").unwrap().index();
    let goal = target.rotations[shoulder].length() as f64;
    println!("style    f (Hz)  zeta   overshoot  reaches 90 % at");
    let styles = [None].into_iter().chain(Style::ALL.map(Some));
    for style in styles {
        let dynamics: Vec<_> = model
            .joint_dynamics()
            .into_iter()
            .map(|d| style.map_or(d, |s| d.styled(s)))
            .collect();
        let d = dynamics[shoulder];
        let mut body = Body::new(skeleton.clone(), dynamics);
        let (mut peak, mut t90) = (0.0f64, None);
        for step in 1..=3000 {
            body.step(1e-3, &target.rotations);
            let angle = body.elastic.angle(shoulder).length();
            peak = peak.max(angle);
            if t90.is_none() && angle >= 0.9 * goal {
                t90 = Some(step as f64 * 1e-3);
            }
        }
        let name = style.map_or("normal".to_owned(), |s| format!("{s:?}").to_lowercase());
        println!(
            "{name:<8} {:>6.2}  {:>4.2}  {:>8.1} %  {:>6.3} s",
            d.natural_frequency_hz(),
            d.damping_ratio(),
            (peak / goal - 1.0).max(0.0) * 100.0,
            t90.unwrap_or(f64::NAN)
        );
    }
}
