//! The render targets of one frame.

/// The HDR format the scattering and surface passes write: `Rgba32Float` where the device can blend it (exact
/// enough to compare with CPU sums), `Rgba16Float` otherwise. Either way the passes apply the exposure first, so
/// that values stay inside f16 range.
pub fn hdr_format(device: &wgpu::Device) -> wgpu::TextureFormat {
    if device.features().contains(wgpu::Features::FLOAT32_BLENDABLE) {
        wgpu::TextureFormat::Rgba32Float
    } else {
        wgpu::TextureFormat::Rgba16Float
    }
}

/// The scene depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The display format of headless output (sRGB-encoded by the hardware on write).
pub const DISPLAY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// One texture and its default view.
#[derive(Debug)]
pub struct Target {
    /// The texture.
    pub texture: wgpu::Texture,
    /// Its view.
    pub view: wgpu::TextureView,
}

impl Target {
    /// A `width`×`height` 2D target of `format`, readable back and bindable. An sRGB target may also be viewed
    /// as its linear twin (`Rgba8Unorm` for `Rgba8UnormSrgb`), which reads the encoded bytes as they are: egui
    /// shows a native texture through such a view.
    pub fn new(device: &wgpu::Device, label: &str, width: u32, height: u32, format: wgpu::TextureFormat) -> Self {
        let linear = format.remove_srgb_suffix();
        let view_formats: &[wgpu::TextureFormat] = if linear == format { &[] } else { &[linear] };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats,
        });
        let view = texture.create_view(&Default::default());
        Self { texture, view }
    }

    /// Bytes of GPU memory held.
    pub fn memory_bytes(&self) -> u64 {
        let bytes_per_texel = self.texture.format().block_copy_size(Some(wgpu::TextureAspect::All)).unwrap_or(4);
        u64::from(self.texture.width()) * u64::from(self.texture.height()) * u64::from(bytes_per_texel)
    }
}

/// The targets of one frame: the HDR image (lit surfaces I_o β(T), with the in-scattering I_s added on top unless
/// it is kept apart), scene depth, and the display image.
///
/// Keeping I_s in a target of its own ([`FrameTargets::new`]'s `separate_scatter`) lets it be read back alone,
/// for error measurements, at the cost of one more HDR target (31.6 MiB at 1920×1080 in `Rgba32Float`).
#[derive(Debug)]
pub struct FrameTargets {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Surfaces (and, without a separate scatter target, in-scattering), exposed, HDR.
    pub surface: Target,
    /// In-scattering alone, exposed, HDR, when kept apart.
    pub scatter: Option<Target>,
    /// Scene depth.
    pub depth: Target,
    /// Tone-mapped, sRGB-encoded display image.
    pub display: Target,
}

impl FrameTargets {
    /// Allocates the targets, with HDR targets of `hdr` format ([`hdr_format`] for the most precise the device
    /// blends; `Rgba16Float` is faster to blend and half the memory) and I_s in a target of its own or not.
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        hdr: wgpu::TextureFormat,
        separate_scatter: bool,
    ) -> Self {
        Self {
            width,
            height,
            surface: Target::new(device, "surface", width, height, hdr),
            scatter: separate_scatter.then(|| Target::new(device, "scatter", width, height, hdr)),
            depth: Target::new(device, "depth", width, height, DEPTH_FORMAT),
            display: Target::new(device, "display", width, height, DISPLAY_FORMAT),
        }
    }

    /// The target the scattering passes write: the separate one, or the surface target they add to.
    pub fn scatter_target(&self) -> &Target {
        self.scatter.as_ref().unwrap_or(&self.surface)
    }

    /// Where the scattering passes draw at full resolution: [`Self::scatter_target`], depth-tested against the
    /// scene depth, cleared first when it is the separate target and `clear` is set.
    pub fn scatter_output(&self, clear: bool) -> ScatterOutput<'_> {
        ScatterOutput {
            color: &self.scatter_target().view,
            depth: &self.depth.view,
            clear: clear && self.scatter.is_some(),
        }
    }

    /// Bytes of GPU memory held.
    pub fn memory_bytes(&self) -> u64 {
        [Some(&self.surface), self.scatter.as_ref(), Some(&self.depth), Some(&self.display)]
            .into_iter()
            .flatten()
            .map(Target::memory_bytes)
            .sum()
    }
}

/// Where a scattering pass draws: a colour target it adds to, the depth it is tested against, and the viewport.
#[derive(Clone, Copy, Debug)]
pub struct ScatterOutput<'a> {
    /// The colour target, blended additively.
    pub color: &'a wgpu::TextureView,
    /// The scene depth at the target's resolution.
    pub depth: &'a wgpu::TextureView,
    /// Clear the colour target first.
    pub clear: bool,
}

/// The targets of in-scattering rendered at 1/`divisor` of the image's width and height, then upsampled by
/// nearest depth: inline by the tone mapping, or by [`crate::upsample`] into the full-resolution scatter target
/// when I_s is kept apart.
///
/// The reduced image has ⌈width / divisor⌉ × ⌈height / divisor⌉ texels and covers the same view as the full
/// image, so a reduced texel spans width / ⌈width / divisor⌉ full-resolution pixels across (exactly `divisor`
/// when the size is a multiple of it). Every pass maps between the two by the ratio of the sizes.
#[derive(Debug)]
pub struct ReducedTargets {
    /// 2 or 4 (1 is full resolution and needs no reduced targets).
    pub divisor: u32,
    /// The reduced in-scattering, exposed, HDR.
    pub color: Target,
    /// The nearest scene depth of each texel's block ([`crate::downsample`]).
    pub depth: Target,
    /// At full resolution, where the upsample is unsure and the lights are marched again ([`crate::refine`]),
    /// when refinement was asked for.
    pub refine_mask: Option<Target>,
}

impl ReducedTargets {
    /// Targets for a `width`×`height` image at 1/`divisor` (clamped to 2..=8), with a refinement mask or not.
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        divisor: u32,
        hdr: wgpu::TextureFormat,
        refine: bool,
    ) -> Self {
        let divisor = divisor.clamp(2, 8);
        let (w, h) = (width.div_ceil(divisor), height.div_ceil(divisor));
        Self {
            divisor,
            color: Target::new(device, "reduced scatter", w, h, hdr),
            depth: Target::new(device, "reduced depth", w, h, DEPTH_FORMAT),
            refine_mask: refine
                .then(|| Target::new(device, "refine mask", width, height, crate::refine::REFINE_MASK_FORMAT)),
        }
    }

    /// Where the scattering passes draw at the reduced resolution: cleared, tested against the reduced depth.
    pub fn scatter_output(&self) -> ScatterOutput<'_> {
        ScatterOutput { color: &self.color.view, depth: &self.depth.view, clear: true }
    }

    /// Bytes of GPU memory held.
    pub fn memory_bytes(&self) -> u64 {
        self.color.memory_bytes()
            + self.depth.memory_bytes()
            + self.refine_mask.as_ref().map_or(0, Target::memory_bytes)
    }
}
