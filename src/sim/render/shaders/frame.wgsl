// The per-frame uniform both shaders read; its layout is the `Frame` struct
// of renderer.rs. Prepended to scene.wgsl and shadow.wgsl, so it is defined
// once.

struct Frame {
    clip_from_world: mat4x4<f32>,
    light_from_world: mat4x4<f32>,
    // xyz: unit vector towards the light; w: unused.
    light_dir: vec4<f32>,
    // rgb: light colour times intensity; w: ambient fraction.
    light_color: vec4<f32>,
    // xy: offset of the four filter taps, shadow-map uv; z: normal offset,
    // metres (one texel); w: fraction of the map's side the window uses.
    shadow: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
