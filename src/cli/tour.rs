//! `pirouette tour`: a short tour of the commands and a small demo of the elastic model in the
//! terminal (`pirouette` alone opens the studio window).
//!
//! Touch this when a command is added or renamed. `tests/cli.rs` runs every line here that starts
//! with `pirouette` (up to the two spaces before its description), so each must work as printed
//! from a folder holding `songs/`, and checks the demo's figures.

use pirouette::model::builtin;
use pirouette::physics::Body;

/// Prints the tour and runs the demo.
pub fn run() -> anyhow::Result<()> {
    println!("Pirouette — music into dance.\n");
    println!("Commands (each has --help; data commands take --json):");
    println!("  pirouette models                         the built-in models");
    println!("  pirouette skeleton human                 joints, parents, rest positions");
    println!("  pirouette postures human                 the posture pool");
    println!("  pirouette pose human --posture raise_arms:0.5 --posture bend_knees");
    println!(
        "  pirouette pose human --drag left_hand=0.25,0.9,0.3 --fix left_shoulder --fix hips --save reach"
    );
    println!("  pirouette analyze songs/groove_44.mid     tempo, meter, beats, drums, phrases");
    println!("  pirouette choreograph songs/waltz_34.mid -o waltz.dance.toml");
    println!(
        "  pirouette export songs/groove_44.mid -o groove.bvh   (or .json, .glb, .gltf, .wav)"
    );
    println!("  pirouette render songs/groove_44.mid -o groove.mp4   (video with its music)");
    println!("  pirouette score groove.bvh songs/groove_44.mid       beat alignment, jerk, feet");
    println!(
        "  pirouette live --song songs/groove_44.mid            postures from a MIDI keyboard"
    );
    println!("  --model takes a built-in name, a model file, or a skinned character (.glb/.gltf).");
    println!();
    let model = builtin::load("human").expect("the human is built in");
    let skeleton = model.skeleton.clone();
    let hand = skeleton.find("left_hand").expect("human has a left hand");
    let mut body = Body::new(skeleton.clone(), model.joint_dynamics());
    let sequence = ["raise_arms", "bend_knees", "clap", "bow"];
    println!(
        "Demo: the human dances {} (elastic model at 1 kHz, f = {:.2} Hz, damping ratio {:.2}).",
        sequence.join(" → "),
        model.dynamics.natural_frequency_hz(),
        model.dynamics.damping_ratio()
    );
    println!("Left hand height every 0.1 s:");
    for name in sequence {
        let target = model.pool.require(name)?.to_pose(&skeleton, 1.0);
        let mut line = format!("  {name:<11}");
        for step in 1..=1000 {
            body.step(1e-3, &target.rotations);
            if step % 100 == 0 {
                line.push_str(&format!(" {:.2}", body.positions()[hand.index()].y));
            }
        }
        println!("{line} m");
    }
    Ok(())
}
