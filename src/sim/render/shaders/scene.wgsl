// The hand-camera look: Blinn–Phong shading of one directional light with
// an ambient term, a percentage-closer-filtered shadow map, and the
// procedural granular texture of the table (CPU reference: granular.rs).
// All positions are world coordinates relative to the camera centre, so
// that f32 keeps sub-millimetre precision far from the world origin.

// `Frame` and `frame` come from frame.wgsl, prepended by renderer.rs.
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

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

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    var albedo = in.albedo.rgb;
    if in.surface.w > 0.5 {
        let value = granular(in.body, in.surface.y, in.seed);
        albedo = max(albedo * (1.0 + in.surface.z * (2.0 * value - 1.0)), vec3<f32>(0.0));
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
    let color = albedo * frame.light_color.w
        + frame.light_color.rgb * lit * (albedo * ndl + vec3<f32>(highlight));
    return vec4<f32>(color, 1.0);
}
