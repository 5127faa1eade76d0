//! The renderer: one skeleton's body, its joint balls and the ground, drawn by the pieces in
//! `passes/`. [`Renderer::prepare`] writes a pose, a camera and the floor's contact shadow into
//! their buffers; [`Renderer::paint`] records the draws into a render pass that someone else owns
//! (the split an egui-wgpu paint callback needs).
//!
//! Touch this to change what is drawn in which order, or to add a piece to the scene (its
//! pipelines and buffers go in a struct of its own in `passes/`). It knows nothing about
//! surfaces: the offscreen target ([`super::Offscreen`]) and the studio's view texture
//! ([`super::TextureTarget`]) each bring their own pass, colour format, depth format and sample
//! count. Every pipeline is created once in [`Renderer::new`]; per frame only buffers are written
//! (bone matrices, the shadow map, joint balls, floor marks, the frame uniform).

use glam::{IVec2, UVec2, Vec2, Vec3};

use super::camera::Camera;
use super::gpu::{background_clear, begin_pass};
use super::mesh::BodyMesh;
use super::passes::Shared;
use super::passes::background::BackgroundPass;
use super::passes::balls::JointBalls;
use super::passes::body::BodyPass;
use super::passes::composite::CompositePass;
use super::passes::frame::FrameBindings;
use super::passes::ground::GroundPass;
use super::passes::marks::MarksPass;
use super::scene::{FloorMark, Scene};
use crate::skeleton::{JointId, Skeleton};

// The look's colours and the grid's spacing, where the studio's stick figure finds them.
pub use super::gpu::{BACKGROUND, encode_srgb};
pub use super::passes::ground::grid_step_m;

/// What the renderer draws into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RendererSettings {
    /// Colour target format: a plain 8-bit format (`Rgba8Unorm`), which the shaders fill with
    /// sRGB-encoded colour.
    pub color_format: wgpu::TextureFormat,
    /// Depth target format.
    pub depth_format: wgpu::TextureFormat,
    /// Samples per pixel (1, or 4 for MSAA).
    pub sample_count: u32,
    /// Whether joints are drawn as balls over the body (for posing), not hidden inside it.
    pub show_joints: bool,
    /// Whether the floor is drawn apart from the body: in a pass of its own with one sample a
    /// pixel and no depth ([`Renderer::paint_floor`]), the body into a multisampled target just
    /// around it ([`Renderer::paint_body`]), laid over the floor by [`Renderer::paint_composite`].
    /// On a software rasteriser MSAA costs every pixel of the target four samples' depth tests
    /// and stores, so the floor, most of the picture and smooth by itself, is better off without.
    /// Else [`Renderer::paint`] draws everything into one pass of `sample_count` samples.
    pub floor_apart: bool,
}

/// Colour of a joint's ball (linear RGB): a warm gold that stands out from every body.
pub const JOINT_COLOR: [f32; 3] = [0.95, 0.72, 0.20];

/// Draws one skeleton's body; see the module doc.
pub struct Renderer {
    skeleton: Skeleton,
    settings: RendererSettings,
    frame: FrameBindings,
    body: BodyPass,
    balls: JointBalls,
    ground: GroundPass,
    marks: MarksPass,
    /// The marks drawn on the floor from the next prepare on.
    floor_marks: Vec<FloorMark>,
    /// With [`RendererSettings::floor_apart`]: lays the body's image over the floor.
    composite: Option<CompositePass>,
    background: BackgroundPass,
    /// Joint positions of the last prepared pose (for picking and the body's extent).
    positions: Vec<Vec3>,
    joint_colors: Vec<[f32; 3]>,
}

impl Renderer {
    /// Whether `device` can run the renderer: it reads the bone matrices from a storage buffer
    /// in the vertex stage.
    pub fn supported_by(device: &wgpu::Device) -> bool {
        device.limits().max_storage_buffers_per_shader_stage >= 1
    }

    /// Builds the body of `skeleton` and every pipeline for `settings`.
    pub fn new(device: &wgpu::Device, skeleton: &Skeleton, settings: RendererSettings) -> Self {
        Self::with_mesh(device, skeleton, BodyMesh::new(skeleton), settings)
    }

    /// The same with a given body (an imported character's own, see [`BodyMesh::from_skinned`]).
    pub fn with_mesh(
        device: &wgpu::Device,
        skeleton: &Skeleton,
        mesh: BodyMesh,
        settings: RendererSettings,
    ) -> Self {
        let n = skeleton.len();
        let shared = Shared::new(
            device,
            settings.color_format,
            settings.depth_format,
            settings.sample_count,
        );
        Self {
            frame: FrameBindings::new(device, &shared, n),
            body: BodyPass::new(device, &shared, skeleton, mesh),
            balls: JointBalls::new(device, &shared, n),
            ground: GroundPass::new(device, &shared, skeleton, settings.floor_apart),
            marks: MarksPass::new(device, &shared, settings.floor_apart),
            floor_marks: Vec::with_capacity(super::passes::marks::MAX_MARKS),
            composite: settings
                .floor_apart
                .then(|| CompositePass::new(device, &shared)),
            background: BackgroundPass::new(device, &shared),
            skeleton: skeleton.clone(),
            settings,
            positions: skeleton.rest_positions().to_vec(),
            joint_colors: vec![JOINT_COLOR; n],
        }
    }

    /// The skeleton drawn.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The settings the pipelines were made for.
    pub fn settings(&self) -> &RendererSettings {
        &self.settings
    }

    /// The body's skin (as built at rest).
    pub fn mesh(&self) -> &BodyMesh {
        self.body.mesh()
    }

    /// Draws `mesh`, a skin of the same skeleton (tessellated for another view, say), from now
    /// on; pipelines and everything else stay.
    pub fn set_mesh(&mut self, device: &wgpu::Device, mesh: BodyMesh) {
        self.body.set_mesh(device, &self.skeleton, mesh);
    }

    /// Radius of the ball drawn (and picked) at each joint, metres.
    pub fn joint_ball_radius_m(&self, id: JointId) -> f32 {
        ball_radius_m(self.body.mesh(), id.index())
    }

    /// Colours joint `id`'s ball (linear RGB) from the next [`Renderer::prepare`] on: the studio
    /// marks hovered, dragged and fixed joints.
    pub fn set_joint_color(&mut self, id: JointId, rgb: [f32; 3]) {
        self.joint_colors[id.index()] = rgb;
    }

    /// Every joint's ball back to [`JOINT_COLOR`].
    pub fn reset_joint_colors(&mut self) {
        self.joint_colors.fill(JOINT_COLOR);
    }

    /// Draws `marks` on the floor (footprints, the stage's edges) from the next
    /// [`Renderer::prepare`] on, until set again; at most 512 are drawn.
    pub fn set_floor_marks(&mut self, marks: &[FloorMark]) {
        self.floor_marks.clear();
        self.floor_marks.extend_from_slice(marks);
    }

    /// Writes `scene` seen by `camera` into the buffers [`Renderer::paint`] draws from.
    ///
    /// # Panics
    /// If the scene's joint count is not the skeleton's.
    pub fn prepare(&mut self, queue: &wgpu::Queue, scene: &Scene<'_>, camera: &Camera) {
        let n = self.skeleton.len();
        assert_eq!(scene.positions.len(), n, "one position per joint");
        assert_eq!(scene.rotations.len(), n, "one rotation per joint");
        self.positions.copy_from_slice(scene.positions);
        self.body.update(
            queue,
            &self.frame,
            self.skeleton.rest_positions(),
            scene.positions,
            scene.rotations,
        );
        let floor_y_m = scene.floor_y_m - self.body.mesh().sole_m(&self.skeleton);
        self.ground.update(
            queue,
            &self.skeleton,
            self.body.mesh(),
            scene.positions,
            floor_y_m,
        );
        self.marks.update(queue, &self.floor_marks);
        if self.settings.show_joints {
            let mesh = self.body.mesh();
            self.balls.update(
                queue,
                scene.positions,
                |i| ball_radius_m(mesh, i),
                &self.joint_colors,
            );
        }
        self.frame
            .write_view(queue, camera, self.ground.placement());
    }

    /// With the floor apart: makes the body's pass (as last prepared) draw the part of the
    /// `viewport_px` picture that starts `origin_px` from its top-left corner and is `size_px`
    /// large — the body's own target — and the composite lay it there.
    pub fn prepare_crop(
        &mut self,
        queue: &wgpu::Queue,
        viewport_px: UVec2,
        origin_px: IVec2,
        size_px: UVec2,
    ) {
        self.frame
            .write_crop(queue, viewport_px, origin_px, size_px);
    }

    /// The pixels of a `camera` picture the body (as last prepared) may cover: top-left corner
    /// and bottom-right corner (exclusive) of a ball around each joint that, with the bones
    /// between them, holds the skin ([`BodyMesh::reach_radii_m`]), grown by a quarter and two
    /// pixels; `None` if it lies behind the camera.
    pub fn body_rect_px(&self, camera: &Camera) -> Option<(IVec2, IVec2)> {
        super::camera::balls_rect_px(camera, &self.positions, self.body.reach_m())
    }

    /// The bind group [`Renderer::paint_composite`] reads the body's image from (`view`, a
    /// single-sample texture of the colour format); `None` unless the floor is apart.
    pub fn composite_bind_group(
        &self,
        device: &wgpu::Device,
        view: &wgpu::TextureView,
    ) -> Option<wgpu::BindGroup> {
        let composite = self.composite.as_ref()?;
        Some(composite.image_bind_group(device, view))
    }

    /// Records the scene's draws (as last prepared) into `pass`, whose targets match the
    /// [`RendererSettings`] (not floor apart).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        let scene = self.frame.picture_group();
        self.body.draw(pass, scene);
        // The floor after the body, so the body hides it early (cheap on software rasterisers).
        self.ground.draw(pass, scene);
        self.marks.draw(pass, scene);
        self.paint_balls(pass, scene);
    }

    /// Records [`Renderer::paint`]'s draws into a pass of their own that clears `color` to the
    /// background and `depth` to far. With `resolve`, `color` is the multisampled target
    /// resolved into it and its own samples are discarded; without, `color` keeps what was
    /// drawn.
    pub fn paint_cleared(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        resolve: Option<&wgpu::TextureView>,
        depth: &wgpu::TextureView,
    ) {
        let mut pass = begin_pass(
            encoder,
            "scene",
            color,
            resolve,
            background_clear(),
            Some(depth),
        );
        self.paint(&mut pass);
    }

    /// Fills `pass`'s viewport with the background and resets its depth to far, as clearing a
    /// target of its own would: for a pass that was not cleared for the scene, such as the
    /// studio's window, whose egui pass neither clears nor tests its depth. Record it before
    /// [`Renderer::paint`].
    pub fn paint_background(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.background.draw(pass, self.frame.picture_group());
    }

    /// With the floor apart: records the floor (as last prepared) into `pass`, one sample a
    /// pixel, no depth.
    pub fn paint_floor(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.ground.draw(pass, self.frame.picture_group());
        self.marks.draw(pass, self.frame.picture_group());
    }

    /// With the floor apart: records the body (and joint balls) into `pass`, whose targets are
    /// the body's own, cropped as [`Renderer::prepare_crop`] said.
    pub fn paint_body(&self, pass: &mut wgpu::RenderPass<'_>) {
        let scene = self.frame.body_group();
        self.body.draw(pass, scene);
        self.paint_balls(pass, scene);
    }

    /// With the floor apart: lays the body's image (`image`, from
    /// [`Renderer::composite_bind_group`]) over the floor in `pass`, within the crop.
    pub fn paint_composite(&self, pass: &mut wgpu::RenderPass<'_>, image: &wgpu::BindGroup) {
        if let Some(composite) = &self.composite {
            composite.draw(pass, self.frame.picture_group(), image);
        }
    }

    /// The joint balls, if shown, with `scene` as group 0.
    fn paint_balls(&self, pass: &mut wgpu::RenderPass<'_>, scene: &wgpu::BindGroup) {
        if self.settings.show_joints {
            self.balls.draw(pass, scene);
        }
    }

    /// The joint under the pixel `cursor_px` in the last prepared pose (its drawn ball, at least
    /// a couple of centimetres), nearest the camera.
    pub fn pick(&self, camera: &Camera, cursor_px: Vec2) -> Option<JointId> {
        let radii: Vec<f32> = self
            .skeleton
            .ids()
            .map(|id| self.joint_ball_radius_m(id))
            .collect();
        super::camera::pick(camera, cursor_px, &self.positions, &radii)
    }
}

/// Radius of the ball drawn (and picked) at joint `index` of a body of `mesh`, metres: under
/// half the body's thickness there, from 8 mm to 3 cm.
fn ball_radius_m(mesh: &BodyMesh, index: usize) -> f32 {
    (0.45 * mesh.joint_radii_m[index]).clamp(0.008, 0.03)
}
