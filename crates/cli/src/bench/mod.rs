//! `shafts bench`: run time against error, for every method and its quality knobs, on each scene.
//!
//! Per scene:
//!
//! 1. The reference ([`shafts_reference`]) is computed once, at the bench resolution.
//! 2. Each configuration of the sweep ([`sweep()`]) renders a few warm-up frames, then `frames` measured frames,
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

mod analysis;
mod report;
mod sweep;
mod worker;

pub use analysis::{
    AutoCheck, ERROR_TARGET, EqualError, Fastest, FastestUnder, Interpolation, OwnSettingCost, auto_checks,
    default_settings_cost, equal_error, fastest_under, own_setting_cost, pareto_front, time_at_error,
};
pub use report::{csv, markdown, table};
pub use sweep::{AUTO_TARGETS, Config, scene_configs, scene_depth, sweep};
pub use worker::{WORKER_CHUNK, run_worker};

use crate::args::BenchArgs;
use crate::memory::{MemoryReport, measure_memory};
use crate::metrics::{ErrorMetrics, compare};
use crate::progress::Progress;
use crate::scenes;
use anyhow::{Context, Result};
use serde::Serialize;
use shafts_reference::{Reference, ReferenceOptions, ReferenceStats};
use shafts_render::{FrameOptions, Renderer};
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
pub const SCATTERING_PASSES: [&str; 5] = ["downsample", "scatter", "refine mask", "upsample", "refine"];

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
    /// A hash of the bits of the I_s and I_c images the configuration drew: two rows with the same hash drew the
    /// same frame (a reduced resolution with every light in view at full, say), so their times differ by noise.
    #[serde(skip)]
    pub image_hash: u64,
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
        image_hash: image_hash(&scatter_pixels, &linear_pixels),
        scatter: compare(&scatter_pixels, reference_scatter),
        scatter_away: crate::metrics::compare_excluding(&scatter_pixels, reference_scatter, near_lights),
        linear: compare(&linear_pixels, reference_linear),
    })
}

/// [`BenchRow::image_hash`] of a frame's I_s and I_c.
fn image_hash(scatter: &[[f32; 4]], linear: &[[f32; 4]]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::hash::DefaultHasher::new();
    for p in scatter.iter().chain(linear) {
        p.map(f32::to_bits).hash(&mut hasher);
    }
    hasher.finish()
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
            rows.extend(worker::measure_in_workers(&setup, &configs, args)?);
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
    report::write_outputs(&report, &args.out)?;
    println!("wrote bench.csv, bench.json, pareto.png and bench.md to {}", args.out.display());
    Ok(report)
}

/// The bench resolution of `scene` for `args`.
fn bench_size(scene: &LoadedScene, args: &BenchArgs) -> (u32, u32) {
    let (w, h) = scene.render.image_size;
    if args.quick {
        (args.width.unwrap_or((w / 4).max(1)), args.height.unwrap_or((h / 4).max(1)))
    } else {
        scenes::image_size(scene, args.width, args.height)
    }
}

/// (warm-up, measured) frames per configuration.
fn bench_frames(args: &BenchArgs) -> (u32, u32) {
    if args.quick { (1, args.frames.unwrap_or(3)) } else { (3, args.frames.unwrap_or(15)) }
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
}
