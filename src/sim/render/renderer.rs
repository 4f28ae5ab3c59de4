//! The headless wgpu renderer: no window, no surface; it draws a
//! [`SceneSnapshot`] into an off-screen texture and reads it back.

use super::adapter::{self, AdapterSummary};
use super::camera;
use super::config::{RenderConfig, Shadows};
use super::effects;
use super::error::RenderError;
use super::granular::seed_words;
use super::shadow::{self, Bounds, LightView};
use super::soiling::SOIL_LIGHT;
use super::texture::{self, MAX_TEXTURE_SIDE, MAX_TILE, MIN_TILE};
use crate::sim::mesh::TriMesh;
use crate::sim::snapshot::{
    Instance, Lighting, Material, MeshId, PinholeCamera, SceneSnapshot, Surface, TextureId,
};
use bytemuck::{Pod, Zeroable};
use image::RgbImage;
use nalgebra::{Isometry3, Matrix4, Point3, Translation3, Vector3};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use wgpu::util::DeviceExt;

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The per-frame uniform; layout matches `Frame` in the shaders.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameRaw {
    clip_from_world: [[f32; 4]; 4],
    light_from_world: [[f32; 4]; 4],
    light_dir: [f32; 4],
    light_colour: [f32; 4],
    shadow: [f32; 4],
    window: [f32; 4],
    soil: [f32; 4],
    dust: [f32; 4],
}

/// One instance as the vertex shader reads it (step mode: instance).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct InstanceRaw {
    model: [[f32; 4]; 4],
    albedo: [f32; 4],
    surface: [f32; 4],
    seed: [u32; 2],
    tiling: [f32; 4],
    soil_seed: [u32; 2],
}

/// Position and normal, interleaved.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct VertexRaw {
    position: [f32; 3],
    normal: [f32; 3],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    /// Bounding box in the body frame, for the shadow map's fit.
    lo: Point3<f64>,
    hi: Point3<f64>,
    /// Bounding sphere in the body frame, for the shadow map's depth range.
    centre: Point3<f64>,
    radius: f64,
}

/// An uploaded image of [`SceneSnapshot::textures`], bound for
/// `fs_textured`.
struct GpuTexture {
    bind: wgpu::BindGroup,
}

/// What the textured pipeline is built from, on the first textured draw.
struct TexturedParts {
    shader: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    bind_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

/// Attachments and readback buffer of one image size.
struct Target {
    width: u32,
    height: u32,
    multisampled: Option<wgpu::TextureView>,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    depth: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
}

/// The off-screen renderer of the hand camera and the overview camera.
///
/// Meshes and texture images are uploaded the first time their
/// [`MeshId`] or [`TextureId`] is drawn and reused for every later frame
/// while the snapshot's mesh or image of that id stays the same (a renderer
/// handed on to another testbed uploads the ones that differ under the
/// same id); image-sized attachments are kept until the image size changes.
pub struct Renderer {
    config: RenderConfig,
    adapter: AdapterSummary,
    max_size: u32,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// Smooth surfaces, and all but images where soiling is off.
    scene_pipeline: wgpu::RenderPipeline,
    /// Granular surfaces where soiling is on.
    grain_pipeline: Option<wgpu::RenderPipeline>,
    textured_parts: TexturedParts,
    textured_pipeline: Option<wgpu::RenderPipeline>,
    shadow_pipeline: wgpu::RenderPipeline,
    frame_uniform: wgpu::Buffer,
    scene_bind: wgpu::BindGroup,
    shadow_bind: wgpu::BindGroup,
    shadow_map: wgpu::TextureView,
    meshes: HashMap<MeshId, GpuMesh>,
    /// The mesh each uploaded id was made from.
    sources: HashMap<MeshId, Arc<TriMesh>>,
    textures: HashMap<TextureId, GpuTexture>,
    /// The image each uploaded texture id was made from.
    texture_sources: HashMap<TextureId, Arc<RgbImage>>,
    /// The soiling's `soil` and `dust` uniforms (see frame.wgsl).
    soil: [[f32; 4]; 2],
    instance_buffer: Option<(wgpu::Buffer, usize)>,
    target: Option<Target>,
    frame: u64,
    errors: Arc<Mutex<Vec<String>>>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("adapter", &self.adapter)
            .field("config", &self.config)
            .field("meshes", &self.meshes.len())
            .field("frame", &self.frame)
            .finish()
    }
}

fn vertex_layouts() -> [wgpu::VertexBufferLayout<'static>; 2] {
    const VERTEX: [wgpu::VertexAttribute; 2] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    const INSTANCE: [wgpu::VertexAttribute; 9] = wgpu::vertex_attr_array![
        2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
        6 => Float32x4, 7 => Float32x4, 8 => Uint32x2, 9 => Float32x4, 10 => Uint32x2
    ];
    [
        wgpu::VertexBufferLayout {
            array_stride: size_of::<VertexRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &VERTEX,
        },
        wgpu::VertexBufferLayout {
            array_stride: size_of::<InstanceRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &INSTANCE,
        },
    ]
}

fn shadow_vertex_layouts() -> [wgpu::VertexBufferLayout<'static>; 2] {
    const VERTEX: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];
    const INSTANCE: [wgpu::VertexAttribute; 4] =
        wgpu::vertex_attr_array![2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4];
    [
        wgpu::VertexBufferLayout {
            array_stride: size_of::<VertexRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &VERTEX,
        },
        wgpu::VertexBufferLayout {
            array_stride: size_of::<InstanceRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &INSTANCE,
        },
    ]
}

/// Which dirt of the soiling a scene pipeline draws (`SOIL` in scene.wgsl).
#[derive(Clone, Copy)]
enum Dirt {
    None = 0,
    Stains = 1,
    Dust = 2,
}

/// The scene pipeline of `layout` drawing with the fragment entry point
/// `entry` of `shader`, and `dirt` where the soiling is on.
fn build_scene_pipeline(
    device: &wgpu::Device,
    config: &RenderConfig,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    entry: &str,
    dirt: Dirt,
) -> wgpu::RenderPipeline {
    let dirt = if config.soiling.is_some() {
        dirt
    } else {
        Dirt::None
    };
    let soft = matches!(config.shadows, Some(s) if s.penumbra > 0.0);
    let pcf_taps = if soft { 4.0 } else { 1.0 };
    let layouts = vertex_layouts().map(Some);
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(entry),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &layouts,
        },
        primitive: primitive_state(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: config.samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(entry),
            // Constants, not uniform flags: software rasterisers run both
            // sides of a branch, so only a shader built without the shadow
            // lookups or the soiling saves their cost.
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &[
                    ("SHADOWS", f64::from(u8::from(config.shadows.is_some()))),
                    ("PCF_TAPS", pcf_taps),
                    ("SOIL", f64::from(dirt as u8)),
                ],
                ..Default::default()
            },
            targets: &[Some(wgpu::ColorTargetState {
                format: COLOR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn primitive_state() -> wgpu::PrimitiveState {
    wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::TriangleList,
        front_face: wgpu::FrontFace::Ccw,
        cull_mode: Some(wgpu::Face::Back),
        ..Default::default()
    }
}

fn columns(m: &Matrix4<f64>) -> [[f32; 4]; 4] {
    std::array::from_fn(|c| std::array::from_fn(|r| m[(r, c)] as f32))
}

fn gpu_error(reason: impl std::fmt::Display) -> RenderError {
    RenderError::Gpu {
        reason: reason.to_string(),
    }
}

impl Renderer {
    /// Opens the adapter the configuration and wgpu's environment overrides
    /// choose (see [`AdapterPreference`](super::AdapterPreference)
    /// and [`RenderConfig`]) and builds the pipelines.
    pub fn new(config: RenderConfig) -> Result<Self, RenderError> {
        config.validate()?;
        pollster::block_on(Self::open(config))
    }

    async fn open(config: RenderConfig) -> Result<Self, RenderError> {
        let descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = descriptor.backends;
        let instance = wgpu::Instance::new(descriptor);
        let adapter = adapter::choose(
            &instance,
            backends,
            config.adapter,
            config.adapter_name.as_deref(),
        )
        .await?;
        let summary = AdapterSummary::of(&adapter.get_info());
        if config.samples > 1 {
            let flags = adapter.get_texture_format_features(COLOR_FORMAT).flags;
            if !flags.sample_count_supported(config.samples) {
                return Err(RenderError::InvalidConfig {
                    reason: format!("{summary} cannot draw {} samples per pixel", config.samples),
                });
            }
        }
        let limits = adapter.limits();
        let max_size = limits.max_texture_dimension_2d;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("eyeinhand renderer"),
                required_limits: limits,
                ..Default::default()
            })
            .await
            .map_err(|e| RenderError::Device {
                adapter: summary.to_string(),
                reason: e.to_string(),
            })?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut list) = sink.lock() {
                list.push(e.to_string());
            }
        }));

        let frame_uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniform"),
            size: size_of::<FrameRaw>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // Without shadows a 1×1 map is bound and never sampled.
        let shadow_size = config.shadows.map_or(1, |s| s.map_size);
        let shadow_map = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("shadow map"),
                size: wgpu::Extent3d {
                    width: shadow_size,
                    height: shadow_size,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&Default::default());
        // The soft shadow weighs 3 × 3 single texels itself (scene.wgsl);
        // the hard one takes a single bilinear lookup.
        let soft = matches!(config.shadows, Some(s) if s.penumbra > 0.0);
        let filter = if soft {
            wgpu::FilterMode::Nearest
        } else {
            wgpu::FilterMode::Linear
        };
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: filter,
            min_filter: filter,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });

        let uniform_entry = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let scene_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene bindings"),
            entries: &[
                uniform_entry,
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow bindings"),
            entries: &[uniform_entry],
        });
        let scene_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene bindings"),
            layout: &scene_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame_uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&shadow_map),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        let shadow_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow bindings"),
            layout: &shadow_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_uniform.as_entire_binding(),
            }],
        });

        let scene_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                concat!(
                    include_str!("shaders/frame.wgsl"),
                    include_str!("shaders/scene.wgsl")
                )
                .into(),
            ),
        });
        let shadow_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                concat!(
                    include_str!("shaders/frame.wgsl"),
                    include_str!("shaders/shadow.wgsl")
                )
                .into(),
            ),
        });
        let primitive = primitive_state();
        let scene_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("scene"),
                bind_group_layouts: &[Some(&scene_layout)],
                immediate_size: 0,
            });
        let scene_pipeline = build_scene_pipeline(
            &device,
            &config,
            &scene_pipeline_layout,
            &scene_shader,
            "fs_main",
            Dirt::Stains,
        );
        // Granular surfaces take the dust; without soiling they share the
        // one pipeline.
        let grain_pipeline = config.soiling.map(|_| {
            build_scene_pipeline(
                &device,
                &config,
                &scene_pipeline_layout,
                &scene_shader,
                "fs_main",
                Dirt::Dust,
            )
        });
        let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("surface image"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let textured_parts = TexturedParts {
            layout: device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("scene, textured"),
                bind_group_layouts: &[Some(&scene_layout), Some(&bind_layout)],
                immediate_size: 0,
            }),
            shader: scene_shader,
            bind_layout,
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("surface image"),
                address_mode_u: wgpu::AddressMode::Repeat,
                address_mode_v: wgpu::AddressMode::Repeat,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: wgpu::MipmapFilterMode::Linear,
                ..Default::default()
            }),
        };
        let soil = match &config.soiling {
            Some(soiling) => {
                let [dark, light] = soiling.stain_thresholds();
                [
                    [dark, light, soiling.stain_size, soiling.contrast],
                    [soiling.dust, soiling.speck_size, SOIL_LIGHT, 0.0],
                ]
            }
            None => [[0.0; 4]; 2],
        };
        let shadow_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow"),
                bind_group_layouts: &[Some(&shadow_layout)],
                immediate_size: 0,
            });
        let shadow_layouts = shadow_vertex_layouts().map(Some);
        let shadow_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&shadow_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shadow_shader,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &shadow_layouts,
            },
            primitive,
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                // Slope-scaled bias against shadow acne on grazing faces.
                bias: wgpu::DepthBiasState {
                    constant: 2,
                    slope_scale: 2.0,
                    clamp: 0.0,
                },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });

        let renderer = Self {
            config,
            adapter: summary,
            max_size,
            device,
            queue,
            scene_pipeline,
            grain_pipeline,
            textured_parts,
            textured_pipeline: None,
            shadow_pipeline,
            frame_uniform,
            scene_bind,
            shadow_bind,
            shadow_map,
            meshes: HashMap::new(),
            sources: HashMap::new(),
            textures: HashMap::new(),
            texture_sources: HashMap::new(),
            soil,
            instance_buffer: None,
            target: None,
            frame: 0,
            errors,
        };
        renderer.take_errors()?;
        Ok(renderer)
    }

    /// The adapter this renderer draws with.
    pub fn adapter(&self) -> &AdapterSummary {
        &self.adapter
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &RenderConfig {
        &self.config
    }

    /// How many distinct meshes are on the GPU.
    pub fn uploaded_meshes(&self) -> usize {
        self.meshes.len()
    }

    /// How many frames it has drawn; frame k's sensor noise is fixed by the
    /// noise seed and k.
    pub fn frames_drawn(&self) -> u64 {
        self.frame
    }

    fn take_errors(&self) -> Result<(), RenderError> {
        let mut list = self.errors.lock().map_err(gpu_error)?;
        if list.is_empty() {
            Ok(())
        } else {
            let reason = list.join("; ");
            list.clear();
            Err(RenderError::Gpu { reason })
        }
    }

    /// Draws `scene` from its camera and reads the image back, with the
    /// configured defocus and sensor noise applied.
    pub fn render(&mut self, scene: &SceneSnapshot) -> Result<RgbImage, RenderError> {
        let mut image = self.render_sharp(scene)?;
        if let Some(defocus) = &self.config.defocus {
            effects::apply_defocus(&mut image, defocus);
        }
        if let Some(noise) = &self.config.noise {
            effects::apply_noise(&mut image, noise, self.frame);
        }
        self.frame += 1;
        Ok(image)
    }

    fn render_sharp(&mut self, scene: &SceneSnapshot) -> Result<RgbImage, RenderError> {
        let cam = &scene.camera;
        camera::validate(cam, self.max_size)?;
        validate_lighting(&scene.lighting)?;
        for (i, instance) in scene.instances.iter().enumerate() {
            validate_instance(i, instance)?;
            let Some(mesh) = scene.meshes.get(&instance.mesh) else {
                // A snapshot need not carry a mesh already uploaded.
                if self.meshes.contains_key(&instance.mesh) {
                    continue;
                }
                return Err(RenderError::MissingMesh {
                    instance: i,
                    id: instance.mesh.0,
                });
            };
            // Pointer equality is the per-frame fast path; contents are
            // compared only when a new testbed brings new meshes.
            let known = self.sources.get(&instance.mesh);
            if !known.is_some_and(|old| Arc::ptr_eq(old, mesh)) {
                if !known.is_some_and(|old| **old == **mesh) {
                    let gpu = self.upload(instance.mesh, mesh)?;
                    self.meshes.insert(instance.mesh, gpu);
                }
                self.sources.insert(instance.mesh, Arc::clone(mesh));
            }
            if let Surface::Image { texture: id, .. } = instance.material.surface {
                self.ensure_texture(i, id, scene)?;
            }
        }

        // Everything is drawn relative to the camera centre (see scene.wgsl).
        let to_camera_centre = Translation3::from(-cam.pose.translation.vector);
        let forward = cam.pose.rotation * Vector3::z();
        let mut placed: Vec<Placed> = scene
            .instances
            .iter()
            .map(|instance| {
                let mesh = &self.meshes[&instance.mesh];
                let pose = to_camera_centre * instance.pose;
                Placed {
                    far_end: forward.dot(&(pose * mesh.centre).coords) + mesh.radius,
                    instance,
                    pose,
                }
            })
            .collect();
        // Near to far by each body's far end, so the table, whose far end
        // is farthest, comes last and is not shaded under the parts.
        placed.sort_by(|a, b| a.far_end.total_cmp(&b.far_end));
        let raw: Vec<InstanceRaw> = placed
            .iter()
            .map(|p| {
                let soil_seed = self
                    .config
                    .soiling
                    .map_or([0; 2], |s| s.mesh_seed(p.instance.mesh));
                instance_raw(&p.pose.to_homogeneous(), &p.instance.material, soil_seed)
            })
            .collect();
        let clip_from_world =
            camera::clip_from_camera(cam) * cam.pose.rotation.inverse().to_homogeneous();
        let travel = scene.lighting.direction;
        let towards_light = -travel.normalize();
        let light_view = self
            .config
            .shadows
            .and_then(|settings| self.light_view(cam, &placed, &travel, &settings));
        let (light_from_world, shadow, window) = match (&light_view, &self.config.shadows) {
            (Some((view, texels)), Some(settings)) => {
                let used = texels.map(f64::from);
                let texel = [0, 1].map(|k| view.extent[k] / used[k]);
                // Four bilinear taps at ±a reach a + 1 texel to each side,
                // so a = penumbra/2 − 1 texel gives the asked-for width. The
                // texels are at least a third of the penumbra long, so a is
                // at most half a texel; the clamp only absorbs rounding.
                let offset = [0, 1].map(|k| {
                    ((0.5 * f64::from(settings.penumbra) - texel[k]) / texel[k]).clamp(0.0, 0.5)
                });
                (
                    view.light_from_world,
                    [
                        offset[0] as f32,
                        offset[1] as f32,
                        texel[0].max(texel[1]) as f32,
                        0.0,
                    ],
                    [
                        used[0] as f32,
                        used[1] as f32,
                        f64::from(settings.map_size).recip() as f32,
                        0.0,
                    ],
                )
            }
            _ => (Matrix4::identity(), [0.0; 4], [1.0, 1.0, 1.0, 0.0]),
        };
        let light = scene.lighting.colour.map(|c| c * scene.lighting.intensity);
        let frame = FrameRaw {
            clip_from_world: columns(&clip_from_world),
            light_from_world: columns(&light_from_world),
            light_dir: [
                towards_light.x as f32,
                towards_light.y as f32,
                towards_light.z as f32,
                0.0,
            ],
            light_colour: [light[0], light[1], light[2], scene.lighting.ambient],
            shadow,
            window,
            soil: self.soil[0],
            dust: self.soil[1],
        };
        self.queue
            .write_buffer(&self.frame_uniform, 0, bytemuck::bytes_of(&frame));
        self.write_instances(&raw);
        self.ensure_target(cam.width, cam.height);

        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let instances = self.instance_buffer.as_ref().map(|(b, _)| b);
        if let Some((_, texels)) = light_view
            && let Some(instance_buffer) = instances
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_map,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            let [across, down] = texels.map(|t| t as f32);
            pass.set_viewport(0.0, 0.0, across, down, 0.0, 1.0);
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_bind_group(0, &self.shadow_bind, &[]);
            pass.set_vertex_buffer(1, instance_buffer.slice(..));
            draw_instances(&mut pass, &self.meshes, &placed);
        }
        let target = self.target.as_ref().expect("ensure_target made it");
        {
            let [r, g, b] = self.config.background.map(f64::from);
            let (view, resolve_target) = match &target.multisampled {
                Some(ms) => (ms, Some(&target.resolved_view)),
                None => (&target.resolved_view, None),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &target.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            if let Some(instance_buffer) = instances {
                pass.set_vertex_buffer(1, instance_buffer.slice(..));
                let mut current: Option<&wgpu::RenderPipeline> = None;
                for (i, Placed { instance, .. }) in placed.iter().enumerate() {
                    let (pipeline, image) = match instance.material.surface {
                        Surface::Image { texture, .. } => (
                            self.textured_pipeline.as_ref().expect("made above"),
                            Some(texture),
                        ),
                        Surface::Granular { .. } => (
                            self.grain_pipeline.as_ref().unwrap_or(&self.scene_pipeline),
                            None,
                        ),
                        Surface::Smooth => (&self.scene_pipeline, None),
                    };
                    if !current.is_some_and(|c| std::ptr::eq(c, pipeline)) {
                        pass.set_pipeline(pipeline);
                        pass.set_bind_group(0, &self.scene_bind, &[]);
                        current = Some(pipeline);
                    }
                    if let Some(id) = image {
                        pass.set_bind_group(1, &self.textures[&id].bind, &[]);
                    }
                    draw_one(&mut pass, &self.meshes, instance, i);
                }
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target.resolved,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &target.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(target.padded_row),
                    rows_per_image: Some(target.height),
                },
            },
            wgpu::Extent3d {
                width: target.width,
                height: target.height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        let image = self.read_back()?;
        self.take_errors()?;
        Ok(image)
    }

    /// The shadow map's light view for this frame, fitted to the receivers
    /// in view (see [`super::shadow`]), and how many texels of the map's
    /// width and height it uses; `None` where nothing is in view.
    fn light_view(
        &self,
        cam: &PinholeCamera,
        placed: &[Placed],
        travel: &Vector3<f64>,
        settings: &Shadows,
    ) -> Option<(LightView, [u32; 2])> {
        let frustum = shadow::frustum(cam, &cam.pose.rotation);
        let mut spheres = Vec::with_capacity(placed.len());
        let mut receivers = Vec::new();
        let frustum_corners = shadow::polytope_vertices(&frustum);
        for Placed { instance, pose, .. } in placed {
            let mesh = &self.meshes[&instance.mesh];
            spheres.push((pose * mesh.centre, mesh.radius));
            let body = shadow::oriented_box(&mesh.lo, &mesh.hi, pose);
            let corners = shadow::box_corners(&mesh.lo, &mesh.hi, pose);
            if shadow::box_misses(&frustum, &body, &corners) {
                continue;
            }
            shadow::clipped_box_vertices(
                &frustum,
                &frustum_corners,
                &body,
                &corners,
                &mut receivers,
            );
        }
        let casters = Bounds::enclosing(&spheres)?;
        // Grow the window by what the filter and the normal offset reach
        // beyond a receiver: half the penumbra and one texel, plus one more
        // texel since the margin itself widens the texels.
        let penumbra = f64::from(settings.penumbra);
        let side = |view: &LightView| view.extent[0].max(view.extent[1]);
        let tight = shadow::fit(&receivers, &casters, travel, 0.0)?;
        let texels = shadow::resolution(side(&tight), penumbra, settings.map_size);
        let margin = 0.5 * penumbra + 2.0 * side(&tight) / f64::from(texels);
        let view = shadow::fit(&receivers, &casters, travel, margin)?;
        let texels = view
            .extent
            .map(|e| shadow::resolution(e, penumbra, settings.map_size));
        Some((view, texels))
    }

    fn read_back(&self) -> Result<RgbImage, RenderError> {
        let target = self.target.as_ref().expect("ensure_target made it");
        let slice = target.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |result| {
            // The receiver outlives the poll below, so a send cannot fail.
            let _ = tx.send(result);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(gpu_error)?;
        rx.recv().map_err(gpu_error)?.map_err(gpu_error)?;
        let (w, h) = (target.width as usize, target.height as usize);
        let mut rgb = vec![0; w * h * 3];
        {
            let data = slice.get_mapped_range().map_err(gpu_error)?;
            for (src, dst) in data
                .chunks_exact(target.padded_row as usize)
                .zip(rgb.chunks_exact_mut(w * 3))
            {
                // Each pixel's four bytes in one move; the next pixel
                // overwrites the alpha byte. The camera is at least 1 px wide.
                for i in 0..w - 1 {
                    dst[3 * i..3 * i + 4].copy_from_slice(&src[4 * i..4 * i + 4]);
                }
                let last = w - 1;
                dst[3 * last..].copy_from_slice(&src[4 * last..4 * last + 3]);
            }
        }
        target.readback.unmap();
        RgbImage::from_raw(target.width, target.height, rgb)
            .ok_or_else(|| gpu_error("readback has the wrong size"))
    }

    fn upload(&self, id: MeshId, mesh: &TriMesh) -> Result<GpuMesh, RenderError> {
        let bad = |reason: String| RenderError::InvalidMesh { id: id.0, reason };
        if mesh.positions.is_empty() || mesh.indices.is_empty() {
            return Err(bad("no vertices or no triangles".into()));
        }
        if mesh.normals.len() != mesh.positions.len() {
            return Err(bad(format!(
                "{} normals for {} positions",
                mesh.normals.len(),
                mesh.positions.len()
            )));
        }
        if !mesh.indices.len().is_multiple_of(3) {
            return Err(bad(format!(
                "{} indices is not whole triangles",
                mesh.indices.len()
            )));
        }
        if let Some(i) = mesh
            .indices
            .iter()
            .find(|&&i| i as usize >= mesh.positions.len())
        {
            return Err(bad(format!(
                "index {i} past {} positions",
                mesh.positions.len()
            )));
        }
        let finite = |v: &[f32; 3]| v.iter().all(|c| c.is_finite());
        if !mesh.positions.iter().all(finite) || !mesh.normals.iter().all(finite) {
            return Err(bad("a position or normal is not finite".into()));
        }
        let points: Vec<Point3<f64>> = mesh
            .positions
            .iter()
            .map(|p| Point3::from(Vector3::from(*p).cast::<f64>()))
            .collect();
        let (lo, hi) = points
            .iter()
            .fold((points[0], points[0]), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
        let centre = nalgebra::center(&lo, &hi);
        let radius = points
            .iter()
            .map(|p| (p - centre).norm())
            .fold(0.0, f64::max);
        let vertices: Vec<VertexRaw> = mesh
            .positions
            .iter()
            .zip(&mesh.normals)
            .map(|(&position, &normal)| VertexRaw { position, normal })
            .collect();
        let vertices = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh vertices"),
                contents: bytemuck::cast_slice(&vertices),
                usage: wgpu::BufferUsages::VERTEX,
            });
        let indices = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh indices"),
                contents: bytemuck::cast_slice(&mesh.indices),
                usage: wgpu::BufferUsages::INDEX,
            });
        Ok(GpuMesh {
            vertices,
            indices,
            index_count: mesh.indices.len() as u32,
            lo,
            hi,
            centre,
            radius,
        })
    }

    /// Uploads the image `id` of `scene`, which instance `instance` uses,
    /// unless the same image is on the GPU, and builds the textured
    /// pipeline on its first use.
    fn ensure_texture(
        &mut self,
        instance: usize,
        id: TextureId,
        scene: &SceneSnapshot,
    ) -> Result<(), RenderError> {
        let Some(image) = scene.textures.get(&id) else {
            if self.textures.contains_key(&id) {
                return Ok(());
            }
            return Err(RenderError::MissingTexture { instance, id: id.0 });
        };
        let known = self.texture_sources.get(&id);
        if !known.is_some_and(|old| Arc::ptr_eq(old, image)) {
            if !known.is_some_and(|old| **old == **image) {
                let gpu = self.upload_texture(id, image)?;
                self.textures.insert(id, gpu);
            }
            self.texture_sources.insert(id, Arc::clone(image));
        }
        if self.textured_pipeline.is_none() {
            let parts = &self.textured_parts;
            self.textured_pipeline = Some(build_scene_pipeline(
                &self.device,
                &self.config,
                &parts.layout,
                &parts.shader,
                "fs_textured",
                Dirt::Dust,
            ));
        }
        Ok(())
    }

    fn upload_texture(&self, id: TextureId, image: &RgbImage) -> Result<GpuTexture, RenderError> {
        let (w, h) = image.dimensions();
        let max = MAX_TEXTURE_SIDE.min(self.max_size);
        if w == 0 || h == 0 || w > max || h > max {
            return Err(RenderError::InvalidTexture {
                id: id.0,
                reason: format!("{w} x {h} pixels: each side must be in 1..={max}"),
            });
        }
        let levels = texture::mip_chain(image);
        let gpu = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("surface image"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: COLOR_FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (level, (lw, lh, data)) in levels.iter().enumerate() {
            self.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &gpu,
                    mip_level: level as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(lw * 4),
                    rows_per_image: Some(*lh),
                },
                wgpu::Extent3d {
                    width: *lw,
                    height: *lh,
                    depth_or_array_layers: 1,
                },
            );
        }
        let view = gpu.create_view(&Default::default());
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("surface image"),
            layout: &self.textured_parts.bind_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.textured_parts.sampler),
                },
            ],
        });
        Ok(GpuTexture { bind })
    }

    fn write_instances(&mut self, raw: &[InstanceRaw]) {
        if raw.is_empty() {
            return;
        }
        let fits = self
            .instance_buffer
            .as_ref()
            .is_some_and(|(_, capacity)| *capacity >= raw.len());
        if !fits {
            let capacity = raw.len().next_power_of_two().max(16);
            let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("instances"),
                size: (capacity * size_of::<InstanceRaw>()) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.instance_buffer = Some((buffer, capacity));
        }
        if let Some((buffer, _)) = &self.instance_buffer {
            self.queue
                .write_buffer(buffer, 0, bytemuck::cast_slice(raw));
        }
    }

    fn ensure_target(&mut self, width: u32, height: u32) {
        if self
            .target
            .as_ref()
            .is_some_and(|t| t.width == width && t.height == height)
        {
            return;
        }
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture =
            |label: &str, samples: u32, format: wgpu::TextureFormat, usage: wgpu::TextureUsages| {
                self.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
            };
        let samples = self.config.samples;
        let multisampled = (samples > 1).then(|| {
            texture(
                "colour (multisampled)",
                samples,
                COLOR_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let resolved = texture(
            "colour",
            1,
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let resolved_view = resolved.create_view(&Default::default());
        let depth = texture(
            "depth",
            samples,
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        // Rows of a texture-to-buffer copy must be padded to 256 bytes.
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (width * 4).div_ceil(align) * align;
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.target = Some(Target {
            width,
            height,
            multisampled,
            resolved,
            resolved_view,
            depth,
            readback,
            padded_row,
        });
    }
}

/// An instance of this frame, in the camera-centred frame it is drawn in.
struct Placed<'a> {
    instance: &'a Instance,
    pose: Isometry3<f64>,
    /// Distance of its bounding sphere's far end along the view direction.
    far_end: f64,
}

/// Draws `placed` in order; instance i of the instance buffer is the i-th.
fn draw_instances(
    pass: &mut wgpu::RenderPass<'_>,
    meshes: &HashMap<MeshId, GpuMesh>,
    placed: &[Placed],
) {
    for (i, Placed { instance, .. }) in placed.iter().enumerate() {
        draw_one(pass, meshes, instance, i);
    }
}

/// Draws `instance`, the i-th of the instance buffer.
fn draw_one(
    pass: &mut wgpu::RenderPass<'_>,
    meshes: &HashMap<MeshId, GpuMesh>,
    instance: &Instance,
    i: usize,
) {
    let mesh = &meshes[&instance.mesh];
    pass.set_vertex_buffer(0, mesh.vertices.slice(..));
    pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
    let i = i as u32;
    pass.draw_indexed(0..mesh.index_count, 0, i..i + 1);
}

fn instance_raw(model: &Matrix4<f64>, material: &Material, soil_seed: [u32; 2]) -> InstanceRaw {
    let [r, g, b] = material.colour;
    let (kind, grain, contrast, seed) = match material.surface {
        Surface::Smooth => (0.0, 1.0, 0.0, 0),
        Surface::Granular {
            seed,
            grain,
            contrast,
        }
        | Surface::Image {
            seed,
            grain,
            contrast,
            ..
        } => (1.0, grain, contrast, seed),
    };
    let turn = match material.surface {
        Surface::Image { tile, rotation, .. } => {
            let (sin, cos) = rotation.sin_cos();
            [cos / tile, sin / tile]
        }
        _ => [0.0; 2],
    };
    InstanceRaw {
        model: columns(model),
        albedo: [r, g, b, material.specular],
        surface: [material.shininess, grain, contrast, kind],
        seed: seed_words(seed),
        tiling: [turn[0], turn[1], f32::from(u8::from(material.soiled)), 0.0],
        soil_seed,
    }
}

fn validate_lighting(lighting: &Lighting) -> Result<(), RenderError> {
    let bad = |reason: String| Err(RenderError::InvalidLighting { reason });
    let d = lighting.direction;
    if !(d.iter().all(|v| v.is_finite()) && d.norm() > 1e-12) {
        return bad(format!("direction {d:?} is not a finite, non-zero vector"));
    }
    let values = lighting
        .colour
        .iter()
        .chain([&lighting.intensity, &lighting.ambient]);
    if !values.into_iter().all(|v| v.is_finite() && *v >= 0.0) {
        return bad("colour, intensity and ambient must be finite and non-negative".into());
    }
    Ok(())
}

fn validate_instance(index: usize, instance: &Instance) -> Result<(), RenderError> {
    let bad = |reason: String| {
        Err(RenderError::InvalidInstance {
            instance: index,
            reason,
        })
    };
    let pose = &instance.pose;
    if !(pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite()))
    {
        return bad("pose is not finite".into());
    }
    let m = &instance.material;
    let unit = |v: f32| (0.0..=1.0).contains(&v);
    if !m.colour.iter().all(|&c| unit(c)) {
        return bad(format!("colour {:?} not in [0, 1]", m.colour));
    }
    if !unit(m.specular) {
        return bad(format!("specular {} not in [0, 1]", m.specular));
    }
    if !(m.shininess.is_finite() && m.shininess >= 0.0) {
        return bad(format!(
            "shininess {} must be finite and non-negative",
            m.shininess
        ));
    }
    if let Surface::Granular {
        grain, contrast, ..
    }
    | Surface::Image {
        grain, contrast, ..
    } = m.surface
        && !(grain.is_finite() && grain > 0.0 && unit(contrast))
    {
        return bad(format!(
            "granular grain {grain} must be positive and contrast {contrast} in [0, 1]"
        ));
    }
    if let Surface::Image { tile, rotation, .. } = m.surface {
        if !(MIN_TILE..=MAX_TILE).contains(&tile) {
            return bad(format!(
                "image tile {tile} m not in [{MIN_TILE}, {MAX_TILE}]"
            ));
        }
        if !rotation.is_finite() {
            return bad(format!("image rotation {rotation} is not finite"));
        }
    }
    Ok(())
}
