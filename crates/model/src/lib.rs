//! The shading model of shafts: single scattering of a spot or point light in a uniform medium, after Dobashi,
//! Yamamoto & Nishita's sampling-plane method, as pure math with no GPU.
//!
//! ```
//! use glam::{DVec3, Vec3};
//! use shafts_model::{
//!     reference::{in_scattering_unshadowed, LitMedium, ReferenceSettings},
//!     Light, Medium, Phase, Ray, SpotLight,
//! };
//!
//! // The paper's Figure 6(a) medium, with a spot light five metres up, shining down.
//! let light = Light::Spot(SpotLight::pointing(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 30f32.to_radians()));
//! let lit = LitMedium { light: &light, map: None, medium: Medium::uniform(0.5), phase: Phase::nishita_normalized() };
//!
//! // The ground truth along one view ray, across the beam, and the per-vertex weight ξ the GPU would use.
//! let ray = Ray::between(DVec3::new(-4.0, 2.0, 6.0), DVec3::new(4.0, 2.0, -6.0));
//! let truth = in_scattering_unshadowed(&ray, &lit, &ReferenceSettings::default())?;
//! assert!(truth.value.x > 0.0 && truth.converged);
//!
//! let xi = shafts_model::sample_weight(Vec3::new(-4.0, 2.0, 6.0), Vec3::new(0.0, 2.0, 0.0), &light,
//!     &lit.medium, &lit.phase, 0.07);
//! assert!(xi > 0.0);
//! # Ok::<(), shafts_model::ModelError>(())
//! ```
//!
//! # The model
//!
//! Light reaching the camera along a view ray that ends on a surface T metres away (eq. 1 of the paper):
//!
//! I_c = I_o β(T) + ∫₀^T σ_s F(α) H(r) I_p(r) β(t) dt,  β(t) = e^{−σt},  I_p(r) = I(θ,Φ) e^{−σr} / r².
//!
//! - [`Medium`]: σ (extinction) and σ_s (scattering), and β.
//! - [`Phase`]: Nishita's K(1 + 9cos¹⁶(α/2)), isotropic, Henyey–Greenstein.
//! - [`SpotLight`], [`PointLight`], [`Light`]: I(θ,Φ) = intensity × colour × falloff × map, with the projective
//!   mapping of [`IlluminationMap`]s.
//! - [`incident_radiance`] (eq. 4) and [`sample_weight`] (ξ, eq. 7), in f32 for real time and f64 for checks.
//! - [`mod@reference`]: the f64 ground truth for one ray, by adaptive Gauss–Kronrod in an angular variable.
//! - [`closed_form`]: exact special cases, used as test oracles.
//! - [`poisson`]: the bound on a uniform plane sum's error near the light, and the spacing for a target error.
//! - [`surface`]: the surface term I_o, glTF's metallic-roughness BRDF, and the ambient constant.
//! - [`display`]: the ACES fit and the sRGB transfer functions of the display image.
//!
//! # Conventions
//!
//! - Right-handed world space, +Y up, metres, as in glTF. Cameras look down their local −Z.
//! - Lights follow glTF `KHR_lights_punctual`: they shine down local −Z; cone angles are half-angles in radians;
//!   intensity is in candela. See [`light`] for θ, Φ and the map projections.
//! - The phase angle α is between the light's direction of travel and the direction to the camera; α = 0 is forward
//!   scattering. Functions take cos α ([`phase`]).
//! - Colours and maps are linear RGB f32.
//! - Unlike the paper's eqs. (5)–(7), which fold σ into K, σ_s is explicit here.
//!
//! # Documented ranges
//!
//! Coefficients finite and ≥ 0; K finite and ≥ 0; |g| < 1; 0 ≤ inner ≤ outer < π/2 with outer > 0; finite
//! positions, unit orientations. Within them no function here returns NaN or infinity; the reference integrator
//! returns an error instead for a ray through an ideal point light.

pub mod closed_form;
pub mod display;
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

pub use light::{Light, PointLight, SpotLight};
pub use map::IlluminationMap;
pub use medium::Medium;
pub use phase::Phase;
pub use ray::{LightGeometry, Ray};
pub use surface::SurfaceMaterial;
pub use terms::{incident_radiance, incident_radiance_f64, sample_weight, sample_weight_f64};
pub use visibility::{SphereOccluder, Unoccluded, Visibility};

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
