//! The 3-D viewport and the thumbnails: the scene drawn by [`crate::render`] on eframe's wgpu
//! device, straight into the window's egui pass through a paint callback (or, with MSAA or a
//! reduced resolution, into a texture shown as an egui image; thumbnails always so); orbit/zoom/
//! pan; hovering and picking joints; turning a left-drag on a joint into drag targets on the plane
//! facing the camera.
//!
//! Touch this for how the view looks or answers the mouse. Mouse: left-drag a joint to pose,
//! click a joint (or hover it and press F) to fix/unfix it, left-drag empty space to orbit,
//! right- or middle-drag (or Shift + left) to pan, scroll to zoom, Home to frame the model.
//! Without a wgpu device (a test harness without a GPU) the same scene is drawn as a stick figure
//! with egui's painter, and everything else works the same.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use egui::{Color32, Pos2, Rect, Sense, Stroke, TextureId, Vec2};
use glam::{Quat, UVec2, Vec3};

use super::posing::ray_plane;
use crate::pose::Pose;
use crate::render::camera::Follow;
use crate::render::mesh::BodyMesh;
use crate::render::{
    Camera, FloorMark, JOINT_COLOR, Renderer, RendererSettings, Scene, TextureTarget,
};
use crate::skeleton::{JointId, Skeleton};

/// Hovered joint's colour (linear RGB).
pub const HOVER_COLOR: [f32; 3] = [0.25, 0.75, 1.0];
/// Fixed joints' colour.
pub const FIXED_COLOR: [f32; 3] = [0.95, 0.18, 0.15];
/// The dragged joint's colour.
pub const DRAG_COLOR: [f32; 3] = [0.25, 0.95, 0.35];

/// What the mouse did in the viewport this frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ViewEvent {
    /// A left-drag started on this joint.
    BeginDrag(JointId),
    /// The dragged joint's target this frame (world, metres).
    DragTo(Vec3),
    /// The drag ended.
    EndDrag,
    /// Fix or unfix this joint.
    ToggleFix(JointId),
}

/// The pose to show and how to mark its joints.
pub struct ViewScene<'a> {
    /// The skeleton.
    pub skeleton: &'a Skeleton,
    /// World joint positions, metres.
    pub positions: &'a [Vec3],
    /// World joint rotations.
    pub rotations: &'a [Quat],
    /// The floor's height, metres.
    pub floor_y_m: f32,
    /// Joints fixed in place.
    pub fixed: &'a [JointId],
    /// The joint being dragged.
    pub dragging: Option<JointId>,
    /// Whether joints can be picked and dragged (posing).
    pub interactive: bool,
    /// Whether F over a joint fixes it (posing; while dancing F plays a posture).
    pub fix_key: bool,
    /// The song time the pose is at, while dancing (the camera follows the dancer then).
    pub time_s: Option<f64>,
    /// Marks on the floor: the stage's edges and the footprints.
    pub marks: &'a [FloorMark],
}

/// A texture rendered into and the id egui shows it by.
struct ShownTexture {
    target: TextureTarget,
    id: TextureId,
}

/// The plane a dragged joint moves on: through where it was grabbed, facing the camera.
#[derive(Clone, Copy, Debug)]
struct DragPlane {
    point: Vec3,
    normal: Vec3,
}

struct GpuView {
    skeleton_name: String,
    joint_count: usize,
    samples: u32,
    /// Pixels a metre the body's skin is tessellated for ([`BodyMesh::for_view`]).
    mesh_px_per_m: f32,
    /// Shared with the frame's paint callback when the view is drawn in the window's pass.
    renderer: Arc<Mutex<Renderer>>,
    /// The view's own texture; `None` when drawn in the window's pass.
    texture: Option<ShownTexture>,
}

/// Paints the 3-D view inside egui's own render pass (the window's), with the renderer as
/// [`Viewport::show`] last prepared it: the background, which also resets the rectangle's depth
/// (the window's depth is never cleared: egui does not use it), then the scene. egui sets the
/// pass's viewport to the view's rectangle and its scissor to the clip.
struct WindowPaint(Arc<Mutex<Renderer>>);

impl eframe::egui_wgpu::CallbackTrait for WindowPaint {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        _resources: &eframe::egui_wgpu::CallbackResources,
    ) {
        let renderer = lock(&self.0);
        renderer.paint_background(pass);
        renderer.paint(pass);
    }
}

/// The renderer behind `m`, even if a panic elsewhere poisoned the lock (it holds no invariant
/// a half-done frame could break: the next prepare rewrites every buffer).
fn lock(m: &Mutex<Renderer>) -> std::sync::MutexGuard<'_, Renderer> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The viewport's camera, hover and GPU resources.
pub struct Viewport {
    /// The camera.
    pub camera: Camera,
    /// Samples per pixel of the 3-D view (1, or 4 for smoother edges; software GPUs pay 4×).
    pub samples: u32,
    /// Resolution of the 3-D view relative to the screen's (1: full; ½ costs a software GPU a
    /// quarter, shown a little soft).
    pub render_scale: f32,
    /// The depth format of the window's egui pass, when it has one (the studio asks eframe
    /// for [`window_depth_format`]). With it, one sample a pixel and full resolution, the view is
    /// drawn straight into the window through egui's paint callback; else into a texture of its
    /// own that egui shows as an image, which costs a software rasteriser a second pass over
    /// every pixel of the view.
    pub window_depth: Option<wgpu::TextureFormat>,
    /// The joint under the mouse.
    pub hovered: Option<JointId>,
    /// Where the view was last drawn, points.
    pub rect: Rect,
    /// Whether the camera follows the dancer over the floor while dancing.
    pub follow_dancer: bool,
    /// Whether the stage and the footprints are drawn on the floor.
    pub show_marks: bool,
    /// The dancer's hips followed, and how far the camera has moved after them since it was
    /// last framed (`x`, `z`), metres.
    follow: Follow,
    followed_m: glam::Vec2,
    framed: Option<String>,
    drag_plane: Option<DragPlane>,
    gpu: Option<GpuView>,
}

impl Default for Viewport {
    fn default() -> Self {
        Self {
            camera: Camera {
                target: Vec3::new(0.0, 1.0, 0.0),
                yaw_rad: 0.5,
                pitch_rad: 0.2,
                distance_m: 4.0,
                fov_y_rad: 32f32.to_radians(),
                viewport_px: UVec2::new(800, 600),
            },
            samples: 1,
            render_scale: 1.0,
            window_depth: None,
            hovered: None,
            rect: Rect::NOTHING,
            follow_dancer: true,
            show_marks: true,
            follow: Follow::new(),
            followed_m: glam::Vec2::ZERO,
            framed: None,
            drag_plane: None,
            gpu: None,
        }
    }
}

impl Viewport {
    /// Frames `skeleton` (keeping the yaw).
    pub fn frame(&mut self, skeleton: &Skeleton) {
        let size = self.camera.viewport_px;
        self.camera = Camera::framing(skeleton, size, self.camera.yaw_rad);
        self.framed = Some(skeleton.name().to_owned());
        self.followed_m = glam::Vec2::ZERO;
    }

    /// Looks from `yaw_rad` (0: the front), framing the model.
    pub fn look_from(&mut self, skeleton: &Skeleton, yaw_rad: f32) {
        self.camera.yaw_rad = yaw_rad;
        self.frame(skeleton);
    }

    /// Where `point` appears on screen (points), as last drawn.
    pub fn screen_pos(&self, point: Vec3) -> Option<Pos2> {
        self.camera
            .project(point)
            .map(|p| self.rect.min + Vec2::new(p.x, p.y))
    }

    /// Draws the scene in all of `ui`'s room and answers the mouse.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        render_state: Option<&eframe::egui_wgpu::RenderState>,
        scene: &ViewScene<'_>,
    ) -> Vec<ViewEvent> {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.rect = rect;
        let size_pt = rect.size().max(Vec2::splat(1.0));
        self.camera.viewport_px = UVec2::new(size_pt.x as u32, size_pt.y as u32).max(UVec2::ONE);
        if self.framed.as_deref() != Some(scene.skeleton.name()) {
            self.frame(scene.skeleton);
        }
        if let Some(time_s) = scene.time_s.filter(|_| self.follow_dancer) {
            // The hips' travel from where they stand at rest, followed smoothly; the camera
            // moves by the change, so a pan of the user's own stays.
            let root = scene.skeleton.root().index();
            let (hips, rest) = (scene.positions[root], scene.skeleton.rest_positions()[root]);
            let now = self
                .follow
                .update(glam::Vec2::new(hips.x - rest.x, hips.z - rest.z), time_s);
            self.camera = self.camera.moved_by(now - self.followed_m);
            self.followed_m = now;
        }
        let mut events = Vec::new();
        let local = |p: Pos2| glam::Vec2::new(p.x - rect.min.x, p.y - rect.min.y);
        let radii: Vec<f32> = scene
            .skeleton
            .ids()
            .map(|id| pick_ball_radius_m(scene.skeleton, id))
            .collect();

        // Hover and picking.
        self.hovered = if scene.interactive && scene.dragging.is_none() {
            response
                .hover_pos()
                .and_then(|p| pick_near(&self.camera, local(p), scene.positions, &radii))
        } else {
            None
        };
        let (shift, scroll, keys_f, key_home) = ui.input(|i| {
            (
                i.modifiers.shift,
                i.smooth_scroll_delta.y,
                i.key_pressed(egui::Key::F),
                i.key_pressed(egui::Key::Home),
            )
        });
        if key_home {
            self.frame(scene.skeleton);
        }
        if keys_f
            && let Some(j) = self.hovered
            && scene.fix_key
        {
            events.push(ViewEvent::ToggleFix(j));
        }
        if response.clicked()
            && let Some(j) = self.hovered
        {
            events.push(ViewEvent::ToggleFix(j));
        }

        // Dragging: a joint, else the camera.
        let primary = response.dragged_by(egui::PointerButton::Primary) && !shift;
        if response.drag_started_by(egui::PointerButton::Primary) && !shift && scene.interactive {
            let origin = ui.input(|i| i.pointer.press_origin()).map(local);
            if let Some(o) = origin
                && let Some(j) = pick_near(&self.camera, o, scene.positions, &radii)
            {
                let forward = (self.camera.target - self.camera.eye()).normalize_or(-Vec3::Z);
                self.drag_plane = Some(DragPlane {
                    point: scene.positions[j.index()],
                    normal: forward,
                });
                events.push(ViewEvent::BeginDrag(j));
            }
        }
        if let Some(DragPlane { point, normal }) = self.drag_plane {
            if primary {
                if let Some(p) = response.interact_pointer_pos().or(response.hover_pos()) {
                    let (origin, dir) = self.camera.ray(local(p));
                    if let Some(target) = ray_plane(origin, dir, point, normal) {
                        events.push(ViewEvent::DragTo(target));
                    }
                }
                ui.ctx().request_repaint();
            } else {
                self.drag_plane = None;
                events.push(ViewEvent::EndDrag);
            }
        } else if primary {
            let d = response.drag_delta();
            self.camera.yaw_rad -= d.x * 0.01;
            self.camera.pitch_rad = (self.camera.pitch_rad + d.y * 0.01).clamp(-1.4, 1.5);
        }
        let pan = response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (response.dragged_by(egui::PointerButton::Primary) && shift);
        if pan {
            let d = response.drag_delta();
            let eye = self.camera.eye();
            let forward = (self.camera.target - eye).normalize_or(-Vec3::Z);
            let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
            let up = right.cross(forward);
            let metres_per_pt =
                2.0 * self.camera.distance_m * (0.5 * self.camera.fov_y_rad).tan() / size_pt.y;
            self.camera.target += (-right * d.x + up * d.y) * metres_per_pt;
        }
        if response.hovered() && scroll != 0.0 {
            self.camera.distance_m =
                (self.camera.distance_m * (-scroll * 0.002).exp()).clamp(0.1, 200.0);
        }

        // Drawing.
        let colors = self.joint_colors(scene);
        let painter = ui.painter_at(rect);
        match render_state {
            Some(rs) => {
                let ppp = ui.ctx().pixels_per_point() * self.render_scale.clamp(0.25, 1.0);
                let px = UVec2::new(
                    (size_pt.x * ppp).round() as u32,
                    (size_pt.y * ppp).round() as u32,
                )
                .max(UVec2::ONE);
                match self.render_gpu(rs, scene, &colors, px) {
                    Drawn::Texture(texture) => painter.image(
                        texture,
                        rect,
                        Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                        Color32::WHITE,
                    ),
                    Drawn::InWindow(renderer) => {
                        painter.add(eframe::egui_wgpu::Callback::new_paint_callback(
                            rect,
                            WindowPaint(renderer),
                        ))
                    }
                };
            }
            None => draw_stick_figure(&painter, rect, &self.camera, scene, &colors),
        }
        if let Some(j) = self.hovered {
            let name = &scene.skeleton.joint(j).name;
            if let Some(p) = self.camera.project(scene.positions[j.index()]) {
                let at = rect.min + Vec2::new(p.x, p.y) + Vec2::new(12.0, -18.0);
                painter.text(
                    at,
                    egui::Align2::LEFT_BOTTOM,
                    name,
                    egui::FontId::proportional(13.0),
                    Color32::from_rgb(200, 230, 255),
                );
            }
        }
        events
    }

    fn joint_colors(&self, scene: &ViewScene<'_>) -> Vec<[f32; 3]> {
        let mut colors = vec![JOINT_COLOR; scene.skeleton.len()];
        for j in scene.fixed {
            colors[j.index()] = FIXED_COLOR;
        }
        if let Some(j) = self.hovered {
            colors[j.index()] = HOVER_COLOR;
        }
        if let Some(j) = scene.dragging {
            colors[j.index()] = DRAG_COLOR;
        }
        colors
    }

    /// Where the view is drawn with `rs` and this frame's settings: `Some(depth format)` when
    /// straight into the window's pass.
    fn in_window(&self, rs: &eframe::egui_wgpu::RenderState) -> Option<wgpu::TextureFormat> {
        // The shaders write sRGB-encoded bytes, so the window must not encode them again.
        self.window_depth.filter(|_| {
            self.samples == 1 && self.render_scale >= 1.0 && !rs.target_format.is_srgb()
        })
    }

    fn render_gpu(
        &mut self,
        rs: &eframe::egui_wgpu::RenderState,
        scene: &ViewScene<'_>,
        colors: &[[f32; 3]],
        px: UVec2,
    ) -> Drawn {
        let in_window = self.in_window(rs);
        let stale = self.gpu.as_ref().is_none_or(|g| {
            g.skeleton_name != scene.skeleton.name()
                || g.joint_count != scene.skeleton.len()
                || g.samples != self.samples
                || g.texture.is_none() != in_window.is_some()
        });
        if stale {
            if let Some(shown) = self.gpu.take().and_then(|old| old.texture) {
                rs.renderer.write().free_texture(&shown.id);
            }
            let settings = match in_window {
                Some(depth_format) => RendererSettings {
                    color_format: rs.target_format,
                    depth_format,
                    sample_count: 1,
                    show_joints: true,
                    floor_apart: false,
                },
                None => TextureTarget::renderer_settings(self.samples, true),
            };
            let renderer = Renderer::new(&rs.device, scene.skeleton, settings);
            let texture = in_window.is_none().then(|| {
                let target = TextureTarget::new(&rs.device, px, self.samples);
                let id = rs.renderer.write().register_native_texture(
                    &rs.device,
                    target.view(),
                    wgpu::FilterMode::Linear,
                );
                ShownTexture { target, id }
            });
            self.gpu = Some(GpuView {
                skeleton_name: scene.skeleton.name().to_owned(),
                joint_count: scene.skeleton.len(),
                samples: self.samples,
                mesh_px_per_m: f32::INFINITY,
                renderer: Arc::new(Mutex::new(renderer)),
                texture,
            });
        }
        let gpu = self.gpu.as_mut().expect("made above");
        if let Some(ShownTexture { target, id }) = &mut gpu.texture
            && target.size_px() != px
        {
            *target = TextureTarget::new(&rs.device, px, self.samples);
            rs.renderer.write().update_egui_texture_from_wgpu_texture(
                &rs.device,
                target.view(),
                wgpu::FilterMode::Linear,
                *id,
            );
        }
        let mut renderer = lock(&gpu.renderer);
        // The skin tessellated for the most pixels a metre the body shows from here (its
        // nearest point, within its size of the root): finer as soon as zooming in needs it,
        // coarser once zooming out leaves a third of it, with headroom so a scroll does not
        // rebuild it every frame.
        let mut camera = self.camera;
        camera.viewport_px = px;
        let root = scene.positions.first().copied().unwrap_or(Vec3::ZERO);
        let nearest_m = (camera.eye() - root).length() - scene.skeleton.size_m();
        let needed = camera.px_per_m_at(nearest_m.max(0.05 * camera.distance_m));
        if needed > gpu.mesh_px_per_m || needed < gpu.mesh_px_per_m / 3.0 {
            gpu.mesh_px_per_m = 1.5 * needed;
            renderer.set_mesh(
                &rs.device,
                BodyMesh::for_view(scene.skeleton, gpu.mesh_px_per_m),
            );
        }
        for (i, c) in colors.iter().enumerate() {
            renderer.set_joint_color(JointId(i as u16), *c);
        }
        renderer.set_floor_marks(if self.show_marks { scene.marks } else { &[] });
        let s = Scene {
            positions: scene.positions,
            rotations: scene.rotations,
            floor_y_m: scene.floor_y_m,
        };
        match &gpu.texture {
            Some(ShownTexture { target, id }) => {
                target.render(&rs.device, &rs.queue, &mut renderer, &s, &self.camera);
                Drawn::Texture(*id)
            }
            None => {
                // The buffers are written now and reach the GPU with egui's submission, ahead
                // of the pass the callback paints in.
                renderer.prepare(&rs.queue, &s, &camera);
                drop(renderer);
                Drawn::InWindow(Arc::clone(&gpu.renderer))
            }
        }
    }
}

/// How [`Viewport::show`]'s frame of the 3-D view reaches the screen.
enum Drawn {
    /// Rendered into this texture, to show as an image.
    Texture(TextureId),
    /// Prepared in this renderer, to paint in the window's pass ([`WindowPaint`]).
    InWindow(Arc<Mutex<Renderer>>),
}

/// Bits of depth the studio asks eframe for (`NativeOptions::depth_buffer`), for the 3-D view to
/// draw with when it draws straight into the window ([`Viewport::window_depth`]); egui itself
/// never tests or writes it.
pub const WINDOW_DEPTH_BITS: u8 = 32;

/// The depth format eframe gives the window for [`WINDOW_DEPTH_BITS`] (egui-wgpu's own table).
pub fn window_depth_format() -> wgpu::TextureFormat {
    eframe::egui_wgpu::depth_format_from_bits(WINDOW_DEPTH_BITS, 0)
        .expect("egui-wgpu has a depth format for WINDOW_DEPTH_BITS")
}

/// Cursor distance, points, within which a joint is picked even off its ball.
pub const PICK_SLOP_PT: f32 = 16.0;

/// The joint nearest `cursor` (points from the view's corner) on screen: one whose ball covers
/// the cursor, or whose centre is within [`PICK_SLOP_PT`]; of several, the one whose centre is
/// nearest relative to its reach, the nearer to the camera on ties.
pub fn pick_near(
    camera: &Camera,
    cursor: glam::Vec2,
    positions: &[Vec3],
    radii_m: &[f32],
) -> Option<JointId> {
    let pt_per_m = camera.viewport_px.y as f32 / (2.0 * (0.5 * camera.fov_y_rad).tan());
    let eye = camera.eye();
    let mut best: Option<(f32, f32, usize)> = None;
    for (i, (&p, &r)) in positions.iter().zip(radii_m).enumerate() {
        let Some(q) = camera.project(p) else {
            continue;
        };
        let depth = (p - eye).length().max(1e-3);
        let reach = (r * pt_per_m / depth).max(PICK_SLOP_PT);
        let d = q.distance(cursor);
        if d <= reach {
            let score = d / reach;
            if best.is_none_or(|(s, z, _)| score < s - 1e-3 || (score <= s + 1e-3 && depth < z)) {
                best = Some((score, depth, i));
            }
        }
    }
    best.map(|(_, _, i)| JointId(i as u16))
}

/// The pickable radius of every joint, metres.
pub fn pick_radii_m(skeleton: &Skeleton) -> Vec<f32> {
    skeleton
        .ids()
        .map(|id| pick_ball_radius_m(skeleton, id))
        .collect()
}

/// The ball picked around a joint (what the renderer draws, at least a couple of centimetres).
fn pick_ball_radius_m(skeleton: &Skeleton, id: JointId) -> f32 {
    (0.45 * skeleton.joint(id).radius_m * 1.6).clamp(0.012, 0.035)
}

fn to_color(rgb: [f32; 3]) -> Color32 {
    let c = |v: f32| (crate::render::renderer::encode_srgb(v) * 255.0).round() as u8;
    Color32::from_rgb(c(rgb[0]), c(rgb[1]), c(rgb[2]))
}

/// The scene as lines and dots with egui's painter (no GPU): floor grid, bones, joints.
pub fn draw_stick_figure(
    painter: &egui::Painter,
    rect: Rect,
    camera: &Camera,
    scene: &ViewScene<'_>,
    colors: &[[f32; 3]],
) {
    let bg = crate::render::renderer::BACKGROUND;
    painter.rect_filled(rect, 0.0, to_color(bg));
    let to_screen = |p: Vec3| camera.project(p).map(|q| rect.min + Vec2::new(q.x, q.y));
    // Floor grid around the root.
    let centre = scene.positions.first().copied().unwrap_or(Vec3::ZERO);
    let step = crate::render::renderer::grid_step_m(scene.skeleton.size_m());
    let grid = Stroke::new(1.0, Color32::from_rgb(45, 52, 64));
    for i in -6..=6 {
        let o = i as f32 * step;
        let cx = (centre.x / step).round() * step;
        let cz = (centre.z / step).round() * step;
        let y = scene.floor_y_m;
        let lines = [
            (
                Vec3::new(cx + o, y, cz - 6.0 * step),
                Vec3::new(cx + o, y, cz + 6.0 * step),
            ),
            (
                Vec3::new(cx - 6.0 * step, y, cz + o),
                Vec3::new(cx + 6.0 * step, y, cz + o),
            ),
        ];
        for (a, b) in lines {
            if let (Some(a), Some(b)) = (to_screen(a), to_screen(b)) {
                painter.line_segment([a, b], grid);
            }
        }
    }
    let px_per_m = rect.height() / (2.0 * camera.distance_m * (0.5 * camera.fov_y_rad).tan());
    for id in scene.skeleton.ids().skip(1) {
        let parent = scene.skeleton.parent(id).expect("not the root");
        if let (Some(a), Some(b)) = (
            to_screen(scene.positions[parent.index()]),
            to_screen(scene.positions[id.index()]),
        ) {
            let w = (scene.skeleton.joint(id).radius_m * px_per_m * 1.2).clamp(1.5, 14.0);
            painter.line_segment([a, b], Stroke::new(w, Color32::from_rgb(150, 160, 180)));
        }
    }
    for id in scene.skeleton.ids() {
        if let Some(p) = to_screen(scene.positions[id.index()]) {
            let r = (pick_ball_radius_m(scene.skeleton, id) * px_per_m).clamp(2.0, 9.0);
            painter.circle_filled(p, r, to_color(colors[id.index()]));
        }
    }
}

/// Thumbnails of poses (postures, models), rendered once each on the GPU and kept.
#[derive(Default)]
pub struct Thumbnails {
    /// The GPU they are rendered on; none: stick figures.
    render_state: Option<eframe::egui_wgpu::RenderState>,
    renderers: HashMap<String, Renderer>,
    images: HashMap<String, ShownTexture>,
    /// Thumbnails still to render this frame (a few per frame keep the first frame quick).
    budget: usize,
}

/// Side of a thumbnail, pixels.
pub const THUMBNAIL_PX: u32 = 96;

impl Thumbnails {
    /// Thumbnails rendered with `render_state`'s device (none: drawn as stick figures).
    pub fn new(render_state: Option<eframe::egui_wgpu::RenderState>) -> Self {
        Self {
            render_state,
            ..Self::default()
        }
    }

    /// Allows `n` more renders this frame.
    pub fn new_frame(&mut self, n: usize) {
        self.budget = n;
    }

    /// Forgets every thumbnail whose key starts with `prefix` (a posture changed).
    pub fn forget(&mut self, prefix: &str) {
        let rs = self.render_state.as_ref();
        let keys: Vec<String> = self
            .images
            .keys()
            .filter(|k| k.starts_with(prefix))
            .cloned()
            .collect();
        for k in keys {
            if let Some(ShownTexture { id, .. }) = self.images.remove(&k)
                && let Some(rs) = rs
            {
                rs.renderer.write().free_texture(&id);
            }
        }
    }

    /// Shows the thumbnail `key` of `pose` on `skeleton` in `ui` (`size` points square):
    /// rendered on the GPU (once), else a stick figure.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        key: &str,
        skeleton: &Skeleton,
        pose: &Pose,
        size: f32,
    ) -> egui::Response {
        let (rect, response) = ui.allocate_exact_size(Vec2::splat(size), Sense::click());
        if !ui.is_rect_visible(rect) {
            return response;
        }
        let rs = self.render_state.as_ref();
        let n = skeleton.len();
        if let (Some(_), Some(ShownTexture { id, .. })) = (rs, self.images.get(key)) {
            // Rendered before: nothing to pose.
            ui.painter_at(rect).image(
                *id,
                rect,
                Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                Color32::WHITE,
            );
            return response;
        }
        let (mut positions, mut rotations) = (vec![Vec3::ZERO; n], vec![Quat::IDENTITY; n]);
        pose.forward_kinematics(skeleton, &mut positions, &mut rotations);
        let mut camera = Camera::framing(skeleton, UVec2::splat(THUMBNAIL_PX), 0.45);
        let floor_y_m = skeleton
            .rest_positions()
            .iter()
            .map(|p| p.y)
            .fold(f32::INFINITY, f32::min)
            .min(0.0);
        let painter = ui.painter_at(rect);
        match rs {
            Some(rs) => {
                if !self.images.contains_key(key) {
                    if self.budget == 0 {
                        painter.rect_filled(rect, 4.0, Color32::from_rgb(20, 22, 28));
                        ui.ctx().request_repaint();
                        return response;
                    }
                    self.budget -= 1;
                    let renderer = self
                        .renderers
                        .entry(format!("{}/{n}", skeleton.name()))
                        .or_insert_with(|| {
                            Renderer::new(
                                &rs.device,
                                skeleton,
                                TextureTarget::renderer_settings(4, false),
                            )
                        });
                    let target = TextureTarget::new(&rs.device, UVec2::splat(THUMBNAIL_PX), 4);
                    let scene = Scene {
                        positions: &positions,
                        rotations: &rotations,
                        floor_y_m: 0.0,
                    };
                    target.render(&rs.device, &rs.queue, renderer, &scene, &camera);
                    let id = rs.renderer.write().register_native_texture(
                        &rs.device,
                        target.view(),
                        wgpu::FilterMode::Linear,
                    );
                    self.images
                        .insert(key.to_owned(), ShownTexture { target, id });
                }
                let id = &self.images[key].id;
                painter.image(
                    *id,
                    rect,
                    Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                    Color32::WHITE,
                );
            }
            None => {
                camera.viewport_px = UVec2::new(size as u32, size as u32);
                let scene = ViewScene {
                    skeleton,
                    positions: &positions,
                    rotations: &rotations,
                    floor_y_m,
                    fixed: &[],
                    dragging: None,
                    interactive: false,
                    fix_key: false,
                    time_s: None,
                    marks: &[],
                };
                draw_stick_figure(&painter, rect, &camera, &scene, &vec![JOINT_COLOR; n]);
            }
        }
        response
    }
}
