//! `pirouette postures import MOTION.bvh|MOTION.vmd --model M [--song SONG] [--merge RAD]
//! [--as-dance DANCE.toml] [--json]`: a motion's key poses as postures in the user's pool of the
//! model, and optionally the whole motion as a dance of them on the song's beats.
//!
//! Touch this when importing motions gains an option. Key poses are taken at the song's beats
//! with `--song`, else at the motion's kinematic beats (see [`pirouette::motion`]). With `--json`:
//! `{"pool": path, "postures": [{"name", "joints": [names], "key_poses": n}], "key_poses":
//! [{"time_s", "posture"}], "matched": n, "unknown": [names], "dance": path|null}`.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args;
use serde::Serialize;

use pirouette::model::builtin;
use pirouette::model::user_pool;
use pirouette::motion::{clip, import};

use super::model_arg::ModelArg;

/// Arguments of `pirouette postures import`.
#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The motion: a BVH (any rig whose joint names the glTF import knows, or the model's own) or
    /// a MikuMikuDance VMD (MMD's standard bones).
    pub motion: PathBuf,
    /// The model to import onto: a built-in model, a model file or a glTF character.
    #[arg(long, value_name = "MODEL", default_value = "human")]
    pub model: String,
    /// Folder of the user's posture pools (default: $PIROUETTE_USER_DIR/postures, else
    /// $XDG_DATA_HOME/pirouette/postures).
    #[arg(long, value_name = "DIR")]
    pub user_dir: Option<PathBuf>,
    /// Take key poses at this song's beats (MIDI or a recording), not at the motion's kinematic beats.
    #[arg(long, value_name = "SONG")]
    pub song: Option<PathBuf>,
    /// Key poses no joint of which differs by more than this merge into one posture, radians.
    #[arg(long, value_name = "RAD", default_value_t = import::DEFAULT_MERGE_RAD)]
    pub merge: f32,
    /// Also write the whole motion as a dance of the imported postures on the song's beats.
    #[arg(long, value_name = "DANCE.toml", requires = "song")]
    pub as_dance: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct ImportJson {
    pool: String,
    postures: Vec<PostureJson>,
    key_poses: Vec<KeyPoseJson>,
    matched: usize,
    unknown: Vec<String>,
    dance: Option<String>,
}

#[derive(Serialize)]
struct PostureJson {
    name: String,
    joints: Vec<String>,
    key_poses: usize,
}

#[derive(Serialize)]
struct KeyPoseJson {
    time_s: f64,
    posture: String,
}

/// Runs `pirouette postures import`.
pub fn run(args: &ImportArgs) -> anyhow::Result<()> {
    if !(args.merge.is_finite() && args.merge >= 0.0) {
        bail!("--merge {}: give an angle ≥ 0 in radians", args.merge);
    }
    let model_arg = ModelArg {
        model: args.model.clone(),
        user_dir: args.user_dir.clone(),
    };
    let mut model = model_arg.load()?;
    let presets = builtin::resolve(&args.model)?.pool;
    let skeleton = model.skeleton.clone();
    let clip = clip::load(&args.motion, &skeleton)?;
    let beats_s = match &args.song {
        Some(song) => {
            let score = pirouette::recording::load_song(song)?.score;
            Some(score.beats_s().to_vec())
        }
        None => None,
    };
    let settings = import::ImportSettings {
        merge_rad: args.merge,
        beats_s,
    };
    let imported = import::import(&clip, &skeleton, &presets, &settings);
    if imported.postures.is_empty() {
        bail!(
            "{}: no key poses found ({:.2} s of motion{})",
            args.motion.display(),
            clip.duration_s(),
            if args.song.is_some() {
                ", and none of the song's beats falls inside it"
            } else {
                " without a dip in its speed"
            }
        );
    }
    let pool_path = user_pool::path_for(&model_arg.user_dir(), skeleton.name());
    let mut pool = user_pool::load(&pool_path, &skeleton)?;
    for p in &imported.postures {
        pool.insert(p.clone());
        model.pool.insert(p.clone());
    }
    user_pool::save(&pool_path, &skeleton, &pool)
        .with_context(|| format!("{}: cannot write", pool_path.display()))?;
    let dance = match &args.as_dance {
        Some(path) => {
            let timeline = import::dance(&imported, &model, &args.model, args.song.as_deref());
            timeline
                .save(path)
                .with_context(|| format!("{}: cannot write", path.display()))?;
            Some(path.clone())
        }
        None => None,
    };
    if args.json {
        let count = |i: usize| imported.key_poses.iter().filter(|k| k.posture == i).count();
        return super::print_json(&ImportJson {
            pool: pool_path.display().to_string(),
            postures: imported
                .postures
                .iter()
                .enumerate()
                .map(|(i, p)| PostureJson {
                    name: p.name.clone(),
                    joints: p
                        .joint_names(&skeleton)
                        .into_iter()
                        .map(str::to_owned)
                        .collect(),
                    key_poses: count(i),
                })
                .collect(),
            key_poses: imported
                .key_poses
                .iter()
                .map(|k| KeyPoseJson {
                    time_s: k.time_s,
                    posture: imported.postures[k.posture].name.clone(),
                })
                .collect(),
            matched: clip.matched.len(),
            unknown: clip.unknown.clone(),
            dance: dance.map(|d| d.display().to_string()),
        });
    }
    println!(
        "{}: {} key poses ({}) → {} postures added to {}",
        args.motion.display(),
        imported.key_poses.len(),
        if args.song.is_some() {
            "at the song's beats"
        } else {
            "at the motion's kinematic beats"
        },
        imported.postures.len(),
        pool_path.display()
    );
    println!(
        "  {} of the motion's joints drive {}; {} left out{}",
        clip.matched.len(),
        skeleton.name(),
        clip.unknown.len(),
        if clip.unknown.is_empty() {
            String::new()
        } else {
            format!(
                " ({})",
                clip.unknown
                    .iter()
                    .take(8)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    for p in &imported.postures {
        println!("  {:<32} {}", p.name, p.description);
    }
    if let Some(d) = dance {
        println!(
            "wrote {}: the motion as a dance of those postures",
            d.display()
        );
    }
    Ok(())
}
