//! The `raymarch` method: a per-pixel ray march with N steps and optional jitter, the baseline every speed and
//! error figure is compared with.

use crate::targets::ScatterOutput;
use crate::uniforms::{FrameBinding, LightBinding, SharedLayouts};
use shafts_shadow::{ShadowMap, ShadowPass};

const SHADER: &str = include_str!("raymarch.wgsl");

/// Bisection taps that place a shadow edge found between two steps of a directional light's march: the edge is
/// then known to 2^−4 of a step (the shader's `EDGE_BISECTIONS`; the CPU twin, `shafts_render::auto::ray_march`,
/// uses it too).
pub const EDGE_BISECTIONS: u32 = 4;

/// Taps across a stretch between two steps of a directional light's march that agree on H but where the map's
/// depth range pyramid says it may change (a shadow thinner than a step), and across the half-steps at the ends
/// (the shader's `STRETCH_TAPS`; the CPU twin uses it too).
pub const STRETCH_TAPS: u32 = 8;

/// How a pipeline looks the light's map up: not at all, per step in the map, or over each step from its epipolar
/// table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MapLookup {
    None = 0,
    Texels = 1,
    Table = 2,
}

/// The WGSL of the pass, as compiled.
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[
        crate::MODEL_WGSL,
        shafts_shadow::VISIBILITY_WGSL,
        crate::FULLSCREEN_WGSL,
        crate::upsample::NEAREST_DEPTH_WGSL,
        SHADER,
    ])
}

/// Adds each light's ray-marched in-scattering into a [`ScatterOutput`]: the scatter target, or a reduced one.
#[derive(Debug)]
pub struct RaymarchPass {
    /// Indexed by [`Kind`], map lookup ([`MapLookup`]), refinement (every pixel, the refine mask's) and the frame's
    /// phase function kind ([`FrameBinding::phase_kind`]), which the pipeline has as constants (`LIGHT_KIND`,
    /// `PHASE_KIND`) with the rest; each compiled on first use.
    pipelines: [[[[std::sync::OnceLock<wgpu::RenderPipeline>; 3]; 2]; 3]; Kind::COUNT],
    device: wgpu::Device,
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    hdr: wgpu::TextureFormat,
    /// [`SharedLayouts::map_filtering_constant`].
    map_filtering: (&'static str, f64),
}

/// The shader variants by light: a spot light (one-layer map) or a point light (six layers), each in a medium that
/// fills space, in one fog volume, in several, or in one fog volume that holds the light, and a directional light
/// in one fog volume or any number. A branch between the spot's and the point's lookups would cost both on every step
/// on lavapipe, so each is a pipeline of its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Spot {
        medium: Medium,
    },
    Point {
        medium: Medium,
    },
    /// `single_volume`: the medium is one fog volume (`FOG_VOLUMES` 1), which each step sums without a loop.
    Directional {
        single_volume: bool,
    },
}

/// Where a spot or point light's medium is, as its march sees it; each but `Volumes` knows how many fog volumes
/// there are (`FOG_VOLUMES`), so that its loops over them unroll.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Medium {
    Everywhere = 0,
    /// Two fog volumes or more.
    Volumes = 1,
    OneVolume = 3,
    /// One fog volume, the light inside it (`LIGHT_IN_ONLY_VOLUME`): the way to the light from every point with
    /// density lies in it, so the march takes τ towards the light as the density times the distance.
    OneVolumeHoldingLight = 2,
}

impl Kind {
    const COUNT: usize = 10;

    fn index(self) -> usize {
        match self {
            Self::Spot { medium } => medium as usize,
            Self::Point { medium } => 4 + medium as usize,
            Self::Directional { single_volume } => 8 + usize::from(single_volume),
        }
    }

    /// `FOG_VOLUMES`: the number of fog volumes where the kind knows it, else −1.
    fn fog_volumes(self) -> f64 {
        match self {
            Self::Spot { medium } | Self::Point { medium } => match medium {
                Medium::Everywhere => 0.0,
                Medium::Volumes => -1.0,
                Medium::OneVolume | Medium::OneVolumeHoldingLight => 1.0,
            },
            Self::Directional { single_volume } => {
                if single_volume {
                    1.0
                } else {
                    -1.0
                }
            }
        }
    }
}

impl RaymarchPass {
    /// The pass for `hdr` targets; its shader variants (per light kind and medium, with and without a map) are
    /// compiled when a draw first needs them.
    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts, shadow: &ShadowPass, hdr: wgpu::TextureFormat) -> Self {
        let module = crate::pipeline::module(device, "raymarch", source());
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("raymarch"),
            bind_group_layouts: &[
                Some(&layouts.frame),
                Some(&layouts.light),
                Some(shadow.lookup_layout()),
                Some(&layouts.scene_depth),
            ],
            immediate_size: 0,
        });
        let pipelines = Default::default();
        let map_filtering = layouts.map_filtering_constant();
        Self { pipelines, device: device.clone(), module, layout, hdr, map_filtering }
    }

    /// The pipeline of `kind`, with or without a map, for every pixel or for those of the refine mask, compiled on
    /// first use.
    fn pipeline(&self, kind: Kind, map: MapLookup, refine: bool, phase: u8) -> &wgpu::RenderPipeline {
        let phase = usize::from(phase).min(2);
        self.pipelines[kind.index()][map as usize][usize::from(refine)][phase].get_or_init(|| {
            let (use_map, epipolar) = (map != MapLookup::None, map == MapLookup::Table);
            let (fragment, medium, light_kind) = match kind {
                Kind::Spot { medium } => ("fs_raymarch", medium, 0),
                Kind::Point { medium } => ("fs_raymarch", medium, 1),
                Kind::Directional { .. } => ("fs_raymarch_directional", Medium::Everywhere, 2),
            };
            let cube = light_kind == 1;
            let constants = [
                ("USE_MAP", f64::from(u8::from(use_map))),
                ("EPIPOLAR_MAP", f64::from(u8::from(epipolar))),
                self.map_filtering,
                ("EDGE_BISECTIONS", f64::from(EDGE_BISECTIONS)),
                ("STRETCH_TAPS", f64::from(STRETCH_TAPS)),
                ("BOUNDED_MEDIUM", f64::from(u8::from(medium != Medium::Everywhere))),
                ("LIGHT_IN_ONLY_VOLUME", f64::from(u8::from(medium == Medium::OneVolumeHoldingLight))),
                ("CUBE_SHADOWS", f64::from(u8::from(cube))),
                ("FOOTPRINT_MEAN", f64::from(u8::from(cube && use_map && !epipolar))),
                ("LIGHT_KIND", f64::from(light_kind)),
                ("FOG_VOLUMES", kind.fog_volumes()),
                ("PHASE_KIND", phase as f64),
            ];
            crate::pipeline::render_pipeline(
                &self.device,
                &crate::pipeline::PipelineSpec {
                    label: "raymarch",
                    layout: &self.layout,
                    module: &self.module,
                    vertex: "vs_fullscreen",
                    fragment,
                    buffers: &[],
                    // The refine mask holds 0 where a pixel is marched; the full-screen triangle is at depth 0.
                    depth: refine.then_some(wgpu::DepthStencilState {
                        format: crate::refine::REFINE_MASK_FORMAT,
                        depth_write_enabled: Some(false),
                        depth_compare: Some(wgpu::CompareFunction::Equal),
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

    /// Records one full-screen draw per light, added into `output`; `depth`
    /// ([`SharedLayouts::scene_depth_bind_group`]) must be the scene depth at `output`'s resolution. With a
    /// `refine_mask` ([`crate::refine`], at `output`'s resolution) only the pixels it marks are marched.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        output: ScatterOutput<'_>,
        depth: &wgpu::BindGroup,
        refine_mask: Option<&wgpu::TextureView>,
        frame: &FrameBinding,
        lights: &[(&LightBinding, &ShadowMap)],
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) -> u32 {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("raymarch"),
            color_attachments: &[crate::pipeline::color_attachment(
                output.color,
                output.clear.then_some(wgpu::Color::TRANSPARENT),
            )],
            depth_stencil_attachment: refine_mask.map(|view| wgpu::RenderPassDepthStencilAttachment {
                view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &frame.bind_group, &[]);
        pass.set_bind_group(3, depth, &[]);
        let volumes = frame.fog_volume_count();
        let single_volume = volumes == 1;
        for (light, shadow) in lights {
            let medium = match (volumes, light.is_held_by_only_fog_volume()) {
                (0, _) => Medium::Everywhere,
                (1, true) => Medium::OneVolumeHoldingLight,
                (1, false) => Medium::OneVolume,
                _ => Medium::Volumes,
            };
            let kind = if light.is_directional() {
                Kind::Directional { single_volume }
            } else if shadow.view_projections().len() == 6 {
                Kind::Point { medium }
            } else {
                Kind::Spot { medium }
            };
            let map = match (light.has_map(), light.has_epipolar()) {
                (false, _) => MapLookup::None,
                // The table is a spot's: Kind::Spot is the only kind with one written.
                (true, true) if matches!(kind, Kind::Spot { .. }) => MapLookup::Table,
                (true, _) => MapLookup::Texels,
            };
            pass.set_pipeline(self.pipeline(kind, map, refine_mask.is_some(), frame.phase_kind()));
            pass.set_bind_group(1, &light.bind_group, &[]);
            pass.set_bind_group(2, shadow.bind_group(), &[]);
            pass.draw(0..3, 0..1);
        }
        lights.len() as u32
    }
}
