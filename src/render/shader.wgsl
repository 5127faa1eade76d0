// The renderer's shaders: skinned bodies (capsules and double-sided blades), joint balls, the
// ground with its grid and soft contact shadow (a map `shadow.rs` computes), the body's image laid
// over a floor drawn apart, and the background. Each entry point belongs to one piece in
// `passes/`; touch this with it (the `Frame` layout must match `passes/frame.rs`'s
// `FrameUniform`). Colours are linear until `encode_srgb`: the colour target is a plain
// `Rgba8Unorm` texture holding sRGB-encoded bytes, which the shaders write. On a software
// rasteriser (lavapipe) a hardware sRGB target converts every sample of every pixel (4 with
// MSAA); here each pixel is encoded once. The MSAA resolve then averages encoded values, as older
// renderers did: an edge's blend leans a little towards the darker side.

struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // Unit directions towards the key, fill and rim lights (w unused).
    key_dir: vec4<f32>,
    fill_dir: vec4<f32>,
    rim_dir: vec4<f32>,
    // x: floor height (m), y: grid step (m), z: distance ahead of the centre, along `facing`,
    // at which the floor has faded (m), w: distance from the centre at which it has faded at the
    // sides (m).
    ground: vec4<f32>,
    // xyz: the point the ground fades around (and the shadow map's centre), w: half the side of
    // the floor's inner square, the shadow map's extent (m).
    ground_centre: vec4<f32>,
    // rgb: the background (fog) colour.
    fog: vec4<f32>,
    // With the floor apart, xy: the body's image's top-left corner in the picture, pixels (zw
    // unused).
    crop: vec4<f32>,
    // xy: the camera's facing along the floor, (x, z), a unit vector (zw unused).
    facing: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> bones: array<mat4x4<f32>>;
// The contact-shadow map over the floor's inner square (light factor), from `shadow.rs`.
@group(1) @binding(0) var shadow_map: texture_2d<f32>;
@group(1) @binding(1) var shadow_sampler: sampler;

const KEY_COLOUR: vec3<f32> = vec3<f32>(1.00, 0.94, 0.84);
const FILL_COLOUR: vec3<f32> = vec3<f32>(0.45, 0.55, 0.75);
const RIM_COLOUR: vec3<f32> = vec3<f32>(0.90, 0.95, 1.00);
const SKY: vec3<f32> = vec3<f32>(0.20, 0.23, 0.30);
const BOUNCE: vec3<f32> = vec3<f32>(0.09, 0.08, 0.07);

struct SurfaceOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

struct SkinIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
    @location(3) joints: vec2<u32>,
    @location(4) weight: f32,
};

@vertex
fn vs_skin(v: SkinIn) -> SurfaceOut {
    let m = bones[v.joints.x] * (1.0 - v.weight) + bones[v.joints.y] * v.weight;
    let world = (m * vec4<f32>(v.position, 1.0)).xyz;
    var out: SurfaceOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = (m * vec4<f32>(v.normal, 0.0)).xyz;
    out.colour = v.colour;
    return out;
}

struct BallIn {
    @location(0) unit: vec3<f32>,
    @location(5) centre_radius: vec4<f32>,
    @location(6) colour: vec4<f32>,
};

@vertex
fn vs_ball(v: BallIn) -> SurfaceOut {
    let world = v.centre_radius.xyz + v.unit * v.centre_radius.w;
    var out: SurfaceOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = v.unit;
    out.colour = v.colour;
    return out;
}

fn shade(p: vec3<f32>, n_in: vec3<f32>, albedo: vec3<f32>, blade: f32, front: bool) -> vec3<f32> {
    var n = normalize(n_in);
    if (!front) {
        n = -n;
    }
    let v = normalize(frame.eye.xyz - p);
    let k = frame.key_dir.xyz;
    let key = max(dot(n, k), 0.0);
    // Wrapped fill, so the shadow side keeps its shape.
    let fill = max(dot(n, frame.fill_dir.xyz) * 0.6 + 0.4, 0.0);
    let ambient = mix(BOUNCE, SKY, n.y * 0.5 + 0.5);
    let facing = 1.0 - max(dot(n, v), 0.0);
    // Powers by multiplication: a software rasteriser (lavapipe) computes `pow` as exp2(y·log2 x)
    // with long polynomials for every pixel.
    let rim = facing * facing * facing * max(dot(n, frame.rim_dir.xyz) + 0.35, 0.0);
    let h = normalize(k + v);
    let s1 = max(dot(n, h), 0.0);
    let s2 = s1 * s1;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let s32 = s8 * s8 * s8 * s8;
    let spec = s32 * s8 * (0.25 - 0.15 * blade) * key;
    // Petals and leaves let light through: lit from behind, they glow a little.
    let through = blade * max(dot(-n, k), 0.0) * 0.45;
    var c = albedo * (ambient + KEY_COLOUR * (key * 1.25 + through) + FILL_COLOUR * fill * 0.35);
    c += RIM_COLOUR * rim * 0.55 + vec3<f32>(spec);
    return c;
}

// Gentle filmic shoulder so highlights do not clip to white on video (linear in, linear out).
fn tone_map(c: vec3<f32>) -> vec3<f32> {
    return c / (1.0 + 0.35 * c) * 1.2;
}

// Linear colour in 0…1 to sRGB encoding: 12.92·c below 0.0031308, above it Ian Taylor's fit of
// 1.055·c^(1/2.4) − 0.055 by square roots (within a quarter of an 8-bit step; `pow` would cost
// exp2 and log2 polynomials per pixel on a software rasteriser).
fn encode_srgb(linear: vec3<f32>) -> vec4<f32> {
    let c = clamp(linear, vec3<f32>(0.0), vec3<f32>(1.0));
    let s1 = sqrt(c);
    let s2 = sqrt(s1);
    let s3 = sqrt(s2);
    let curve = 0.662002687 * s1 + 0.684122060 * s2 - 0.323583601 * s3 - 0.0225411470 * c;
    return vec4<f32>(select(curve, 12.92 * c, c < vec3<f32>(0.0031308)), 1.0);
}

@fragment
fn fs_surface(in: SurfaceOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return encode_srgb(tone_map(shade(in.world, in.normal, in.colour.rgb, in.colour.a, front)));
}

struct GroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) shadow: f32,
};

// The floor mesh: offsets (x, z) from the centre in metres, and 1 on the square around the body
// where the contact shadow is computed, 0 on the plain squares around it.
@vertex
fn vs_ground(@location(0) offset_shadowed: vec3<f32>) -> GroundOut {
    let world = vec3<f32>(
        frame.ground_centre.x + offset_shadowed.x,
        frame.ground.x,
        frame.ground_centre.z + offset_shadowed.y,
    );
    var out: GroundOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.shadow = offset_shadowed.z;
    return out;
}

@fragment
fn fs_ground(in: GroundOut) -> @location(0) vec4<f32> {
    let p = in.world;
    // Grid: thin lines every step, stronger every five, antialiased by their screen width.
    let grid_step = frame.ground.y;
    let coord = p.xz / grid_step;
    // The every-five grid's coordinate is a fifth of this one, and so is its screen width.
    let width = fwidth(coord);
    let g = abs(fract(coord - 0.5) - 0.5) / max(width, vec2<f32>(1e-4));
    let minor = 1.0 - min(min(g.x, g.y), 1.0);
    let coord5 = coord / 5.0;
    let g5 = abs(fract(coord5 - 0.5) - 0.5) / max(width / 5.0, vec2<f32>(1e-4));
    let major = 1.0 - min(min(g5.x, g5.y) * 0.6, 1.0);
    var albedo = vec3<f32>(0.24, 0.245, 0.26);
    albedo = mix(albedo, vec3<f32>(0.38, 0.39, 0.42), max(minor * 0.45, major * 0.85));
    // Soft contact shadow from the map, within the inner square (where `in.shadow` is 1).
    let uv = (p.xz - frame.ground_centre.xz) / (2.0 * frame.ground_centre.w) + 0.5;
    let lit = textureSampleLevel(shadow_map, shadow_sampler, uv, 0.0).r;
    let shadow = mix(1.0, lit, step(0.5, in.shadow));
    let key = max(frame.key_dir.y, 0.0);
    var c = albedo * (SKY * 0.9 + KEY_COLOUR * key * 0.75) * shadow;
    // Faded by the distance ahead along the view, the far edge is a level line in the picture;
    // the sides fade radially, further out than the picture reaches.
    let from_centre = p.xz - frame.ground_centre.xz;
    let ahead = dot(from_centre, frame.facing.xy);
    let far = smoothstep(frame.ground.z * 0.3, frame.ground.z, ahead);
    let side = smoothstep(frame.ground.w * 0.7, frame.ground.w, length(from_centre));
    let fade = max(far, side);
    return encode_srgb(mix(tone_map(c), frame.fog.rgb, fade));
}

// Marks on the floor (footprints, the stage's edges): one quad per instance lying on the floor,
// turned by its yaw, blended over the floor and faded with it into the background.
struct MarkIn {
    @builtin(vertex_index) corner: u32,
    // x, z: centre (m), z: yaw about +Y (rad), w: shape (0 a foot, 1 a bar).
    @location(0) place: vec4<f32>,
    // x: half-width across (m), y: half-length along (m), z: opacity, w unused.
    @location(1) size: vec4<f32>,
    // rgb: linear colour.
    @location(2) colour: vec4<f32>,
};

struct MarkOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    // xy: position in the mark, -1…1 across and heel to toe; z: shape; w: opacity.
    @location(1) local: vec4<f32>,
    @location(2) colour: vec3<f32>,
};

@vertex
fn vs_mark(v: MarkIn) -> MarkOut {
    // Two triangles: corners (-1,-1) (1,-1) (1,1), (-1,-1) (1,1) (-1,1).
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let uv = corners[v.corner];
    let s = sin(v.place.z);
    let c = cos(v.place.z);
    // The mark's own x (across) and forward, on the floor, for a yaw about +Y.
    let across = vec2<f32>(c, -s);
    let forward = vec2<f32>(s, c);
    let xz = v.place.xy + uv.x * v.size.x * across + uv.y * v.size.y * forward;
    // Two millimetres above the floor, so the floor's depth does not hide it.
    let world = vec3<f32>(xz.x, frame.ground.x + 0.002, xz.y);
    var out: MarkOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.local = vec4<f32>(uv, v.place.w, v.size.z);
    out.colour = v.colour.rgb;
    return out;
}

@fragment
fn fs_mark(in: MarkOut) -> @location(0) vec4<f32> {
    let uv = in.local.xy;
    var inside: f32;
    if (in.local.z < 0.5) {
        // A sole: wider at the ball of the foot than at the heel, rounded at both ends.
        let half_width = 0.72 + 0.28 * clamp(uv.y + 0.2, -1.0, 1.0);
        let r = length(vec2<f32>(uv.x / half_width, uv.y));
        inside = 1.0 - r;
    } else {
        inside = 1.0 - max(abs(uv.x), abs(uv.y));
    }
    let cover = clamp(inside / max(fwidth(inside), 1e-4), 0.0, 1.0);
    let from_centre = in.world.xz - frame.ground_centre.xz;
    let ahead = dot(from_centre, frame.facing.xy);
    let far = smoothstep(frame.ground.z * 0.3, frame.ground.z, ahead);
    let side = smoothstep(frame.ground.w * 0.7, frame.ground.w, length(from_centre));
    let alpha = in.local.w * cover * (1.0 - max(far, side));
    return vec4<f32>(encode_srgb(tone_map(in.colour)).rgb, alpha);
}

// With the floor apart: the body's image (premultiplied: alpha is its coverage), laid over the
// floor by a triangle covering the picture; a scissor keeps it to the image's pixels.
@group(1) @binding(0) var body_image: texture_2d<f32>;

// Corner `i` (0, 1, 2) of one triangle that covers the whole picture, in clip space.
fn picture_corner(i: u32) -> vec2<f32> {
    return vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
}

@vertex
fn vs_composite(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(picture_corner(i), 0.0, 1.0);
}

@fragment
fn fs_composite(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = vec2<i32>(floor(pixel.xy - frame.crop.xy));
    return textureLoad(body_image, texel, 0);
}

// The background, for a pass not cleared for the scene (the studio's window): a triangle covering
// the picture at the far plane, drawn first, writing its colour and far depth everywhere as a
// clear of the picture's rectangle would. Its colour is encoded once a vertex.
struct BackgroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) colour: vec4<f32>,
};

@vertex
fn vs_background(@builtin(vertex_index) i: u32) -> BackgroundOut {
    var out: BackgroundOut;
    out.clip = vec4<f32>(picture_corner(i), 1.0, 1.0);
    out.colour = encode_srgb(frame.fog.rgb);
    return out;
}

@fragment
fn fs_background(in: BackgroundOut) -> @location(0) vec4<f32> {
    return in.colour;
}
