//! GPU memory: the renderer's at 1920×1080, per method and HDR target format, against the 64 MiB target; what
//! `shafts memory` prints and the memory figure of `shafts bench`.

use anyhow::Result;
use serde::Serialize;
use shafts_render::{FrameOptions, GpuContext, Method, Renderer};
use std::fmt::Write as _;

/// One memory figure: a method and an HDR target format.
#[derive(Clone, Debug, Serialize)]
pub struct MemoryFigure {
    /// The method of the frame.
    pub method: &'static str,
    /// The HDR target format.
    pub hdr_format: String,
    /// Whether I_s had a target of its own ([`FrameOptions::separate_scatter`], as the bench and the stress sweep
    /// render) or was added to the surfaces (the default, and what the editor does).
    pub separate_scatter: bool,
    /// [`Renderer::memory_bytes`] after the frame.
    pub bytes: u64,
    /// Of which the frame targets (the HDR target or two, depth, display), from their formats.
    pub targets_bytes: u64,
    /// Of which the shadow map (one 32-bit depth layer).
    pub shadow_bytes: u64,
}

/// The renderer's GPU memory in the configuration.
#[derive(Clone, Debug, Serialize)]
pub struct MemoryReport {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Shadow-map resolution.
    pub shadow_resolution: u32,
    /// Per configuration and method; the first configuration is the editor's.
    pub figures: Vec<MemoryFigure>,
    /// The adapter.
    pub adapter: String,
}

const MIB: f64 = 1024.0 * 1024.0;

/// The memory target.
pub const MEMORY_TARGET_BYTES: u64 = 64 << 20;

impl MemoryReport {
    /// The editor's configuration's largest figure over the methods, bytes.
    pub fn editor_bytes(&self) -> u64 {
        let first = &self.figures[0];
        self.figures
            .iter()
            .filter(|f| f.hdr_format == first.hdr_format && f.separate_scatter == first.separate_scatter)
            .map(|f| f.bytes)
            .max()
            .unwrap_or(0)
    }

    /// A summary for the terminal and the docs.
    pub fn line(&self) -> String {
        let mut out = format!(
            "renderer GPU memory at {}×{}, one spot light, {}² shadow map, meshes not counted:",
            self.width, self.height, self.shadow_resolution
        );
        let mut configurations: Vec<(&str, bool)> =
            self.figures.iter().map(|f| (f.hdr_format.as_str(), f.separate_scatter)).collect();
        configurations.dedup();
        for (i, (format, separate)) in configurations.into_iter().enumerate() {
            let figures: Vec<&MemoryFigure> =
                self.figures.iter().filter(|f| f.hdr_format == format && f.separate_scatter == separate).collect();
            let per: Vec<String> =
                figures.iter().map(|f| format!("{} {:.1} MiB", f.method, f.bytes as f64 / MIB)).collect();
            let f = figures[0];
            let max = figures.iter().map(|f| f.bytes).max().unwrap_or(0);
            let _ = write!(
                out,
                " [{format}, {}{}: {} — of which frame targets {:.1} MiB, shadow map {:.1} MiB, bloom chain, maps and \
                 plane buffers {:.1} MiB; target <= 64 MiB {}]",
                if separate { "I_s in its own target" } else { "I_s added to the surfaces" },
                if i == 0 { " (the editor)" } else { "" },
                per.join(", "),
                f.targets_bytes as f64 / MIB,
                f.shadow_bytes as f64 / MIB,
                (max - f.targets_bytes - f.shadow_bytes) as f64 / MIB,
                if max <= MEMORY_TARGET_BYTES { "met" } else { "NOT met" }
            );
        }
        out
    }
}

/// Renders the benchmark scene at 1920×1080 with a 2048² shadow map by each method and reads
/// [`Renderer::memory_bytes`] (render targets, bloom chain, shadow map, illumination map, plane buffers; the
/// scene's meshes and textures are not counted), in three configurations: the editor's (`Rgba16Float`, I_s added
/// to the surfaces), the same in the renderer's default, most precise format, and the measuring one of the bench
/// (that format, I_s in its own target).
///
/// # Errors
///
/// A GPU error.
pub fn measure_memory(gpu: &GpuContext) -> Result<MemoryReport> {
    let (mut scene, _) = shafts_scene::embedded::load("benchmark")?;
    let (width, height, shadow_resolution) = (1920u32, 1080u32, 2048u32);
    scene.render.shadow_map_resolution = shadow_resolution;
    let precise = shafts_render::hdr_format(&gpu.device);
    let mut configurations = vec![(wgpu::TextureFormat::Rgba16Float, false)];
    if precise != wgpu::TextureFormat::Rgba16Float {
        configurations.push((precise, false));
    }
    configurations.push((precise, true));
    let mut figures = Vec::new();
    for (hdr, separate_scatter) in configurations {
        let texel = u64::from(hdr.block_copy_size(None).unwrap_or(8));
        let pixels = u64::from(width) * u64::from(height);
        for method in [Method::Planes, Method::PlanesFragment, Method::Raymarch] {
            let mut renderer = Renderer::with_hdr_format(gpu.clone(), wgpu::TextureFormat::Rgba8UnormSrgb, hdr);
            renderer.set_scene(&scene)?;
            let options = FrameOptions {
                method,
                shadow_resolution,
                separate_scatter,
                ..FrameOptions::from_settings(&scene.render)
            };
            renderer.render(&scene.camera.for_image(width, height), width, height, &options)?;
            renderer.read_display()?;
            figures.push(MemoryFigure {
                method: method.name(),
                hdr_format: format!("{hdr:?}"),
                separate_scatter,
                bytes: renderer.memory_bytes(),
                targets_bytes: pixels * ((1 + u64::from(separate_scatter)) * texel + 4 + 4),
                shadow_bytes: u64::from(shadow_resolution).pow(2) * 4,
            });
        }
    }
    Ok(MemoryReport { width, height, shadow_resolution, figures, adapter: gpu.adapter_summary() })
}
