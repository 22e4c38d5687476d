//! The `planes` and `planes-fragment` methods: the sampling planes of `shafts-planes`, drawn additively into the
//! in-scattering target.

use crate::targets::{DEPTH_FORMAT, ScatterOutput};
use crate::uniforms::{FrameBinding, LightBinding, SharedLayouts};
use shafts_planes::{FragmentStage, PlaneMesh, PlaneVertex, WeightMode};
use shafts_shadow::{ShadowMap, ShadowPass};

const SHADER: &str = include_str!("scatter.wgsl");

/// The WGSL of the pass, as compiled.
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[
        crate::MODEL_WGSL,
        shafts_shadow::VISIBILITY_WGSL,
        crate::upsample::NEAREST_DEPTH_WGSL,
        SHADER,
    ])
}

/// [`PlaneVertex`] as a vertex buffer: position (0), weight (1), slab (2), plane (3).
pub const PLANE_VERTEX_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<PlaneVertex>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32x2, 3 => Uint32],
};

/// One light's planes on the GPU; the buffers grow as needed and are rewritten each frame they change.
#[derive(Debug, Default)]
pub struct PlaneBuffers {
    vertices: Option<wgpu::Buffer>,
    indices: Option<wgpu::Buffer>,
    index_count: u32,
    /// How many of the indices, from the first, are quads inside a spot's inner cone ([`PlaneMesh::cone_split`]).
    inner_index_count: u32,
}

impl PlaneBuffers {
    /// Uploads `mesh`, reallocating only when it outgrows the buffers. Its indices go in the order of
    /// [`PlaneMesh::cone_split`].
    pub fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, mesh: &PlaneMesh) {
        let vertices: &[u8] = bytemuck::cast_slice(mesh.vertices());
        let (inner, edge) = mesh.cone_split();
        let (inner, edge): (&[u8], &[u8]) = (bytemuck::cast_slice(inner), bytemuck::cast_slice(edge));
        self.index_count = mesh.indices().len() as u32;
        self.inner_index_count = (inner.len() / 4) as u32;
        if self.index_count == 0 {
            return;
        }
        let ensure = |slot: &mut Option<wgpu::Buffer>, size: usize, usage: wgpu::BufferUsages, label: &str| {
            if slot.as_ref().is_none_or(|b| b.size() < size as u64) {
                *slot = Some(device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: (size as u64).next_power_of_two().max(256),
                    usage: usage | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }));
            }
        };
        ensure(&mut self.vertices, vertices.len(), wgpu::BufferUsages::VERTEX, "plane vertices");
        ensure(&mut self.indices, inner.len() + edge.len(), wgpu::BufferUsages::INDEX, "plane indices");
        if let (Some(v), Some(i)) = (&self.vertices, &self.indices) {
            queue.write_buffer(v, 0, vertices);
            queue.write_buffer(i, 0, inner);
            if !edge.is_empty() {
                queue.write_buffer(i, inner.len() as u64, edge);
            }
        }
    }

    /// Indices of the current mesh; 0 when there is nothing to draw.
    pub fn index_count(&self) -> u32 {
        self.index_count
    }

    /// Bytes of GPU memory held.
    pub fn memory_bytes(&self) -> u64 {
        self.vertices.as_ref().map_or(0, wgpu::Buffer::size) + self.indices.as_ref().map_or(0, wgpu::Buffer::size)
    }
}

/// One light's planes and how to weight them.
#[derive(Clone, Copy, Debug)]
pub struct PlaneDraw<'a> {
    /// The light.
    pub light: &'a LightBinding,
    /// Its shadow map.
    pub shadow: &'a ShadowMap,
    /// Its planes.
    pub planes: &'a PlaneBuffers,
    /// How the planes' weights are stored ([`PlaneMesh::fragment_stage`]): interpolated as they are, restored by
    /// a per-fragment geometry factor, or ξ evaluated per fragment (`planes-fragment`).
    pub stage: FragmentStage,
}

/// The shader variant for a stage: (fragment weights, geometry mode 0/1/2).
fn variant(stage: &FragmentStage) -> (bool, u32) {
    match (stage.weights, stage.inverse_square_per_fragment) {
        (WeightMode::Fragment, _) => (true, 0),
        (WeightMode::Point, true) => (false, 1),
        (WeightMode::Slab, true) => (false, 2),
        (_, false) => (false, 0),
    }
}

fn pipeline_index(fragment_weights: bool, geometry: u32, use_map: bool) -> usize {
    let base = if fragment_weights { 6 } else { 2 * geometry as usize };
    base + usize::from(use_map)
}

/// The shader variants: indexed by [`pipeline_index`], the first eight without the fog-volume and directional
/// terms (`GENERIC_LIGHT`), the next eight with them; then the same sixteen for quads inside a spot's inner cone,
/// without the cone-edge integration (`CONE_EDGES` false); then those thirty-two again for a map looked up by its
/// epipolar table (`EPIPOLAR_MAP`); these sixty-four for a frame without fog volumes, with one and with more
/// (`FOG_VOLUMES` 0, 1 and read from the frame, so that the loops over them unroll).
const VARIANTS: usize = 192;

/// Draws sampling planes into a [`ScatterOutput`]: the scatter target, or a reduced one.
#[derive(Debug)]
pub struct ScatterPass {
    /// Indexed by [`pipeline_index`] (+ 8 for `GENERIC_LIGHT`, + 16 without cone edges, + 32 with the epipolar
    /// table, + 64 × the fog volumes up to two): (geometry 0, 1, 2) ×
    /// (map or not) for vertex weights, then the two fragment-weight variants; each compiled on first use.
    pipelines: Vec<std::sync::OnceLock<wgpu::RenderPipeline>>,
    device: wgpu::Device,
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    hdr: wgpu::TextureFormat,
    /// [`SharedLayouts::map_filtering_constant`].
    map_filtering: (&'static str, f64),
}

impl ScatterPass {
    /// The pass for `hdr` targets. Its shader variants (vertex weights with each geometry mode, or fragment
    /// weights; with or without a map; with or without the fog-volume and directional terms; with or without the
    /// cone-edge integration) are compiled when a draw first needs them.
    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts, shadow: &ShadowPass, hdr: wgpu::TextureFormat) -> Self {
        let module = crate::pipeline::module(device, "scatter", source());
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scatter"),
            bind_group_layouts: &[
                Some(&layouts.frame),
                Some(&layouts.light),
                Some(shadow.lookup_layout()),
                Some(&layouts.scene_depth),
            ],
            immediate_size: 0,
        });
        let pipelines = (0..VARIANTS).map(|_| std::sync::OnceLock::new()).collect();
        let map_filtering = layouts.map_filtering_constant();
        Self { pipelines, device: device.clone(), module, layout, hdr, map_filtering }
    }

    /// The pipeline of variant `index` ([`VARIANTS`]), compiled on first use.
    fn pipeline(&self, index: usize) -> &wgpu::RenderPipeline {
        self.pipelines[index].get_or_init(|| {
            let fog = index / 64;
            let epipolar = index % 64 >= 32;
            let cone_edges = index % 32 < 16;
            let generic = index % 16 >= 8;
            let base = index % 8;
            let (fragment, geometry) = if base >= 6 { (true, 0) } else { (false, (base / 2) as u32) };
            let use_map = base % 2 == 1;
            let constants = [
                ("FRAGMENT_WEIGHTS", f64::from(u8::from(fragment))),
                ("GEOMETRY", f64::from(geometry)),
                ("USE_MAP", f64::from(u8::from(use_map))),
                self.map_filtering,
                ("GENERIC_LIGHT", f64::from(u8::from(generic))),
                ("CONE_EDGES", f64::from(u8::from(cone_edges))),
                ("EPIPOLAR_MAP", f64::from(u8::from(epipolar))),
                ("FOG_VOLUMES", if fog < 2 { fog as f64 } else { -1.0 }),
            ];
            crate::pipeline::render_pipeline(
                &self.device,
                &crate::pipeline::PipelineSpec {
                    label: "scatter",
                    layout: &self.layout,
                    module: &self.module,
                    vertex: "vs_plane",
                    fragment: "fs_plane",
                    buffers: &[Some(PLANE_VERTEX_LAYOUT)],
                    depth: Some(wgpu::DepthStencilState {
                        format: DEPTH_FORMAT,
                        depth_write_enabled: Some(false),
                        depth_compare: Some(wgpu::CompareFunction::Less),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    format: self.hdr,
                    blend: Some(crate::ADDITIVE),
                    constants: &constants,
                },
            )
        })
    }

    /// Records the planes of every light into `output`, depth-tested against its depth, which `depth`
    /// ([`SharedLayouts::scene_depth_bind_group`] of `output.depth`) also gives the fragments that clip their
    /// stretch to it. Returns the number of draws (one per light with planes).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        output: ScatterOutput<'_>,
        depth: &wgpu::BindGroup,
        frame: &FrameBinding,
        draws: &[PlaneDraw<'_>],
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> u32 {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scattering planes"),
            color_attachments: &[crate::pipeline::color_attachment(
                output.color,
                output.clear.then_some(wgpu::Color::TRANSPARENT),
            )],
            // Read-only, so that the fragments can read it too.
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: output.depth,
                depth_ops: None,
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &frame.bind_group, &[]);
        pass.set_bind_group(3, depth, &[]);
        let mut count = 0;
        let fog = 64 * (frame.fog_volume_count() as usize).min(2);
        for draw in draws {
            let (Some(vertices), Some(indices)) = (&draw.planes.vertices, &draw.planes.indices) else {
                continue;
            };
            if draw.planes.index_count == 0 {
                continue;
            }
            let (fragment, geometry) = variant(&draw.stage);
            let generic = if draw.stage.needs_volumes() { 8 } else { 0 };
            let epipolar = if draw.light.has_epipolar() { 32 } else { 0 };
            let index = fog + epipolar + generic + pipeline_index(fragment, geometry, draw.light.has_map());
            pass.set_bind_group(1, &draw.light.bind_group, &[]);
            pass.set_bind_group(2, draw.shadow.bind_group(), &[]);
            pass.set_vertex_buffer(0, vertices.slice(..));
            pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
            // Slab weights restored per fragment: the quads inside the inner cone without the cone-edge code,
            // which a fragment there would skip but a SIMD batch runs wherever any fragment needs it. Under an
            // epipolar table no fragment takes it, and one draw does.
            let inner = if geometry == 2 && epipolar == 0 { draw.planes.inner_index_count } else { 0 };
            if inner > 0 {
                pass.set_pipeline(self.pipeline(16 + index));
                pass.draw_indexed(0..inner, 0, 0..1);
            }
            if draw.planes.index_count > inner {
                pass.set_pipeline(self.pipeline(index));
                pass.draw_indexed(inner..draw.planes.index_count, 0, 0..1);
            }
            count += 1;
        }
        count
    }
}
