// The per-frame uniform both shaders read; its layout is the `Frame` struct
// of renderer.rs. Prepended to scene.wgsl and shadow.wgsl, so it is defined
// once.

struct Frame {
    clip_from_world: mat4x4<f32>,
    light_from_world: mat4x4<f32>,
    // xyz: unit vector towards the light; w: unused.
    light_dir: vec4<f32>,
    // rgb: light colour times intensity; w: ambient fraction.
    light_colour: vec4<f32>,
    // xy: offset of the four filter taps, texels, at most one half; z:
    // normal offset, metres (one texel); w: unused.
    shadow: vec4<f32>,
    // xy: texels of the map's width and height the window uses; z: one
    // over the map's side, texels; w: unused.
    window: vec4<f32>,
    // Soiling (soiling.rs): x, y: the stain noise's dark and light
    // thresholds; z: stain lattice spacing, metres; w: contrast.
    soil: vec4<f32>,
    // x: fraction of dust cells with a speck; y: dust cell side, metres;
    // z: the light grey of light stains; w: unused.
    dust: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
