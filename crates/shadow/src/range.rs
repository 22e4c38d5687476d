//! The depth range pyramid of a directional light's shadow map: per block of texels, the least and the greatest
//! occluder depth, and its dilated copy, per block the range of the 2×2 blocks from it on. Its ray march reads the
//! copy, one lookup a step, to learn whether visibility can change between two of its steps, and takes more taps
//! there only (`visibility.wgsl`, `shadow_segment_may_change`). The functions work on any one-layer map.

/// Map texels per side of one texel of the pyramid's level 0.
pub const RANGE_BLOCK: u32 = 4;

const SHADER: &str = include_str!("range.wgsl");

/// The pyramid's textures: `Rg32Float`, level 0 a quarter of the map's resolution per side (at least 1), down to
/// 1×1; the pyramid itself and its dilated copy.
#[derive(Debug)]
pub struct DepthRange {
    texture: wgpu::Texture,
    dilated: wgpu::Texture,
    /// All levels of the dilated copy, for lookups.
    pub(crate) view: wgpu::TextureView,
    /// One bind group per level, for building the pyramid.
    groups: Vec<wgpu::BindGroup>,
    /// One bind group per level, for dilating it.
    dilate_groups: Vec<wgpu::BindGroup>,
}

impl DepthRange {
    /// The pyramid's texture, one mip level per level ([`depth_range_pyramid`]).
    pub fn texture(&self) -> &wgpu::Texture {
        &self.texture
    }

    /// Its dilated copy's, which lookups read ([`dilated`]).
    pub fn dilated_texture(&self) -> &wgpu::Texture {
        &self.dilated
    }

    /// Levels of the pyramid of a `resolution`² map.
    pub fn levels(resolution: u32) -> u32 {
        base_size(resolution).ilog2() + 1
    }

    /// Bytes of GPU memory the pyramid of a `resolution`² map and its dilated copy hold.
    pub fn memory_bytes(resolution: u32) -> u64 {
        2 * (0..Self::levels(resolution))
            .map(|k| u64::from((base_size(resolution) >> k).max(1)).pow(2) * 8)
            .sum::<u64>()
    }
}

fn base_size(resolution: u32) -> u32 {
    resolution.div_ceil(RANGE_BLOCK).max(1)
}

/// Builds [`DepthRange`] pyramids; one per renderer, shared by every map.
#[derive(Debug)]
pub struct DepthRangePass {
    from_depth: wgpu::ComputePipeline,
    from_level: wgpu::ComputePipeline,
    dilate: wgpu::ComputePipeline,
    depth_layout: wgpu::BindGroupLayout,
    level_layout: wgpu::BindGroupLayout,
}

impl DepthRangePass {
    /// The three pipelines.
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("depth range"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let storage = wgpu::BindGroupLayoutEntry {
            binding: 2,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format: wgpu::TextureFormat::Rg32Float,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        };
        let depth_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depth range from the map"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                storage,
            ],
        });
        let level_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depth range from a level"),
            entries: &[shafts_gpu::unfilterable_texture_entry(1, wgpu::ShaderStages::COMPUTE), storage],
        });
        let pipeline = |layout: &wgpu::BindGroupLayout, entry: &str| {
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("depth range"),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("depth range"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Self {
            from_depth: pipeline(&depth_layout, "from_depth"),
            from_level: pipeline(&level_layout, "from_level"),
            dilate: pipeline(&level_layout, "dilate"),
            depth_layout,
            level_layout,
        }
    }

    /// The pyramid of a `resolution`² map whose one-layer array view is `map` (none: a 1×1 stand-in that is never
    /// built, for the maps whose lookups do not read it).
    pub fn create(&self, device: &wgpu::Device, map: Option<&wgpu::TextureView>, resolution: u32) -> DepthRange {
        let (size, levels) = match map {
            Some(_) => (base_size(resolution), DepthRange::levels(resolution)),
            None => (1, 1),
        };
        let create_texture = |label: &str| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 1 },
                mip_level_count: levels,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rg32Float,
                usage: wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        let texture = create_texture("shadow depth range");
        let dilated = create_texture("shadow depth range, dilated");
        let view = dilated.create_view(&wgpu::TextureViewDescriptor::default());
        let level_of = |texture: &wgpu::Texture, k: u32| {
            texture.create_view(&wgpu::TextureViewDescriptor {
                base_mip_level: k,
                mip_level_count: Some(1),
                ..Default::default()
            })
        };
        let level_view = |k: u32| level_of(&texture, k);
        let level_group = |label: &str, below: &wgpu::TextureView, out: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &self.level_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(below) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(out) },
                ],
            })
        };
        let groups = match map {
            None => Vec::new(),
            Some(map) => (0..levels)
                .map(|k| {
                    let out = level_view(k);
                    if k == 0 {
                        device.create_bind_group(&wgpu::BindGroupDescriptor {
                            label: Some("depth range level 0"),
                            layout: &self.depth_layout,
                            entries: &[
                                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(map) },
                                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&out) },
                            ],
                        })
                    } else {
                        level_group("depth range level", &level_view(k - 1), &out)
                    }
                })
                .collect(),
        };
        let dilate_groups = match map {
            None => Vec::new(),
            Some(_) => (0..levels)
                .map(|k| level_group("depth range dilation", &level_view(k), &level_of(&dilated, k)))
                .collect(),
        };
        DepthRange { texture, dilated, view, groups, dilate_groups }
    }

    /// Records the pyramid's building from its map (after the map is drawn), then its dilation.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, range: &DepthRange) {
        if range.groups.is_empty() {
            return;
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("shadow depth range"),
            timestamp_writes: None,
        });
        for (k, group) in range.groups.iter().enumerate() {
            let size = (range.texture.width() >> k).max(1);
            pass.set_pipeline(if k == 0 { &self.from_depth } else { &self.from_level });
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), 1);
        }
        pass.set_pipeline(&self.dilate);
        for (k, group) in range.dilate_groups.iter().enumerate() {
            let size = (range.texture.width() >> k).max(1);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(size.div_ceil(8), size.div_ceil(8), 1);
        }
    }
}

/// The CPU twin of `range.wgsl`: the pyramid of a `resolution`² map's depths (row-major), level by level, each a
/// row-major list of (least, greatest).
pub fn depth_range_pyramid(depths: &[f32], resolution: u32) -> Vec<Vec<(f32, f32)>> {
    let res = resolution as usize;
    let mut levels = Vec::new();
    let base = base_size(resolution) as usize;
    let mut level = vec![(1.0f32, 0.0f32); base * base];
    for y in 0..base {
        for x in 0..base {
            let cell = &mut level[y * base + x];
            for dy in 0..RANGE_BLOCK as usize {
                for dx in 0..RANGE_BLOCK as usize {
                    let (px, py) = ((x * 4 + dx).min(res - 1), (y * 4 + dy).min(res - 1));
                    let d = depths[py * res + px];
                    *cell = (cell.0.min(d), cell.1.max(d));
                }
            }
        }
    }
    let mut size = base;
    levels.push(level);
    while size > 1 {
        let below = levels.last().map_or(&[][..], |l| l.as_slice());
        let next_size = (size / 2).max(1);
        let mut next = vec![(1.0f32, 0.0f32); next_size * next_size];
        for y in 0..next_size {
            for x in 0..next_size {
                let cell = &mut next[y * next_size + x];
                let span = |i: usize| {
                    let last = if i == next_size - 1 { size - 1 } else { (2 * i + 1).min(size - 1) };
                    2 * i..=last
                };
                for py in span(y) {
                    for px in span(x) {
                        let r = below[py * size + px];
                        *cell = (cell.0.min(r.0), cell.1.max(r.1));
                    }
                }
            }
        }
        levels.push(next);
        size = next_size;
    }
    levels
}

/// The CPU twin of `range.wgsl`'s `dilate`: per level of `pyramid` ([`depth_range_pyramid`]), each texel the range of
/// the 2×2 texels from it on, clamped to the level.
pub fn dilated(pyramid: &[Vec<(f32, f32)>]) -> Vec<Vec<(f32, f32)>> {
    pyramid
        .iter()
        .map(|level| {
            let size = level.len().isqrt();
            let mut out = vec![(1.0f32, 0.0f32); level.len()];
            for y in 0..size {
                for x in 0..size {
                    let cell = &mut out[y * size + x];
                    for py in y..=(y + 1).min(size - 1) {
                        for px in x..=(x + 1).min(size - 1) {
                            let r = level[py * size + px];
                            *cell = (cell.0.min(r.0), cell.1.max(r.1));
                        }
                    }
                }
            }
            out
        })
        .collect()
}

/// The CPU twin of `visibility.wgsl`'s `shadow_range_over`: the least and greatest occluder depth of `pyramid`
/// ([`depth_range_pyramid`] of a `resolution`² map) over the footprint of the stretch between map coordinates `a`
/// and `b` (uv, 0..1 from the top left), widened by a map texel: at the level where it spans at most two texels
/// per side, the 2×2 texels from its first on (the dilated copy's texel there, [`dilated`]).
pub fn range_over(pyramid: &[Vec<(f32, f32)>], resolution: u32, a: glam::Vec2, b: glam::Vec2) -> (f32, f32) {
    let texels = resolution as f32;
    let lo = a.min(b) * texels - glam::Vec2::ONE;
    let hi = a.max(b) * texels + glam::Vec2::ONE;
    let levels = pyramid.len().max(1);
    let extent = (hi - lo).max_element() / RANGE_BLOCK as f32;
    let level = (extent.max(1.0).log2().ceil().max(0.0) as usize).min(levels - 1);
    let size = (base_size(resolution) >> level).max(1) as i32;
    let cell = RANGE_BLOCK as f32 * (level as f32).exp2();
    let index = |v: f32| ((v / cell).floor() as i32).clamp(0, size - 1) as usize;
    let (x0, y0) = (index(lo.x), index(lo.y));
    let last = size as usize - 1;
    let mut range = (1.0f32, 0.0f32);
    for y in y0..=(y0 + 1).min(last) {
        for x in x0..=(x0 + 1).min(last) {
            let r = pyramid[level][y * size as usize + x];
            range = (range.0.min(r.0), range.1.max(r.1));
        }
    }
    range
}

/// The CPU twin of `shadow_segment_may_change` for two points inside a one-layer map, each (u, v, depth): whether
/// the occluder depths over the stretch's footprint straddle the stretch's own.
pub fn segment_may_change(pyramid: &[Vec<(f32, f32)>], resolution: u32, a: glam::Vec3, b: glam::Vec3) -> bool {
    let (least, greatest) = range_over(pyramid, resolution, a.truncate(), b.truncate());
    !(least > a.z.max(b.z) || greatest < a.z.min(b.z))
}
