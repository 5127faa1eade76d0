//! The studio's 3-D view drawn straight into egui's window pass (a paint callback) against the
//! same view drawn into a texture of its own and shown as an image.

use pirouette::render::required_limits;
use pirouette::studio::viewport::window_depth_format;

use super::{HUMAN_POSE, SIZE, load, posed, read_texture, standing_floor_y_m};

/// The window's clear colour in [`studio_frame`]: magenta, which nothing in the scene is.
const WINDOW_CLEAR: wgpu::Color = wgpu::Color {
    r: 1.0,
    g: 0.0,
    b: 1.0,
    a: 1.0,
};

/// One frame of an egui window of `SIZE` showing `viewport` over all of it, drawn the way eframe
/// draws the studio's window: egui's pass (cleared to [`WINDOW_CLEAR`], with a depth buffer of
/// [`window_depth_format`] that egui does not clear: it starts at 0, the nearest, which hides
/// everything drawn unless the view resets its rectangle) into a `Bgra8Unorm` texture, X11's
/// usual window format. Returns the window's bytes (BGRA) and whether the view came as a paint
/// callback.
fn studio_frame(
    rs: &eframe::egui_wgpu::RenderState,
    viewport: &mut pirouette::studio::viewport::Viewport,
    scene: &pirouette::studio::viewport::ViewScene<'_>,
) -> (Vec<u8>, bool) {
    let ctx = egui::Context::default();
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(SIZE.x as f32, SIZE.y as f32),
        )),
        ..Default::default()
    };
    let output = ctx.run_ui(input, |ui| {
        egui::CentralPanel::no_frame().show(ui, |ui| {
            viewport.show(ui, Some(rs), scene);
        });
    });
    let callback = output
        .shapes
        .iter()
        .any(|s| matches!(s.shape, egui::Shape::Callback(_)));
    let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);
    let screen = eframe::egui_wgpu::ScreenDescriptor {
        size_in_pixels: [SIZE.x, SIZE.y],
        pixels_per_point: output.pixels_per_point,
    };
    let texture = |label, format| {
        rs.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: SIZE.x,
                height: SIZE.y,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    };
    let window = texture("window", rs.target_format);
    let depth = texture("window depth", window_depth_format());
    let (window_view, depth_view) = (
        window.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    let mut renderer = rs.renderer.write();
    let mut textures = output.textures_delta;
    for (id, deltas) in &textures.set {
        for delta in deltas {
            renderer.update_texture(&rs.device, &rs.queue, *id, delta);
        }
    }
    let mut encoder = rs.device.create_command_encoder(&Default::default());
    let user = renderer.update_buffers(&rs.device, &rs.queue, &mut encoder, &jobs, &screen);
    {
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &window_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(WINDOW_CLEAR),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            })
            .forget_lifetime();
        renderer.render(&mut pass, &jobs, &screen);
    }
    rs.queue.submit(user.into_iter().chain([encoder.finish()]));
    for id in &textures.free {
        renderer.free_texture(id);
    }
    textures.clear();
    drop(renderer);
    (read_texture(&rs.device, &rs.queue, &window), callback)
}

/// The studio's 3-D view drawn straight into the window's egui pass (a paint callback, as the
/// studio draws it at one sample a pixel and full resolution) is the picture the view draws into
/// a texture of its own and egui shows as an image: every channel of every pixel within one
/// level, the background filled in where the window was cleared, the body there.
#[test]
fn the_view_drawn_in_the_window_is_the_view_drawn_as_an_image() {
    use pirouette::studio::viewport::{ViewScene, Viewport};
    let mut setup = eframe::egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.device_descriptor = std::sync::Arc::new(|adapter| wgpu::DeviceDescriptor {
        required_limits: required_limits(adapter),
        ..Default::default()
    });
    // egui's renderer as the studio's window has it: a depth buffer, no dithering, and (made
    // again for it) X11's window format.
    let options = eframe::egui_wgpu::RendererOptions {
        depth_stencil_format: Some(window_depth_format()),
        dithering: false,
        ..Default::default()
    };
    let mut rs = egui_kittest::wgpu::create_render_state(
        eframe::egui_wgpu::WgpuSetup::CreateNew(setup),
        options,
    );
    rs.target_format = wgpu::TextureFormat::Bgra8Unorm;
    rs.renderer = std::sync::Arc::new(egui::mutex::RwLock::new(eframe::egui_wgpu::Renderer::new(
        &rs.device,
        rs.target_format,
        options,
    )));

    let (model, _) = load("human");
    let skeleton = &model.skeleton;
    let posed = posed(&model, HUMAN_POSE);
    let fixed = [skeleton.root()];
    let scene = ViewScene {
        skeleton,
        positions: &posed.positions,
        rotations: &posed.rotations,
        floor_y_m: standing_floor_y_m(skeleton, &posed),
        fixed: &fixed,
        dragging: None,
        interactive: false,
        fix_key: false,
        time_s: None,
        marks: &[],
    };
    let draw = |window_depth| {
        let mut viewport = Viewport::default();
        viewport.window_depth = window_depth;
        viewport.look_from(skeleton, 0.5);
        studio_frame(&rs, &mut viewport, &scene)
    };
    let (image, as_image) = draw(None);
    let (window, as_callback) = draw(Some(window_depth_format()));
    assert!(
        !as_image && as_callback,
        "the two ways were not the ones asked for"
    );

    let worst = image
        .iter()
        .zip(&window)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap();
    let differing = image
        .chunks_exact(4)
        .zip(window.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        worst <= 1,
        "drawn in the window, {differing} pixels differ from the image, by up to {worst} levels"
    );
    // The top-left corner is above the floor's horizon: the background, not the window's clear.
    let [r, g, b] = pirouette::render::gpu::BACKGROUND
        .map(|c| (pirouette::render::gpu::encode_srgb(c) * 255.0).round() as i16);
    let corner = &window[..4];
    let (cb, cg, cr) = (corner[0] as i16, corner[1] as i16, corner[2] as i16);
    assert!(
        (cr - r).abs() <= 1 && (cg - g).abs() <= 1 && (cb - b).abs() <= 1,
        "the view's corner is {corner:?} (BGRA), not the background {:?}",
        [b, g, r]
    );
    let magenta = window
        .chunks_exact(4)
        .filter(|p| p[0] > 200 && p[1] < 50 && p[2] > 200)
        .count();
    assert_eq!(magenta, 0, "the window's clear shows through the view");
    // The body: warm pixels, red well above blue, a good share of the picture.
    let body = window
        .chunks_exact(4)
        .filter(|p| i16::from(p[2]) > i16::from(p[0]) + 40)
        .count();
    assert!(
        body > (SIZE.x * SIZE.y / 50) as usize,
        "only {body} pixels of skin in the view"
    );
}
