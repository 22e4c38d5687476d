//! What one frame is rendered with: the method and its quality knobs.

use shafts_planes::{Camera, DepthRange, PlaneSettings, Spacing, WeightMode};
pub use shafts_scene::{Method, ScatterResolution};
use shafts_scene::{PlaneSpacing, RenderSettings, SlabWeights};

/// How one light's in-scattering is drawn: the method and the knob it has per light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightQuality {
    /// The method.
    pub method: Method,
    /// Sampling planes, for the plane methods (the count of an evenly or near-light spaced set; a fixed spacing
    /// keeps its own).
    pub plane_count: u32,
    /// Steps per pixel, for the ray march.
    pub raymarch_steps: u32,
    /// For the planes under a spot map's epipolar table: the widest piece of a fragment's stretch, radians
    /// ([`PlaneSettings::piece_angle`]); `None` keeps the frame's.
    pub piece_angle: Option<f32>,
    /// Drawn at full resolution even when the frame's [`FrameOptions::scatter_resolution`] is reduced: for a light
    /// whose I_s the nearest-depth upsample would blur, such as one in view, beside lights that upsample well.
    pub full_resolution: bool,
}

/// Everything that decides how a frame is rendered, apart from the scene and the camera.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameOptions {
    /// The in-scattering method of every light that [`FrameOptions::lights`] does not name.
    pub method: Method,
    /// Per-light method and knob, by the scene's light index; lights past its end use `method`, `planes` and
    /// `raymarch_steps`. Empty by default; [`crate::auto`] fills it.
    pub lights: Vec<LightQuality>,
    /// Plane generation for the plane methods (`weights` is forced to `Fragment` for `PlanesFragment`).
    pub planes: PlaneSettings,
    /// Steps per pixel for the ray march.
    pub raymarch_steps: u32,
    /// Whether the ray march jitters per pixel and frame.
    pub raymarch_jitter: bool,
    /// Linear exposure factor.
    pub exposure: f32,
    /// Bloom mix, 0 for none.
    pub bloom: f32,
    /// Shadow-map resolution, texels.
    pub shadow_resolution: u32,
    /// The resolution the in-scattering is drawn at; below full it is upsampled by nearest depth.
    pub scatter_resolution: ScatterResolution,
    /// At a reduced [`Self::scatter_resolution`], draw each spot or point light whose I_s peak reaches into the image
    /// ([`crate::light_peak_in_image`]) at full resolution: I_s grows like 1 / distance towards the light's
    /// projection, which the upsample blurs. On by default; the editor's drag preview turns it off.
    pub lights_in_view_at_full: bool,
    /// At a reduced [`Self::scatter_resolution`], march again at full resolution the pixels whose upsample is
    /// unsure ([`shafts_composite::refine::needs_refinement`]: the four reduced texels around them spread by more
    /// than 1/32 of the largest, as at a shaft's edge). Applies when every light drawn at the reduced resolution
    /// is ray-marched. Off by default.
    pub refine_edges: bool,
    /// PCF radius of the shadow lookups, texels.
    pub pcf_radius: u32,
    /// Read GPU timestamps back after the frame (waits for the GPU).
    pub measure: bool,
    /// Keep the in-scattering I_s in an HDR target of its own, so that [`crate::Renderer::read_scatter`] can read
    /// it alone (error measurements). Off by default: I_s is added to the surfaces' target, which saves one
    /// full-size HDR target.
    pub separate_scatter: bool,
}

impl Default for FrameOptions {
    fn default() -> Self {
        Self::from_settings(&RenderSettings::default())
    }
}

impl FrameOptions {
    /// The options a scene file asks for.
    pub fn from_settings(settings: &RenderSettings) -> Self {
        let weights = match (settings.method, settings.slab_weights) {
            (Method::PlanesFragment, _) => WeightMode::Fragment,
            (_, SlabWeights::PointSampled) => WeightMode::Point,
            (_, SlabWeights::Integrated) => WeightMode::Slab,
        };
        let count = settings.plane_count;
        let spacing = match settings.plane_spacing {
            PlaneSpacing::Uniform { delta_t } => Spacing::Fixed { spacing: delta_t },
            PlaneSpacing::FitToLight => Spacing::Uniform { count },
            // A core of (1 − strength) of a metre-scale half-width: 0 is nearly uniform, 0.9 gathers tightly.
            PlaneSpacing::ConcentrateNearLight { strength } => {
                Spacing::NearLight { count, core: (2.0 * (1.0 - strength.clamp(0.0, 0.99))).max(0.02) }
            }
        };
        // Integrated slab weights go with their exact near-light companions: the inverse-square factor restored per
        // fragment and a vertex at the light's projection (shafts_planes::PlaneSettings::accurate).
        let exact = weights == WeightMode::Slab;
        let planes = PlaneSettings {
            spacing,
            depth_range: DepthRange::Light,
            grid: [settings.quad_grid.0, settings.quad_grid.1],
            weights,
            inverse_square_per_fragment: exact,
            vertex_at_light: exact,
            piece_angle: settings
                .piece_angle_degrees
                .map(|d| d.to_radians().clamp(shafts_planes::MIN_PIECE_ANGLE, shafts_planes::MAX_PIECE_ANGLE)),
            ..PlaneSettings::default()
        };
        Self {
            method: settings.method,
            lights: Vec::new(),
            planes,
            raymarch_steps: settings.raymarch_steps,
            raymarch_jitter: false,
            exposure: settings.exposure_ev.exp2(),
            bloom: if settings.bloom { 0.15 } else { 0.0 },
            shadow_resolution: settings.shadow_map_resolution,
            scatter_resolution: settings.scatter_resolution,
            lights_in_view_at_full: true,
            refine_edges: settings.refine_edges,
            pcf_radius: 1,
            measure: false,
            separate_scatter: false,
        }
    }

    /// Whether each of the frame's `lights`, seen by `camera` in a `size` image, is drawn at full resolution when
    /// the frame's in-scattering is reduced: its [`LightQuality::full_resolution`], or
    /// [`Self::lights_in_view_at_full`] for a light in view, with the margin of a frame that refines its edges
    /// or not ([`Self::refines_edges`]).
    pub fn lights_at_full_resolution(
        &self,
        lights: &[&shafts_model::Light],
        camera: &Camera,
        size: [u32; 2],
    ) -> Vec<bool> {
        let refines = self.refines_edges(lights, camera, size);
        (lights.iter().enumerate()).map(|(i, light)| self.drawn_at_full(i, light, camera, size, refines)).collect()
    }

    /// Whether a reduced frame of `lights` takes the in-view margin of a frame that refines its edges
    /// ([`crate::REFINED_IN_VIEW_MARGIN_TEXELS`]): it asks to refine ([`Self::refine_edges`]) and every light it
    /// draws reduced with that margin is ray-marched, so that it does refine. Otherwise the wider margin applies
    /// (and the frame still refines if the lights it then draws reduced are all ray-marched).
    pub fn refines_edges(&self, lights: &[&shafts_model::Light], camera: &Camera, size: [u32; 2]) -> bool {
        self.refine_edges
            && (lights.iter().enumerate()).all(|(i, light)| {
                self.light_quality(i).method == Method::Raymarch || self.drawn_at_full(i, light, camera, size, true)
            })
    }

    fn drawn_at_full(
        &self,
        index: usize,
        light: &shafts_model::Light,
        camera: &Camera,
        size: [u32; 2],
        refines: bool,
    ) -> bool {
        self.light_quality(index).full_resolution
            || self.kept_at_full(light, camera, size, self.scatter_resolution, refines)
    }

    /// Whether [`Self::lights_in_view_at_full`] keeps `light` at full resolution in a frame whose in-scattering is
    /// drawn at `resolution`, refining its edges or not (`refines`, [`crate::light_peak_in_image`]).
    pub fn kept_at_full(
        &self,
        light: &shafts_model::Light,
        camera: &Camera,
        size: [u32; 2],
        resolution: ScatterResolution,
        refines: bool,
    ) -> bool {
        self.lights_in_view_at_full && crate::light_peak_in_image(light, camera, size, resolution.divisor(), refines)
    }

    /// How light `index` is drawn.
    pub fn light_quality(&self, index: usize) -> LightQuality {
        self.lights.get(index).copied().unwrap_or(LightQuality {
            method: self.method,
            plane_count: match self.planes.spacing {
                Spacing::Uniform { count } | Spacing::NearLight { count, .. } => count,
                Spacing::Fixed { .. } => 0,
            },
            raymarch_steps: self.raymarch_steps,
            piece_angle: None,
            full_resolution: false,
        })
    }

    /// The plane settings of a light drawn with `quality` (its method decides the weights; its count replaces
    /// the spacing's).
    pub fn plane_settings_for(&self, quality: &LightQuality) -> PlaneSettings {
        let mut planes = self.planes;
        planes.spacing = match planes.spacing {
            Spacing::Uniform { .. } => Spacing::Uniform { count: quality.plane_count },
            Spacing::NearLight { core, .. } => Spacing::NearLight { count: quality.plane_count, core },
            fixed @ Spacing::Fixed { .. } => fixed,
        };
        planes.piece_angle = quality.piece_angle.or(planes.piece_angle);
        if quality.method == Method::PlanesFragment {
            planes.weights = WeightMode::Fragment;
        } else if planes.weights == WeightMode::Fragment {
            planes.weights = WeightMode::Slab;
        }
        planes
    }

    /// The plane settings as the frame's method uses them.
    pub fn plane_settings(&self) -> PlaneSettings {
        let mut planes = self.planes;
        if self.method == Method::PlanesFragment {
            planes.weights = WeightMode::Fragment;
        } else if planes.weights == WeightMode::Fragment {
            planes.weights = WeightMode::Slab;
        }
        planes
    }
}
