#![doc = include_str!("../README.md")]

pub mod camera;
pub mod closed_form;
pub mod display;
pub mod epipolar;
pub mod light;
pub mod map;
pub mod medium;
pub mod phase;
pub mod poisson;
pub mod ray;
pub mod reference;
pub mod surface;
pub mod terms;
pub mod visibility;
pub mod volume;

pub use camera::Camera;
pub use epipolar::{EpipolarLine, EpipolarTable};
pub use light::{DirectionalLight, Light, PointLight, SpotLight};
pub use map::IlluminationMap;
pub use medium::Medium;
pub use phase::Phase;
pub use ray::{LightGeometry, Ray};
pub use surface::SurfaceMaterial;
pub use terms::{incident_radiance, incident_radiance_f64, sample_weight, sample_weight_f64};
pub use visibility::{SphereOccluder, Unoccluded, Visibility};
pub use volume::{FogVolume, FogVolumes, MAX_FOG_VOLUMES};

/// Errors from the model's checks and from the reference integrator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A parameter lies outside its documented range.
    #[error("{field} = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// The parameter's name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the range is.
        expected: &'static str,
    },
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
    /// An illumination map's size or texels are unusable.
    #[error("bad illumination map: {reason}")]
    BadMap {
        /// What is wrong.
        reason: String,
    },
    /// A ray with a non-finite origin, a zero or non-finite direction, or a negative length.
    #[error("invalid ray: its origin, direction and length must be finite, with a non-zero direction and length >= 0")]
    InvalidRay,
    /// The ray passes through an ideal point light, where the in-scattered radiance is infinite.
    #[error("the ray passes {distance:e} m from an ideal point light; give the light a radius to regularise it")]
    RayThroughLight {
        /// The distance between the ray and the light.
        distance: f64,
    },
    /// The quadrature rejected its settings.
    #[error("quadrature failed: {0}")]
    Quadrature(String),
}
