//! The configurations the bench measures on a scene: the scene's own settings, the sweep of every method's
//! quality knobs, the default render settings and the `quality: Auto` plans.

use super::report::pct;
use serde::Serialize;
use shafts_planes::{Spacing, WeightMode};
use shafts_render::auto::quality_name;
use shafts_render::{FrameOptions, Method, QualityPlan, ScatterResolution};
use shafts_scene::{LoadedScene, Quality};

/// One configuration of the sweep.
#[derive(Clone, Debug, Serialize)]
pub struct Config {
    /// `planes`, `planes-fragment` or `raymarch`.
    pub method: &'static str,
    /// A short description of the knobs.
    pub label: String,
    /// Whether these are the scene's own settings (the paper's, for the Figure 6 scenes).
    pub paper: bool,
    /// Whether these are `RenderSettings::default()`.
    pub defaults: bool,
    /// Plane count (for a fixed spacing, the planes drawn are counted in [`BenchRow::planes_drawn`](super::BenchRow::planes_drawn)).
    pub planes: Option<u32>,
    /// `uniform` (n planes over the light's depth range), `near-light` (n planes, denser near the light) or
    /// `fixed Δz=…` (the paper's fixed spacing).
    pub spacing: Option<String>,
    /// Quads per plane, across and up.
    pub grid: Option<[u32; 2]>,
    /// `point`, `slab` or `fragment`.
    pub weights: Option<&'static str>,
    /// How ξ is interpolated across a quad: `xi` (the paper's Gouraud-interpolated ξ) or `g/fragment` (the
    /// inverse-square factor divided out of the vertex weights and restored per fragment, with a vertex at the
    /// light's projection: `PlaneSettings::inverse_square_per_fragment` and `vertex_at_light`).
    pub interpolation: Option<&'static str>,
    /// The widest piece, degrees seen from the light, of a fragment under a spot map's epipolar table, where the
    /// setting names one (`PlaneSettings::piece_angle`; otherwise it follows the plane count).
    pub piece_degrees: Option<f32>,
    /// Ray-march steps.
    pub steps: Option<u32>,
    /// Whether the ray march jitters.
    pub jitter: Option<bool>,
    /// The resolution the in-scattering is drawn at: `full`, `half` or `quarter`.
    pub resolution: &'static str,
    /// Whether, below full resolution, the pixels whose upsample is unsure are marched again at full resolution
    /// (`FrameOptions::refine_edges`).
    pub refine_edges: bool,
    /// For `auto`: the error target the plan was made for.
    pub target: Option<f64>,
    /// For `auto`: the plan's predicted I_s relative RMSE.
    pub predicted: Option<f64>,
    /// For `auto`: the plan's predicted GPU time of the scattering passes, ms on lavapipe.
    pub predicted_ms: Option<f64>,
    /// The frame options it renders with.
    #[serde(skip)]
    pub options: FrameOptions,
}

fn weight_name(w: WeightMode) -> &'static str {
    match w {
        WeightMode::Point => "point",
        WeightMode::Slab => "slab",
        WeightMode::Fragment => "fragment",
    }
}

fn spacing_name(s: Spacing) -> (Option<u32>, String) {
    match s {
        Spacing::Uniform { count } => (Some(count), "uniform".to_owned()),
        Spacing::NearLight { count, core } => (Some(count), format!("near-light w={core:.2}")),
        Spacing::Fixed { spacing } => (None, format!("fixed dz={spacing}")),
    }
}

impl Config {
    /// The configuration that renders with `options`.
    pub fn new(options: FrameOptions, paper: bool) -> Self {
        let method = options.method.name();
        let planes = options.plane_settings();
        let interpolation = match (options.method, planes.inverse_square_per_fragment) {
            (Method::Planes, false) => Some("xi"),
            (Method::Planes, true) => Some("g/fragment"),
            _ => None,
        };
        let depth = match planes.depth_range {
            shafts_planes::DepthRange::Explicit { near, far } => format!(" z={near:.2}..{far:.2}"),
            shafts_planes::DepthRange::Frustum => " z=frustum".to_owned(),
            shafts_planes::DepthRange::Light => String::new(),
        };
        let (mut config, label) = match options.method {
            Method::Raymarch => (
                Self {
                    method,
                    label: String::new(),
                    paper,
                    defaults: false,
                    planes: None,
                    spacing: None,
                    grid: None,
                    weights: None,
                    interpolation: None,
                    piece_degrees: None,
                    steps: Some(options.raymarch_steps),
                    jitter: Some(options.raymarch_jitter),
                    resolution: options.scatter_resolution.name(),
                    refine_edges: refined(&options),
                    target: None,
                    predicted: None,
                    predicted_ms: None,
                    options: options.clone(),
                },
                format!("{} steps{}", options.raymarch_steps, if options.raymarch_jitter { " jittered" } else { "" }),
            ),
            Method::Planes | Method::PlanesFragment => {
                let (count, spacing) = spacing_name(planes.spacing);
                let spacing = format!("{spacing}{depth}");
                let label = format!(
                    "{} {} {}x{} {}{}{}",
                    count.map_or_else(String::new, |n| format!("n={n}")),
                    spacing,
                    planes.grid[0],
                    planes.grid[1],
                    weight_name(planes.weights),
                    if interpolation == Some("g/fragment") { " g/fragment" } else { "" },
                    planes.piece_angle.map_or_else(String::new, |a| format!(" pieces {:.1}°", a.to_degrees()))
                );
                (
                    Self {
                        method,
                        label: String::new(),
                        paper,
                        defaults: false,
                        planes: count,
                        spacing: Some(spacing),
                        grid: Some(planes.grid),
                        weights: Some(weight_name(planes.weights)),
                        interpolation,
                        piece_degrees: planes.piece_angle.map(f32::to_degrees),
                        steps: None,
                        jitter: None,
                        resolution: options.scatter_resolution.name(),
                        refine_edges: refined(&options),
                        target: None,
                        predicted: None,
                        predicted_ms: None,
                        options: options.clone(),
                    },
                    label.trim().to_owned(),
                )
            }
        };
        let label = match options.scatter_resolution {
            ScatterResolution::Full => label,
            r => format!("{label} @{}{}", r.name(), if options.refine_edges { " refined" } else { "" }),
        };
        config.label = if paper { format!("{label} (scene's)") } else { label };
        config
    }
}

impl Config {
    /// A configuration that renders a [`QualityPlan`] (`quality: Auto`).
    pub fn auto(plan: &QualityPlan) -> Self {
        let lights: Vec<String> = plan.lights.iter().map(|l| quality_name(&l.quality)).collect();
        let resolution = match plan.options.scatter_resolution {
            ScatterResolution::Full => String::new(),
            r => format!(" @{}{}", r.name(), if plan.options.refine_edges { " refined" } else { "" }),
        };
        Self {
            method: "auto",
            label: format!("target {}: {}{resolution}", pct(plan.target), lights.join(", ")),
            paper: false,
            defaults: false,
            planes: None,
            spacing: None,
            grid: None,
            weights: None,
            interpolation: None,
            piece_degrees: None,
            steps: None,
            jitter: None,
            resolution: plan.options.scatter_resolution.name(),
            refine_edges: refined(&plan.options),
            target: Some(plan.target),
            predicted: Some(plan.predicted_error),
            predicted_ms: Some(plan.predicted_cost_ms),
            options: plan.options.clone(),
        }
    }
}

/// Whether `options` refine a reduced resolution's unsure pixels.
fn refined(options: &FrameOptions) -> bool {
    options.refine_edges && options.scatter_resolution != ScatterResolution::Full
}

/// The error targets the bench plans `quality: Auto` for on every scene, to check that the prediction holds.
pub const AUTO_TARGETS: [f64; 3] = [0.003, 0.01, 0.03];

/// Every configuration the bench measures on `scene` at `width`×`height`: the [`sweep`] (whose first, the scene's
/// own setting, is its plan when the scene asks for `quality: Auto`), the default render settings, then one
/// [`Config::auto`] per [`AUTO_TARGETS`].
pub fn scene_configs(
    scene: &LoadedScene,
    camera: &shafts_planes::Camera,
    (width, height): (u32, u32),
    quick: bool,
) -> Vec<Config> {
    let base = FrameOptions::from_settings(&scene.render);
    let mut configs = sweep(&base, quick, scene_depth(scene, camera));
    // The lights whose slab planes have a table: a spot with a map, or one whose falloff is tabulated.
    let tabled = |l: &shafts_scene::LoadedLight| {
        l.light.as_spot().is_some() && (l.map.is_some() || shafts_planes::tabulates_falloff(&l.light, &scene.medium))
    };
    if scene.lights.iter().any(tabled) {
        configs.extend(piece_sweep(&base, quick));
    }
    // At a reduced resolution the lights in view are drawn at full resolution (FrameOptions::lights_in_view_at_full):
    // the label says so.
    for c in configs.iter_mut().filter(|c| c.options.scatter_resolution != ScatterResolution::Full) {
        let lights: Vec<&shafts_model::Light> = scene.lights.iter().map(|l| &l.light).collect();
        let at_full = c.options.lights_at_full_resolution(&lights, camera, [width, height]);
        let in_view = (at_full.iter().enumerate())
            .filter(|&(i, full)| *full && !c.options.light_quality(i).full_resolution)
            .count();
        if in_view > 0 {
            let lights = if in_view == 1 { "light" } else { "lights" };
            c.label = format!("{} ({lights} in view at full)", c.label);
        }
    }
    if let (_, Some(plan)) = shafts_render::scene_options(scene, camera, width, height) {
        let own = Config::auto(&plan);
        configs[0] = Config { paper: true, label: format!("{} (scene's)", own.label), ..own };
    }
    configs.push(default_settings(scene, camera, (width, height)));
    for target in AUTO_TARGETS {
        configs.push(Config::auto(&shafts_render::auto::plan(scene, camera, width, height, &base, target)));
    }
    configs
}

/// `RenderSettings::default()` on `scene`: its knobs as they are, or with `quality: Auto` (the default) its plan.
fn default_settings(scene: &LoadedScene, camera: &shafts_planes::Camera, (width, height): (u32, u32)) -> Config {
    let settings = shafts_scene::RenderSettings::default();
    let options = FrameOptions::from_settings(&settings);
    let config = match settings.quality {
        Quality::Manual => Config::new(options, false),
        Quality::Auto { error } => {
            Config::auto(&shafts_render::auto::plan(scene, camera, width, height, &options, f64::from(error)))
        }
    };
    Config { defaults: true, label: format!("{} (defaults)", config.label), ..config }
}

/// One planes setting of the sweep.
struct SweptPlanes {
    near_light: bool,
    count: u32,
    depth_range: shafts_planes::DepthRange,
    grid: u32,
    weights: WeightMode,
    /// The inverse square restored per fragment, with a vertex at the light.
    per_fragment: bool,
}

impl SweptPlanes {
    /// `base` drawn by these planes.
    fn options(&self, base: FrameOptions) -> FrameOptions {
        let mut o = FrameOptions { method: Method::Planes, ..base };
        let count = self.count;
        o.planes.spacing =
            if self.near_light { Spacing::NearLight { count, core: 1.0 } } else { Spacing::Uniform { count } };
        o.planes.depth_range = self.depth_range;
        o.planes.grid = [self.grid, self.grid];
        o.planes.weights = self.weights;
        o.planes.inverse_square_per_fragment = self.per_fragment;
        o.planes.vertex_at_light = self.per_fragment;
        o
    }
}

/// The sweep for a scene whose own options are `base`: the scene's settings first, then
///
/// - planes: n × grid × point or slab weights × ξ interpolated (the paper) or the inverse square restored per
///   fragment with a vertex at the light × three spacings: uniform over the depth range the planes crate chooses
///   (where the light's volume meets the frustum), denser near the light over that range, and uniform over
///   `scene_depth` when given (the view depths of the scene's bounding box: where the light can meet visible
///   geometry; the full sweep only);
/// - planes-fragment: n, uniform spacing, the scene's grid;
/// - raymarch: steps × jitter off or on;
/// - at half and quarter resolution ([`ScatterResolution`]): the ray march's steps (not jittered), plain and with
///   the unsure pixels refined at full resolution (`FrameOptions::refine_edges`), and the planes with the inverse
///   square restored per fragment, over n × grid × point or slab weights × uniform or near-light spacing.
///
/// Every configuration but the scene's own draws the in-scattering at the resolution it names.
pub fn sweep(base: &FrameOptions, quick: bool, scene_depth: Option<(f32, f32)>) -> Vec<Config> {
    let (counts, grids, fragment_counts, steps): (&[u32], &[u32], &[u32], &[u32]) = if quick {
        (&[1, 2, 6, 20, 60], &[10, 30], &[20, 60], &[8, 16, 32, 64])
    } else {
        (&[1, 2, 5, 10, 20, 40, 80, 160], &[10, 30], &[10, 20, 40, 80, 160], &[8, 16, 32, 64, 128, 256])
    };
    let mut configs = vec![Config::new(base.clone(), true)];
    let base = &FrameOptions { scatter_resolution: ScatterResolution::Full, refine_edges: false, ..base.clone() };
    // The scene's depth range is a third spacing in the full sweep only.
    let scene_depth = scene_depth.filter(|_| !quick);
    let ranges: Vec<(bool, Option<(f32, f32)>)> =
        [(false, None), (true, None)].into_iter().chain(scene_depth.map(|d| (false, Some(d)))).collect();
    for (near_light, depth) in ranges {
        for per_fragment in [false, true] {
            for &count in counts {
                for &grid in grids {
                    for weights in [WeightMode::Point, WeightMode::Slab] {
                        let depth_range = match depth {
                            Some((near, far)) => shafts_planes::DepthRange::Explicit { near, far },
                            None => shafts_planes::DepthRange::Light,
                        };
                        let planes = SweptPlanes { near_light, count, depth_range, grid, weights, per_fragment };
                        let o = planes.options(base.clone());
                        configs.push(Config::new(o, false));
                    }
                }
            }
        }
    }
    for &count in fragment_counts {
        let mut o = base.clone();
        o.method = Method::PlanesFragment;
        o.planes.spacing = Spacing::Uniform { count };
        o.planes.weights = WeightMode::Fragment;
        configs.push(Config::new(o, false));
    }
    for jitter in [false, true] {
        for &s in steps {
            let mut o = base.clone();
            o.method = Method::Raymarch;
            o.raymarch_steps = s;
            o.raymarch_jitter = jitter;
            configs.push(Config::new(o, false));
        }
    }
    for resolution in [ScatterResolution::Half, ScatterResolution::Quarter] {
        for near_light in [false, true] {
            for (&count, &grid) in counts.iter().flat_map(|c| grids.iter().map(move |g| (c, g))) {
                for weights in [WeightMode::Point, WeightMode::Slab] {
                    let depth_range = shafts_planes::DepthRange::Light;
                    let planes = SweptPlanes { near_light, count, depth_range, grid, weights, per_fragment: true };
                    let o = planes.options(FrameOptions { scatter_resolution: resolution, ..base.clone() });
                    configs.push(Config::new(o, false));
                }
            }
        }
        for refine_edges in [false, true] {
            for &s in steps {
                let o = FrameOptions {
                    scatter_resolution: resolution,
                    method: Method::Raymarch,
                    raymarch_steps: s,
                    raymarch_jitter: false,
                    refine_edges,
                    ..base.clone()
                };
                configs.push(Config::new(o, false));
            }
        }
    }
    configs
}

/// The piece angles [`piece_sweep`] tries, degrees: from the widest of `stretch_piece_angle` (9.17°) down.
pub const PIECE_DEGREES: [f32; 5] = [7.5, 6.0, 4.5, 3.5, 2.5];

/// Under a spot light's epipolar table (of its map, or in a medium that fills space of its falloff), the fragments
/// of slab planes integrate their own stretch in pieces
/// (`PlaneSettings::piece_angle`): one and two uniform slab planes of 10×10 with the inverse square restored per
/// fragment at each of [`PIECE_DEGREES`] (the quick sweep: one plane), at full resolution.
pub fn piece_sweep(base: &FrameOptions, quick: bool) -> Vec<Config> {
    let counts: &[u32] = if quick { &[1] } else { &[1, 2] };
    let base = FrameOptions { scatter_resolution: ScatterResolution::Full, refine_edges: false, ..base.clone() };
    let mut configs = Vec::new();
    for &count in counts {
        for degrees in PIECE_DEGREES {
            let depth_range = shafts_planes::DepthRange::Light;
            let planes = SweptPlanes {
                near_light: false,
                count,
                depth_range,
                grid: 10,
                weights: WeightMode::Slab,
                per_fragment: true,
            };
            let mut o = planes.options(base.clone());
            o.planes.piece_angle = Some(degrees.to_radians());
            configs.push(Config::new(o, false));
        }
    }
    configs
}

/// The view depths of `scene`'s bounding box seen by `camera`, clamped to [near, far]: the depth range in which
/// the light's volume can meet visible geometry. `None` without geometry or with the box behind the camera.
pub fn scene_depth(scene: &LoadedScene, camera: &shafts_planes::Camera) -> Option<(f32, f32)> {
    let (lo, hi) = scene.bounds()?;
    let (mut z0, mut z1) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in 0..8 {
        let corner = glam::Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let z = camera.view_depth(corner);
        z0 = z0.min(z);
        z1 = z1.max(z);
    }
    let (near, far) = (z0.max(camera.near), z1.min(camera.far));
    (near < far).then_some((near, far))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_covers_every_knob() {
        let base = FrameOptions::default();
        for quick in [true, false] {
            let configs = sweep(&base, quick, Some((1.0, 9.0)));
            assert!(configs[0].paper && configs.iter().filter(|c| c.paper).count() == 1);
            for method in ["planes", "planes-fragment", "raymarch"] {
                assert!(configs.iter().any(|c| c.method == method && !c.paper), "{method}");
            }
            let planes: Vec<&Config> = configs.iter().filter(|c| c.method == "planes" && !c.paper).collect();
            for w in ["point", "slab"] {
                assert!(planes.iter().any(|c| c.weights == Some(w)));
            }
            assert!(planes.iter().any(|c| c.spacing.as_deref() == Some("uniform")));
            assert!(planes.iter().any(|c| c.spacing.as_deref().is_some_and(|s| s.starts_with("near-light"))));
            if quick {
                assert_eq!(sweep(&base, quick, None).len(), configs.len());
            } else {
                assert!(planes.iter().any(|c| c.spacing.as_deref() == Some("uniform z=1.00..9.00")));
                let full: Vec<&&Config> = planes.iter().filter(|c| c.resolution == "full").collect();
                assert_eq!(sweep(&base, quick, None).len() + full.len() / 3, configs.len());
            }
            for i in ["xi", "g/fragment"] {
                assert!(planes.iter().any(|c| c.interpolation == Some(i)));
            }
            let grids: std::collections::BTreeSet<_> = planes.iter().map(|c| c.grid).collect();
            let counts: std::collections::BTreeSet<_> = planes.iter().map(|c| c.planes).collect();
            assert!(grids.len() >= 2 && counts.len() >= 2);
            let raymarch: Vec<&Config> = configs.iter().filter(|c| c.method == "raymarch").collect();
            assert!(
                raymarch.iter().any(|c| c.jitter == Some(true)) && raymarch.iter().any(|c| c.jitter == Some(false))
            );
            for c in &configs {
                assert_eq!(c.options.method.name(), c.method);
            }
        }
    }
}
