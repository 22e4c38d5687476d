//! The scene file's schema: what a `.ron` scene holds, field by field.
//!
//! Every struct here has `#[serde(default)]`, so a field left out takes the default given in its docs and files
//! written before a field existed keep loading; and `#[serde(deny_unknown_fields)]`, so a misspelt field is an error
//! rather than silently ignored.
//!
//! # Units
//!
//! Metres for distances; **degrees** for every angle in the file, with `_degrees` in the field name (the loader
//! converts them to the radians [`shafts_model`] uses); candela for intensities; per metre for σ; linear RGB for
//! colours; paths relative to the scene file, with `/` as separator.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};
use shafts_model::Phase;

/// The newest scene-file version this build reads and the version it writes.
pub const CURRENT_VERSION: u32 = 1;

/// A scene file: camera, medium, lights, geometry and render settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    /// The file format's version, [`CURRENT_VERSION`] for files this build writes. Required in files.
    pub version: u32,
    /// Free text shown by tools; may be empty.
    pub description: String,
    /// The viewpoint.
    pub camera: Camera,
    /// The participating medium.
    pub medium: MediumSettings,
    /// Any number of spot and point lights.
    pub lights: Vec<LightSettings>,
    /// glTF files to draw, each placed by a transform.
    pub geometry: Vec<GeometryRef>,
    /// How to render.
    pub render: RenderSettings,
}

impl Default for Scene {
    /// Version [`CURRENT_VERSION`], the default camera and medium, no lights and no geometry.
    fn default() -> Self {
        Self {
            version: CURRENT_VERSION,
            description: String::new(),
            camera: Camera::default(),
            medium: MediumSettings::default(),
            lights: Vec::new(),
            geometry: Vec::new(),
            render: RenderSettings::default(),
        }
    }
}

/// Which way something points: used by the camera and the lights, which both look down their local −Z.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Aim {
    /// Towards a point in world space, keeping local +Y as close to world +Y as possible (world −Z when looking
    /// straight up or down), as [`shafts_model::light::orientation_towards`] does.
    LookAt(Vec3),
    /// Along a world-space direction (need not be unit length), with the same up rule as `LookAt`.
    Direction(Vec3),
    /// An explicit rotation from local to world space: a unit quaternion `(x, y, z, w)`, as glTF stores it.
    Orientation(Quat),
}

impl Default for Aim {
    /// Straight down.
    fn default() -> Self {
        Aim::Direction(Vec3::NEG_Y)
    }
}

impl Aim {
    /// The rotation from local to world space for something at `position`; `None` when the aim is degenerate
    /// (a target at the position, a zero or non-finite direction or quaternion).
    pub fn orientation(&self, position: Vec3) -> Option<Quat> {
        let direction = match *self {
            Aim::LookAt(target) => target - position,
            Aim::Direction(d) => d,
            Aim::Orientation(q) => {
                let len = q.length();
                return (q.is_finite() && len > 0.0).then(|| q / len);
            }
        };
        let usable = direction.is_finite() && direction.length_squared() > 1e-12 * position.length_squared().max(1.0);
        usable.then(|| shafts_model::light::orientation_towards(direction))
    }
}

/// A perspective camera looking down its local −Z (glTF's convention).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Camera {
    /// Position in world space, metres. Default (0, 1.5, 6).
    pub position: Vec3,
    /// Where it looks. Default `LookAt((0, 1.2, 0))`.
    pub aim: Aim,
    /// Vertical field of view, degrees, in (0, 180). Default 45.
    pub fov_y_degrees: f32,
    /// Near clipping distance, metres, > 0. Default 0.05.
    pub near: f32,
    /// Far clipping distance, metres, > near. Default 100.
    pub far: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            position: Vec3::new(0.0, 1.5, 6.0),
            aim: Aim::LookAt(Vec3::new(0.0, 1.2, 0.0)),
            fov_y_degrees: 45.0,
            near: 0.05,
            far: 100.0,
        }
    }
}

/// The participating medium: [`shafts_model::Medium`] plus its [`Phase`] function.
///
/// The paper has one σ and folds it into its phase constant K; shafts keeps the scattering coefficient σ_s explicit.
/// To reproduce a paper setting (σ, K), write `extinction: σ, scattering: σ, phase: Nishita(k: K/σ)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MediumSettings {
    /// σ (σ_t), the extinction coefficient, per metre, finite and ≥ 0. Default 0.1.
    pub extinction: f32,
    /// σ_s, the scattering coefficient, per metre, finite and ≥ 0 (physically ≤ extinction). Default 0.1.
    pub scattering: f32,
    /// The phase function: `Nishita(k: …)`, `Isotropic` or `HenyeyGreenstein(g: …)`. Default Nishita with
    /// K = 1/(8π), the normalised form.
    pub phase: PhaseSettings,
    /// Fog volumes, at most 8: boxes the medium is limited to. Empty (the default): the medium fills space.
    /// Where volumes overlap their densities add. A directional light needs at least one.
    pub volumes: Vec<FogVolumeSettings>,
}

impl Default for MediumSettings {
    fn default() -> Self {
        let m = shafts_model::Medium::default();
        Self { extinction: m.extinction, scattering: m.scattering, phase: Phase::default().into(), volumes: Vec::new() }
    }
}

impl MediumSettings {
    /// The model's medium. Volumes beyond the eighth or out of range (which validation reports) are left out.
    pub fn medium(&self) -> shafts_model::Medium {
        let volumes: Vec<shafts_model::FogVolume> = self
            .volumes
            .iter()
            .map(FogVolumeSettings::model_volume)
            .filter(|v| v.validate().is_ok())
            .take(shafts_model::MAX_FOG_VOLUMES)
            .collect();
        let volumes = shafts_model::FogVolumes::new(&volumes).unwrap_or_default();
        shafts_model::Medium { extinction: self.extinction, scattering: self.scattering, volumes }
    }
}

/// A fog volume: a box of medium with a transform, as Bevy's and Godot's `FogVolume` have.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FogVolumeSettings {
    /// A name for tools; may be empty.
    pub name: String,
    /// The box's centre, world space, metres. Default the origin.
    pub center: Vec3,
    /// The box's full size along its local X, Y and Z, metres, each > 0. Default (10, 10, 10).
    pub size: Vec3,
    /// Rotation about world +Y, degrees, finite. Default 0.
    pub yaw_degrees: f32,
    /// Then about the box's own X (tilting its −Z face up for a positive angle), degrees, finite. Default 0.
    pub pitch_degrees: f32,
    /// Then about the box's own Z, degrees, finite. Default 0.
    pub roll_degrees: f32,
    /// Factor on the medium's coefficients inside the box, finite and ≥ 0. Default 1.
    pub density: f32,
}

impl Default for FogVolumeSettings {
    fn default() -> Self {
        Self {
            name: String::new(),
            center: Vec3::ZERO,
            size: Vec3::splat(10.0),
            yaw_degrees: 0.0,
            pitch_degrees: 0.0,
            roll_degrees: 0.0,
            density: 1.0,
        }
    }
}

impl FogVolumeSettings {
    /// The box's rotation: yaw about world +Y, then pitch about its own X, then roll about its own Z.
    pub fn orientation(&self) -> glam::Quat {
        let [yaw, pitch, roll] = [self.yaw_degrees, self.pitch_degrees, self.roll_degrees].map(f32::to_radians);
        glam::Quat::from_euler(glam::EulerRot::YXZ, yaw, pitch, roll)
    }

    /// The model's volume.
    pub fn model_volume(&self) -> shafts_model::FogVolume {
        shafts_model::FogVolume {
            center: self.center,
            orientation: self.orientation(),
            half_extents: 0.5 * self.size,
            density: self.density,
        }
    }
}

/// The phase function, as the file spells it: the file's own copy of [`shafts_model::Phase`], so that the format
/// stays stable whatever the model's types do.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PhaseSettings {
    /// Nishita's K (1 + 9 cos¹⁶(α/2)) (the paper's eq. 3).
    Nishita {
        /// K, finite and ≥ 0. 1/(8π) ≈ 0.0398 normalises it.
        k: f32,
    },
    /// 1/(4π).
    Isotropic,
    /// Henyey–Greenstein with asymmetry `g` in (−1, 1).
    HenyeyGreenstein {
        /// Asymmetry: > 0 forward, < 0 backward.
        g: f32,
    },
}

impl From<Phase> for PhaseSettings {
    fn from(p: Phase) -> Self {
        match p {
            Phase::Nishita { k } => PhaseSettings::Nishita { k },
            Phase::Isotropic => PhaseSettings::Isotropic,
            Phase::HenyeyGreenstein { g } => PhaseSettings::HenyeyGreenstein { g },
        }
    }
}

impl From<PhaseSettings> for Phase {
    fn from(p: PhaseSettings) -> Self {
        match p {
            PhaseSettings::Nishita { k } => Phase::Nishita { k },
            PhaseSettings::Isotropic => Phase::Isotropic,
            PhaseSettings::HenyeyGreenstein { g } => Phase::HenyeyGreenstein { g },
        }
    }
}

/// The kind of a light and its cone.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum LightKind {
    /// A cone of light (glTF's spot light).
    Spot {
        /// Half-angle inside which the light is at full intensity, degrees, 0 ≤ inner ≤ outer. Default 24.
        #[serde(default = "default_inner_degrees")]
        inner_angle_degrees: f32,
        /// Half-angle outside which the light is dark, degrees, 0 < outer < 90. Default 30.
        #[serde(default = "default_outer_degrees")]
        outer_angle_degrees: f32,
    },
    /// An omnidirectional light; its map is latitude–longitude with the pole on the aim.
    Point,
    /// A light from infinitely far away (the sun) shining along the aim. Its `position` only places the editor's
    /// handle; `intensity_candela`, `range`, `radius` and `map` do not apply. It lights the medium inside the
    /// medium's fog volumes, which it needs.
    Directional {
        /// Illuminance on a surface facing the light, lux, finite and ≥ 0 (glTF's directional intensity).
        /// Default 10.
        #[serde(default = "default_illuminance_lux")]
        illuminance_lux: f32,
    },
}

fn default_illuminance_lux() -> f32 {
    10.0
}

fn default_inner_degrees() -> f32 {
    24.0
}

fn default_outer_degrees() -> f32 {
    30.0
}

impl Default for LightKind {
    fn default() -> Self {
        LightKind::Spot { inner_angle_degrees: default_inner_degrees(), outer_angle_degrees: default_outer_degrees() }
    }
}

/// One light, with shafts' volumetric extras.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightSettings {
    /// A name for tools; may be empty.
    pub name: String,
    /// Spot (with its cone), point or directional. Default a spot with 24° inner and 30° outer half-angles.
    pub kind: LightKind,
    /// Position in world space, metres. Default (0, 5, 0).
    pub position: Vec3,
    /// Which way the light's local −Z points (the cone's axis; the lat-long map's pole). Default straight down.
    pub aim: Aim,
    /// Luminous intensity on the axis, candela, finite and ≥ 0. Default 100.
    pub intensity_candela: f32,
    /// Linear-RGB colour factor, each channel finite and ≥ 0. Default white (1, 1, 1).
    pub color: Vec3,
    /// The illumination map I(θ,Φ) modulating the intensity. Default none (uniform).
    pub map: MapRef,
    /// Whether objects in the beam cast shadow volumes into the medium (the paper's H). Default true.
    pub casts_volumetric_shadows: bool,
    /// Factor on this light's in-scattered light only (not on the surfaces it lights), finite and ≥ 0. Default 1.
    pub volumetric_multiplier: f32,
    /// glTF's range cut-off, metres, > 0; `None` for unlimited. Default `None`.
    pub range: Option<f32>,
    /// Regularisation radius ε, metres, finite and ≥ 0: the inverse square law becomes 1/(r² + ε²). Default 0.
    pub radius: f32,
}

impl Default for LightSettings {
    fn default() -> Self {
        Self {
            name: String::new(),
            kind: LightKind::default(),
            position: Vec3::new(0.0, 5.0, 0.0),
            aim: Aim::default(),
            intensity_candela: 100.0,
            color: Vec3::ONE,
            map: MapRef::None,
            casts_volumetric_shadows: true,
            volumetric_multiplier: 1.0,
            range: None,
            radius: 0.0,
        }
    }
}

/// Where a light's illumination map comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum MapRef {
    /// No map: the light is uniform inside its cone.
    #[default]
    None,
    /// An image file: PNG or JPEG (8- or 16-bit, sRGB-decoded), EXR or Radiance HDR (linear). Texel values are
    /// factors on the light's intensity.
    Image {
        /// Path relative to the scene file.
        path: String,
    },
    /// A procedural map ([`crate::maps::preset`]).
    Preset {
        /// Which pattern.
        preset: MapPreset,
        /// Width and height in texels, ≥ 1. Default 256.
        #[serde(default = "default_map_resolution")]
        resolution: u32,
    },
    /// An IES LM-63 photometric profile, converted to the light's mapping ([`crate::ies`]).
    Ies {
        /// Path relative to the scene file.
        path: String,
        /// When true (the default) the light's intensity becomes the profile's peak candela, so that the light
        /// reproduces the measured table in absolute terms and `intensity_candela` is ignored; when false the profile
        /// only shapes the beam and `intensity_candela` sets its peak.
        #[serde(default = "default_true")]
        keep_candela: bool,
        /// The generated map's size, ≥ 1: `resolution` × `resolution` texels for a spot light, `2·resolution` ×
        /// `resolution` (latitude–longitude) for a point light. Default 256.
        #[serde(default = "default_map_resolution")]
        resolution: u32,
    },
}

fn default_map_resolution() -> u32 {
    256
}

fn default_true() -> bool {
    true
}

/// Procedural illumination maps, in the spot's projective square (the outer cone is the inscribed circle).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MapPreset {
    /// 1 everywhere.
    Uniform,
    /// A smooth radial falloff, (1 − ρ²)² with ρ the distance from the centre in units of the cone's radius; the
    /// paper's "good" map. Low frequency: it does not alias.
    SmoothRadial,
    /// A window gobo: a grid of bright panes separated by dark bars, with softened edges.
    Window {
        /// Panes across, ≥ 1.
        panes_x: u32,
        /// Panes down, ≥ 1.
        panes_y: u32,
        /// Bar width as a fraction of the map's width, in [0, 0.5).
        bar_width: f32,
        /// Edge softness as a fraction of the map's width, ≥ 0; 0 gives hard (anti-aliased) edges.
        softness: f32,
    },
    /// A checkerboard of `cells` × `cells` squares: the paper's "bad", high-frequency map, which aliases.
    HighFrequency {
        /// Squares across, ≥ 1.
        cells: u32,
    },
}

/// A glTF file placed in the scene.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeometryRef {
    /// Path to a `.gltf` or `.glb` file, relative to the scene file.
    pub path: String,
    /// Applied on top of the file's own node transforms. Default identity.
    pub transform: Transform,
    /// Whether the file's `KHR_lights_punctual` spot and point lights join the scene's lights (with default
    /// volumetric settings). Default false.
    pub import_lights: bool,
}

/// A translation, rotation and scale, applied in the order scale, rotate, translate (glTF's TRS).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Transform {
    /// Metres. Default (0, 0, 0).
    pub translation: Vec3,
    /// A unit quaternion `(x, y, z, w)`. Default identity.
    pub rotation: Quat,
    /// Per-axis factors, finite and non-zero. Default (1, 1, 1).
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self { translation: Vec3::ZERO, rotation: Quat::IDENTITY, scale: Vec3::ONE }
    }
}

impl Transform {
    /// The matrix of this transform (column vectors: `M · p`).
    pub fn matrix(&self) -> glam::Mat4 {
        glam::Mat4::from_scale_rotation_translation(self.scale, self.rotation.normalize(), self.translation)
    }
}

/// How the in-scattering is computed: in scene files, by the renderer and on the command line (`--method`, with
/// the `clap` feature).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Method {
    /// The paper's method: sampling planes, ξ per quad-grid vertex, interpolated across quads.
    #[default]
    Planes,
    /// Sampling planes with ξ evaluated per fragment instead of per vertex.
    PlanesFragment,
    /// Per-pixel ray marching, the baseline engines use.
    Raymarch,
}

impl Method {
    /// Every method.
    pub const ALL: [Method; 3] = [Method::Planes, Method::PlanesFragment, Method::Raymarch];

    /// The name used on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::Planes => "planes",
            Method::PlanesFragment => "planes-fragment",
            Method::Raymarch => "raymarch",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How the sampling planes are spaced along the view direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum PlaneSpacing {
    /// The paper's scheme: planes `delta_t` metres apart (Δt), starting where the light's volume begins in view.
    Uniform {
        /// Δt, metres, finite and > 0.
        delta_t: f32,
    },
    /// Evenly spaced, with Δt chosen so that the planes span the depth range of the light's volume. The default.
    #[default]
    FitToLight,
    /// Non-uniform: denser around the light's depth, where the plane sum's error is largest (see
    /// [`shafts_model::poisson`]). `strength` in [0, 1): 0 is `FitToLight`; larger values pull planes closer to the
    /// light.
    ConcentrateNearLight {
        /// How strongly planes gather near the light, in [0, 1).
        strength: f32,
    },
}

/// How each plane's contribution is weighted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum SlabWeights {
    /// The paper's eq. (5): ξ at the plane times Δt. Flickers near the light as the camera moves.
    PointSampled,
    /// Each plane carries the exact integral over its slab, which removes that error (`docs/model.md`).
    #[default]
    Integrated,
}

/// The resolution the in-scattering is drawn at, as a fraction of the image's width and height. Below full
/// resolution it is upsampled by nearest depth, so shafts stay sharp at silhouettes; what it costs in error is
/// measured by `shafts bench` (`docs/benchmarks.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum ScatterResolution {
    /// Every pixel. The default.
    #[default]
    Full,
    /// Half the width and height: a quarter of the pixels.
    Half,
    /// A quarter of the width and height: a sixteenth of the pixels.
    Quarter,
}

impl ScatterResolution {
    /// Every resolution, full first.
    pub const ALL: [Self; 3] = [Self::Full, Self::Half, Self::Quarter];

    /// The divisor of the width and height: 1, 2 or 4.
    pub fn divisor(self) -> u32 {
        match self {
            Self::Full => 1,
            Self::Half => 2,
            Self::Quarter => 4,
        }
    }

    /// A short name for tables and the command line: `full`, `half`, `quarter`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Full => "full",
            Self::Half => "half",
            Self::Quarter => "quarter",
        }
    }
}

/// How a scene's quality knobs are chosen. The default is `Auto { error: 0.01 }`
/// ([`Quality::DEFAULT_ERROR`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Quality {
    /// As `method`, `plane_count`, `raymarch_steps` and `scatter_resolution` say.
    Manual,
    /// The renderer picks, per light, the method and its knob (plane count or ray-march steps), and the
    /// scattering resolution, that it predicts reach a relative RMSE of I_s of at most `error` at the least cost
    /// (`shafts_render::auto`). The four manual knobs are then ignored; the others still apply.
    Auto {
        /// The target relative RMSE of I_s, in [0.001, 0.5] (0.01 is 1%).
        error: f32,
    },
}

impl Quality {
    /// The smallest and largest error target `Auto` accepts.
    pub const ERROR_RANGE: (f32, f32) = (0.001, 0.5);
    /// The error target of the default quality: a relative RMSE of I_s of 1%.
    pub const DEFAULT_ERROR: f32 = 0.01;
}

impl Default for Quality {
    fn default() -> Self {
        Self::Auto { error: Self::DEFAULT_ERROR }
    }
}

/// Render settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSettings {
    /// Which method. Default `Planes`.
    pub method: Method,
    /// Output width and height in pixels, each in 1..=16384. Default (512, 512).
    pub image_size: (u32, u32),
    /// n, the number of sampling planes, in 1..=4096. Default 40.
    pub plane_count: u32,
    /// Plane spacing. Default `FitToLight`.
    pub plane_spacing: PlaneSpacing,
    /// Slab weights. Default `Integrated`.
    pub slab_weights: SlabWeights,
    /// Quads per plane, across and down, each in 1..=1024. Default (20, 20).
    pub quad_grid: (u32, u32),
    /// Under a spot light's map with `Integrated` slab weights: the widest piece, in degrees seen from the light,
    /// into which each plane's fragments cut their stretch of view ray, one shadow lookup a piece, in
    /// [`RenderSettings::PIECE_ANGLE_DEGREES`]. One plane with narrower pieces can reach an error more cheaply
    /// than more planes. Default `None`: from the plane count (9.17° for one or two planes, 0.32 rad / n for
    /// more, at least 2.29°).
    pub piece_angle_degrees: Option<f32>,
    /// Width and height of the light's shadow map in texels, in 16..=16384. Default 1024.
    pub shadow_map_resolution: u32,
    /// Exposure in stops: the image is scaled by 2^exposure_ev before tone mapping, finite. Default 0.
    pub exposure_ev: f32,
    /// Whether to add bloom. Default false.
    pub bloom: bool,
    /// Steps per pixel for `Raymarch`, in 1..=4096. Default 64.
    pub raymarch_steps: u32,
    /// The resolution the in-scattering is drawn at. Default `Full`.
    pub scatter_resolution: ScatterResolution,
    /// Below full `scatter_resolution`, draw again at full resolution the pixels whose upsample is unsure (the
    /// four reduced texels around them disagree, as at a shaft's edge), for the lights the ray march draws.
    /// Default false.
    pub refine_edges: bool,
    /// Whether the knobs above are taken as they are (`Manual`) or chosen for an error target. Default
    /// `Auto(error: 0.01)`: the knobs above apply when it is `Manual`, and to what `Auto` does not choose.
    pub quality: Quality,
}

impl RenderSettings {
    /// The range of [`RenderSettings::piece_angle_degrees`].
    pub const PIECE_ANGLE_DEGREES: (f32, f32) = (0.3, 28.6);
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            method: Method::Planes,
            image_size: (512, 512),
            plane_count: 40,
            plane_spacing: PlaneSpacing::default(),
            slab_weights: SlabWeights::default(),
            quad_grid: (20, 20),
            piece_angle_degrees: None,
            shadow_map_resolution: 1024,
            exposure_ev: 0.0,
            bloom: false,
            raymarch_steps: 64,
            scatter_resolution: ScatterResolution::Full,
            refine_edges: false,
            quality: Quality::default(),
        }
    }
}
