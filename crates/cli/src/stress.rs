//! `shafts stress`: a numerical-stability sweep over extreme configurations, each rendered on the GPU by every
//! method (planes with point weights, planes with slab weights, planes with fragment weights, the ray march).
//!
//! The cases start from the built-in benchmark scene (a floor, a sphere, a spot light from above) and push one
//! thing to an extreme: σ from 0 to 50; the light exactly on a sampling plane (and on a vertex of its grid),
//! inside the view, behind the camera; the camera inside the cone; near = 10⁻⁴ with far = 10⁵; cone half-angles
//! from 0.1° to 89.9°; K from 0 to 10⁴; images from 1×1 to 4096×4096; an all-zero illumination map, a map of
//! one texel, a map of one-texel-wide stripes and (above the test level) a 4096² map.
//!
//! Each render is checked for
//!
//! - **NaN and Inf** in I_s and in the final linear image;
//! - **bound violations**: pixels whose I_s exceeds the unshadowed, full-intensity integral along the pixel's ray
//!   to the far plane, Σ_lights multiplier · max emission · max map · σ_s · max F · ∫₀^far dt / (r² + ε²)
//!   ([`shafts_model::closed_form::unattenuated_inverse_square`] with h' = √(h² + ε²)), which bounds the
//!   attenuated, shadowed, windowed integral;
//! - **convergence** (at a small size, on the cases that have a meaningful reference): the relative RMSE of I_s
//!   against the reference ([`shafts_reference`]) at three quality levels ([`QUALITY_LEVELS`]: 16, 96 and 512
//!   planes of 6², 16² and 32² quads, their pieces under a spot's epipolar table 0.04, 0.0067 and 0.005 rad, or
//!   16, 128 and 1024 ray-march steps, with 256², 1024² and 4096² shadow maps) must
//!   not grow from one level to the next, and the highest level must halve the lowest level's error or reach
//!   [`CONVERGED_ERROR`] (a level may exceed the one before by 10% of it plus 0.5% of the reference).
//!   Silhouette pixels ([`Reference::silhouettes`]), where the rasteriser's sub-pixel precision decides which
//!   surface a pixel shows, are left out of this comparison.
//!
//! Any NaN, Inf, violation, render error or failure to converge is a failure; the command exits non-zero.

use crate::args::{StressArgs, StressLevel};
use crate::metrics::compare_excluding;
use crate::progress::Progress;
use anyhow::Result;
use glam::{DVec2, DVec3, UVec2, Vec3};
use serde::Serialize;
use shafts_model::closed_form::unattenuated_inverse_square;
use shafts_model::{IlluminationMap, Light, LightGeometry, Medium, Phase, Ray};
use shafts_planes::{Camera, DepthRange, Spacing, WeightMode};
use shafts_reference::{Reference, ReferenceOptions};
use shafts_render::{FrameOptions, GpuContext, Method, Renderer};
use shafts_scene::LoadedScene;

/// An error below which a setting counts as converged whatever its lower levels did.
pub const CONVERGED_ERROR: f64 = 0.01;

/// Relative slack on I_s against the bound, for f32 rounding.
const BOUND_SLACK: f64 = 1e-3;

/// One quality level of the convergence check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quality {
    /// Ray-march steps.
    pub steps: u32,
    /// Planes.
    pub planes: u32,
    /// Quads per plane side.
    pub grid: u32,
    /// Shadow-map resolution.
    pub shadow: u32,
}

/// The quality levels of the convergence check. The grid and the shadow map rise with the sample count, or the
/// interpolation across quads and the shadow map's resolution would put a floor under the error.
pub const QUALITY_LEVELS: [Quality; 3] = [
    Quality { steps: 16, planes: 16, grid: 6, shadow: 256 },
    Quality { steps: 128, planes: 96, grid: 16, shadow: 1024 },
    Quality { steps: 1024, planes: 512, grid: 32, shadow: 4096 },
];

/// One extreme configuration.
#[derive(Clone, Debug)]
pub struct StressCase {
    /// A name such as `sigma=50` or `cone=89.9deg`.
    pub name: String,
    /// The scene.
    pub scene: LoadedScene,
    /// The camera, before its aspect is set for the image.
    pub view: Camera,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The options every method starts from (its method and quality are set per render).
    pub options: FrameOptions,
    /// Whether the convergence check runs on this case.
    pub convergence: bool,
    /// Keep the plane count odd (a plane stays on the light).
    pub odd_planes: bool,
}

/// The methods every case is rendered by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Planes, ξ per vertex, point-sampled (the paper's eq. 5).
    PlanesPoint,
    /// Planes, exact slab integrals per vertex.
    PlanesSlab,
    /// Planes, ξ per fragment.
    PlanesFragment,
    /// The ray march.
    Raymarch,
}

impl Variant {
    /// All of them.
    pub const ALL: [Variant; 4] =
        [Variant::PlanesPoint, Variant::PlanesSlab, Variant::PlanesFragment, Variant::Raymarch];

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Variant::PlanesPoint => "planes/point",
            Variant::PlanesSlab => "planes/slab",
            Variant::PlanesFragment => "planes-fragment",
            Variant::Raymarch => "raymarch",
        }
    }

    /// `base` set up for this variant at `quality` planes or steps (`None`: the base's own).
    pub fn options(self, base: &FrameOptions, quality: Option<u32>, odd_planes: bool) -> FrameOptions {
        let mut o = base.clone();
        o.measure = false;
        o.separate_scatter = true;
        let count = |n: u32| if odd_planes { n | 1 } else { n };
        match self {
            Variant::Raymarch => {
                o.method = Method::Raymarch;
                if let Some(q) = quality {
                    o.raymarch_steps = q;
                }
            }
            planes => {
                o.method = if planes == Variant::PlanesFragment { Method::PlanesFragment } else { Method::Planes };
                o.planes.weights = match planes {
                    Variant::PlanesPoint => WeightMode::Point,
                    Variant::PlanesSlab => WeightMode::Slab,
                    _ => WeightMode::Fragment,
                };
                if let Some(q) = quality {
                    o.planes.spacing = match o.planes.spacing {
                        Spacing::NearLight { core, .. } => Spacing::NearLight { count: count(q), core },
                        _ => Spacing::Uniform { count: count(q) },
                    };
                }
            }
        }
        o
    }
}

/// The checks of one render.
#[derive(Clone, Debug, Serialize)]
pub struct RenderCheck {
    /// The case.
    pub case: String,
    /// The method.
    pub variant: Variant,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// NaN values in I_s or the linear image.
    pub nan: usize,
    /// Infinite values in I_s or the linear image.
    pub inf: usize,
    /// Pixels whose I_s exceeds the bound.
    pub over_bound: usize,
    /// The largest I_s / bound over the pixels (0 where the bound is 0 and I_s is 0).
    pub max_bound_ratio: f64,
    /// The largest I_s value.
    pub max_scatter: f64,
    /// A GPU or settings error, if the render failed.
    pub error: Option<String>,
}

impl RenderCheck {
    /// Whether this render failed any check.
    pub fn failed(&self) -> bool {
        self.nan > 0 || self.inf > 0 || self.over_bound > 0 || self.error.is_some()
    }
}

/// The convergence of one method on one case.
#[derive(Clone, Debug, Serialize)]
pub struct ConvergenceCheck {
    /// The case.
    pub case: String,
    /// The method.
    pub variant: Variant,
    /// (quality, relative RMSE of I_s) per level.
    pub errors: Vec<(u32, f64)>,
    /// Whether it passed (see the module docs).
    pub converged: bool,
    /// Why it was not checked, when the reference is below f32's range.
    pub note: Option<String>,
}

/// What kind of check failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureKind {
    /// NaN or Inf in an image.
    NonFinite,
    /// I_s above its bound.
    OverBound,
    /// A render or set-up error.
    Error,
    /// The error did not fall as quality rose.
    Convergence,
}

/// One failed check.
#[derive(Clone, Debug, Serialize)]
pub struct Failure {
    /// The case.
    pub case: String,
    /// The method, when the failure is one method's.
    pub variant: Option<Variant>,
    /// What failed.
    pub kind: FailureKind,
    /// The report line.
    pub line: String,
}

/// A failure the sweep finds in the renderer as it stands, with its cause. `shafts stress` reports known failures
/// like any other, with the cause beneath, and exits non-zero; [`StressReport::known_but_absent`] lists the ones
/// that no longer occur, so that the list can be kept true. Both belong to the full sweep; the reduced one of the
/// test suite must pass with no failure at all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KnownFailure {
    /// The case.
    pub case: &'static str,
    /// The method; `None` for every method.
    pub variant: Option<Variant>,
    /// What fails.
    pub kind: FailureKind,
    /// The sweep levels at which it shows (the sizes differ between levels).
    pub levels: &'static [StressLevel],
    /// Why, in the renderer.
    pub cause: &'static str,
}

/// The failures of the renderer as it stands (see `docs/benchmarks.md`).
pub const KNOWN_FAILURES: &[KnownFailure] = &[KnownFailure {
    case: "light-on-plane-and-vertex",
    variant: Some(Variant::PlanesPoint),
    kind: FailureKind::OverBound,
    levels: &[StressLevel::Full],
    cause: "the paper's point-sampled plane sum next to the light: at 192×192 one pixel beside the vertex on the \
                light reaches 1.06 × the unattenuated integral's bound (Poisson: a plane sum of 1/r² can exceed the \
                integral by coth(πh/Δt) for a ray h from the light); slab weights stay under it and converge",
}];

impl KnownFailure {
    fn matches(&self, f: &Failure) -> bool {
        self.case == f.case && self.kind == f.kind && (self.variant.is_none() || self.variant == f.variant)
    }
}

/// Everything the sweep found.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StressReport {
    /// Every render.
    pub renders: Vec<RenderCheck>,
    /// Every convergence check.
    pub convergence: Vec<ConvergenceCheck>,
    /// Every failure.
    pub failures: Vec<Failure>,
    /// The level that ran.
    pub level: Option<StressLevel>,
}

impl StressReport {
    /// Whether nothing failed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }

    /// The failures that are not in [`KNOWN_FAILURES`].
    pub fn unexpected(&self) -> Vec<&Failure> {
        self.failures.iter().filter(|f| !KNOWN_FAILURES.iter().any(|k| k.matches(f))).collect()
    }

    /// The known failures that did not occur, among those listed for this level whose case was run.
    pub fn known_but_absent(&self) -> Vec<&'static KnownFailure> {
        KNOWN_FAILURES
            .iter()
            .filter(|k| self.level.is_some_and(|l| k.levels.contains(&l)))
            .filter(|k| {
                self.convergence.iter().any(|c| c.case == k.case) || self.renders.iter().any(|r| r.case == k.case)
            })
            .filter(|k| !self.failures.iter().any(|f| k.matches(f)))
            .collect()
    }
}

/// The per-pixel bound on I_s for `scene` seen by `camera` (see the module docs).
pub fn scatter_bound(scene: &LoadedScene, camera: &Camera, width: u32, height: u32) -> Vec<f64> {
    let mut out = Vec::with_capacity((width * height) as usize);
    // Each light's peak, once: a map's maximum is a pass over all its texels.
    let peaks: Vec<f64> = scene
        .lights
        .iter()
        .map(|light| {
            f64::from(light.light.emission().max_element())
                * light.map.as_ref().map_or(1.0, |m| f64::from(m.max_value()))
                * f64::from(light.volumetric_multiplier)
                * f64::from(scene.medium.scattering)
                * scene.phase.max_value()
        })
        .collect();
    for j in 0..height {
        for i in 0..width {
            let ndc = Camera::pixel_ndc_f64(DVec2::new(f64::from(i), f64::from(j)), UVec2::new(width, height));
            let (origin, direction, _, far) = Reference::view_ray(camera, ndc);
            let ray = Ray { origin, direction, length: far };
            let mut bound = 0.0;
            // Inside fog volumes σ_s is at most the medium's times the sum of all densities.
            let volumes = scene.medium.volumes.as_slice();
            let densest =
                if volumes.is_empty() { 1.0 } else { volumes.iter().map(|v| f64::from(v.density)).sum::<f64>() };
            for (light, &peak) in scene.lights.iter().zip(&peaks) {
                if peak == 0.0 {
                    continue;
                }
                bound += match light.light.position() {
                    Some(position) => {
                        let g = LightGeometry::new(&ray, position.as_dvec3());
                        let h = g.distance.hypot(f64::from(light.light.radius()));
                        peak * densest * unattenuated_inverse_square(g.along, h, far)
                    }
                    // No 1/r²: at most the peak over the ray's optical length in the volumes.
                    None => peak * scene.medium.volumes.optical_length(origin, direction, 0.0, far),
                };
            }
            out.push(bound);
        }
    }
    out
}

fn base_scene() -> Result<LoadedScene> {
    Ok(shafts_scene::embedded::load("benchmark")?.0)
}

fn look(position: Vec3, target: Vec3, near: f32, far: f32) -> Camera {
    Camera { fov_y: 45f32.to_radians(), near, far, ..Camera::looking_at(position, target, Vec3::Y) }
}

fn spot_mut(scene: &mut LoadedScene) -> Option<&mut shafts_model::SpotLight> {
    match &mut scene.lights.first_mut()?.light {
        Light::Spot(s) => Some(s),
        _ => None,
    }
}

/// The cases of `level`.
///
/// # Errors
///
/// If the built-in benchmark scene does not load.
pub fn cases(level: StressLevel) -> Result<Vec<StressCase>> {
    let base = base_scene()?;
    let size = match level {
        StressLevel::Test => 12,
        StressLevel::Quick => 64,
        StressLevel::Full => 192,
    };
    let mut base_options = FrameOptions::from_settings(&base.render);
    // Each method is stressed at full resolution: the cases are about the methods' numerics, not the upsample.
    base_options.scatter_resolution = shafts_render::ScatterResolution::Full;
    base_options.shadow_resolution = 512;
    base_options.planes.spacing = Spacing::Uniform { count: 40 };
    let case = |name: String, scene: LoadedScene, view| StressCase {
        name,
        scene,
        view,
        width: size,
        height: size,
        options: base_options.clone(),
        convergence: true,
        odd_planes: false,
    };
    let view = base.camera;
    let mut out = Vec::new();

    let sigmas: &[f32] =
        if level == StressLevel::Test { &[0.0, 1.0, 50.0] } else { &[0.0, 1e-3, 0.1, 1.0, 10.0, 50.0] };
    for &sigma in sigmas {
        let mut s = base.clone();
        s.medium = Medium::uniform(sigma);
        out.push(case(format!("sigma={sigma}"), s, view));
    }

    // The light on the middle plane of an odd count over a depth range centred on it, projected to the image's
    // centre, where an even grid has a vertex: the light lies exactly on a plane and on one of its vertices.
    let mut on_plane = case(
        "light-on-plane-and-vertex".into(),
        base.clone(),
        look(Vec3::new(0.0, 5.0, 6.0), Vec3::new(0.0, 5.0, 0.0), 0.1, 100.0),
    );
    on_plane.options.planes.depth_range = DepthRange::Explicit { near: 0.1, far: 11.9 };
    on_plane.options.planes.spacing = Spacing::Uniform { count: 41 };
    on_plane.options.planes.grid = [20, 20];
    on_plane.odd_planes = true;
    out.push(on_plane);

    out.push(case(
        "light-in-view".into(),
        base.clone(),
        look(Vec3::new(0.0, 3.0, 6.0), Vec3::new(0.0, 4.5, 0.0), 0.1, 100.0),
    ));

    let mut behind = base.clone();
    if let Some(s) = spot_mut(&mut behind) {
        s.orientation = shafts_model::light::orientation_towards(Vec3::new(0.0, -5.0, -6.0).normalize());
    }
    out.push(case(
        "light-behind-camera".into(),
        behind,
        look(Vec3::new(0.0, 2.0, -1.0), Vec3::new(0.0, 1.0, -8.0), 0.1, 100.0),
    ));

    // Inside the cone (1.28 m from its axis, where it is 2.02 m wide) and 0.57 m outside the sphere's shadow
    // volume. Standing at that volume's edge instead would put much of I_s in front of the near plane, which no
    // plane can sample.
    out.push(case(
        "camera-in-cone".into(),
        base.clone(),
        look(Vec3::new(1.0, 1.5, 0.8), Vec3::new(0.0, 0.5, 0.0), 0.05, 100.0),
    ));

    let near_far = case("near=1e-4,far=1e5".into(), base.clone(), Camera { near: 1e-4, far: 1e5, ..view });
    out.push(near_far);

    let angles: &[f32] = if level == StressLevel::Test { &[0.1, 89.9] } else { &[0.1, 1.0, 10.0, 45.0, 80.0, 89.9] };
    for &angle in angles {
        let mut s = base.clone();
        if let Some(spot) = spot_mut(&mut s) {
            // Aimed beside the sphere, so that a narrow beam is not wholly in its shadow.
            spot.orientation = shafts_model::light::orientation_towards(Vec3::new(2.0, -5.0, -1.0).normalize());
            spot.outer_angle = angle.to_radians();
            spot.inner_angle = 0.8 * spot.outer_angle;
        }
        out.push(case(format!("cone={angle}deg"), s, view));
    }

    let ks: &[f32] = if level == StressLevel::Test { &[0.0, 1e4] } else { &[0.0, 1e-3, 1.0, 100.0, 1e4] };
    for &k in ks {
        let mut s = base.clone();
        s.phase = Phase::Nishita { k };
        out.push(case(format!("K={k}"), s, view));
    }

    let sizes: &[(u32, u32)] = match level {
        StressLevel::Test => &[(1, 1), (3, 2), (17, 5)],
        StressLevel::Quick => &[(1, 1), (3, 2), (17, 13), (256, 256), (512, 512)],
        StressLevel::Full => &[(1, 1), (3, 2), (17, 13), (256, 256), (1024, 1024), (4096, 4096)],
    };
    for &(w, h) in sizes {
        let mut c = case(format!("size={w}x{h}"), base.clone(), view);
        (c.width, c.height) = (w, h);
        c.convergence = w * h <= size * size;
        out.push(c);
    }

    // The sun in place of the spot, inside a 10 m × 5 m × 10 m fog volume around the scene: grazing the horizon,
    // straight down, from behind the camera, exactly along the view direction, and straight into the camera.
    let forward = view.orientation * Vec3::NEG_Z;
    let suns: &[(&str, Vec3)] = &[
        ("grazing", Vec3::new(1.0, -0.01, 0.0)),
        ("straight-down", Vec3::NEG_Y),
        ("behind-camera", Vec3::new(0.2, -0.4, -1.0)),
        ("along-view", forward),
        ("into-camera", -forward),
    ];
    let volume = shafts_model::FogVolume::from_corners(Vec3::new(-5.0, 0.0, -5.0), Vec3::new(5.0, 5.0, 5.0));
    for &(name, travel) in suns {
        let mut s = base.clone();
        s.medium = s.medium.within(shafts_model::FogVolumes::new(&[volume])?);
        if let Some(l) = s.lights.first_mut() {
            l.light = Light::Directional(shafts_model::DirectionalLight {
                orientation: shafts_model::light::orientation_towards(travel),
                illuminance: 20.0,
                color: Vec3::ONE,
            });
            l.map = None;
        }
        out.push(case(format!("sun-{name}"), s, view));
    }

    let mut zero = base.clone();
    if let Some(l) = zero.lights.first_mut() {
        l.map = Some(IlluminationMap::new(4, 4, vec![[0.0; 3]; 16])?);
    }
    out.push(case("all-zero-map".into(), zero, view));
    let mut one = base.clone();
    if let Some(l) = one.lights.first_mut() {
        l.map = Some(IlluminationMap::new(1, 1, vec![[0.5, 0.25, 1.0]])?);
    }
    out.push(case("one-texel-map".into(), one, view));
    // Maps finer than any sampling: stripes one texel wide, which only the prefiltered lookups keep from aliasing,
    // and (beyond the test level) a 4096² map, the largest the loader accepts, with its 13-level pyramid.
    let mut stripes = base.clone();
    if let Some(l) = stripes.lights.first_mut() {
        l.map = Some(IlluminationMap::from_fn(512, 512, |uv| {
            [if ((uv.x * 512.0) as u32).is_multiple_of(2) { 1.0 } else { 0.0 }; 3]
        }));
    }
    out.push(case("one-texel-stripes-map".into(), stripes, view));
    if level != StressLevel::Test {
        let mut large = base.clone();
        if let Some(l) = large.lights.first_mut() {
            l.map = Some(IlluminationMap::from_fn(4096, 4096, |uv| {
                let cells = ((uv.x * 64.0) as u32 + (uv.y * 64.0) as u32) % 2;
                [0.2 + 0.8 * cells as f32, 0.5, uv.x]
            }));
        }
        out.push(case("map-4096".into(), large, view));
    }
    Ok(out)
}

fn check_render(
    renderer: &mut Renderer,
    case: &StressCase,
    variant: Variant,
    bound: &[f64],
) -> (RenderCheck, Option<Vec<[f32; 4]>>) {
    let mut check = RenderCheck {
        case: case.name.clone(),
        variant,
        width: case.width,
        height: case.height,
        nan: 0,
        inf: 0,
        over_bound: 0,
        max_bound_ratio: 0.0,
        max_scatter: 0.0,
        error: None,
    };
    let camera = case.view.for_image(case.width, case.height);
    let options = variant.options(&case.options, None, case.odd_planes);
    let result = renderer
        .render(&camera, case.width, case.height, &options)
        .and_then(|_| Ok((renderer.read_scatter()?, renderer.read_linear()?)));
    let (scatter, linear) = match result {
        Ok(images) => images,
        Err(e) => {
            check.error = Some(e.to_string());
            return (check, None);
        }
    };
    for p in scatter.iter().chain(&linear) {
        for c in &p[..3] {
            check.nan += usize::from(c.is_nan());
            check.inf += usize::from(c.is_infinite());
        }
    }
    for (p, b) in scatter.iter().zip(bound) {
        let value = f64::from(p[0].max(p[1]).max(p[2]));
        if !value.is_finite() {
            continue;
        }
        check.max_scatter = check.max_scatter.max(value);
        if value > b * (1.0 + BOUND_SLACK) {
            check.over_bound += 1;
        }
        if value > 0.0 {
            check.max_bound_ratio = check.max_bound_ratio.max(value / b);
        }
    }
    (check, Some(scatter))
}

fn convergence(
    renderer: &mut Renderer,
    case: &StressCase,
    variant: Variant,
    reference: &[DVec3],
    silhouettes: &[bool],
) -> Result<ConvergenceCheck> {
    let (w, h) = (case.width, case.height);
    let camera = case.view.for_image(w, h);
    let mut errors = Vec::new();
    for q in QUALITY_LEVELS {
        let samples = if variant == Variant::Raymarch { q.steps } else { q.planes };
        let mut options = variant.options(&case.options, Some(samples), case.odd_planes);
        options.shadow_resolution = q.shadow;
        // Under a spot's epipolar table the pieces, not the planes, follow H: they narrow with the level.
        options.planes.piece_angle = Some((0.64 / q.planes as f32).max(shafts_planes::MIN_PIECE_ANGLE));
        if !case.odd_planes {
            options.planes.grid = [q.grid, q.grid];
        }
        renderer.render(&camera, w, h, &options)?;
        let scatter = renderer.read_scatter()?;
        errors.push((samples, compare_excluding(&scatter, reference, silhouettes).rel_rmse));
    }
    let e: Vec<f64> = errors.iter().map(|(_, e)| *e).collect();
    // A level may be worse than the one before by 10% and half a percent: on a handful of pixels the error moves
    // by that much as the planes move.
    let monotone = e.windows(2).all(|p| p[1] <= p[0] * 1.1 + 0.005);
    let improves = e[2] <= (0.5 * e[0]).max(CONVERGED_ERROR);
    Ok(ConvergenceCheck {
        case: case.name.clone(),
        variant,
        errors,
        converged: e.iter().all(|x| x.is_finite()) && monotone && improves,
        note: None,
    })
}

/// Runs the sweep of `level` on `gpu`, printing one line per case and method.
///
/// # Errors
///
/// Only if the built-in scene does not load or the reference fails; render failures are reported as failures.
pub fn run_level(gpu: &GpuContext, level: StressLevel) -> Result<StressReport> {
    let cases = cases(level)?;
    let mut report = StressReport { level: Some(level), ..StressReport::default() };
    let conv_size = match level {
        StressLevel::Test => 12,
        StressLevel::Quick => 24,
        StressLevel::Full => 48,
    };
    let steps = cases.iter().map(|c| 4 + if c.convergence { 5 } else { 0 }).sum::<usize>();
    let progress = Progress::new(steps as u64, "stress");
    for case in &cases {
        progress.set_message(format!("stress: {}", case.name));
        let mut renderer = Renderer::new(gpu.clone(), wgpu::TextureFormat::Rgba8UnormSrgb);
        if let Err(e) = renderer.set_scene(&case.scene) {
            report.failures.push(Failure {
                case: case.name.clone(),
                variant: None,
                kind: FailureKind::Error,
                line: format!("{}: set_scene failed: {e}", case.name),
            });
            continue;
        }
        let camera = case.view.for_image(case.width, case.height);
        let bound = scatter_bound(&case.scene, &camera, case.width, case.height);
        for variant in Variant::ALL {
            let (check, _) = check_render(&mut renderer, case, variant, &bound);
            let line = format!(
                "{:<28} {:<16} {:>5}x{:<5} NaN {:>3} Inf {:>3} over bound {:>6} (max I_s/bound {:.3}, max I_s {:.3e}){}",
                check.case,
                variant.name(),
                check.width,
                check.height,
                check.nan,
                check.inf,
                check.over_bound,
                check.max_bound_ratio,
                check.max_scatter,
                check.error.as_deref().map_or_else(String::new, |e| format!(" ERROR {e}"))
            );
            progress.println(&line);
            if check.failed() {
                let kind = if check.error.is_some() {
                    FailureKind::Error
                } else if check.nan + check.inf > 0 {
                    FailureKind::NonFinite
                } else {
                    FailureKind::OverBound
                };
                report.failures.push(Failure { case: case.name.clone(), variant: Some(variant), kind, line });
            }
            report.renders.push(check);
            progress.inc(1);
        }
        if case.convergence {
            // Small images are checked at their own size, the others at the convergence size.
            let (cw, ch) = if case.width * case.height <= conv_size * conv_size {
                (case.width, case.height)
            } else {
                (conv_size, conv_size)
            };
            let small = StressCase { width: cw, height: ch, ..case.clone() };
            let camera = small.view.for_image(cw, ch);
            let options = ReferenceOptions { rel_tol: 1e-5, ..ReferenceOptions::default() };
            let truth = Reference::new(&small.scene, options);
            let reference = truth.render(&camera, cw, ch)?;
            let silhouettes = truth.silhouettes(&camera, cw, ch, 1.0 / 16.0);
            progress.inc(1);
            let rms = (reference.scatter.iter().map(|c| c.length_squared()).sum::<f64>()
                / reference.scatter.len().max(1) as f64)
                .sqrt();
            for variant in Variant::ALL {
                let check = if rms < 1e-30 && rms > 0.0 {
                    ConvergenceCheck {
                        case: small.name.clone(),
                        variant,
                        errors: Vec::new(),
                        converged: true,
                        note: Some(format!("reference RMS {rms:.1e} is below f32's range; not checked")),
                    }
                } else {
                    match convergence(&mut renderer, &small, variant, &reference.scatter, &silhouettes) {
                        Ok(c) => c,
                        Err(e) => {
                            report.failures.push(Failure {
                                case: small.name.clone(),
                                variant: Some(variant),
                                kind: FailureKind::Error,
                                line: format!("{} {}: convergence render failed: {e}", small.name, variant.name()),
                            });
                            continue;
                        }
                    }
                };
                let line = format!(
                    "{:<28} {:<16} convergence at {cw}x{ch}: {}{}",
                    check.case,
                    variant.name(),
                    check.errors.iter().map(|(q, e)| format!("{q}: {:.3}%", 100.0 * e)).collect::<Vec<_>>().join(", "),
                    match (&check.note, check.converged) {
                        (Some(n), _) => format!(" ({n})"),
                        (None, true) => " ok".to_owned(),
                        (None, false) => " DOES NOT CONVERGE".to_owned(),
                    }
                );
                progress.println(&line);
                if !check.converged {
                    report.failures.push(Failure {
                        case: case.name.clone(),
                        variant: Some(variant),
                        kind: FailureKind::Convergence,
                        line,
                    });
                }
                report.convergence.push(check);
                progress.inc(1);
            }
        }
    }
    drop(progress);
    println!(
        "stress ({level:?}): {} renders, {} convergence checks, {} failure(s)",
        report.renders.len(),
        report.convergence.len(),
        report.failures.len()
    );
    for f in &report.failures {
        let known = KNOWN_FAILURES.iter().find(|k| k.matches(f));
        println!("FAILED: {}", f.line);
        if let Some(k) = known {
            println!("        known: {}", k.cause);
        }
    }
    for k in report.known_but_absent() {
        println!("no longer fails (remove it from KNOWN_FAILURES): {} {:?} {:?}", k.case, k.variant, k.kind);
    }
    Ok(report)
}

/// `shafts stress`.
///
/// # Errors
///
/// No GPU, or as [`run_level`].
pub fn stress(args: &StressArgs) -> Result<StressReport> {
    let gpu = crate::render::gpu()?;
    println!("shafts stress on {}", gpu.adapter_summary());
    run_level(&gpu, args.level())
}
