//! `shafts bench`: run time against error, for every method and its quality knobs, on each scene.
//!
//! Per scene:
//!
//! 1. The reference ([`shafts_reference`]) is computed once, at the bench resolution.
//! 2. Each configuration of the sweep ([`sweep`]) renders a few warm-up frames, then `frames` measured frames,
//!    as a frame is drawn for display (I_s added to the surfaces, or upsampled inside the tone mapping); the
//!    figures are the medians of the GPU frame time (the sum of the passes' timestamps), of the scattering
//!    passes' GPU time, of the CPU wall time of `render` (plane generation, recording, submission and the wait
//!    for the GPU) and of the plane generation time.
//! 3. One more frame keeps I_s in a target of its own; its I_s and final linear image are compared with the reference ([`crate::metrics`]); I_s also
//!    away from the lights ([`near_light_mask`]), since a few pixels next to a light in view, where I_s grows like
//!    1/distance, can dominate the whole image's RMSE.
//! 4. The scene's own settings (the paper's, for the Figure 6 scenes) are compared with the ray march at equal
//!    I_s error ([`EqualError`]).
//!
//! The binary measures in child processes of itself, [`WORKER_CHUNK`] configurations each, unless
//! `--in-process` is given: on lavapipe every frame of a scene with geometry leaves about 10 MB behind that is
//! not given back even when the renderer and the device are dropped (`docs/benchmarks.md`), and a full sweep of a
//! Figure 6 scene in one process runs out of memory. The reference is computed once in the parent and handed to
//! the workers in a file.

use crate::args::BenchArgs;
use crate::metrics::{ErrorMetrics, compare};
use crate::progress::Progress;
use crate::scenes;
use anyhow::{Context, Result};
use serde::Serialize;
use shafts_planes::{Spacing, WeightMode};
use shafts_reference::{Reference, ReferenceOptions, ReferenceStats};
use shafts_render::auto::quality_name;
use shafts_render::{FrameOptions, GpuContext, Method, QualityPlan, Renderer, ScatterResolution};
use shafts_scene::LoadedScene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The scenes benchmarked when none are named: the paper's three Figure 6 scenes, the scene on which a peer
/// measured Bevy's volumetric fog (`docs/benchmarks.md`), the editor's default scene, and the two validation
/// scenes with the light in view (Nishita's phase, and forward-scattering Henyey–Greenstein), and the sun through
/// windows into a room bounded by a fog volume.
pub const DEFAULT_SCENES: [&str; 8] = [
    "figure6a",
    "figure6b",
    "figure6c",
    "benchmark",
    "default",
    "light-in-view",
    "forward-scatter",
    "sun-through-windows",
];

/// The passes that make the in-scattering, as [`shafts_render::PassTiming`] names them.
pub const SCATTERING_PASSES: [&str; 3] = ["downsample", "scatter", "upsample"];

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
    /// Plane count (for a fixed spacing, the planes drawn are counted in [`BenchRow::planes_drawn`]).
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
    /// Ray-march steps.
    pub steps: Option<u32>,
    /// Whether the ray march jitters.
    pub jitter: Option<bool>,
    /// The resolution the in-scattering is drawn at: `full`, `half` or `quarter`.
    pub resolution: &'static str,
    /// For `auto`: the error target the plan was made for.
    pub target: Option<f64>,
    /// For `auto`: the plan's predicted I_s relative RMSE.
    pub predicted: Option<f64>,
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
                    steps: Some(options.raymarch_steps),
                    jitter: Some(options.raymarch_jitter),
                    resolution: options.scatter_resolution.name(),
                    target: None,
                    predicted: None,
                    options: options.clone(),
                },
                format!("{} steps{}", options.raymarch_steps, if options.raymarch_jitter { " jittered" } else { "" }),
            ),
            Method::Planes | Method::PlanesFragment => {
                let (count, spacing) = spacing_name(planes.spacing);
                let spacing = format!("{spacing}{depth}");
                let label = format!(
                    "{} {} {}x{} {}{}",
                    count.map_or_else(String::new, |n| format!("n={n}")),
                    spacing,
                    planes.grid[0],
                    planes.grid[1],
                    weight_name(planes.weights),
                    if interpolation == Some("g/fragment") { " g/fragment" } else { "" }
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
                        steps: None,
                        jitter: None,
                        resolution: options.scatter_resolution.name(),
                        target: None,
                        predicted: None,
                        options: options.clone(),
                    },
                    label.trim().to_owned(),
                )
            }
        };
        let label = match options.scatter_resolution {
            ScatterResolution::Full => label,
            r => format!("{label} @{}", r.name()),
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
            r => format!(" @{}", r.name()),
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
            steps: None,
            jitter: None,
            resolution: plan.options.scatter_resolution.name(),
            target: Some(plan.target),
            predicted: Some(plan.predicted_error),
            options: plan.options.clone(),
        }
    }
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
    if let (_, Some(plan)) = shafts_render::scene_options(scene, camera, width, height) {
        let own = Config::auto(&plan);
        configs[0] = Config { paper: true, label: format!("{} (scene's)", own.label), ..own };
    }
    let defaults = Config::new(FrameOptions::from_settings(&shafts_scene::RenderSettings::default()), false);
    configs.push(Config { defaults: true, label: format!("{} (defaults)", defaults.label), ..defaults });
    for target in AUTO_TARGETS {
        configs.push(Config::auto(&shafts_render::auto::plan(scene, camera, width, height, &base, target)));
    }
    configs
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
/// - at half and quarter resolution ([`ScatterResolution`]): the ray march's steps (not jittered) and the planes
///   with the inverse square restored per fragment, over n × grid × point or slab weights × uniform or
///   near-light spacing.
///
/// Every configuration but the scene's own draws the in-scattering at the resolution it names.
pub fn sweep(base: &FrameOptions, quick: bool, scene_depth: Option<(f32, f32)>) -> Vec<Config> {
    let (counts, grids, fragment_counts, steps): (&[u32], &[u32], &[u32], &[u32]) = if quick {
        (&[20, 60], &[10, 30], &[20, 60], &[8, 16, 32, 64])
    } else {
        (&[10, 20, 40, 80, 160], &[10, 30], &[10, 20, 40, 80, 160], &[8, 16, 32, 64, 128, 256])
    };
    let mut configs = vec![Config::new(base.clone(), true)];
    let base = &FrameOptions { scatter_resolution: ScatterResolution::Full, ..base.clone() };
    // The scene's depth range is a third spacing in the full sweep only.
    let scene_depth = scene_depth.filter(|_| !quick);
    let ranges: Vec<(bool, Option<(f32, f32)>)> =
        [(false, None), (true, None)].into_iter().chain(scene_depth.map(|d| (false, Some(d)))).collect();
    for (near_light, depth) in ranges {
        for per_fragment in [false, true] {
            for &count in counts {
                for &grid in grids {
                    for weights in [WeightMode::Point, WeightMode::Slab] {
                        let mut o = base.clone();
                        o.method = Method::Planes;
                        o.planes.spacing = if near_light {
                            Spacing::NearLight { count, core: 1.0 }
                        } else {
                            Spacing::Uniform { count }
                        };
                        o.planes.depth_range = match depth {
                            Some((near, far)) => shafts_planes::DepthRange::Explicit { near, far },
                            None => shafts_planes::DepthRange::Light,
                        };
                        o.planes.grid = [grid, grid];
                        o.planes.weights = weights;
                        o.planes.inverse_square_per_fragment = per_fragment;
                        o.planes.vertex_at_light = per_fragment;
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
                    let mut o = FrameOptions { scatter_resolution: resolution, method: Method::Planes, ..base.clone() };
                    o.planes.spacing =
                        if near_light { Spacing::NearLight { count, core: 1.0 } } else { Spacing::Uniform { count } };
                    o.planes.depth_range = shafts_planes::DepthRange::Light;
                    o.planes.grid = [grid, grid];
                    o.planes.weights = weights;
                    o.planes.inverse_square_per_fragment = true;
                    o.planes.vertex_at_light = true;
                    configs.push(Config::new(o, false));
                }
            }
        }
        for &s in steps {
            let o = FrameOptions {
                scatter_resolution: resolution,
                method: Method::Raymarch,
                raymarch_steps: s,
                raymarch_jitter: false,
                ..base.clone()
            };
            configs.push(Config::new(o, false));
        }
    }
    configs
}

/// The measurements of one configuration on one scene.
#[derive(Clone, Debug, Serialize)]
pub struct BenchRow {
    /// The scene's short name.
    pub scene: String,
    /// The configuration.
    #[serde(flatten)]
    pub config: Config,
    /// Median GPU frame time (sum of the passes' timestamps), ms; `None` without timestamps.
    pub gpu_ms: Option<f64>,
    /// Median GPU time of the scattering passes (at a reduced resolution the depth downsample too; the upsample
    /// is part of the tone mapping then), ms.
    pub scatter_ms: Option<f64>,
    /// Median CPU wall time of a frame, ms.
    pub cpu_ms: f64,
    /// Median CPU time of plane generation, ms.
    pub plane_generation_ms: f64,
    /// Planes drawn in the last frame.
    pub planes_drawn: u32,
    /// Quads drawn in the last frame.
    pub quads_drawn: u32,
    /// Error of I_s.
    pub scatter: ErrorMetrics,
    /// Error of I_s away from the lights: leaving out the pixels within [`near_light_radius`] of a light's
    /// projection, where I_s grows like 1/(distance to the light) and a handful of pixels can dominate the RMSE.
    pub scatter_away: ErrorMetrics,
    /// Error of the final linear image I_c.
    pub linear: ErrorMetrics,
}

impl BenchRow {
    /// The time the comparisons use: the larger of the GPU frame time and the CPU wall time (so that plane
    /// generation and submission count), or the CPU time without timestamps.
    pub fn time_ms(&self) -> f64 {
        self.gpu_ms.map_or(self.cpu_ms, |gpu| gpu.max(self.cpu_ms))
    }
}

/// How the ray march's time at a given error was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Interpolated (log time against log error) between two settings on the ray march's Pareto front.
    Interpolated,
    /// Even the cheapest ray march is at least this accurate: its time is an upper bound, the ratio a lower one.
    CheapestIsBetter,
    /// Not reached in the sweep: no ray march in it is this accurate. Its most accurate setting's time is a lower
    /// bound of the time it would need, and the ratio an upper bound. Nothing is extrapolated.
    BeyondSweep,
}

/// The scene's own (paper's) planes against the ray march, at equal I_s error.
#[derive(Clone, Debug, Serialize)]
pub struct EqualError {
    /// The scene.
    pub scene: String,
    /// The scene's own setting.
    pub label: String,
    /// Its method.
    pub method: &'static str,
    /// Which error: `I_s` or `I_s away from the lights`.
    pub metric: &'static str,
    /// Its relative RMSE of I_s.
    pub error: f64,
    /// Its time, ms.
    pub time_ms: f64,
    /// The ray march's time at that error, ms.
    pub raymarch_ms: f64,
    /// How `raymarch_ms` was found.
    pub interpolation: Interpolation,
    /// time_ms / raymarch_ms.
    pub ratio: f64,
    /// The same ratio on the scattering passes alone.
    pub scatter_ratio: Option<f64>,
}

/// The Pareto front of `points` (time, error): sorted by time, each point more accurate than every faster one.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<(f64, f64)> = points.iter().copied().filter(|(t, e)| t.is_finite() && e.is_finite()).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|last| p.1 < last.1) {
            front.push(p);
        }
    }
    front
}

/// The time a method with Pareto front `front` (time, error) needs for `error`, and how it was found.
pub fn time_at_error(front: &[(f64, f64)], error: f64) -> Option<(f64, Interpolation)> {
    let first = *front.first()?;
    if error >= first.1 {
        return Some((first.0, Interpolation::CheapestIsBetter));
    }
    let log_interp = |a: (f64, f64), b: (f64, f64)| {
        let (la, lb) = (a.1.max(1e-300).ln(), b.1.max(1e-300).ln());
        let s = if la == lb { 0.0 } else { (error.max(1e-300).ln() - la) / (lb - la) };
        (a.0.ln() + s * (b.0.ln() - a.0.ln())).exp()
    };
    for w in front.windows(2) {
        if error <= w[0].1 && error >= w[1].1 {
            return Some((log_interp(w[0], w[1]), Interpolation::Interpolated));
        }
    }
    Some((front[front.len() - 1].0, Interpolation::BeyondSweep))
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

/// The radius, in pixels, of the neighbourhood of a light left out of [`BenchRow::scatter_away`]: 1/16 of the
/// image's smaller side, at least 2 pixels.
pub fn near_light_radius(width: u32, height: u32) -> f64 {
    (f64::from(width.min(height)) / 16.0).max(2.0)
}

/// The pixels within [`near_light_radius`] of some light's projection (for lights in front of the camera).
pub fn near_light_mask(scene: &LoadedScene, camera: &shafts_planes::Camera, width: u32, height: u32) -> Vec<bool> {
    let radius = near_light_radius(width, height);
    let centres: Vec<(f64, f64)> = scene
        .lights
        .iter()
        .filter_map(|l| l.light.position().and_then(|p| camera.project(p)))
        .map(|p| ((f64::from(p.x) + 1.0) * 0.5 * f64::from(width), (1.0 - f64::from(p.y)) * 0.5 * f64::from(height)))
        .collect();
    (0..width * height)
        .map(|k| {
            let (x, y) = (f64::from(k % width) + 0.5, f64::from(k / width) + 0.5);
            centres.iter().any(|(cx, cy)| (x - cx).hypot(y - cy) < radius)
        })
        .collect()
}

fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) }
}

/// One memory figure: a method and an HDR target format.
#[derive(Clone, Debug, Serialize)]
pub struct MemoryFigure {
    /// The method of the frame.
    pub method: &'static str,
    /// The HDR target format.
    pub hdr_format: String,
    /// Whether I_s had a target of its own ([`FrameOptions::separate_scatter`], as the bench and the stress sweep
    /// render) or was added to the surfaces (the default, and what the editor does).
    pub separate_scatter: bool,
    /// [`Renderer::memory_bytes`] after the frame.
    pub bytes: u64,
    /// Of which the frame targets (the HDR target or two, depth, display), from their formats.
    pub targets_bytes: u64,
    /// Of which the shadow map (one 32-bit depth layer).
    pub shadow_bytes: u64,
}

/// The renderer's GPU memory in the configuration.
#[derive(Clone, Debug, Serialize)]
pub struct MemoryReport {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Shadow-map resolution.
    pub shadow_resolution: u32,
    /// Per configuration and method; the first configuration is the editor's.
    pub figures: Vec<MemoryFigure>,
    /// The adapter.
    pub adapter: String,
}

const MIB: f64 = 1024.0 * 1024.0;

/// The memory target.
pub const MEMORY_TARGET_BYTES: u64 = 64 << 20;

impl MemoryReport {
    /// The editor's configuration's largest figure over the methods, bytes.
    pub fn editor_bytes(&self) -> u64 {
        let first = &self.figures[0];
        self.figures
            .iter()
            .filter(|f| f.hdr_format == first.hdr_format && f.separate_scatter == first.separate_scatter)
            .map(|f| f.bytes)
            .max()
            .unwrap_or(0)
    }

    /// A summary for the terminal and the docs.
    pub fn line(&self) -> String {
        let mut out = format!(
            "renderer GPU memory at {}×{}, one spot light, {}² shadow map, meshes not counted:",
            self.width, self.height, self.shadow_resolution
        );
        let mut configurations: Vec<(&str, bool)> =
            self.figures.iter().map(|f| (f.hdr_format.as_str(), f.separate_scatter)).collect();
        configurations.dedup();
        for (i, (format, separate)) in configurations.into_iter().enumerate() {
            let figures: Vec<&MemoryFigure> =
                self.figures.iter().filter(|f| f.hdr_format == format && f.separate_scatter == separate).collect();
            let per: Vec<String> =
                figures.iter().map(|f| format!("{} {:.1} MiB", f.method, f.bytes as f64 / MIB)).collect();
            let f = figures[0];
            let max = figures.iter().map(|f| f.bytes).max().unwrap_or(0);
            let _ = write!(
                out,
                " [{format}, {}{}: {} — of which frame targets {:.1} MiB, shadow map {:.1} MiB, bloom chain, maps and \
                 plane buffers {:.1} MiB; target <= 64 MiB {}]",
                if separate { "I_s in its own target" } else { "I_s added to the surfaces" },
                if i == 0 { " (the editor)" } else { "" },
                per.join(", "),
                f.targets_bytes as f64 / MIB,
                f.shadow_bytes as f64 / MIB,
                (max - f.targets_bytes - f.shadow_bytes) as f64 / MIB,
                if max <= MEMORY_TARGET_BYTES { "met" } else { "NOT met" }
            );
        }
        out
    }
}

/// Renders the benchmark scene at 1920×1080 with a 2048² shadow map by each method and reads
/// [`Renderer::memory_bytes`] (render targets, bloom chain, shadow map, illumination map, plane buffers; the
/// scene's meshes and textures are not counted), in three configurations: the editor's (`Rgba16Float`, I_s added
/// to the surfaces), the same in the renderer's default, most precise format, and the measuring one of the bench
/// (that format, I_s in its own target).
///
/// # Errors
///
/// A GPU error.
pub fn measure_memory(gpu: &GpuContext) -> Result<MemoryReport> {
    let (mut scene, _) = shafts_scene::embedded::load("benchmark")?;
    let (width, height, shadow_resolution) = (1920u32, 1080u32, 2048u32);
    scene.render.shadow_map_resolution = shadow_resolution;
    let precise = shafts_render::hdr_format(&gpu.device);
    let mut configurations = vec![(wgpu::TextureFormat::Rgba16Float, false)];
    if precise != wgpu::TextureFormat::Rgba16Float {
        configurations.push((precise, false));
    }
    configurations.push((precise, true));
    let mut figures = Vec::new();
    for (hdr, separate_scatter) in configurations {
        let texel = u64::from(hdr.block_copy_size(None).unwrap_or(8));
        let pixels = u64::from(width) * u64::from(height);
        for method in [Method::Planes, Method::PlanesFragment, Method::Raymarch] {
            let mut renderer = Renderer::with_hdr_format(gpu.clone(), wgpu::TextureFormat::Rgba8UnormSrgb, hdr);
            renderer.set_scene(&scene)?;
            let options = FrameOptions {
                method,
                shadow_resolution,
                separate_scatter,
                ..FrameOptions::from_settings(&scene.render)
            };
            renderer.render(&scene.camera.for_image(width, height), width, height, &options)?;
            renderer.read_display()?;
            figures.push(MemoryFigure {
                method: method.name(),
                hdr_format: format!("{hdr:?}"),
                separate_scatter,
                bytes: renderer.memory_bytes(),
                targets_bytes: pixels * ((1 + u64::from(separate_scatter)) * texel + 4 + 4),
                shadow_bytes: u64::from(shadow_resolution).pow(2) * 4,
            });
        }
    }
    Ok(MemoryReport { width, height, shadow_resolution, figures, adapter: gpu.adapter_summary() })
}

/// One scene's results.
#[derive(Clone, Debug, Serialize)]
pub struct SceneResult {
    /// Short name.
    pub scene: String,
    /// The scene file.
    pub path: PathBuf,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// What the reference took.
    pub reference: ReferenceStats,
    /// Planes against the ray march at the scene's own setting's error.
    pub equal_error: Option<EqualError>,
    /// The same, with the errors measured away from the lights ([`BenchRow::scatter_away`]).
    pub equal_error_away: Option<EqualError>,
    /// Each method's fastest setting at [`ERROR_TARGET`].
    pub fastest: FastestUnder,
    /// The scene's own setting against the fastest at its error.
    pub own_cost: Option<OwnSettingCost>,
    /// The default render settings against the fastest at their error.
    pub default_cost: Option<OwnSettingCost>,
    /// The `quality: Auto` plans for [`AUTO_TARGETS`], measured.
    pub auto: Vec<AutoCheck>,
    /// Pixels left out of the errors away from the lights.
    pub near_light_pixels: usize,
}

/// Everything a bench run measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// The adapter.
    pub adapter: String,
    /// Whether GPU timestamps were available (otherwise times are CPU wall times).
    pub timestamps: bool,
    /// `--quick`.
    pub quick: bool,
    /// Warm-up frames per configuration.
    pub warmup: u32,
    /// Measured frames per configuration.
    pub frames: u32,
    /// The command line that reproduces the run.
    pub command: String,
    /// Per scene.
    pub scenes: Vec<SceneResult>,
    /// Every measurement.
    pub rows: Vec<BenchRow>,
    /// The memory figure.
    pub memory: MemoryReport,
}

/// Everything the measurement of a scene's configurations needs.
struct SceneSetup<'a> {
    name: &'a str,
    /// The scene as named on the command line, for workers.
    scene_arg: &'a Path,
    camera: &'a shafts_planes::Camera,
    size: (u32, u32),
    /// (warm-up, measured) frames.
    frames: (u32, u32),
    reference_scatter: &'a [glam::DVec3],
    reference_linear: &'a [glam::DVec3],
    near_lights: &'a [bool],
}

/// Frames a fresh renderer draws, unmeasured, before its first configuration: the first frames of a process pay
/// for the driver's shader compilation and allocations, which would otherwise be charged to whichever
/// configuration comes first (the scene's own).
const PROCESS_WARM_UP_FRAMES: u32 = 3;

fn warm_up(renderer: &mut Renderer, setup: &SceneSetup<'_>, config: &Config) -> Result<()> {
    let (width, height) = setup.size;
    for _ in 0..PROCESS_WARM_UP_FRAMES {
        renderer.render(setup.camera, width, height, &config.options)?;
    }
    Ok(())
}

/// Measures one configuration.
fn measure(renderer: &mut Renderer, setup: &SceneSetup<'_>, config: &Config) -> Result<BenchRow> {
    measure_inner(renderer, setup, config)
        .with_context(|| format!("{}: {} {}", setup.name, config.method, config.label))
}

fn measure_inner(renderer: &mut Renderer, setup: &SceneSetup<'_>, config: &Config) -> Result<BenchRow> {
    let (camera, (width, height), (warmup, frames)) = (setup.camera, setup.size, setup.frames);
    let (reference_scatter, reference_linear, near_lights) =
        (setup.reference_scatter, setup.reference_linear, setup.near_lights);
    // Timed as a frame is drawn for display (I_s added to the surfaces, or upsampled inside the tone mapping);
    // then one more frame keeps I_s apart, to read it back alone.
    let options = FrameOptions { measure: true, separate_scatter: false, ..config.options.clone() };
    for _ in 0..warmup {
        renderer.render(camera, width, height, &options)?;
    }
    let (mut gpu, mut scatter, mut cpu, mut generation) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..frames.max(1) {
        let report = renderer.render(camera, width, height, &options)?;
        if let Some(ms) = report.gpu_ms() {
            gpu.push(ms);
        }
        let scattering: Vec<f64> =
            report.passes.iter().filter(|p| SCATTERING_PASSES.contains(&p.name)).map(|p| p.milliseconds).collect();
        if !scattering.is_empty() {
            scatter.push(scattering.iter().sum());
        }
        cpu.push(report.cpu_ms);
        generation.push(report.plane_generation_ms);
        last = Some(report);
    }
    let last = last.context("no frame rendered")?;
    renderer.render(camera, width, height, &FrameOptions { separate_scatter: true, ..options })?;
    let scatter_pixels = renderer.read_scatter()?;
    let linear_pixels = renderer.read_linear()?;
    Ok(BenchRow {
        scene: setup.name.to_owned(),
        config: config.clone(),
        gpu_ms: (!gpu.is_empty()).then(|| median(&mut gpu)),
        // A frame whose scattering pass was skipped (nothing in view) spends nothing on it.
        scatter_ms: (!gpu.is_empty()).then(|| if scatter.is_empty() { 0.0 } else { median(&mut scatter) }),
        cpu_ms: median(&mut cpu),
        plane_generation_ms: median(&mut generation),
        planes_drawn: last.stats.planes_drawn,
        quads_drawn: last.stats.quads_drawn,
        scatter: compare(&scatter_pixels, reference_scatter),
        scatter_away: crate::metrics::compare_excluding(&scatter_pixels, reference_scatter, near_lights),
        linear: compare(&linear_pixels, reference_linear),
    })
}

/// The paper's setting against the ray march's front, at equal I_s error: over the whole image, or (`away`)
/// away from the lights.
pub fn equal_error(rows: &[BenchRow], scene: &str, away: bool) -> Option<EqualError> {
    let error_of = |r: &BenchRow| if away { r.scatter_away.rel_rmse } else { r.scatter.rel_rmse };
    let paper = rows.iter().find(|r| r.scene == scene && r.config.paper)?;
    let raymarch: Vec<&BenchRow> = rows.iter().filter(|r| r.scene == scene && r.config.method == "raymarch").collect();
    let front = pareto_front(&raymarch.iter().map(|r| (r.time_ms(), error_of(r))).collect::<Vec<_>>());
    let error = error_of(paper);
    let (raymarch_ms, interpolation) = time_at_error(&front, error)?;
    let scatter_front =
        pareto_front(&raymarch.iter().filter_map(|r| Some((r.scatter_ms?, error_of(r)))).collect::<Vec<_>>());
    let scatter_ratio = match (paper.scatter_ms, time_at_error(&scatter_front, error)) {
        (Some(p), Some((r, _))) if r > 0.0 => Some(p / r),
        _ => None,
    };
    Some(EqualError {
        scene: scene.to_owned(),
        label: paper.config.label.clone(),
        method: paper.config.method,
        metric: if away { "I_s away from the lights" } else { "I_s" },
        error,
        time_ms: paper.time_ms(),
        raymarch_ms,
        interpolation,
        ratio: paper.time_ms() / raymarch_ms,
        scatter_ratio,
    })
}

impl EqualError {
    /// The line `bench` prints for the scene.
    pub fn line(&self) -> String {
        let (relation, how) = match self.interpolation {
            Interpolation::Interpolated => ("=", "interpolated on the ray march's Pareto front"),
            Interpolation::CheapestIsBetter => (">=", "even the cheapest ray march in the sweep is this accurate"),
            Interpolation::BeyondSweep => (
                "<=",
                "the ray march's error is not reached in the sweep; its most accurate setting's time bounds it from \
                 below",
            ),
        };
        let goal = |bound: f64| match (self.interpolation, self.ratio <= bound) {
            (Interpolation::CheapestIsBetter, false) => "unknown (lower bound above)",
            (Interpolation::BeyondSweep, false) => "unknown (upper bound above)",
            (_, true) => "met",
            (Interpolation::Interpolated, false) => "not met",
        };
        format!(
            "{}: {} {} {:.2} ms at {} error {:.2}% vs raymarch {:.2} ms: ratio {relation} {:.3}{} (goal <= 1: {}; aim \
             <= 1/3: {}; {how})",
            self.scene,
            self.method,
            self.label,
            self.time_ms,
            self.metric,
            100.0 * self.error,
            self.raymarch_ms,
            self.ratio,
            self.scatter_ratio.map_or_else(String::new, |r| format!(", scattering passes alone {r:.3}")),
            goal(1.0),
            goal(1.0 / 3.0),
        )
    }
}

/// The I_s error at which [`fastest_under`] compares the methods: the 1%.
pub const ERROR_TARGET: f64 = 0.01;

/// Each method's fastest measured configuration whose I_s error is at most `target`, on one scene.
#[derive(Clone, Debug, Serialize)]
pub struct FastestUnder {
    /// The scene.
    pub scene: String,
    /// The I_s relative RMSE target.
    pub target: f64,
    /// Per method (`planes`, `planes-fragment`, `raymarch`), its fastest setting at the target; `None` where no
    /// configuration of the method reaches it.
    pub methods: Vec<(&'static str, Option<Fastest>)>,
}

/// One method's fastest setting at an error target.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fastest {
    /// The configuration's label.
    pub label: String,
    /// Its time, ms ([`BenchRow::time_ms`]).
    pub time_ms: f64,
    /// Its I_s relative RMSE.
    pub error: f64,
}

/// [`FastestUnder`] from the measured rows: no interpolation, no extrapolation.
pub fn fastest_under(rows: &[BenchRow], scene: &str, target: f64) -> FastestUnder {
    let methods = ["planes", "planes-fragment", "raymarch"]
        .into_iter()
        .map(|method| {
            let best = rows
                .iter()
                .filter(|r| r.scene == scene && r.config.method == method && r.scatter.rel_rmse <= target)
                .min_by(|a, b| a.time_ms().total_cmp(&b.time_ms()))
                .map(|r| Fastest { label: r.config.label.clone(), time_ms: r.time_ms(), error: r.scatter.rel_rmse });
            (method, best)
        })
        .collect();
    FastestUnder { scene: scene.to_owned(), target, methods }
}

impl FastestUnder {
    /// The line `bench` prints for the scene: each method's fastest setting at the target, and the planes'
    /// time over the ray march's (the goal is at most 1).
    pub fn line(&self) -> String {
        let get = |m: &str| self.methods.iter().find(|(name, _)| *name == m).and_then(|(_, b)| b.as_ref());
        let parts: Vec<String> = self
            .methods
            .iter()
            .map(|(method, best)| match best {
                Some(f) => format!("{method} {} {:.2} ms ({:.2}%)", f.label, f.time_ms, 100.0 * f.error),
                None => format!("{method} not reached in the sweep"),
            })
            .collect();
        let ratio = match (get("planes"), get("raymarch")) {
            (Some(p), Some(r)) => {
                let ratio = p.time_ms / r.time_ms;
                format!("planes/raymarch {ratio:.3} (goal <= 1: {})", if ratio <= 1.0 { "met" } else { "not met" })
            }
            (Some(_), None) => "planes/raymarch: the ray march does not reach it in the sweep".to_owned(),
            (None, _) => "planes/raymarch: the planes do not reach it in the sweep".to_owned(),
        };
        format!("{}: fastest at I_s <= {:.0}%: {}; {ratio}", self.scene, 100.0 * self.target, parts.join("; "))
    }
}

/// The scene's own setting, or the default render settings, against the fastest configuration of the sweep, of
/// any method, that is at least as accurate in I_s.
#[derive(Clone, Debug, Serialize)]
pub struct OwnSettingCost {
    /// The scene.
    pub scene: String,
    /// `the scene's setting` or `the default settings`.
    pub which: &'static str,
    /// The setting.
    pub label: String,
    /// Its time, ms ([`BenchRow::time_ms`]).
    pub time_ms: f64,
    /// Its I_s relative RMSE.
    pub error: f64,
    /// The fastest configuration at or under that error: method and label.
    pub fastest: String,
    /// Its time, ms.
    pub fastest_ms: f64,
    /// time_ms / fastest_ms: at least 1; the goal is at most 1.25.
    pub ratio: f64,
}

/// [`OwnSettingCost`] of the scene's own setting, from the measured rows; `None` without its row.
pub fn own_setting_cost(rows: &[BenchRow], scene: &str) -> Option<OwnSettingCost> {
    setting_cost(rows, scene, "the scene's setting", |c| c.paper)
}

/// [`OwnSettingCost`] of `RenderSettings::default()` on the scene, from the measured rows; `None` without its row.
pub fn default_settings_cost(rows: &[BenchRow], scene: &str) -> Option<OwnSettingCost> {
    setting_cost(rows, scene, "the default settings", |c| c.defaults)
}

fn setting_cost(
    rows: &[BenchRow],
    scene: &str,
    which: &'static str,
    is_it: impl Fn(&Config) -> bool,
) -> Option<OwnSettingCost> {
    let own = rows.iter().find(|r| r.scene == scene && is_it(&r.config))?;
    let error = own.scatter.rel_rmse;
    let fastest = rows
        .iter()
        .filter(|r| r.scene == scene && r.config.target.is_none() && r.scatter.rel_rmse <= error)
        .min_by(|a, b| a.time_ms().total_cmp(&b.time_ms()))?;
    Some(OwnSettingCost {
        scene: scene.to_owned(),
        which,
        label: format!("{} {}", own.config.method, own.config.label),
        time_ms: own.time_ms(),
        error,
        fastest: format!("{} {}", fastest.config.method, fastest.config.label),
        fastest_ms: fastest.time_ms(),
        ratio: own.time_ms() / fastest.time_ms(),
    })
}

impl OwnSettingCost {
    /// The line `bench` prints for the scene.
    pub fn line(&self) -> String {
        format!(
            "{}: {} ({}) {:.2} ms at I_s {:.2}% costs {:.2}x the fastest at that error ({} {:.2} ms; goal <= 1.25: \
             {})",
            self.scene,
            self.which,
            self.label,
            self.time_ms,
            100.0 * self.error,
            self.ratio,
            self.fastest,
            self.fastest_ms,
            if self.ratio <= 1.25 { "met" } else { "not met" }
        )
    }
}

/// A `quality: Auto` plan measured: whether its error holds the target, and what it costs against the fastest
/// swept configuration that reaches the target.
#[derive(Clone, Debug, Serialize)]
pub struct AutoCheck {
    /// The scene.
    pub scene: String,
    /// The error target.
    pub target: f64,
    /// What the plan chose.
    pub label: String,
    /// The plan's predicted I_s relative RMSE.
    pub predicted: f64,
    /// The measured one, against the reference.
    pub measured: f64,
    /// Its time, ms ([`BenchRow::time_ms`]).
    pub time_ms: f64,
    /// The fastest swept configuration at or under the target, and its time; `None` where none reaches it.
    pub fastest: Option<(String, f64)>,
}

impl AutoCheck {
    /// Whether the measured error is within the target.
    pub fn holds(&self) -> bool {
        self.measured <= self.target
    }

    /// The line `bench` prints.
    pub fn line(&self) -> String {
        let cost = match &self.fastest {
            Some((label, ms)) => {
                format!("{:.2}x the fastest swept setting under the target ({label} {ms:.2} ms)", self.time_ms / ms)
            }
            None => "no swept setting reaches the target".to_owned(),
        };
        format!(
            "{}: auto {} predicted {:.2}%, measured {:.2}% ({}), {:.2} ms, {cost}",
            self.scene,
            self.label,
            100.0 * self.predicted,
            100.0 * self.measured,
            if self.holds() { "holds" } else { "does not hold" },
            self.time_ms,
        )
    }
}

/// An [`AutoCheck`] per `auto` row of `scene`.
pub fn auto_checks(rows: &[BenchRow], scene: &str) -> Vec<AutoCheck> {
    rows.iter()
        .filter(|r| r.scene == scene && !r.config.paper)
        .filter_map(|r| {
            let (target, predicted) = (r.config.target?, r.config.predicted?);
            let fastest = rows
                .iter()
                .filter(|s| s.scene == scene && s.config.target.is_none() && s.scatter.rel_rmse <= target)
                .min_by(|a, b| a.time_ms().total_cmp(&b.time_ms()))
                .map(|s| (format!("{} {}", s.config.method, s.config.label), s.time_ms()));
            Some(AutoCheck {
                scene: scene.to_owned(),
                target,
                label: r.config.label.clone(),
                predicted,
                measured: r.scatter.rel_rmse,
                time_ms: r.time_ms(),
                fastest,
            })
        })
        .collect()
}

/// Runs the benchmark: see the module docs. Writes `bench.csv`, `bench.json`, `pareto.png` and `bench.md` to
/// `args.out`, prints the table, one equal-error line per scene and the memory line.
///
/// # Errors
///
/// A scene that does not load, no GPU, a GPU error, or an unwritable output.
pub fn bench(args: &BenchArgs) -> Result<BenchReport> {
    anyhow::ensure!(args.worker_reference.is_none(), "the worker arguments are for `shafts bench` itself (run_worker)");
    let scene_args: Vec<PathBuf> =
        if args.scenes.is_empty() { DEFAULT_SCENES.iter().map(PathBuf::from).collect() } else { args.scenes.clone() };
    let loaded: Vec<LoadedScene> = scene_args.iter().map(|s| scenes::load(s)).collect::<Result<_>>()?;
    let gpu = crate::render::gpu()?;
    let adapter = gpu.adapter_summary();
    let (warmup, frames) = bench_frames(args);
    let mut command = String::from("shafts bench");
    if args.quick {
        command.push_str(" --quick");
    }
    for (flag, v) in [("--width", args.width), ("--height", args.height), ("--frames", args.frames)] {
        if let Some(v) = v {
            let _ = write!(command, " {flag} {v}");
        }
    }
    let _ = write!(command, " --out {}", args.out.display());
    for s in &args.scenes {
        let _ = write!(command, " {}", s.display());
    }
    println!("shafts bench on {adapter}{}", if gpu.has_timestamps() { "" } else { " (no GPU timestamps)" });

    let isolate =
        !args.in_process && std::env::current_exe().is_ok_and(|p| p.file_stem().is_some_and(|s| s == "shafts"));
    let mut rows = Vec::new();
    let mut results = Vec::new();
    for (scene, scene_arg) in loaded.iter().zip(&scene_args) {
        let name = scenes::short_name(scene);
        let (width, height) = bench_size(scene, args);
        let camera = scene.camera.for_image(width, height);
        println!("{name}: reference at {width}×{height}…");
        let reference = Reference::new(scene, ReferenceOptions::default());
        let image = crate::reference::render_with_progress(&reference, &camera, width, height)?;
        println!(
            "{name}: reference took {:.1} s ({} pixels not converged, {} through a point light)",
            image.stats.seconds, image.stats.not_converged, image.stats.through_light
        );
        let linear = image.linear();
        let near_lights = near_light_mask(scene, &camera, width, height);
        let configs = scene_configs(scene, &camera, (width, height), args.quick);
        let first = rows.len();
        let setup = SceneSetup {
            name: &name,
            scene_arg: scene_arg.as_path(),
            camera: &camera,
            size: (width, height),
            frames: (warmup, frames),
            reference_scatter: &image.scatter,
            reference_linear: &linear,
            near_lights: &near_lights,
        };
        if isolate {
            rows.extend(measure_in_workers(&setup, &configs, args)?);
        } else {
            let mut renderer = Renderer::new(gpu.clone(), wgpu::TextureFormat::Rgba8UnormSrgb);
            renderer.set_scene(scene)?;
            let progress = Progress::new(configs.len() as u64, format!("{name}: sweep"));
            if let Some(first) = configs.first() {
                warm_up(&mut renderer, &setup, first)?;
            }
            for config in &configs {
                progress.set_message(format!("{name}: {} {}", config.method, config.label));
                rows.push(measure(&mut renderer, &setup, config)?);
                progress.inc(1);
            }
        }
        print!("{}", table(&rows[first..]));
        let equal = equal_error(&rows, &name, false);
        // Without a light in view the two figures are the same one.
        let equal_away = if near_lights.contains(&true) { equal_error(&rows, &name, true) } else { None };
        for e in equal.iter().chain(&equal_away) {
            println!("{}", e.line());
        }
        let fastest = fastest_under(&rows, &name, ERROR_TARGET);
        println!("{}", fastest.line());
        let own_cost = own_setting_cost(&rows, &name);
        let default_cost = default_settings_cost(&rows, &name);
        for c in own_cost.iter().chain(&default_cost) {
            println!("{}", c.line());
        }
        let auto = auto_checks(&rows, &name);
        for a in &auto {
            println!("{}", a.line());
        }
        results.push(SceneResult {
            scene: name,
            path: scene.path.clone(),
            width,
            height,
            reference: image.stats,
            equal_error: equal,
            equal_error_away: equal_away,
            fastest,
            own_cost,
            default_cost,
            auto,
            near_light_pixels: near_lights.iter().filter(|b| **b).count(),
        });
    }
    let memory = measure_memory(&gpu)?;
    let report = BenchReport {
        adapter,
        timestamps: gpu.has_timestamps(),
        quick: args.quick,
        warmup,
        frames,
        command,
        scenes: results,
        rows,
        memory,
    };
    println!();
    for s in &report.scenes {
        for e in s.equal_error.iter().chain(&s.equal_error_away) {
            println!("{}", e.line());
        }
        println!("{}", s.fastest.line());
        for c in s.own_cost.iter().chain(&s.default_cost) {
            println!("{}", c.line());
        }
        for a in &s.auto {
            println!("{}", a.line());
        }
    }
    println!("{}", report.memory.line());
    write_outputs(&report, &args.out)?;
    println!("wrote bench.csv, bench.json, pareto.png and bench.md to {}", args.out.display());
    Ok(report)
}

/// How many configurations one worker process measures.
pub const WORKER_CHUNK: usize = 24;

/// The bench resolution of `scene` for `args`.
fn bench_size(scene: &LoadedScene, args: &BenchArgs) -> (u32, u32) {
    let (w, h) = scene.render.image_size;
    if args.quick {
        (args.width.unwrap_or((w / 4).max(1)), args.height.unwrap_or((h / 4).max(1)))
    } else {
        scenes::image_size(scene, args.width, args.height)
    }
}

fn write_reference(
    path: &Path,
    (width, height): (u32, u32),
    scatter: &[glam::DVec3],
    linear: &[glam::DVec3],
) -> Result<()> {
    let mut bytes = Vec::with_capacity(8 + 48 * scatter.len());
    bytes.extend_from_slice(&width.to_le_bytes());
    bytes.extend_from_slice(&height.to_le_bytes());
    for c in scatter.iter().chain(linear) {
        for v in c.to_array() {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// A reference's size, I_s and linear image, as the parent hands them to its workers.
type ReferenceData = ((u32, u32), Vec<glam::DVec3>, Vec<glam::DVec3>);

fn read_reference(path: &Path) -> Result<ReferenceData> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let u32_at = |i: usize| bytes.get(i..i + 4).and_then(|b| b.try_into().ok()).map(u32::from_le_bytes);
    let (Some(width), Some(height)) = (u32_at(0), u32_at(4)) else {
        anyhow::bail!("{}: truncated reference", path.display());
    };
    let n = (width * height) as usize;
    anyhow::ensure!(bytes.len() == 8 + 48 * n, "{}: {} bytes for {width}×{height}", path.display(), bytes.len());
    let values: Vec<f64> =
        bytes[8..].chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap_or([0; 8]))).collect();
    let vectors: Vec<glam::DVec3> = values.chunks_exact(3).map(|v| glam::DVec3::new(v[0], v[1], v[2])).collect();
    let (scatter, linear) = vectors.split_at(n);
    Ok(((width, height), scatter.to_vec(), linear.to_vec()))
}

/// One measured row as a line of text (floats in Rust's round-trip formatting, `-` for none).
fn row_line(index: usize, r: &BenchRow) -> String {
    let o = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |v| format!("{v:?}"));
    let m = |e: &ErrorMetrics| {
        format!("{:?} {:?} {:?} {} {} {}", e.rel_rmse, e.max_error, e.psnr_db, e.compared, e.skipped, e.non_finite)
    };
    format!(
        "{index} {} {} {:?} {:?} {} {} {} {} {}",
        o(r.gpu_ms),
        o(r.scatter_ms),
        r.cpu_ms,
        r.plane_generation_ms,
        r.planes_drawn,
        r.quads_drawn,
        m(&r.scatter),
        m(&r.scatter_away),
        m(&r.linear)
    )
}

/// Parses [`row_line`] back into a row of `configs`.
fn parse_row(line: &str, scene: &str, configs: &[Config]) -> Result<BenchRow> {
    let f: Vec<&str> = line.split_whitespace().collect();
    anyhow::ensure!(f.len() == 25, "bad worker line `{line}`");
    let num = |i: usize| f[i].parse::<f64>().with_context(|| format!("bad number `{}` in `{line}`", f[i]));
    let int = |i: usize| f[i].parse::<usize>().with_context(|| format!("bad count `{}` in `{line}`", f[i]));
    let opt = |i: usize| if f[i] == "-" { Ok(None) } else { num(i).map(Some) };
    let metrics = |i: usize| -> Result<ErrorMetrics> {
        Ok(ErrorMetrics {
            rel_rmse: num(i)?,
            max_error: num(i + 1)?,
            psnr_db: num(i + 2)?,
            compared: int(i + 3)?,
            skipped: int(i + 4)?,
            non_finite: int(i + 5)?,
        })
    };
    let config = configs.get(int(0)?).with_context(|| format!("no configuration {} in `{line}`", f[0]))?;
    Ok(BenchRow {
        scene: scene.to_owned(),
        config: config.clone(),
        gpu_ms: opt(1)?,
        scatter_ms: opt(2)?,
        cpu_ms: num(3)?,
        plane_generation_ms: num(4)?,
        planes_drawn: int(5)? as u32,
        quads_drawn: int(6)? as u32,
        scatter: metrics(7)?,
        scatter_away: metrics(13)?,
        linear: metrics(19)?,
    })
}

/// Measures `configs` in child processes of [`WORKER_CHUNK`] configurations each (`shafts bench` run as a
/// worker), so that the driver's memory is given back between them.
fn measure_in_workers(setup: &SceneSetup<'_>, configs: &[Config], args: &BenchArgs) -> Result<Vec<BenchRow>> {
    let exe = std::env::current_exe().context("finding the shafts executable for the bench workers")?;
    let dir = std::env::temp_dir().join(format!("shafts-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let reference = dir.join("reference.bin");
    write_reference(&reference, setup.size, setup.reference_scatter, setup.reference_linear)?;
    let progress = Progress::new(configs.len() as u64, format!("{}: sweep", setup.name));
    let mut rows = Vec::with_capacity(configs.len());
    for start in (0..configs.len()).step_by(WORKER_CHUNK) {
        let end = (start + WORKER_CHUNK).min(configs.len());
        progress.set_message(format!("{}: configurations {start}..{end}", setup.name));
        let out = dir.join(format!("rows-{start}.txt"));
        let mut command = std::process::Command::new(&exe);
        command.arg("bench").arg(setup.scene_arg);
        command.args(["--width", &setup.size.0.to_string(), "--height", &setup.size.1.to_string()]);
        command.args(["--frames", &setup.frames.1.to_string(), "--worker-range", &format!("{start}..{end}")]);
        command.arg("--worker-reference").arg(&reference).arg("--worker-out").arg(&out);
        if args.quick {
            command.arg("--quick");
        }
        let status = command.stdout(std::process::Stdio::null()).status().context("starting a bench worker")?;
        anyhow::ensure!(
            status.success(),
            "{}: the bench worker for configurations {start}..{end} failed: {status}",
            setup.name
        );
        let text = std::fs::read_to_string(&out).with_context(|| format!("reading {}", out.display()))?;
        for line in text.lines() {
            rows.push(parse_row(line, setup.name, configs)?);
        }
        progress.inc((end - start) as u64);
    }
    let _ = std::fs::remove_dir_all(&dir);
    anyhow::ensure!(
        rows.len() == configs.len(),
        "the workers measured {} of {} configurations",
        rows.len(),
        configs.len()
    );
    Ok(rows)
}

/// `shafts bench` as a worker: measures configurations `START..END` of one scene's sweep against the reference in
/// `args.worker_reference` and writes one line per configuration to `args.worker_out`.
///
/// # Errors
///
/// Missing or malformed worker arguments, or whatever measuring fails with.
pub fn run_worker(args: &BenchArgs) -> Result<()> {
    let (Some(reference), Some(range), Some(out), [scene_arg]) =
        (&args.worker_reference, &args.worker_range, &args.worker_out, args.scenes.as_slice())
    else {
        anyhow::bail!("a bench worker needs --worker-reference, --worker-range, --worker-out and one scene");
    };
    let (a, b) = range.split_once("..").context("--worker-range is START..END")?;
    let (start, end): (usize, usize) = (a.parse()?, b.parse()?);
    // The parent has printed the scene's warnings already.
    let (scene, _warnings) = scenes::load_with_warnings(scene_arg)?;
    let (size, scatter, linear) = read_reference(reference)?;
    anyhow::ensure!(
        size == bench_size(&scene, args),
        "the reference is {size:?}, the bench {:?}",
        bench_size(&scene, args)
    );
    let camera = scene.camera.for_image(size.0, size.1);
    let near_lights = near_light_mask(&scene, &camera, size.0, size.1);
    let configs = scene_configs(&scene, &camera, size, args.quick);
    let gpu = crate::render::gpu()?;
    let mut renderer = Renderer::new(gpu, wgpu::TextureFormat::Rgba8UnormSrgb);
    renderer.set_scene(&scene)?;
    let name = scenes::short_name(&scene);
    let setup = SceneSetup {
        name: &name,
        scene_arg: scene_arg.as_path(),
        camera: &camera,
        size,
        frames: bench_frames(args),
        reference_scatter: &scatter,
        reference_linear: &linear,
        near_lights: &near_lights,
    };
    let mut text = String::new();
    if let Some(first) = configs.get(start) {
        warm_up(&mut renderer, &setup, first)?;
    }
    for (i, config) in configs.iter().enumerate().take(end).skip(start) {
        let row = measure(&mut renderer, &setup, config)?;
        let _ = writeln!(text, "{}", row_line(i, &row));
    }
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))
}

/// (warm-up, measured) frames per configuration.
fn bench_frames(args: &BenchArgs) -> (u32, u32) {
    if args.quick { (1, args.frames.unwrap_or(3)) } else { (3, args.frames.unwrap_or(15)) }
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.digits$}"))
}

fn pct(v: f64) -> String {
    if v.is_finite() { format!("{:.3}%", 100.0 * v) } else { "inf".to_owned() }
}

/// The terminal table of `rows`.
pub fn table(rows: &[BenchRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<12} {:<16} {:<50} {:>9} {:>9} {:>9} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8}",
        "scene",
        "method",
        "setting",
        "GPU ms",
        "scat. ms",
        "CPU ms",
        "I_s RMSE",
        "away",
        "I_c RMSE",
        "I_s max",
        "I_s dB",
        "I_c dB"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "{:<12} {:<16} {:<50} {:>9} {:>9} {:>9.2} {:>10} {:>10} {:>10} {:>10} {:>8.2} {:>8.2}",
            r.scene,
            r.config.method,
            r.config.label,
            fmt_opt(r.gpu_ms, 2),
            fmt_opt(r.scatter_ms, 2),
            r.cpu_ms,
            pct(r.scatter.rel_rmse),
            pct(r.scatter_away.rel_rmse),
            pct(r.linear.rel_rmse),
            pct(r.scatter.max_error),
            r.scatter.psnr_db,
            r.linear.psnr_db
        );
    }
    out
}

/// `bench.csv`.
pub fn csv(rows: &[BenchRow]) -> String {
    let mut out = String::from(
        "scene,method,setting,scene_settings,planes,spacing,grid,weights,interpolation,steps,jitter,scatter_resolution,gpu_ms,scatter_ms,cpu_ms,\
         plane_generation_ms,planes_drawn,quads_drawn,scatter_rel_rmse,scatter_max_error,scatter_psnr_db,\
         scatter_away_rel_rmse,linear_rel_rmse,linear_max_error,linear_psnr_db\n",
    );
    let o = |v: Option<String>| v.unwrap_or_default();
    for r in rows {
        let c = &r.config;
        let _ = writeln!(
            out,
            "{},{},\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.scene,
            c.method,
            c.label,
            c.paper,
            o(c.planes.map(|v| v.to_string())),
            o(c.spacing.clone()),
            o(c.grid.map(|g| format!("{}x{}", g[0], g[1]))),
            o(c.weights.map(str::to_owned)),
            o(c.interpolation.map(str::to_owned)),
            o(c.steps.map(|v| v.to_string())),
            o(c.jitter.map(|v| v.to_string())),
            c.resolution,
            o(r.gpu_ms.map(|v| format!("{v:.4}"))),
            o(r.scatter_ms.map(|v| format!("{v:.4}"))),
            format_args!("{:.4}", r.cpu_ms),
            format_args!("{:.4}", r.plane_generation_ms),
            r.planes_drawn,
            r.quads_drawn,
            r.scatter.rel_rmse,
            r.scatter.max_error,
            r.scatter.psnr_db,
            r.scatter_away.rel_rmse,
            r.linear.rel_rmse,
            r.linear.max_error,
            r.linear.psnr_db
        );
    }
    out
}

/// `bench.md`: a summary for the docs, with each method's Pareto-optimal settings and the scene's own.
pub fn markdown(report: &BenchReport) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "Adapter: {}.", report.adapter);
    let _ = writeln!(
        out,
        "Command: `{}`; {} warm-up and {} measured frames per setting, medians; times are {}.\n",
        report.command,
        report.warmup,
        report.frames,
        if report.timestamps {
            "the larger of the GPU timestamps summed over the passes and the CPU wall time of the frame"
        } else {
            "CPU wall times (no timestamps)"
        }
    );
    for s in &report.scenes {
        let _ = writeln!(
            out,
            "### {} ({}×{}; reference {:.1} s on the CPU, {} pixels not converged; {} pixels near the light)\n",
            s.scene, s.width, s.height, s.reference.seconds, s.reference.not_converged, s.near_light_pixels
        );
        let _ = writeln!(
            out,
            "| method | setting | GPU ms | scattering ms | CPU ms | I_s rel. RMSE | away from the light | I_s max | I_s PSNR | I_c rel. RMSE | I_c PSNR |"
        );
        let _ = writeln!(out, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        let rows: Vec<&BenchRow> = report.rows.iter().filter(|r| r.scene == s.scene).collect();
        for method in ["planes", "planes-fragment", "raymarch", "auto"] {
            let mut mine: Vec<&&BenchRow> = rows.iter().filter(|r| r.config.method == method).collect();
            mine.sort_by(|a, b| a.time_ms().total_cmp(&b.time_ms()));
            let front = pareto_front(&mine.iter().map(|r| (r.time_ms(), r.scatter.rel_rmse)).collect::<Vec<_>>());
            for r in mine {
                let on_front = front.iter().any(|&(t, e)| t == r.time_ms() && e == r.scatter.rel_rmse);
                if !(on_front || r.config.paper || r.config.defaults || r.config.target.is_some()) {
                    continue;
                }
                let _ = writeln!(
                    out,
                    "| {} | {}{} | {} | {} | {:.2} | {} | {} | {} | {:.1} dB | {} | {:.1} dB |",
                    method,
                    r.config.label,
                    if on_front { "" } else { " (not Pareto-optimal)" },
                    fmt_opt(r.gpu_ms, 2),
                    fmt_opt(r.scatter_ms, 2),
                    r.cpu_ms,
                    pct(r.scatter.rel_rmse),
                    pct(r.scatter_away.rel_rmse),
                    pct(r.scatter.max_error),
                    r.scatter.psnr_db,
                    pct(r.linear.rel_rmse),
                    r.linear.psnr_db
                );
            }
        }
        let _ = writeln!(out);
        for e in s.equal_error.iter().chain(&s.equal_error_away) {
            let _ = writeln!(out, "- {}", e.line());
        }
        let _ = writeln!(out, "- {}", s.fastest.line());
        for c in s.own_cost.iter().chain(&s.default_cost) {
            let _ = writeln!(out, "- {}", c.line());
        }
        for a in &s.auto {
            let _ = writeln!(out, "- {}", a.line());
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(out, "{}.", report.memory.line());
    out
}

fn write_outputs(report: &BenchReport, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    };
    write("bench.csv", csv(&report.rows))?;
    write("bench.json", serde_json::to_string_pretty(report)?)?;
    write("bench.md", markdown(report))?;
    crate::plot::pareto_png(&dir.join("pareto.png"), report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_near_light_mask_surrounds_the_light() {
        let (scene, _) = shafts_scene::embedded::load("light-in-view").unwrap();
        let camera = scene.camera.for_image(128, 96);
        let p = camera.project(scene.lights[0].light.position().unwrap()).unwrap();
        let (lx, ly) = ((f64::from(p.x) + 1.0) * 64.0, (1.0 - f64::from(p.y)) * 48.0);
        assert!((0.0..128.0).contains(&lx) && (0.0..96.0).contains(&ly), "the light is in view");
        let mask = near_light_mask(&scene, &camera, 128, 96);
        let radius = near_light_radius(128, 96);
        assert_eq!(radius, 6.0);
        let count = mask.iter().filter(|m| **m).count();
        // About π r² pixel centres.
        assert!((90..=135).contains(&count), "{count}");
        for (k, m) in mask.iter().enumerate() {
            let (x, y) = ((k % 128) as f64 + 0.5, (k / 128) as f64 + 0.5);
            assert_eq!(*m, (x - lx).hypot(y - ly) < radius);
        }
    }

    #[test]
    fn worker_lines_round_trip() {
        let configs = sweep(&FrameOptions::default(), true, None);
        let metrics = |x: f64| ErrorMetrics {
            rel_rmse: x,
            max_error: f64::INFINITY,
            psnr_db: f64::NEG_INFINITY,
            compared: 7,
            skipped: 1,
            non_finite: 0,
        };
        let row = BenchRow {
            scene: "s".into(),
            config: configs[3].clone(),
            gpu_ms: Some(1.0 / 3.0),
            scatter_ms: None,
            cpu_ms: 2.5e-7,
            plane_generation_ms: 0.0,
            planes_drawn: 40,
            quads_drawn: 1234,
            scatter: metrics(0.1),
            scatter_away: metrics(f64::NAN),
            linear: metrics(12.0),
        };
        let back = parse_row(&row_line(3, &row), "s", &configs).unwrap();
        assert_eq!(back.config.label, configs[3].label);
        assert_eq!((back.gpu_ms, back.scatter_ms, back.cpu_ms), (row.gpu_ms, None, row.cpu_ms));
        assert_eq!((back.planes_drawn, back.quads_drawn), (40, 1234));
        assert_eq!(back.scatter, row.scatter);
        assert_eq!(back.linear, row.linear);
        assert!(back.scatter_away.rel_rmse.is_nan() && back.scatter_away.max_error == f64::INFINITY);
        assert!(parse_row("3 1 2", "s", &configs).is_err());
        assert!(parse_row(&row_line(configs.len(), &row), "s", &configs).is_err());
    }

    #[test]
    fn pareto_front_keeps_only_improvements() {
        let front = pareto_front(&[(4.0, 0.1), (1.0, 0.5), (2.0, 0.6), (3.0, 0.2), (5.0, 0.15), (f64::NAN, 0.0)]);
        assert_eq!(front, vec![(1.0, 0.5), (3.0, 0.2), (4.0, 0.1)]);
    }

    #[test]
    fn time_at_error_interpolates_in_log_log() {
        let front = [(1.0, 0.4), (4.0, 0.1), (16.0, 0.025)];
        let (t, how) = time_at_error(&front, 0.2).unwrap();
        assert_eq!(how, Interpolation::Interpolated);
        // Error ∝ 1/t along this front, so error 0.2 is at t = 2.
        assert!((t - 2.0).abs() < 1e-12);
        assert_eq!(time_at_error(&front, 0.5), Some((1.0, Interpolation::CheapestIsBetter)));
        // Beyond the sweep the most accurate setting's time is a bound, never an extrapolation.
        assert_eq!(time_at_error(&front, 0.0125), Some((16.0, Interpolation::BeyondSweep)));
        assert!(time_at_error(&[], 0.1).is_none());
    }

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
