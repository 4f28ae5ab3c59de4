// Depth of the nearest surface seen from the directional light, for the
// shadow map the scene shader filters. Same uniform and instance layout as
// scene.wgsl.

// `Frame` and `frame` come from frame.wgsl, prepended by renderer.rs.

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(2) model0: vec4<f32>,
    @location(3) model1: vec4<f32>,
    @location(4) model2: vec4<f32>,
    @location(5) model3: vec4<f32>,
};

@vertex
fn vs_shadow(v: VertexIn) -> @builtin(position) vec4<f32> {
    let model = mat4x4<f32>(v.model0, v.model1, v.model2, v.model3);
    return frame.light_from_world * (model * vec4<f32>(v.position, 1.0));
}
