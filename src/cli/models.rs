//! `pirouette models`, `skeleton MODEL` and `postures MODEL`: what the model pool holds.
//!
//! Touch this when those listings change shape; their `--json` output is a stable interface.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;

use super::model_arg::ModelArg;
use pirouette::model::builtin;
use pirouette::model::file::Model;
use pirouette::skeleton::JointLimit;

/// Arguments of `pirouette models`.
#[derive(Args, Debug)]
pub struct ModelsArgs {
    /// Print JSON: `[{"name": …, "joints": N}, …]`.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pirouette skeleton`.
#[derive(Args, Debug)]
pub struct SkeletonArgs {
    #[command(flatten)]
    model: ModelArg,
    /// Print JSON: `{"name": …, "joints": [{"name", "parent", "rest_position", "limit",
    /// "contact"}, …]}` (`limit`: null for a free joint, else `{"swing_max_rad", "twist_min_rad",
    /// "twist_max_rad", "hinge"}`, `hinge` null or `{"axis", "bend_min_rad", "bend_max_rad"}`).
    #[arg(long)]
    json: bool,
}

/// Arguments of `pirouette postures`: list a model's postures, or import a motion as postures.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct PosturesArgs {
    /// `import MOTION`: a motion's key poses as postures (without it: the list).
    #[command(subcommand)]
    pub action: Option<PosturesAction>,
    /// A built-in model (`human`, `lily`, …) or the path of a model file.
    #[arg(required = true)]
    model: Option<String>,
    /// Folder of the user's posture pools (default: $PIROUETTE_USER_DIR/postures, else
    /// $XDG_DATA_HOME/pirouette/postures).
    #[arg(long, value_name = "DIR")]
    user_dir: Option<PathBuf>,
    /// Print JSON: `[{"name": …, "joints": [names moved]}, …]`.
    #[arg(long)]
    json: bool,
}

/// What `pirouette postures` can do besides listing.
#[derive(clap::Subcommand, Debug)]
pub enum PosturesAction {
    /// Import a motion (BVH or VMD) as postures in the user's pool, optionally as a dance too.
    Import(super::import::ImportArgs),
}

#[derive(Serialize)]
struct ModelRow<'a> {
    name: &'a str,
    joints: usize,
}

/// Runs `pirouette models`.
pub fn run_models(args: &ModelsArgs) -> anyhow::Result<()> {
    let models: Vec<Model> = builtin::names()
        .map(|n| builtin::load(n).context("built-in model"))
        .collect::<anyhow::Result<_>>()?;
    if args.json {
        let rows: Vec<ModelRow> = models
            .iter()
            .map(|m| ModelRow {
                name: m.skeleton.name(),
                joints: m.skeleton.len(),
            })
            .collect();
        return super::print_json(&rows);
    }
    println!(
        "{:<10} {:>6} {:>9}  description",
        "model", "joints", "postures"
    );
    for m in &models {
        println!(
            "{:<10} {:>6} {:>9}  {}",
            m.skeleton.name(),
            m.skeleton.len(),
            m.pool.len(),
            m.description
        );
    }
    Ok(())
}

#[derive(Serialize)]
struct SkeletonJson<'a> {
    name: &'a str,
    joints: Vec<JointJson<'a>>,
}

#[derive(Serialize)]
struct JointJson<'a> {
    name: &'a str,
    parent: Option<usize>,
    rest_position: [f32; 3],
    limit: Option<LimitJson>,
    contact: bool,
}

/// A joint's range of motion, radians (see [`JointLimit`]).
#[derive(Serialize)]
struct LimitJson {
    swing_max_rad: f32,
    twist_min_rad: f32,
    twist_max_rad: f32,
    hinge: Option<HingeJson>,
}

#[derive(Serialize)]
struct HingeJson {
    axis: [f32; 3],
    bend_min_rad: f32,
    bend_max_rad: f32,
}

impl From<&JointLimit> for LimitJson {
    fn from(l: &JointLimit) -> Self {
        Self {
            swing_max_rad: l.swing_max_rad,
            twist_min_rad: l.twist_min_rad,
            twist_max_rad: l.twist_max_rad,
            hinge: l.hinge.map(|h| HingeJson {
                axis: h.axis.to_array(),
                bend_min_rad: h.bend_min_rad,
                bend_max_rad: h.bend_max_rad,
            }),
        }
    }
}

/// A limit as the listing shows it, degrees: `swing ≤ 30°, twist −30…30°` (and the hinge's bend).
fn limit_text(l: &JointLimit) -> String {
    let deg = |r: f32| r.to_degrees().round();
    let mut text = format!(
        "swing ≤ {}°, twist {}…{}°",
        deg(l.swing_max_rad),
        deg(l.twist_min_rad),
        deg(l.twist_max_rad)
    );
    if let Some(h) = l.hinge {
        text.push_str(&format!(
            ", bends {}…{}°",
            deg(h.bend_min_rad),
            deg(h.bend_max_rad)
        ));
    }
    text
}

/// Runs `pirouette skeleton MODEL`.
pub fn run_skeleton(args: &SkeletonArgs) -> anyhow::Result<()> {
    let model = args.model.load()?;
    let s = &model.skeleton;
    let joints: Vec<JointJson> = s
        .ids()
        .map(|id| JointJson {
            name: &s.joint(id).name,
            parent: s.parent(id).map(|p| p.index()),
            rest_position: s.rest_positions()[id.index()].to_array(),
            limit: s.joint(id).limit.as_ref().map(LimitJson::from),
            contact: s.joint(id).contact,
        })
        .collect();
    if args.json {
        return super::print_json(&SkeletonJson {
            name: s.name(),
            joints,
        });
    }
    println!(
        "{} — {} joints (metres, Y up, facing +Z)",
        s.name(),
        s.len()
    );
    for (id, j) in s.ids().zip(&joints) {
        let indent = "  ".repeat(s.depth(id));
        let p = j.rest_position;
        let limit = s
            .joint(id)
            .limit
            .as_ref()
            .map(|l| format!("  [{}]", limit_text(l)))
            .unwrap_or_default();
        let contact = if s.joint(id).contact {
            "  [contact]"
        } else {
            ""
        };
        println!(
            "{:>3} {indent}{:<20} ({:+.3}, {:+.3}, {:+.3}){limit}{contact}",
            id.index(),
            j.name,
            p[0],
            p[1],
            p[2]
        );
    }
    Ok(())
}

#[derive(Serialize)]
struct PostureJson<'a> {
    name: &'a str,
    joints: Vec<&'a str>,
}

/// Runs `pirouette postures MODEL`.
pub fn run_postures(args: &PosturesArgs) -> anyhow::Result<()> {
    if let Some(PosturesAction::Import(import)) = &args.action {
        return super::import::run(import);
    }
    let model = ModelArg {
        model: args
            .model
            .clone()
            .context("a model to list the postures of")?,
        user_dir: args.user_dir.clone(),
    }
    .load()?;
    let s = &model.skeleton;
    if args.json {
        let rows: Vec<PostureJson> = model
            .pool
            .postures()
            .iter()
            .map(|p| PostureJson {
                name: &p.name,
                joints: p.joint_names(s),
            })
            .collect();
        return super::print_json(&rows);
    }
    println!("{} postures of {}:", model.pool.len(), s.name());
    for p in model.pool.postures() {
        println!(
            "  {:<18} {} ({} joints)",
            p.name,
            p.description,
            p.rotations.len()
        );
    }
    Ok(())
}
