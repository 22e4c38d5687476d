//! The surface pass: scene meshes lit by each light, shadowed, attenuated by the medium (the first term of eq. 1).

use crate::targets::{DEPTH_FORMAT, FrameTargets};
use crate::uniforms::{FrameBinding, LightBinding, SharedLayouts};
use glam::Mat4;
use shafts_gpu::{GpuMesh, MeshVertex};
use shafts_shadow::{ShadowMap, ShadowPass};
use wgpu::util::DeviceExt;

const SHADER: &str = include_str!("surface.wgsl");

/// The WGSL of the pass, as compiled (model + visibility + surface).
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[crate::MODEL_WGSL, shafts_shadow::VISIBILITY_WGSL, SHADER])
}

/// `Instance` in `surface.wgsl`: 144 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct InstanceUniform {
    model: [f32; 16],
    normal: [f32; 16],
    base_color: [f32; 4],
}

/// A linear-RGBA8 or sRGB texture for a mesh's base colour.
#[derive(Clone, Debug)]
pub struct BaseColorTexture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// sRGB-encoded RGBA8 texels, row by row (glTF base-colour textures are sRGB).
    pub rgba8_srgb: Vec<u8>,
}

/// A mesh placed in the scene with its material, ready to draw.
#[derive(Debug)]
pub struct SurfaceInstance {
    bind_group: wgpu::BindGroup,
    buffer: wgpu::Buffer,
    /// Index of the mesh in the slice given to [`SurfacePass::record`].
    pub mesh: usize,
}

impl SurfaceInstance {
    /// Moves the instance.
    pub fn set_transform(&self, queue: &wgpu::Queue, transform: Mat4, base_color: [f32; 4]) {
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(&InstanceUniform::new(transform, base_color)));
    }
}

impl InstanceUniform {
    fn new(transform: Mat4, base_color: [f32; 4]) -> Self {
        Self { model: transform.to_cols_array(), normal: transform.inverse().transpose().to_cols_array(), base_color }
    }
}

/// Draws lit surfaces into [`FrameTargets::surface`] and [`FrameTargets::depth`].
#[derive(Debug)]
pub struct SurfacePass {
    pipelines: [wgpu::RenderPipeline; 2],
    instance_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    white: wgpu::TextureView,
}

impl SurfacePass {
    /// The pipelines (with and without an illumination map) for `hdr` targets.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layouts: &SharedLayouts,
        shadow: &ShadowPass,
        hdr: wgpu::TextureFormat,
    ) -> Self {
        let instance_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("surface instance"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<InstanceUniform>() as u64),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let module = crate::pipeline::module(device, "surface", source());
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("surface"),
            bind_group_layouts: &[
                Some(&layouts.frame),
                Some(&layouts.light),
                Some(shadow.lookup_layout()),
                Some(&instance_layout),
            ],
            immediate_size: 0,
        });
        let pipelines = [false, true].map(|use_map| {
            let constants = [("USE_MAP", f64::from(u8::from(use_map)))];
            crate::pipeline::render_pipeline(
                device,
                &crate::pipeline::PipelineSpec {
                    label: "surface",
                    layout: &layout,
                    module: &module,
                    vertex: "vs_main",
                    fragment: "fs_main",
                    buffers: &[Some(MeshVertex::LAYOUT)],
                    depth: Some(wgpu::DepthStencilState {
                        format: DEPTH_FORMAT,
                        depth_write_enabled: Some(true),
                        depth_compare: Some(wgpu::CompareFunction::LessEqual),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    format: hdr,
                    blend: Some(crate::ADDITIVE),
                    constants: &constants,
                },
            )
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("base colour"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let white = device
            .create_texture_with_data(
                queue,
                &wgpu::TextureDescriptor {
                    label: Some("white"),
                    size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba8UnormSrgb,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                &[255; 4],
            )
            .create_view(&Default::default());
        Self { pipelines, instance_layout, sampler, white }
    }

    /// An instance of mesh number `mesh` with `transform`, a linear base-colour factor and an optional texture.
    pub fn create_instance(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mesh: usize,
        transform: Mat4,
        base_color: [f32; 4],
        texture: Option<&BaseColorTexture>,
    ) -> SurfaceInstance {
        let view = texture.map(|t| {
            device
                .create_texture_with_data(
                    queue,
                    &wgpu::TextureDescriptor {
                        label: Some("base colour"),
                        size: wgpu::Extent3d { width: t.width, height: t.height, depth_or_array_layers: 1 },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: wgpu::TextureFormat::Rgba8UnormSrgb,
                        usage: wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    },
                    wgpu::util::TextureDataOrder::LayerMajor,
                    &t.rgba8_srgb,
                )
                .create_view(&Default::default())
        });
        let color = [base_color[0], base_color[1], base_color[2], f32::from(u8::from(texture.is_some()))];
        let buffer = shafts_gpu::buffer_with_data(
            device,
            queue,
            "surface instance",
            bytemuck::bytes_of(&InstanceUniform::new(transform, color)),
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("surface instance"),
            layout: &self.instance_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(view.as_ref().unwrap_or(&self.white)),
                },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        });
        SurfaceInstance { bind_group, buffer, mesh }
    }

    /// Records one pass per light (the first clears the targets), adding each light's contribution. With no
    /// lights it still clears, so the depth buffer is valid. Returns the number of draws.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        frame: &FrameBinding,
        lights: &[(&LightBinding, &ShadowMap)],
        meshes: &[GpuMesh],
        instances: &[SurfaceInstance],
        mut timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> u32 {
        let mut draws = 0;
        let passes = lights.len().max(1);
        for i in 0..passes {
            let first = i == 0;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("surfaces"),
                color_attachments: &[crate::pipeline::color_attachment(
                    &targets.surface.view,
                    first.then_some(wgpu::Color::BLACK),
                )],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth.view,
                    depth_ops: Some(wgpu::Operations {
                        load: if first { wgpu::LoadOp::Clear(1.0) } else { wgpu::LoadOp::Load },
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: if first { timestamps.take() } else { None },
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let Some((light, shadow)) = lights.get(i) else {
                continue;
            };
            pass.set_pipeline(&self.pipelines[usize::from(light.has_map())]);
            pass.set_bind_group(0, &frame.bind_group, &[]);
            pass.set_bind_group(1, &light.bind_group, &[]);
            pass.set_bind_group(2, shadow.bind_group(), &[]);
            for instance in instances {
                let Some(mesh) = meshes.get(instance.mesh) else {
                    continue;
                };
                if mesh.index_count == 0 {
                    continue;
                }
                pass.set_bind_group(3, &instance.bind_group, &[]);
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, 0..1);
                draws += 1;
            }
        }
        draws
    }
}
