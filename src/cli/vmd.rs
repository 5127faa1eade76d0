//! `pirouette export SONG.mid -o OUT.vmd [--pmx MODEL.pmx]`: the dance as a MikuMikuDance motion
//! (see [`pirouette::export::vmd`] for what the file holds).
//!
//! Touch this when the VMD export gains an option. The performance is recorded at MMD's 30 fps
//! whatever `--fps` says; the rig is MMD's standard bones on the dancer, or `--pmx`'s bones.

use anyhow::Context;

use pirouette::choreo::perform::Performer;
use pirouette::export::{self, vmd};
use pirouette::midi::Score;
use pirouette::mmd::frame::FPS;
use pirouette::mmd::pmx;
use pirouette::mmd::rig::Rig;

use std::path::Path;

/// Writes the performance as a VMD (the `.vmd` arm of `pirouette export`).
pub fn export(
    output: &Path,
    pmx_path: Option<&Path>,
    score: &Score,
    performer: &mut Performer,
) -> anyhow::Result<()> {
    let recording = export::record(performer, FPS, score.end_time_s());
    let skeleton = &recording.skeleton;
    let (rig, what) = match pmx_path {
        Some(path) => {
            let model = pmx::load(path)?;
            let rig =
                Rig::from_pmx(&model, skeleton).with_context(|| path.display().to_string())?;
            (rig, format!("the bones of {}", path.display()))
        }
        None => (
            Rig::standard(skeleton).with_context(|| output.display().to_string())?,
            "MMD's standard bones".to_owned(),
        ),
    };
    let written = vmd::save_vmd(output, &recording, &rig)?;
    println!(
        "wrote {}: {} of {} bones keyed ({what}), {} frames at 30 fps ({:.2} s), {} keys ({:.1} % of \
         frames), leg IK off; replay within {:.1} mm RMS, {:.1} mm at most",
        output.display(),
        written.keyed_bones,
        rig.bones.len(),
        written.frames,
        score.end_time_s(),
        written.keys,
        100.0 * written.keyed_fraction,
        1000.0 * written.rms_error_m,
        1000.0 * written.max_error_m,
    );
    Ok(())
}
