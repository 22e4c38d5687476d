//! Refinement of in-scattering drawn at a reduced resolution: the pixels whose nearest-depth upsample
//! ([`crate::upsample`]) is unsure are marched again at full resolution.
//!
//! [`needs_refinement`] says which: those where the largest channels of the four reduced texels around the
//! pixel (the upsample's bilinear four) spread by more than 1/32 of the largest and 2⁻⁹ of display white, as at a
//! shaft's edge or next to a light. [`RefineMaskPass`] writes them into a full-resolution depth mask
//! ([`REFINE_MASK_FORMAT`]: 0 where refined, 1 elsewhere); the ray march's refining pipelines
//! ([`crate::raymarch::RaymarchPass::record`] with a mask) test against it with `Equal`, so early depth testing
//! skips the rest, and the upsample leaves the refined pixels out (the pass writes zero there, the tone mapping
//! adds nothing). Every pass decides by the same integer texel lookup and the same comparisons, so they agree on
//! every pixel.

use crate::uniforms::{FrameBinding, SharedLayouts};
use crate::upsample::ReducedImage;

const SHADER: &str = include_str!("refine.wgsl");

/// The mask's format: depth 0 where a pixel is refined, 1 elsewhere.
pub const REFINE_MASK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth16Unorm;

/// The WGSL of the pass, as compiled.
pub fn source() -> String {
    shafts_gpu::compose_wgsl(&[crate::FULLSCREEN_WGSL, crate::upsample::NEAREST_DEPTH_WGSL, SHADER])
}

/// [`needs_refinement`]'s threshold: the four texels spread by more than this fraction of the largest (1/32).
pub const REFINE_RELATIVE_SPREAD: f32 = 0.031_25;

/// [`needs_refinement`]'s floor: the four texels spread by more than this much exposed radiance (2⁻⁹ of display
/// white).
pub const REFINE_ABSOLUTE_SPREAD: f32 = 0.001_953_125;

/// Whether pixel (`x`, `y`) of a `full`-sized image is one whose upsample is unsure, to be marched again at full
/// resolution: the largest channels of the four reduced texels around it spread by more than
/// [`REFINE_RELATIVE_SPREAD`] of the largest and [`REFINE_ABSOLUTE_SPREAD`], as at a shaft's edge or next to a
/// light. The CPU twin of `upsample_needs_refinement` in `nearest_depth.wgsl`; both
/// find the texels in integers and compare with one subtraction and one product, so they agree bit for bit.
pub fn needs_refinement(reduced: &ReducedImage<'_>, full: [u32; 2], x: u32, y: u32) -> bool {
    let base = |p: u32, size: u32, full: u32| {
        let numerator = (2 * i64::from(p) + 1) * i64::from(size) - i64::from(full);
        numerator.div_euclid(2 * i64::from(full))
    };
    let bx = base(x, reduced.width, full[0]);
    let by = base(y, reduced.height, full[1]);
    let (mut high, mut low) = (0.0f32, f32::MAX);
    for k in 0..4i64 {
        let tx = (bx + (k & 1)).clamp(0, i64::from(reduced.width) - 1) as usize;
        let ty = (by + (k >> 1)).clamp(0, i64::from(reduced.height) - 1) as usize;
        let [r, g, b] = reduced.color[ty * reduced.width as usize + tx];
        let v = r.max(g.max(b));
        high = high.max(v);
        low = low.min(v);
    }
    let spread = high - low;
    spread > REFINE_RELATIVE_SPREAD * high && spread > REFINE_ABSOLUTE_SPREAD
}

/// Writes [`ReducedTargets::refine_mask`](crate::targets::ReducedTargets::refine_mask) from the reduced
/// in-scattering.
#[derive(Debug)]
pub struct RefineMaskPass {
    pipeline: wgpu::RenderPipeline,
}

impl RefineMaskPass {
    /// The pipeline, reading the bind group of `upsample` ([`crate::upsample::UpsamplePass::bind_group`]).
    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts, upsample: &crate::upsample::UpsamplePass) -> Self {
        let module = crate::pipeline::module(device, "refine mask", source());
        let pipeline = crate::pipeline::depth_only_pipeline(
            device,
            "refine mask",
            &layouts.frame,
            upsample.layout(),
            &module,
            "fs_refine_mask",
            REFINE_MASK_FORMAT,
        );
        Self { pipeline }
    }

    /// Records the pass into `mask` ([`ReducedTargets::refine_mask`](crate::targets::ReducedTargets::refine_mask)),
    /// which it clears to 1 first; `group` is the upsample's bind group.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        mask: &wgpu::TextureView,
        frame: &FrameBinding,
        group: &wgpu::BindGroup,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        crate::pipeline::record_depth_only(encoder, "refine mask", mask, &self.pipeline, frame, group, timestamps);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first of the upsample's texels for pixel `p`, as `upsample_pixel` finds it: floor(q) in floats, with q
    /// = (p + ½) · reduced / full − ½.
    fn float_base(p: u32, reduced: u32, full: u32) -> i64 {
        ((p as f32 + 0.5) * (reduced as f32 / full as f32) - 0.5).floor() as i64
    }

    #[test]
    fn only_the_pixels_beside_a_step_are_refined() {
        let (w, h) = (25, 19);
        let depth = vec![0.5; (w * h) as usize];
        let full = [2 * w - 1, 2 * h];
        let columns = |value: &dyn Fn(u32) -> f32| -> Vec<[f32; 3]> {
            (0..h).flat_map(|_| (0..w).map(|x| [value(x); 3])).collect()
        };
        let refined_columns = |color: &[[f32; 3]]| -> Vec<u32> {
            let reduced = ReducedImage { width: w, height: h, color, depth: &depth };
            (0..full[0])
                .filter(|&x| {
                    let refined: Vec<bool> = (0..full[1]).map(|y| needs_refinement(&reduced, full, x, y)).collect();
                    assert!(refined.iter().all(|r| *r == refined[0]), "column {x} should be refined whole or not");
                    refined[0]
                })
                .collect()
        };
        // The columns whose two texels straddle the step between reduced columns 11 and 12.
        let straddle: Vec<u32> = (0..full[0]).filter(|&x| float_base(x, w, full[0]) == 11).collect();
        assert!(!straddle.is_empty());
        assert_eq!(refined_columns(&columns(&|x| if x < 12 { 0.8 } else { 0.2 })), straddle, "step");
        // A step of 1/32 of the largest or less, or below the absolute floor, and a flat image, need nothing.
        assert!(refined_columns(&columns(&|x| if x < 12 { 0.8 } else { 0.8 * (1.0 - 1.0 / 32.0) })).is_empty());
        assert!(refined_columns(&columns(&|x| if x < 12 { 0.001 } else { 0.0 })).is_empty(), "dim step");
        assert!(refined_columns(&columns(&|_| 0.8)).is_empty(), "flat");
    }

    #[test]
    fn the_four_texels_are_the_upsamples() {
        // needs_refinement finds the texels in integers; upsample_pixel in floats. A single bright texel among dark
        // ones shows which a pixel reads: it is refined where exactly one of its two texels per axis is the bright
        // one.
        for (full, divisor) in [(98u32, 2u32), (98, 4), (75, 4), (640, 2), (1919, 4), (1080, 2)] {
            let reduced = full.div_ceil(divisor);
            for bright in [0, 1, reduced / 2, reduced - 1] {
                let color: Vec<[f32; 3]> = (0..reduced).map(|x| [f32::from(u8::from(x == bright)); 3]).collect();
                let depth = vec![0.5; reduced as usize];
                let image = ReducedImage { width: reduced, height: 1, color: &color, depth: &depth };
                for x in 0..full {
                    let base = float_base(x, reduced, full);
                    let tap = |k: i64| (base + k).clamp(0, i64::from(reduced) - 1) == i64::from(bright);
                    let want = tap(0) != tap(1);
                    let what = format!("{full}/{divisor}, texel {bright}, pixel {x}");
                    assert_eq!(needs_refinement(&image, [full, 1], x, 0), want, "{what}");
                }
            }
        }
    }

    #[test]
    fn the_shader_has_the_same_thresholds() {
        let constant = |name: &str| -> f32 {
            let line = crate::upsample::NEAREST_DEPTH_WGSL
                .lines()
                .find(|l| l.starts_with(&format!("const {name}: f32 = ")))
                .unwrap_or_else(|| panic!("nearest_depth.wgsl has no {name}"));
            line.rsplit(' ').next().unwrap().trim_end_matches(';').parse().unwrap()
        };
        assert_eq!(constant("REFINE_RELATIVE_SPREAD"), REFINE_RELATIVE_SPREAD);
        assert_eq!(constant("REFINE_ABSOLUTE_SPREAD"), REFINE_ABSOLUTE_SPREAD);
    }
}
