//! Illumination maps: the I(θ,Φ) of the paper, stored as an image of linear RGB factors.

use glam::{DVec2, DVec3, Vec2, Vec3};

/// The relative RMS error within which a coarser level counts as reconstructing the map
/// ([`IlluminationMap::smooth_scale`]).
pub const SMOOTH_TOLERANCE: f32 = 0.005;

/// A linear-RGB image that modulates a light's intensity by direction.
///
/// Texel values are dimensionless factors (1 = the light's full intensity), stored row by row from the top-left
/// corner. A light maps each direction to `uv` in [0, 1]² ([`crate::Light::map_uv`]); this type samples the image
/// bilinearly at `uv`, with texel centres at `(i + ½)/width`, clamped to the edge inside the unit square and zero
/// outside it. The GPU passes sample the same way.
///
/// Its mip pyramid ([`IlluminationMap::level`]) prefilters it for lookups that stand for a footprint wider than a
/// texel ([`IlluminationMap::sample_lod`]); it is built on first use.
#[derive(Clone, Debug)]
pub struct IlluminationMap {
    width: u32,
    height: u32,
    texels: Vec<[f32; 3]>,
    monochrome: bool,
    /// Levels 1.. of the mip pyramid.
    pyramid: std::sync::OnceLock<Vec<IlluminationMap>>,
    /// [`IlluminationMap::smooth_scale`], measured on first use.
    smooth_scale: std::sync::OnceLock<u32>,
}

impl PartialEq for IlluminationMap {
    fn eq(&self, other: &Self) -> bool {
        (self.width, self.height) == (other.width, other.height) && self.texels == other.texels
    }
}

impl IlluminationMap {
    /// A map from texels in row-major order. Fails when the size is zero or does not match `texels`, or when a
    /// texel is negative or not finite.
    pub fn new(width: u32, height: u32, texels: Vec<[f32; 3]>) -> Result<Self, crate::ModelError> {
        if width == 0 || height == 0 || texels.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(crate::ModelError::BadMap {
                reason: format!("{width}x{height} map with {} texels", texels.len()),
            });
        }
        if let Some(bad) = texels.iter().flatten().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(crate::ModelError::BadMap { reason: format!("texel value {bad} is not a finite value >= 0") });
        }
        Ok(Self::from_checked_texels(width, height, texels))
    }

    /// A map of texels already known to be finite, ≥ 0 and `width` × `height` in number.
    fn from_checked_texels(width: u32, height: u32, texels: Vec<[f32; 3]>) -> Self {
        let monochrome = texels.iter().all(|[r, g, b]| r == g && g == b);
        let (pyramid, smooth_scale) = (std::sync::OnceLock::new(), std::sync::OnceLock::new());
        Self { width, height, texels, monochrome, pyramid, smooth_scale }
    }

    /// A 1×1 map of one value: the same as no map at all, scaled by `value`.
    pub fn uniform(value: f32) -> Self {
        Self::from_fn(1, 1, |_| [value; 3])
    }

    /// A map whose texel at centre `uv` is `f(uv)`. Non-finite or negative values become 0.
    pub fn from_fn(width: u32, height: u32, mut f: impl FnMut(Vec2) -> [f32; 3]) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        let mut texels = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                let uv = Vec2::new((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32);
                texels.push(f(uv).map(|v| if v.is_finite() { v.max(0.0) } else { 0.0 }));
            }
        }
        Self::from_checked_texels(width, height, texels)
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row by row from the top-left.
    pub fn texels(&self) -> &[[f32; 3]] {
        &self.texels
    }

    /// Whether every texel is grey (r = g = b), so one channel describes the map.
    pub fn is_monochrome(&self) -> bool {
        self.monochrome
    }

    /// Whether every texel holds the same value, so a renderer may skip the map fetch.
    pub fn is_constant(&self) -> bool {
        self.texels.iter().all(|t| *t == self.texels[0])
    }

    /// The largest channel value of any texel.
    pub fn max_value(&self) -> f32 {
        self.texels.iter().flatten().fold(0.0f32, |m, v| m.max(*v))
    }

    /// The texel at (x, y), clamped to the image.
    pub fn texel(&self, x: i64, y: i64) -> [f32; 3] {
        let x = x.clamp(0, i64::from(self.width) - 1) as usize;
        let y = y.clamp(0, i64::from(self.height) - 1) as usize;
        self.texels[y * self.width as usize + x]
    }

    /// The number of mip levels: ⌊log₂ max(width, height)⌋ + 1, as a GPU texture with a full chain has.
    pub fn level_count(&self) -> u32 {
        32 - self.width.max(self.height).leading_zeros()
    }

    /// Mip level `level` (0 is the map itself, clamped to the last): max(1, ⌊width / 2^level⌋) ×
    /// max(1, ⌊height / 2^level⌋) texels, each the mean of the texels of the level above whose centres fall in
    /// its footprint (a 2×2 block, 2×3 or 3×3 at an odd edge).
    pub fn level(&self, level: u32) -> &IlluminationMap {
        if level == 0 {
            return self;
        }
        let pyramid = self.pyramid.get_or_init(|| {
            let mut levels: Vec<IlluminationMap> = Vec::new();
            for l in 1..self.level_count() {
                let source = levels.last().unwrap_or(self);
                levels.push(source.halved((self.width >> l).max(1), (self.height >> l).max(1)));
            }
            levels
        });
        pyramid.get(level as usize - 1).or(pyramid.last()).unwrap_or(self)
    }

    /// This map reduced to `width` × `height` (at most its own size) by the mean over each texel's footprint.
    fn halved(&self, width: u32, height: u32) -> IlluminationMap {
        let span = |i: u32, from: u32, to: u32| {
            let lo = (u64::from(i) * u64::from(from) / u64::from(to)) as u32;
            let hi = ((u64::from(i + 1) * u64::from(from)).div_ceil(u64::from(to)) as u32).clamp(lo + 1, from);
            lo..hi
        };
        let mut texels = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            let rows = span(y, self.height, height);
            for x in 0..width {
                let columns = span(x, self.width, width);
                let mut sum = [0.0f64; 3];
                for sy in rows.clone() {
                    for sx in columns.clone() {
                        let t = self.texels[sy as usize * self.width as usize + sx as usize];
                        for c in 0..3 {
                            sum[c] += f64::from(t[c]);
                        }
                    }
                }
                let n = (rows.len() * columns.len()) as f64;
                texels.push(sum.map(|v| (v / n) as f32));
            }
        }
        IlluminationMap::from_checked_texels(width, height, texels)
    }

    /// How many texels of the map it is smooth over: 2^ℓ for the coarsest pyramid level ℓ from which a bilinear
    /// lookup reconstructs the map within [`SMOOTH_TOLERANCE`] (relative RMS over up to 256 × 256 texel centres).
    /// 1 for a map with detail at the texel scale. Measured once.
    pub fn smooth_scale(&self) -> u32 {
        *self.smooth_scale.get_or_init(|| {
            let (sx, sy) = (self.width.min(256), self.height.min(256));
            let centres: Vec<Vec2> = (0..sy)
                .flat_map(|j| {
                    (0..sx).map(move |i| {
                        // The centre of texel ⌊(i + ½) w / sx⌋: stratified over the whole map.
                        let x = ((f64::from(i) + 0.5) * f64::from(self.width) / f64::from(sx)).floor();
                        let y = ((f64::from(j) + 0.5) * f64::from(self.height) / f64::from(sy)).floor();
                        Vec2::new(
                            ((x + 0.5) / f64::from(self.width)) as f32,
                            ((y + 0.5) / f64::from(self.height)) as f32,
                        )
                    })
                })
                .collect();
            let energy: f64 = centres.iter().map(|uv| self.sample(*uv).as_dvec3().length_squared()).sum();
            if energy <= 0.0 {
                return 1 << (self.level_count() - 1);
            }
            let mut scale = 1;
            for level in 1..self.level_count() {
                let coarse = self.level(level);
                let error: f64 =
                    centres.iter().map(|uv| (coarse.sample(*uv) - self.sample(*uv)).as_dvec3().length_squared()).sum();
                if (error / energy).sqrt() > f64::from(SMOOTH_TOLERANCE) {
                    break;
                }
                scale = 1 << level;
            }
            scale
        })
    }

    /// Trilinear sample at `uv`: [`IlluminationMap::sample`] of levels ⌊lod⌋ and ⌊lod⌋ + 1, mixed by the fraction,
    /// `lod` clamped to [0, [`IlluminationMap::level_count`] − 1]. A lookup standing for a footprint of s texels
    /// (of level 0) across takes lod = log₂ s.
    pub fn sample_lod(&self, uv: Vec2, lod: f32) -> Vec3 {
        let last = (self.level_count() - 1) as f32;
        let lod = if lod.is_finite() { lod.clamp(0.0, last) } else { 0.0 };
        let l0 = lod.floor();
        let f = lod - l0;
        let a = self.level(l0 as u32).sample(uv);
        if f > 0.0 { a.lerp(self.level(l0 as u32 + 1).sample(uv), f) } else { a }
    }

    /// Bilinear sample at `uv`; zero outside [0, 1]².
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        self.sample_f64(uv.as_dvec2()).as_vec3()
    }

    /// [`IlluminationMap::sample`] in f64.
    pub fn sample_f64(&self, uv: DVec2) -> DVec3 {
        if !(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0) {
            return DVec3::ZERO;
        }
        let x = uv.x * f64::from(self.width) - 0.5;
        let y = uv.y * f64::from(self.height) - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let t = |dx: i64, dy: i64| DVec3::from(self.texel(x0 + dx, y0 + dy).map(f64::from));
        let top = t(0, 0).lerp(t(1, 0), fx);
        let bottom = t(0, 1).lerp(t(1, 1), fx);
        top.lerp(bottom, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_maps_are_smooth_over_more_texels_than_detailed_ones() {
        let radial = IlluminationMap::from_fn(256, 256, |uv| [(1.0 - 2.0 * (uv - 0.5).length()).max(0.0); 3]);
        let checker = IlluminationMap::from_fn(64, 64, |uv| {
            [if ((uv.x * 64.0) as u32 + (uv.y * 64.0) as u32).is_multiple_of(2) { 1.0 } else { 0.0 }; 3]
        });
        let constant = IlluminationMap::uniform(0.5);
        assert!(radial.smooth_scale() >= 4, "{}", radial.smooth_scale());
        assert_eq!(checker.smooth_scale(), 1);
        assert_eq!(constant.smooth_scale(), 1, "a 1×1 map has no coarser level");
        let flat = IlluminationMap::from_fn(32, 16, |_| [0.25; 3]);
        assert_eq!(flat.smooth_scale(), 32, "a constant map is smooth over its whole pyramid, to 1×1");
    }

    #[test]
    fn the_pyramid_halves_to_one_texel_and_keeps_the_mean() {
        let map = IlluminationMap::from_fn(12, 5, |uv| [uv.x * 3.0, uv.y, (uv.x * 40.0).sin().abs()]);
        assert_eq!(map.level_count(), 4);
        let sizes: Vec<(u32, u32)> = (0..5).map(|l| (map.level(l).width(), map.level(l).height())).collect();
        assert_eq!(sizes, [(12, 5), (6, 2), (3, 1), (1, 1), (1, 1)]);
        // An even size halves exactly: each texel is the mean of its 2×2 block, so the mean is kept.
        let even = IlluminationMap::from_fn(8, 4, |uv| [uv.x, uv.y * uv.y, 1.0]);
        let mean =
            |m: &IlluminationMap| m.texels().iter().map(|t| f64::from(t[1])).sum::<f64>() / m.texels().len() as f64;
        for l in 0..even.level_count() {
            assert!((mean(even.level(l)) - mean(&even)).abs() < 1e-6, "level {l}");
        }
        // Level 0 is the bilinear sample; the last level is the mean everywhere.
        let uv = Vec2::new(0.3, 0.7);
        assert_eq!(even.sample_lod(uv, 0.0), even.sample(uv));
        assert!((even.sample_lod(uv, 10.0).y as f64 - mean(&even)).abs() < 1e-6);
        // Between levels it mixes linearly.
        let half = even.sample_lod(uv, 0.5);
        assert!((half - 0.5 * (even.level(0).sample(uv) + even.level(1).sample(uv))).abs().max_element() < 1e-6);
        // Equality ignores whether the pyramid was built.
        assert_eq!(even, IlluminationMap::from_fn(8, 4, |uv| [uv.x, uv.y * uv.y, 1.0]));
    }

    #[test]
    fn bilinear_interpolates_between_texel_centres() {
        let map = IlluminationMap::new(2, 1, vec![[0.0; 3], [1.0; 3]]).unwrap();
        assert_eq!(map.sample(Vec2::new(0.25, 0.5)).x, 0.0);
        assert_eq!(map.sample(Vec2::new(0.75, 0.5)).x, 1.0);
        assert!((map.sample(Vec2::new(0.5, 0.5)).x - 0.5).abs() < 1e-6);
        // Clamped to the edge inside the square, zero outside it.
        assert_eq!(map.sample(Vec2::new(0.99, 0.5)).x, 1.0);
        assert_eq!(map.sample(Vec2::new(1.01, 0.5)).x, 0.0);
        assert_eq!(map.sample(Vec2::new(f32::NAN, 0.5)).x, 0.0);
    }

    #[test]
    fn rejects_bad_sizes_and_values() {
        assert!(IlluminationMap::new(0, 1, vec![]).is_err());
        assert!(IlluminationMap::new(2, 2, vec![[1.0; 3]; 3]).is_err());
        assert!(IlluminationMap::new(1, 1, vec![[f32::NAN, 0.0, 0.0]]).is_err());
        assert!(IlluminationMap::new(1, 1, vec![[-1.0, 0.0, 0.0]]).is_err());
    }

    #[test]
    fn flags_monochrome_and_constant_maps() {
        let grey = IlluminationMap::from_fn(4, 4, |uv| [uv.x; 3]);
        assert!(grey.is_monochrome() && !grey.is_constant());
        let red = IlluminationMap::from_fn(2, 2, |_| [1.0, 0.0, 0.0]);
        assert!(!red.is_monochrome() && red.is_constant());
        assert_eq!(IlluminationMap::uniform(2.0).max_value(), 2.0);
    }
}
