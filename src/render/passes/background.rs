//! The background for a pass nobody cleared for the scene (the studio's window, whose egui pass
//! neither clears nor tests its depth): one triangle over the picture at the far plane, writing
//! the background colour and far depth everywhere, as a clear of the view's rectangle would.
//!
//! Touch this if the studio's window draws the view differently; targets of the renderer's own
//! are cleared instead (`gpu.rs`'s `background_clear`).

use super::{PipelineSpec, Shared};

/// The background's pipeline.
pub struct BackgroundPass {
    pipeline: wgpu::RenderPipeline,
}

impl BackgroundPass {
    /// The pipeline for `shared`'s targets.
    pub fn new(device: &wgpu::Device, shared: &Shared) -> Self {
        let pipeline = shared.pipeline(
            device,
            PipelineSpec {
                label: "background",
                layout: &shared.scene_pipeline_layout,
                vs: "vs_background",
                fs: "fs_background",
                buffers: &[],
                cull: None,
                depth_compare: Some(wgpu::CompareFunction::Always),
                samples: shared.sample_count,
            },
        );
        Self { pipeline }
    }

    /// Records the background into `pass` with `scene` as group 0.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, scene: &wgpu::BindGroup) {
        pass.set_bind_group(0, scene, &[]);
        pass.set_pipeline(&self.pipeline);
        pass.draw(0..3, 0..1);
    }
}
