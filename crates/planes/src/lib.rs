#![doc = include_str!("../README.md")]
// Range checks are written `!(x > 0.0)` on purpose: unlike `x <= 0.0`, they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod cull;
pub mod eval;
pub mod mesh;
pub mod settings;
pub mod slab;

pub use cull::{cutoff_radius, influence_radius};
pub use eval::{
    Fragment, FragmentSample, FragmentStage, clip_to_cone, fragment_sample, geometry_factor, shade_fragment,
};
pub use mesh::{
    COVERAGE_GRID, MAX_FALLOFF_TABLE_ANGLE, PlaneInfo, PlaneMesh, PlaneStats, PlaneVertex, VertexAttribute, generate,
    tabulates_falloff,
};
pub use settings::{
    DepthRange, MAX_GRID, MAX_PIECE_ANGLE, MAX_PLANES, MIN_PIECE_ANGLE, PlaneSettings, SlabSettings, Spacing,
    WeightMode,
};
pub use shafts_model::Camera;
pub use slab::slab_weight;

use shafts_model::{Light, ModelError};

/// The light's position; the origin for a directional light, whose code paths never read it.
pub(crate) fn apex(light: &Light) -> glam::Vec3 {
    light.position().unwrap_or(glam::Vec3::ZERO)
}

/// Errors from plane generation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanesError {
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
