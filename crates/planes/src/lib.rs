//! Sampling planes for volumetric light shafts, after Dobashi, Yamamoto & Nishita (2000): n planes parallel to
//! the image plane, each a grid of quads, whose additive blending sums the in-scattering integral of
//! `shafts_model` (eqs. 5–7), culled to the light's volume, with a CPU evaluator that sums them as the GPU does.
//!
//! ```
//! use glam::{Vec2, Vec3};
//! use shafts_model::{reference::LitMedium, Light, Medium, Phase, SpotLight};
//! use shafts_planes::{generate, Camera, PlaneSettings, WeightMode};
//!
//! // The notes' benchmark scene: a spot light 5 m up shining down, seen from (0, 1.5, 6).
//! let mut spot = SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians());
//! spot.range = Some(6.0);
//! let light = Light::Spot(spot);
//! let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.5), phase: Phase::Nishita { k: 30.0 } };
//! let camera = Camera::looking_at(Vec3::new(0.0, 1.5, 6.0), Vec3::new(0.0, 1.2, 0.0), Vec3::Y);
//!
//! // The paper's 40 planes of 30×30 quads, with exact slab weights.
//! let mesh = generate(&camera, &lit, &PlaneSettings::paper(WeightMode::Slab))?;
//! let stats = mesh.stats();
//! assert_eq!(stats.planes + stats.planes_skipped, 40);
//! assert!(stats.quads_culled > 0 && stats.quads > 0);
//! let bytes: &[u8] = bytemuck::cast_slice(mesh.vertices()); // ready for a vertex buffer
//! assert_eq!(bytes.len(), 32 * mesh.vertices().len());
//!
//! // The CPU evaluator: what the GPU pass will write at the centre of the image, in the beam.
//! let radiance = mesh.radiance_unshadowed(&lit, Vec2::new(0.0, 0.0));
//! assert!(radiance.x > 0.0 && radiance.is_finite());
//! # Ok::<(), shafts_planes::PlanesError>(())
//! ```
//!
//! # Conventions
//!
//! - World space is right-handed, +Y up, metres; lights follow `shafts_model` (glTF `KHR_lights_punctual`).
//! - The [`Camera`] looks down its local −Z with +Y up; NDC x and y run from −1 to 1 (y up) and depth from 0 at
//!   the near plane to 1 at the far plane (WebGPU, [`glam::Mat4::perspective_rh`]). *View depth* z is the
//!   distance along the camera's forward axis; t is the distance along a view ray, t = z / cos ψ for a ray at
//!   angle ψ to the axis. Pixel centres are at [`Camera::pixel_ndc`].
//! - Radiance and weights are linear, per channel, f32 on the GPU path and in the evaluator; the slab integrals
//!   and the culling geometry are computed in f64.
//!
//! # What is generated
//!
//! - **Planes.** A lattice of view depths ([`Spacing`]: uniform, fixed spacing, or denser near the light) over a
//!   depth range ([`DepthRange`], by default where the light's volume meets the frustum). Plane k stands for the
//!   slab [z⁻, z⁺] around it; the slabs tile the range. The lattice never depends on culling.
//! - **Quads.** Each plane covers the frustum's cross-section at its depth exactly with an nx×ny grid, evenly
//!   spaced in NDC, optionally with a column and a row through the light's projection
//!   ([`PlaneSettings::vertex_at_light`]). Every plane has the same NDC grid lines ([`PlaneMesh::grid_lines`]).
//! - **Buffers.** [`PlaneVertex`] (32 bytes: position, weight, slab, plane index) and `u32` triangle-list indices,
//!   6 per quad; see [`PlaneMesh`] for the order and the triangle split.
//! - **Weights** ([`WeightMode`]): the paper's ξ(t_k)·Δt per vertex, the exact slab integral per vertex
//!   ([`slab`]), or nothing (ξ per fragment). Optionally the inverse-square factor is divided out of the vertex
//!   weights and restored per fragment ([`PlaneSettings::inverse_square_per_fragment`]).
//! - **Culling** ([`cull`]): planes and quads that cannot contribute are dropped, losslessly; [`PlaneStats`]
//!   counts what was made and skipped.
//! - **The evaluator** ([`eval`]): [`PlaneMesh::radiance`] sums the planes for one pixel as the GPU rasterises and
//!   blends them.
//!
//! # The GPU contract: per vertex and per fragment
//!
//! Per vertex, computed here: the world `position`, the `weight`, the plane's `slab` [z⁻, z⁺] and its index
//! `plane` ([`PlaneVertex`] lists the offsets and formats). Per fragment, computed by the shader:
//!
//! 1. `position` and `weight` interpolated over the triangle (`slab` and `plane` flat). Each quad is the two
//!    triangles v₀₀v₁₀v₁₁ and v₀₀v₁₁v₀₁, counter-clockwise seen from the camera. The planes are parallel to the
//!    image plane, so perspective-correct interpolation is linear in screen space and in NDC.
//! 2. I(θ,Φ) = `light.intensity_towards(normalize(position − light), map)`: emission × cone falloff × map.
//! 3. H, the visibility of `position` from the light (shadow map).
//! 4. ξ = `weight`, times [`geometry_factor`] when the mesh was made with `inverse_square_per_fragment`, or
//!    `sample_weight(camera, position, …, Δt)` with Δt = (z⁺ − z⁻)·t/z in [`WeightMode::Fragment`].
//! 5. Output I·H·ξ, added into the target (blend `One + One`), with a `Less` depth test against the scene and no
//!    depth writes. One draw call over all indices draws the planes nearest first, the evaluator's order.
//!
//! [`shade_fragment`] is steps 2 and 4 in Rust, the function a WGSL port must match, and [`FragmentStage`]
//! (from [`PlaneMesh::fragment_stage`]) is what the shader's uniforms need besides the light, medium, phase and
//! camera. To reproduce [`PlaneMesh::radiance`] on the GPU, upload [`PlaneMesh::vertices`] and
//! [`PlaneMesh::indices`] unchanged and follow these steps at each pixel centre; the remaining differences are
//! f32 rasterisation and interpolation rounding, and the order of additions in the blend unit.
//!
//! # Accuracy
//!
//! Measured against the `shafts_model` f64 reference by `examples/accuracy.rs` (which prints the full tables).
//!
//! **Near the light.** A camera with a 3° field of view on a point light 3 m away, 41 planes 0.07 m apart,
//! σ = 0.5, Nishita's phase with K = 1/(8π), 64×64 quads; the worst relative error over 8 pixels whose rays pass
//! the light at h:
//!
//! | mode | h = 1 mm | 5 mm | 10 mm | 20 mm | 50 mm |
//! |---|---:|---:|---:|---:|---:|
//! | point (the paper), a plane through the light | 1045% | 125% | 18% | 6.4% | 0.30% |
//! | point, the light halfway between planes | 91% | 58% | 25% | 4.0% | 0.10% |
//! | ξ per fragment, a plane through the light | 738% | 82% | 12% | 6.3% | 0.26% |
//! | slab | 47% | 7.5% | 2.0% | 0.49% | 0.06% |
//! | slab, inverse square (and phase) per fragment | 0.04% | 0.01% | < 0.01% | < 0.01% | < 0.01% |
//! | [`PlaneSettings::accurate`] (the above and a vertex at the light) | 0.01% | 0.01% | < 0.01% | < 0.01% | < 0.01% |
//! | point, [`Spacing::NearLight`] with a 5 cm core | 82% | 4.6% | 2.5% | 0.66% | 0.23% |
//!
//! Point sampling errs within the Poisson bound of `shafts_model::poisson` (coth(πh/Δt) − 1 for an isotropic
//! phase; the forward lobe of Nishita's lessens it), and the error changes sign as the planes move past the light. Slab weights remove that error; what remains is Gouraud interpolation of a 1/h
//! peak, and of the phase angle that turns by half a turn as the ray passes the light, across quads much wider
//! than h. Restoring the inverse square per fragment, with the phase integrated in closed form over the
//! fragment's own stretch of ray ([`geometry_factor`]), removes both and leaves only the attenuation to be
//! interpolated: with 32×32 quads the accurate setting errs by at most 0.02% (0.11% at h = 1 mm without the
//! vertex at the light); before the phase moved into the fragment it erred by 0.8–1% there.
//!
//! **Far from the light.** The notes' benchmark scene (a 30° spot with a 6 m range, the apex out of view,
//! σ = 0.5), 36 pixels across the beam, mean (worst) relative error: with the paper's 40 planes of 30×30, 0.096%
//! (0.29%) for point weights, 0.089% (0.28%) for slab weights and 0.088% (0.17%) for ξ per fragment; with 128 planes
//! of 64×64, 0.12% (0.24%), 0.12% (0.24%) and 0.011% (0.025%). Here the plane sum is already accurate and what
//! is left of the per-vertex modes is Gouraud interpolation of ξ, chiefly of glTF's range window near the end of
//! the range; restoring the inverse square and the phase per fragment, with the cone's falloff integrated along
//! the fragments that leave the inner cone ([`fragment_sample`]), gives 0.081% (0.13%) with 40 planes of 30×30
//! and 0.033% (0.093%) with 128 of 64×64.
//!
//! # Performance
//!
//! `benches/planes.rs` times [`PlaneMesh::regenerate`] into a reused mesh (no allocation after the first frame)
//! in the benchmark scene, on one core. With point weights and culling it makes 15 893 vertices for the paper's
//! 40 planes of 30×30 and 205 997 for 128 planes of 64×64, in about 0.22 ms and 2.3–2.5 ms of CPU time on the
//! project's shared 2-core machine (0.13 ms and 1.6 ms with ξ per fragment; slab weights, which integrate in f64
//! per vertex, take about 5 ms and 70 ms). The time goes to writing the buffers (32-byte vertices and 6 indices per
//! quad, 11 MB per frame at 128×64×64), to the ξ kernel (branch-free, vectorised, with its own `exp`), and to
//! the exact culling (two quadratics per grid line per plane).
//!
//! # Limitations
//!
//! - A slab weight integrates the unshadowed F/r² and attenuation along the ray; I(θ,Φ) and H are taken at the
//!   plane, as the GPU does per fragment. Where they vary within a slab — across a shadow edge, across a spot's
//!   falloff, or near its apex, where the direction from the light turns through the slab and part of it lies
//!   outside the cone — the error is that of point-sampling them, O(Δt). With the inverse square restored per
//!   fragment ([`PlaneSettings::accurate`]) the cone is no longer point-sampled: fragments whose stretch of ray
//!   leaves the inner cone integrate I·ξ along it ([`fragment_sample`]), at about twice the cost of a plain
//!   fragment on lavapipe; H still is, and so is an illumination map inside the inner cone.
//! - An intensity cutoff makes culling lossy by design, by at most the cutoff per metre of view ray.
//! - Rays through an ideal point light are regularised at [`SlabSettings::min_ray_distance`].

// Range checks are written `!(x > 0.0)` on purpose: unlike `x <= 0.0`, they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod camera;
pub mod cull;
pub mod eval;
pub mod mesh;
pub mod settings;
pub mod slab;

pub use camera::Camera;
pub use cull::{cutoff_radius, influence_radius};
pub use eval::{
    Fragment, FragmentSample, FragmentStage, clip_to_cone, fragment_sample, geometry_factor, shade_fragment,
};
pub use mesh::{PlaneInfo, PlaneMesh, PlaneStats, PlaneVertex, VertexAttribute, generate};
pub use settings::{DepthRange, MAX_GRID, MAX_PLANES, PlaneSettings, SlabSettings, Spacing, WeightMode};
pub use slab::slab_weight;

use shafts_model::ModelError;

/// Errors from plane generation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanesError {
    /// A camera parameter lies outside its documented range (including `near >= far` and a zero-area viewport).
    #[error("invalid camera: {field} = {value}: expected {expected}")]
    InvalidCamera {
        /// The parameter's name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the range is.
        expected: &'static str,
    },
    /// A setting lies outside its documented range.
    #[error("invalid plane settings: {field} = {value}: expected {expected}")]
    InvalidSettings {
        /// The setting's name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the range is.
        expected: &'static str,
    },
    /// The light, medium or phase function is out of range.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A fixed spacing would put more than [`MAX_PLANES`] planes in the depth range.
    #[error("a fixed spacing gives {planes} planes, more than MAX_PLANES")]
    TooManyPlanes {
        /// How many planes it would give.
        planes: f64,
    },
    /// The mesh could need more vertices or indices than `u32` can address.
    #[error("the planes could need {vertices} vertices, beyond u32 indexing")]
    TooLarge {
        /// The most vertices the lattice could need.
        vertices: u64,
    },
}

#[cfg(test)]
mod tests;
