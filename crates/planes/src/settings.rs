//! What to generate: spacing, depth range, grid, weight mode, culling and slab quadrature.

use crate::PlanesError;

/// The most planes one mesh may have.
pub const MAX_PLANES: u32 = 4096;

/// The most quads along either side of a plane's grid.
pub const MAX_GRID: u32 = 4096;

/// How the planes are spread over their depth range [z₀, z₁] (view depths, metres).
///
/// Each plane k sits at view depth z_k and stands for a *slab* [z_k⁻, z_k⁺] of view depth; the slabs tile the
/// range without gaps or overlaps. Along a view ray that makes angle ψ with the view axis, a slab of depth Δz is
/// Δt = Δz / cos ψ long.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spacing {
    /// `count` planes evenly spaced: Δz = (z₁ − z₀)/count, slab k = [z₀ + kΔz, z₀ + (k+1)Δz], the plane at its
    /// middle. The paper's method.
    Uniform {
        /// Number of planes, ≤ [`MAX_PLANES`]. 0 gives an empty mesh.
        count: u32,
    },
    /// Planes a fixed `spacing` Δz apart on a lattice anchored at the camera's near plane, slab m =
    /// [near + mΔz, near + (m+1)Δz], keeping the slabs that overlap [z₀, z₁]. The planes stay put as the light
    /// moves.
    Fixed {
        /// Δz, metres, finite and > 0. At most [`MAX_PLANES`] slabs may overlap the range.
        spacing: f32,
    },
    /// `count` planes, denser near the light's view depth z_L: z = z_L + w sinh(v) with v evenly spaced over
    /// [asinh((z₀ − z_L)/w), asinh((z₁ − z_L)/w)]. Spacing is about w·Δv within `core` of the light's depth and
    /// grows in proportion to |z − z_L| beyond, which keeps the near-light error e^{−2πh/Δt} of
    /// `shafts_model::poisson` roughly constant for rays passing at h ∝ |z − z_L|.
    NearLight {
        /// Number of planes, ≤ [`MAX_PLANES`]. 0 gives an empty mesh.
        count: u32,
        /// w, metres, finite and > 0: the half-width of the evenly spaced core around the light's depth.
        core: f32,
    },
}

/// Which view depths the planes span.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DepthRange {
    /// Where the light's bounded volume (its cone, cut at [`crate::influence_radius`]) meets the view frustum:
    /// the planes go only where they can pick up light. The range is computed the same way whether culling is on
    /// or off, so culling never moves a plane.
    Light,
    /// The whole frustum, [near, far]; with culling on, planes outside the light's volume are then skipped.
    Frustum,
    /// An explicit range of view depths, clamped to [near, far].
    Explicit {
        /// Nearest view depth, metres.
        near: f32,
        /// Farthest view depth, metres.
        far: f32,
    },
}

/// What each vertex's `weight` holds, and so what the fragment shader computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeightMode {
    /// The paper's ξ(t_k) (eq. 7) at the vertex, times the slab's length along the vertex's ray,
    /// Δt = Δz / cos ψ: `shafts_model::sample_weight` with `dt = Δz·t/z`.
    Point,
    /// The exact integral of σ_s F(α) e^{−σ(t+r)} w(r) / (r² + ε²) over the vertex's slab, along the vertex's view
    /// ray (see [`crate::slab`]). Removes the plane sum's near-light error.
    Slab,
    /// Nothing per vertex (`weight` = 0): the fragment shader evaluates ξ (eq. 7) at each fragment, the paper's
    /// "programmable shaders" future work.
    Fragment,
}

/// The quadrature of [`WeightMode::Slab`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabSettings {
    /// Gauss–Legendre points per piece of the angular interval, 1 to 8. Default 3.
    ///
    /// For Nishita and isotropic phases the unattenuated integral is taken in closed form and these points only
    /// estimate the phase-weighted mean of the attenuation e^{−σ(t+r)} w(r) over the slab; with 1 point the
    /// attenuation is factored out at the slab's angular midpoint. For Henyey–Greenstein they integrate everything.
    pub points: u32,
    /// The widest piece, in v = asinh((t − b)/h'), that one Gauss–Legendre rule covers, in (0, 8]. Default 0.5.
    /// In v the weight 1/r² becomes sech v and the attenuation stays smooth however close the ray passes the
    /// light, so even phase lobes as sharp as Henyey–Greenstein's need no finer pieces.
    pub max_piece: f32,
    /// Rays closer than this (metres) to the light are treated as passing at this distance, which keeps the slab
    /// weight of a vertex whose ray goes through an ideal point light finite. Default 1e-4. A light's `radius`
    /// regularises physically and applies too.
    pub min_ray_distance: f32,
}

impl Default for SlabSettings {
    fn default() -> Self {
        Self { points: 3, max_piece: 0.5, min_ray_distance: 1e-4 }
    }
}

/// Everything [`crate::generate`] needs besides the camera and the light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneSettings {
    /// How the planes are spaced. Default `Uniform { count: 40 }`, the paper's Figure 6(a).
    pub spacing: Spacing,
    /// Which depths they span. Default [`DepthRange::Light`].
    pub depth_range: DepthRange,
    /// Quads per plane, across and up, each ≥ 1 and ≤ [`MAX_GRID`]. Default [30, 30].
    pub grid: [u32; 2],
    /// What the vertices carry. Default [`WeightMode::Point`].
    pub weights: WeightMode,
    /// Skip planes and drop quads the light cannot reach. Default `true`. Lossless: see [`crate::cull`].
    pub cull: bool,
    /// An intensity cutoff, in radiance per metre of view ray (the light's intensity unit per m³, cd/m³ for
    /// candela), finite and > 0, or `None` (the default) for none. With a cutoff, the light's volume ends at the
    /// distance [`crate::cutoff_radius`] beyond which no metre of any view ray can gather more than this, even
    /// unshadowed; culling is then lossy by at most that much per metre.
    pub intensity_cutoff: Option<f32>,
    /// A distance from the light, metres, finite and > 0, beyond which every ray the light sends is blocked by
    /// opaque geometry, so that no medium beyond it is lit — for instance the farthest caster depth of a shadow map
    /// that covers the whole cone — or `None` (the default). Culling treats the light's volume as ending there;
    /// lossless for lights whose shadows are applied to the medium (H = 0 beyond it).
    pub occlusion_radius: Option<f32>,
    /// Insert a column and a row of vertices through the light's projection, when it is in view. Default `false`.
    pub vertex_at_light: bool,
    /// Divide the inverse-square geometry G ([`crate::eval::geometry_factor`]) out of the vertex weights and have
    /// the fragment shader multiply its own G back, for [`WeightMode::Point`] and [`WeightMode::Slab`]. Default
    /// `false` (the paper's Gouraud-interpolated ξ). The values at the vertices are unchanged, but between them
    /// only the slowly varying phase and attenuation are interpolated, which removes most of the interpolation
    /// error near the light (see the crate docs for figures).
    pub inverse_square_per_fragment: bool,
    /// Slab quadrature, for [`WeightMode::Slab`].
    pub slab: SlabSettings,
    /// The widest piece, radians of the angle seen from the light, into which a fragment under a spot map's
    /// epipolar table cuts its stretch of view ray ([`crate::eval::table_stretch_intensity`]: one table lookup, one
    /// weight and one H each), in [[`MIN_PIECE_ANGLE`], [`MAX_PIECE_ANGLE`]]; `None` (the default) for
    /// [`crate::eval::stretch_piece_angle`] of the plane count. It sets how finely such fragments follow H along
    /// their stretch, whatever the plane count: one plane with narrower pieces can cost less than more planes at
    /// the same error (`docs/benchmarks.md`). Ignored elsewhere.
    pub piece_angle: Option<f32>,
}

/// The narrowest [`PlaneSettings::piece_angle`], radians: at most [`crate::eval::STRETCH_MAX_PIECES`] pieces cut a
/// stretch anyway.
pub const MIN_PIECE_ANGLE: f32 = 0.005;
/// The widest [`PlaneSettings::piece_angle`], radians, within which the fragments' small-angle rotations hold to
/// 3e-6 ([`crate::eval::small_angle_cos_sin`]).
pub const MAX_PIECE_ANGLE: f32 = 0.5;

impl Default for PlaneSettings {
    fn default() -> Self {
        Self {
            spacing: Spacing::Uniform { count: 40 },
            depth_range: DepthRange::Light,
            grid: [30, 30],
            weights: WeightMode::Point,
            cull: true,
            intensity_cutoff: None,
            occlusion_radius: None,
            vertex_at_light: false,
            inverse_square_per_fragment: false,
            slab: SlabSettings::default(),
            piece_angle: None,
        }
    }
}

impl PlaneSettings {
    /// The paper's Figure 6(a) setting, 40 planes of 30×30 quads, with the given weight mode.
    pub fn paper(weights: WeightMode) -> Self {
        Self { weights, ..Self::default() }
    }

    /// The most accurate per-vertex setting for `count` uniform planes of `grid`×`grid` quads: exact slab weights,
    /// the inverse square restored per fragment and a vertex at the light's projection. Near the light it errs
    /// by about 1% where the paper's point sampling errs by 100% and more (see the crate docs).
    pub fn accurate(count: u32, grid: u32) -> Self {
        Self {
            spacing: Spacing::Uniform { count },
            grid: [grid, grid],
            weights: WeightMode::Slab,
            inverse_square_per_fragment: true,
            vertex_at_light: true,
            ..Self::default()
        }
    }

    /// Checks the documented ranges.
    ///
    /// # Errors
    ///
    /// [`PlanesError::InvalidSettings`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), PlanesError> {
        let bad = |field: &'static str, value: f64, expected: &'static str| {
            Err(PlanesError::InvalidSettings { field, value, expected })
        };
        match self.spacing {
            Spacing::Uniform { count } | Spacing::NearLight { count, .. } if count > MAX_PLANES => {
                return bad("count", f64::from(count), "at most MAX_PLANES planes");
            }
            Spacing::Fixed { spacing } if !(spacing.is_finite() && spacing > 0.0) => {
                return bad("spacing", f64::from(spacing), "a finite spacing > 0 metres");
            }
            Spacing::NearLight { core, .. } if !(core.is_finite() && core > 0.0) => {
                return bad("core", f64::from(core), "a finite width > 0 metres");
            }
            _ => {}
        }
        if let DepthRange::Explicit { near, far } = self.depth_range
            && !(near.is_finite() && far.is_finite() && near <= far)
        {
            return bad("depth_range", f64::from(far - near), "finite depths with near <= far");
        }
        for n in self.grid {
            if !(1..=MAX_GRID).contains(&n) {
                return bad("grid", f64::from(n), "1 to MAX_GRID quads per side");
            }
        }
        if let Some(r) = self.occlusion_radius
            && !(r.is_finite() && r > 0.0)
        {
            return bad("occlusion_radius", f64::from(r), "a finite distance > 0 metres");
        }
        if let Some(c) = self.intensity_cutoff
            && !(c.is_finite() && c > 0.0)
        {
            return bad("intensity_cutoff", f64::from(c), "a finite radiance per metre > 0");
        }
        if let Some(a) = self.piece_angle
            && !(MIN_PIECE_ANGLE..=MAX_PIECE_ANGLE).contains(&a)
        {
            return bad("piece_angle", f64::from(a), "MIN_PIECE_ANGLE to MAX_PIECE_ANGLE radians");
        }
        let slab = &self.slab;
        if !(1..=8).contains(&slab.points) {
            return bad("slab.points", f64::from(slab.points), "1 to 8 Gauss-Legendre points");
        }
        if !(slab.max_piece > 0.0 && slab.max_piece <= 8.0) {
            return bad("slab.max_piece", f64::from(slab.max_piece), "a width in (0, 8]");
        }
        if !(slab.min_ray_distance.is_finite() && slab.min_ray_distance > 0.0) {
            return bad("slab.min_ray_distance", f64::from(slab.min_ray_distance), "a finite distance > 0 metres");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_caught() {
        assert!(PlaneSettings::default().validate().is_ok());
        assert!(PlaneSettings::accurate(40, 30).validate().is_ok());
        assert_eq!(PlaneSettings::paper(WeightMode::Point), PlaneSettings::default());
        let ok = PlaneSettings::default();
        let cases = [
            PlaneSettings { grid: [0, 4], ..ok },
            PlaneSettings { grid: [4, MAX_GRID + 1], ..ok },
            PlaneSettings { spacing: Spacing::Uniform { count: MAX_PLANES + 1 }, ..ok },
            PlaneSettings { spacing: Spacing::Fixed { spacing: 0.0 }, ..ok },
            PlaneSettings { spacing: Spacing::Fixed { spacing: f32::NAN }, ..ok },
            PlaneSettings { spacing: Spacing::NearLight { count: 4, core: -1.0 }, ..ok },
            PlaneSettings { depth_range: DepthRange::Explicit { near: 2.0, far: 1.0 }, ..ok },
            PlaneSettings { intensity_cutoff: Some(0.0), ..ok },
            PlaneSettings { slab: SlabSettings { points: 0, ..SlabSettings::default() }, ..ok },
            PlaneSettings { slab: SlabSettings { points: 9, ..SlabSettings::default() }, ..ok },
            PlaneSettings { slab: SlabSettings { max_piece: 0.0, ..SlabSettings::default() }, ..ok },
            PlaneSettings { slab: SlabSettings { min_ray_distance: 0.0, ..SlabSettings::default() }, ..ok },
            PlaneSettings { piece_angle: Some(0.0), ..ok },
            PlaneSettings { piece_angle: Some(f32::NAN), ..ok },
            PlaneSettings { piece_angle: Some(MAX_PIECE_ANGLE * 1.01), ..ok },
        ];
        for s in cases {
            assert!(matches!(s.validate(), Err(PlanesError::InvalidSettings { .. })), "{s:?}");
        }
        for angle in [MIN_PIECE_ANGLE, 0.05, MAX_PIECE_ANGLE] {
            assert!(PlaneSettings { piece_angle: Some(angle), ..ok }.validate().is_ok(), "{angle}");
        }
        let Err(PlanesError::InvalidSettings { field, .. }) = PlaneSettings { piece_angle: Some(1.0), ..ok }.validate()
        else {
            panic!("a piece angle of 1 rad should be refused");
        };
        assert_eq!(field, "piece_angle");
    }
}
