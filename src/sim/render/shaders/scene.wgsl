// The hand-camera look: Blinn–Phong shading of one directional light with
// an ambient term, a percentage-closer-filtered shadow map, the procedural
// granular texture of the table (CPU reference: granular.rs), a tiled
// image on textured surfaces (fs_textured) and soiling (CPU reference:
// soiling.rs).
// All positions are world coordinates relative to the camera centre, so
// that f32 keeps sub-millimetre precision far from the world origin.

// `Frame` and `frame` come from frame.wgsl, prepended by renderer.rs.
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
// Only fs_textured reads these, so only its pipeline binds them.
@group(1) @binding(0) var surface_image: texture_2d<f32>;
@group(1) @binding(1) var surface_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) model0: vec4<f32>,
    @location(3) model1: vec4<f32>,
    @location(4) model2: vec4<f32>,
    @location(5) model3: vec4<f32>,
    // rgb: diffuse colour (linear); a: specular strength.
    @location(6) albedo: vec4<f32>,
    // x: shininess; y: grain, metres; z: contrast; w: 1 for granular.
    @location(7) surface: vec4<f32>,
    @location(8) seed: vec2<u32>,
    // xy: cos and sin of the image's turn over its tile, per metre; z: 1
    // where soiling applies.
    @location(9) tiling: vec4<f32>,
    // Seed words of the stains or dust on this mesh.
    @location(10) soil_seed: vec2<u32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) body: vec3<f32>,
    @location(3) @interpolate(flat) albedo: vec4<f32>,
    @location(4) @interpolate(flat) surface: vec4<f32>,
    @location(5) @interpolate(flat) seed: vec2<u32>,
    // Where the shadow map is looked up: the light's view is orthographic,
    // hence affine, so the vertices' values interpolate to each fragment's.
    @location(6) light: vec3<f32>,
    @location(7) @interpolate(flat) tiling: vec4<f32>,
    @location(8) @interpolate(flat) soil_seed: vec2<u32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let model = mat4x4<f32>(v.model0, v.model1, v.model2, v.model3);
    let world = model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = frame.clip_from_world * world;
    out.world = world.xyz;
    // Poses are rigid, so the model matrix itself turns normals.
    out.normal = (model * vec4<f32>(v.normal, 0.0)).xyz;
    // Offset along the normal by a texel against shadow acne.
    let lookup = world.xyz + out.normal * frame.shadow.z;
    out.light = (frame.light_from_world * vec4<f32>(lookup, 1.0)).xyz;
    out.body = v.position;
    out.albedo = v.albedo;
    out.surface = v.surface;
    out.seed = v.seed;
    out.tiling = v.tiling;
    out.soil_seed = v.soil_seed;
    return out;
}

fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn lattice(c: vec3<i32>, seed: vec2<u32>) -> f32 {
    let mix = (bitcast<u32>(c.x) * 0x8da6b343u) ^ (bitcast<u32>(c.y) * 0xd8163841u)
        ^ (bitcast<u32>(c.z) * 0xcb1ab31fu);
    let h = pcg(pcg(mix ^ seed.x) ^ seed.y);
    return f32(h >> 8u) / 16777216.0;
}

fn granular(p: vec3<f32>, grain: f32, seed: vec2<u32>) -> f32 {
    let q = p / grain;
    let cell = floor(q);
    let t = q - cell;
    let f = t * t * (3.0 - 2.0 * t);
    let c = vec3<i32>(cell);
    var value = 0.0;
    for (var corner = 0; corner < 8; corner++) {
        let d = vec3<i32>(corner & 1, (corner >> 1u) & 1, (corner >> 2u) & 1);
        let w = select(1.0 - f, f, d == vec3<i32>(1));
        value += w.x * w.y * w.z * lattice(c + d, seed);
    }
    return value;
}

// Set per pipeline, as SHADOWS below, so that soiling off costs nothing
// and each surface pays only for its own dirt: 0 none, 1 stains (the
// pipeline of smooth surfaces), 2 dust (that of textured ones).
override SOIL: u32 = 0u;

fn smooth_edge(lo: f32, hi: f32, x: f32) -> f32 {
    let t = clamp((x - lo) / (hi - lo), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// The stains' two-octave noise on a lattice turned obliquely to the body
// axes (soiling.rs: stain_noise).
fn stain_noise(p: vec3<f32>, size: f32, seed: vec2<u32>) -> f32 {
    let q = vec3<f32>(
        dot(vec3<f32>(0.573138, -0.609007, 0.548292), p),
        dot(vec3<f32>(0.740349, 0.671645, -0.027879), p),
        dot(vec3<f32>(-0.351279, 0.421906, 0.835822), p),
    );
    let fine = seed ^ vec2<u32>(0x68e31da4u, 0xb5297a4du);
    return (granular(q, size, seed) + 0.5 * granular(q, 0.5 * size, fine)) / 1.5;
}

// Signed strength of the stain at the body point p of a smooth surface:
// −1 dark core, +1 light core (soiling.rs: stain_at).
fn stain_amount(p: vec3<f32>, seed: vec2<u32>) -> f32 {
    let v = stain_noise(p, frame.soil.z, seed);
    let edge = 0.02;
    return smooth_edge(frame.soil.y - edge, frame.soil.y + edge, v)
        - (1.0 - smooth_edge(frame.soil.x - edge, frame.soil.x + edge, v));
}

// The same for the dust speck at p on a textured surface (soiling.rs:
// speck_at).
fn speck_amount(p: vec3<f32>, seed: vec2<u32>) -> f32 {
    let uv = p.xy / frame.dust.y;
    let cell = floor(uv);
    let c = vec2<i32>(cell);
    if lattice(vec3<i32>(c, 0), seed) >= frame.dust.x {
        return 0.0;
    }
    let centre = 0.3 + 0.4 * vec2<f32>(lattice(vec3<i32>(c, 1), seed), lattice(vec3<i32>(c, 2), seed));
    let core = 1.0 - smooth_edge(0.2, 0.3, length(uv - cell - centre));
    return select(core, -core, lattice(vec3<i32>(c, 3), seed) < 0.5);
}

// Set per pipeline: a uniform flag would not do, as a software rasteriser
// evaluates both sides of a branch and pays for the lookups either way.
override SHADOWS: bool = true;
// 4: percentage-closer filtering by four bilinear comparison taps at ±a, a
// filter 2a + 2 texels wide; 1: one bilinear tap, an edge one texel wide,
// for a fraction of the cost.
override PCF_TAPS: u32 = 4u;

fn lit_fraction(p: vec3<f32>) -> f32 {
    let uv = vec2<f32>(p.x * 0.5 + 0.5, 0.5 - p.y * 0.5);
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) || p.z > 1.0 {
        return 1.0;
    }
    // The window fills only the map's first texels (see renderer.rs).
    let texels = uv * frame.window.xy;
    if PCF_TAPS == 1u {
        return textureSampleCompareLevel(shadow_map, shadow_sampler, texels * frame.window.z, p.z);
    }
    // The four bilinear taps at ±a, computed exactly from the texels they
    // fall on, axis by axis: with a ≤ ½ texel the two taps of an axis
    // reach three texels, k, k + 1 and k + 2, so nine single comparisons
    // (the sampler is nearest) replace the taps' sixteen. On a CPU
    // rasteriser each lookup is a gather, the frame's dearest instruction.
    let a = frame.shadow.xy;
    let below = texels - 0.5 - a;
    let above = texels - 0.5 + a;
    let k = floor(below);
    let f = below - k;
    let g = above - floor(above);
    let same = floor(above) == k;
    // Each axis: the bilinear weights of both taps on its three texels.
    let w0 = 1.0 - f + select(vec2<f32>(0.0), 1.0 - g, same);
    let w1 = f + select(1.0 - g, g, same);
    let w2 = select(g, vec2<f32>(0.0), same);
    var sum = 0.0;
    for (var j = 0; j < 3; j++) {
        let wy = select(select(w2.y, w1.y, j == 1), w0.y, j == 0);
        var row = 0.0;
        for (var i = 0; i < 3; i++) {
            let wx = select(select(w2.x, w1.x, i == 1), w0.x, i == 0);
            let centre = (k + vec2<f32>(f32(i), f32(j)) + 0.5) * frame.window.z;
            row += wx * textureSampleCompareLevel(shadow_map, shadow_sampler, centre, p.z);
        }
        sum += wy * row;
    }
    return 0.25 * sum;
}

// The lit colour of a fragment whose diffuse colour before grain and
// soiling is `base`.
fn shade(in: VertexOut, base: vec3<f32>) -> vec4<f32> {
    var albedo = base;
    if in.surface.w > 0.5 {
        let value = granular(in.body, in.surface.y, in.seed);
        albedo = max(albedo * (1.0 + in.surface.z * (2.0 * value - 1.0)), vec3<f32>(0.0));
    }
    if SOIL != 0u && in.tiling.z > 0.5 {
        var amount: f32;
        if SOIL == 1u {
            amount = stain_amount(in.body, in.soil_seed);
        } else {
            amount = speck_amount(in.body, in.soil_seed);
        }
        let dark = frame.soil.w * max(-amount, 0.0);
        let light = frame.soil.w * max(amount, 0.0);
        albedo = albedo * (1.0 - dark) + (vec3<f32>(frame.dust.z) - albedo) * light;
    }
    let n = normalize(in.normal);
    let l = frame.light_dir.xyz;
    let view = normalize(-in.world);
    let ndl = max(dot(n, l), 0.0);
    var lit = select(0.0, 1.0, ndl > 0.0);
    if SHADOWS {
        lit *= lit_fraction(in.light);
    }
    let h = normalize(l + view);
    let highlight = in.albedo.a * pow(max(dot(n, h), 1e-4), max(in.surface.x, 1.0));
    let colour = albedo * frame.light_colour.w
        + frame.light_colour.rgb * lit * (albedo * ndl + vec3<f32>(highlight));
    return vec4<f32>(colour, 1.0);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return shade(in, in.albedo.rgb);
}

// Surfaces with an image: its columns along the body x axis turned by the
// tiling's angle, one repeat per tile (the sampler repeats).
@fragment
fn fs_textured(in: VertexOut) -> @location(0) vec4<f32> {
    let c = in.tiling.x;
    let s = in.tiling.y;
    let uv = vec2<f32>(c * in.body.x + s * in.body.y, c * in.body.y - s * in.body.x);
    let texel = textureSample(surface_image, surface_sampler, uv).rgb;
    return shade(in, in.albedo.rgb * texel);
}
