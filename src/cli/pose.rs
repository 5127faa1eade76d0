//! `pirouette pose MODEL`: apply postures, drag a joint with the spring model (as if the mouse
//! rested on the target), print joint positions, optionally save the result to the user pool.
//!
//! Touch this when posing from the command line gains options. Output with `--json`:
//! `{"joints": [{"name", "position": [x, y, z]}, …], "max_elongation": f}`.

use clap::Args;
use glam::Vec3;
use serde::Serialize;

use pirouette::fsutil::nearest;
use pirouette::model::user_pool;
use pirouette::physics::ground::{GroundSettings, ground_pose};
use pirouette::physics::spring::{SpringModel, SpringSettings, max_elongation, settle_rigid};
use pirouette::pose::pool::MAX_EXTENT;
use pirouette::pose::{Layer, Posture};
use pirouette::skeleton::{JointId, Skeleton};

use super::model_arg::ModelArg;
use super::{UsageError, usage};

/// Arguments of `pirouette pose`.
#[derive(Args, Debug)]
pub struct PoseArgs {
    #[command(flatten)]
    model: ModelArg,
    /// A posture to apply, at an extent 0–2 (default 1); repeat to layer several, bottom first.
    #[arg(long = "posture", value_name = "NAME[:EXTENT]")]
    postures: Vec<String>,
    /// Mirror the combined posture left/right.
    #[arg(long)]
    mirror: bool,
    /// Drag a joint to a world position, metres.
    #[arg(long, value_name = "JOINT=X,Y,Z")]
    drag: Option<String>,
    /// Fix a joint in place while dragging (repeatable).
    #[arg(long = "fix", value_name = "JOINT")]
    fix: Vec<String>,
    /// Springs join joints up to this many bones apart.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=3))]
    hops: u8,
    /// Ignore joint limits while dragging.
    #[arg(long)]
    no_limits: bool,
    /// Most solver frames before giving up on settling.
    #[arg(long, default_value_t = 500)]
    max_frames: u32,
    /// Save the result as a posture with this name in the user pool.
    #[arg(long, value_name = "NAME")]
    save: Option<String>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct PoseJson<'a> {
    joints: Vec<JointPosition<'a>>,
    max_elongation: f32,
}

#[derive(Serialize)]
struct JointPosition<'a> {
    name: &'a str,
    position: [f32; 3],
}

fn joint(skeleton: &Skeleton, name: &str) -> anyhow::Result<JointId> {
    let Some(id) = skeleton.find(name) else {
        let hint = nearest(name, skeleton.joints().iter().map(|j| j.name.as_str()))
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default();
        usage!("model `{}` has no joint `{name}`{hint}", skeleton.name());
    };
    Ok(id)
}

fn parse_layer(arg: &str) -> anyhow::Result<Layer> {
    let (name, extent) = match arg.rsplit_once(':') {
        Some((name, e)) => match e.parse::<f32>() {
            Ok(extent) => (name, extent),
            Err(_) => usage!("--posture {arg}: extent `{e}` is not a number"),
        },
        None => (arg, 1.0),
    };
    if !(0.0..=MAX_EXTENT).contains(&extent) {
        usage!("--posture {arg}: extent must be between 0 and {MAX_EXTENT}");
    }
    Ok(Layer {
        posture: name.to_owned(),
        extent,
    })
}

fn parse_drag(skeleton: &Skeleton, arg: &str) -> anyhow::Result<(JointId, Vec3)> {
    let Some((name, xyz)) = arg.split_once('=') else {
        usage!("--drag {arg}: expected JOINT=X,Y,Z");
    };
    let v: Vec<f32> = xyz
        .split(',')
        .map(|c| c.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .unwrap_or_default();
    let [x, y, z] = v[..] else {
        usage!("--drag {arg}: expected three numbers X,Y,Z");
    };
    let target = Vec3::new(x, y, z);
    if !target.is_finite() {
        usage!("--drag {arg}: the target must be finite");
    }
    Ok((joint(skeleton, name)?, target))
}

/// What a saved posture says of itself: the postures it was built on and the drag that moved it.
fn describe(
    skeleton: &Skeleton,
    postures: &[String],
    mirror: bool,
    drag: Option<(JointId, Vec3)>,
    fixed: &[JointId],
) -> String {
    let mut parts = Vec::new();
    if !postures.is_empty() {
        parts.push(format!(
            "{}{}",
            postures.join(" + "),
            if mirror { ", mirrored" } else { "" }
        ));
    }
    if let Some((joint, t)) = drag {
        let mut text = format!(
            "{} dragged to ({:.3}, {:.3}, {:.3})",
            skeleton.joint(joint).name,
            t.x,
            t.y,
            t.z
        );
        if !fixed.is_empty() {
            let names: Vec<&str> = fixed
                .iter()
                .map(|&f| skeleton.joint(f).name.as_str())
                .collect();
            text.push_str(&format!(", {} fixed", names.join(" and ")));
        }
        parts.push(text);
    }
    if parts.is_empty() {
        parts.push("the rest pose".to_owned());
    }
    format!("saved by `pirouette pose`: {}", parts.join("; "))
}

/// How close forward kinematics of a drag's saved rotations must come to the spring model's
/// positions, and how many times the drag is solved again from the rigid pose to get there.
const RIGID_TOLERANCE_M: f32 = 0.2e-3;
const RIGID_ROUNDS: u32 = 12;

/// Runs `pirouette pose`.
pub fn run(args: &PoseArgs) -> anyhow::Result<()> {
    let model = args.model.load()?;
    let skeleton = &model.skeleton;
    let layers: Vec<Layer> = args
        .postures
        .iter()
        .map(|a| parse_layer(a))
        .collect::<anyhow::Result<_>>()?;
    // A posture the pool lacks was misnamed on the command line.
    let mut pose = model
        .pool
        .mix(skeleton, &layers)
        .map_err(|e| UsageError(format!("--posture: {e}")))?;
    if args.mirror {
        pose = pose.mirrored(skeleton);
    }
    // On the floor as the dance stands it (the same rule), so a preset looks alike in both.
    ground_pose(skeleton, &GroundSettings::default(), &mut pose);
    let drag = args
        .drag
        .as_deref()
        .map(|d| parse_drag(skeleton, d))
        .transpose()?;
    let fixed: Vec<JointId> = args
        .fix
        .iter()
        .map(|f| joint(skeleton, f))
        .collect::<anyhow::Result<_>>()?;
    let settings = SpringSettings {
        hops: args.hops,
        limits: !args.no_limits,
        ..SpringSettings::default()
    };
    let mut springs = SpringModel::new(skeleton, &pose, settings);
    // The springs as the pose began: the deviation reported is from its shape.
    let original = springs.springs().to_vec();
    let mut frames = 0;
    // Without a drag the positions are the posture's; with one, the spring model's solution made
    // rigid, so the saved rotations give back exactly what is shown.
    if let Some(pin) = drag {
        // A fixed joint with several children (the hips) holds its frame too, by holding the
        // children's places: springs keep distances only, and would turn a pelvis held by its
        // centre round to bring a foot forward.
        for &f in &fixed {
            springs.set_fixed(f, true);
            if f != pin.0 && skeleton.children(f).len() > 1 {
                for &c in skeleton.children(f) {
                    if c != pin.0 {
                        springs.set_fixed(c, true);
                    }
                }
            }
        }
        (frames, _, pose) = settle_rigid(
            &mut springs,
            skeleton,
            &[pin],
            args.max_frames,
            RIGID_TOLERANCE_M,
            RIGID_ROUNDS,
        );
    }
    let positions = pose.positions(skeleton);
    let elongation = max_elongation(&original, &positions);
    if let Some(name) = &args.save {
        // Every joint the drag or the postures turned at all: a posture holds rotations only,
        // so one left out comes back at rest.
        let mut posture = Posture::from_pose(name.clone(), &pose, 1e-6);
        posture.description = describe(skeleton, &args.postures, args.mirror, drag, &fixed);
        let path = user_pool::path_for(&args.model.user_dir(), skeleton.name());
        user_pool::save_posture(&path, skeleton, posture)?;
        if !args.json {
            println!("saved posture `{name}` to {}", path.display());
            if drag.is_some() {
                // What the saved posture gives back (read from the file, at full extent),
                // against this pose, with the hips put where they are here: a posture holds
                // rotations, and where it stands is the grounding's.
                let pool = user_pool::load(&path, skeleton)?;
                let saved = pool.get(name).ok_or_else(|| {
                    anyhow::anyhow!("{} lost the posture just saved", path.display())
                })?;
                let back = saved.to_pose(skeleton, 1.0).positions(skeleton);
                let shift = positions[0] - back[0];
                let (worst, off) = skeleton
                    .ids()
                    .map(|id| {
                        let at = back[id.index()] + shift;
                        (id, at.distance(positions[id.index()]))
                    })
                    .fold(
                        (skeleton.root(), 0.0f32),
                        |a, b| if b.1 > a.1 { b } else { a },
                    );
                println!(
                    "  applied again it gives every joint back within {:.2} mm of this pose ({}), the hips placed as here",
                    off * 1000.0,
                    skeleton.joint(worst).name
                );
            }
        }
    }
    if args.json {
        let joints = skeleton
            .ids()
            .map(|id| JointPosition {
                name: &skeleton.joint(id).name,
                position: positions[id.index()].to_array(),
            })
            .collect();
        return super::print_json(&PoseJson {
            joints,
            max_elongation: elongation,
        });
    }
    if let Some((j, target)) = drag {
        let at = positions[j.index()];
        println!(
            "dragged {} to ({:+.3}, {:+.3}, {:+.3}) in {frames} frames; it is {:.1} mm from the target",
            skeleton.joint(j).name,
            at.x,
            at.y,
            at.z,
            at.distance(target) * 1000.0
        );
    }
    println!("largest spring deviation: {:.2} %", elongation * 100.0);
    for id in skeleton.ids() {
        let p = positions[id.index()];
        println!(
            "  {:<20} ({:+.3}, {:+.3}, {:+.3})",
            skeleton.joint(id).name,
            p.x,
            p.y,
            p.z
        );
    }
    Ok(())
}
