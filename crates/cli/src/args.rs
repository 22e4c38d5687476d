//! The command line, as clap derive types. Every command's arguments are a plain struct, so that tests and other
//! programs can build them directly and call the command's function.

use clap::{Args, Parser, Subcommand, ValueEnum};
use shafts_scene::Method;
use std::path::PathBuf;

/// Real-time volumetric light shafts (Dobashi et al.'s sampling planes): render, ground truth, benchmarks and
/// numerical stress tests.
#[derive(Debug, Parser)]
#[command(name = "shafts", version, about, long_about = None)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene headless on the GPU to a PNG (display image) or an EXR (linear, scene-referred radiance).
    Render(RenderArgs),
    /// Compute the f64 ground truth of a scene per pixel on the CPU, with exact visibility by ray casting.
    Reference(ReferenceArgs),
    /// Load and check a scene and everything it refers to; print each problem with file, line:column and field.
    Validate(ValidateArgs),
    /// Write a scene file (RON) made from a glTF file, to edit and keep: the file's lights and camera, or ones made
    /// up to frame it.
    New(NewArgs),
    /// Measure run time against error for every method and its quality knobs.
    Bench(BenchArgs),
    /// Render extreme configurations by every method and check for NaN, Inf, bound violations and divergence.
    Stress(StressArgs),
    /// Compare a linear image (EXR) with a reference (EXR, from `shafts reference`): relative RMSE, maximum error
    /// and PSNR, as the bench measures them.
    Compare(CompareArgs),
    /// Print the renderer's GPU memory at 1920×1080 with one spot light and a 2048² shadow map.
    Memory,
}

/// `shafts render`.
#[derive(Clone, Debug, Args)]
pub struct RenderArgs {
    /// The scene: a RON file, a glTF file (`.gltf`, `.glb`: its lights and camera, or ones made up to frame it), or
    /// the name of a built-in sample scene (`default`, `benchmark`, `figure6a`, …).
    pub scene: PathBuf,
    /// The output image: `.png` for the display image, `.exr` for linear, scene-referred radiance.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Width in pixels (default: the scene's `image_size`).
    #[arg(long)]
    pub width: Option<u32>,
    /// Height in pixels (default: the scene's `image_size`).
    #[arg(long)]
    pub height: Option<u32>,
    /// The in-scattering method (default: the scene's).
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Write the in-scattered radiance I_s alone (PNG: exposed and tone-mapped like the display image).
    #[arg(long)]
    pub scatter_only: bool,
    /// Print each pass's GPU time: the median of `--frames` frames after one warm-up frame.
    #[arg(long)]
    pub timings: bool,
    /// Frames measured for `--timings`.
    #[arg(long, default_value_t = 5, requires = "timings")]
    pub frames: u32,
    /// Quality settings that override the scene's.
    #[command(flatten)]
    pub quality: QualityArgs,
    /// Choose the method, planes, steps and scattering resolution for this relative RMSE of I_s (0.01 is 1%), as
    /// a scene's `quality: Auto(error: …)` does, and print the plan. Without it a scene's `Auto` applies unless
    /// `--method`, `--planes`, `--steps` or `--scatter-resolution` is given.
    #[arg(long, value_parser = parse_error_target, conflicts_with_all = ["method", "planes", "steps", "scatter_resolution"])]
    pub auto: Option<f32>,
}

fn parse_error_target(s: &str) -> Result<f32, String> {
    let (lo, hi) = shafts_scene::Quality::ERROR_RANGE;
    match s.trim().parse::<f32>() {
        Ok(e) if e.is_finite() && (lo..=hi).contains(&e) => Ok(e),
        _ => Err(format!("`{s}` is not an error target in [{lo}, {hi}] (0.01 is 1%)")),
    }
}

/// Quality settings that override a scene's `render` block, to try a setting without editing the file.
#[derive(Clone, Debug, Default, Args)]
pub struct QualityArgs {
    /// Sampling planes, evenly spaced over the light's depth range (`planes` methods).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub planes: Option<u32>,
    /// Quads per plane: `N` or `NxM` (across × up).
    #[arg(long, value_parser = parse_grid)]
    pub grid: Option<[u32; 2]>,
    /// Plane weights: `point` (eq. 7 at the plane, the paper's) or `slab` (integrated over each slab, with the
    /// inverse square and phase restored per fragment).
    #[arg(long, value_parser = ["point", "slab"])]
    pub weights: Option<String>,
    /// Under a spot light's map with slab weights: the widest piece, in degrees seen from the light, into which each
    /// fragment cuts its stretch of view ray to follow H and the map along it (default: 9.17° for one or two
    /// planes, 0.32 rad / n for more, at least 2.29°), in [0.3, 28.6]; the scene's `piece_angle_degrees`. Narrower
    /// pieces cost more per fragment and need fewer planes.
    #[arg(long, value_parser = parse_piece_angle)]
    pub piece_angle: Option<f32>,
    /// Ray-march steps (`raymarch`).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub steps: Option<u32>,
    /// Jitter the ray march per pixel.
    #[arg(long)]
    pub jitter: bool,
    /// Shadow-map width and height, texels.
    #[arg(long, value_parser = clap::value_parser!(u32).range(16..=16384))]
    pub shadow_map: Option<u32>,
    /// PCF radius of the surfaces' shadow lookups, texels: 0 is one hardware-filtered tap, r is (2r + 1)² taps.
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=4))]
    pub pcf_radius: Option<u32>,
    /// The resolution the in-scattering is drawn at: `full`, `half` or `quarter` of the image's width and height.
    #[arg(long, value_parser = parse_scatter_resolution)]
    pub scatter_resolution: Option<shafts_render::ScatterResolution>,
    /// Below full `--scatter-resolution`, march again at full resolution the pixels whose upsample is unsure (the
    /// four reduced texels around them disagree, as at a shaft's edge), for the ray-marched lights.
    #[arg(long)]
    pub refine_edges: bool,
}

fn parse_grid(s: &str) -> Result<[u32; 2], String> {
    let parse = |v: &str| match v.trim().parse::<u32>() {
        Ok(n) if (1..=1024).contains(&n) => Ok(n),
        _ => Err(format!("`{v}` is not a quad count in 1..=1024")),
    };
    match s.split_once(['x', 'X', '×']) {
        Some((a, b)) => Ok([parse(a)?, parse(b)?]),
        None => parse(s).map(|n| [n, n]),
    }
}

/// Degrees in, radians out.
fn parse_piece_angle(s: &str) -> Result<f32, String> {
    let (lo, hi) = shafts_scene::RenderSettings::PIECE_ANGLE_DEGREES;
    match s.trim().parse::<f32>() {
        Ok(d) if d.is_finite() && (lo..=hi).contains(&d) => {
            Ok(d.to_radians().clamp(shafts_planes::MIN_PIECE_ANGLE, shafts_planes::MAX_PIECE_ANGLE))
        }
        _ => Err(format!("`{s}` is not a piece angle in [{lo}, {hi}] degrees")),
    }
}

fn parse_scatter_resolution(s: &str) -> Result<shafts_render::ScatterResolution, String> {
    shafts_render::ScatterResolution::ALL.into_iter().find(|r| r.name() == s).ok_or_else(|| {
        let names: Vec<&str> = shafts_render::ScatterResolution::ALL.iter().map(|r| r.name()).collect();
        format!("`{s}` is not one of {}", names.join(", "))
    })
}

impl QualityArgs {
    /// Whether a flag sets one of the knobs that `Quality::Auto` chooses.
    pub fn sets_auto_knobs(&self) -> bool {
        self.planes.is_some() || self.steps.is_some() || self.scatter_resolution.is_some()
    }

    /// Applies the overrides to `options`.
    pub fn apply(&self, options: &mut shafts_render::FrameOptions) {
        if let Some(count) = self.planes {
            options.planes.spacing = shafts_planes::Spacing::Uniform { count };
        }
        if let Some(grid) = self.grid {
            options.planes.grid = grid;
        }
        if let Some(weights) = self.weights.as_deref() {
            let slab = weights == "slab";
            options.planes.weights =
                if slab { shafts_planes::WeightMode::Slab } else { shafts_planes::WeightMode::Point };
            options.planes.inverse_square_per_fragment = slab;
            options.planes.vertex_at_light = slab;
        }
        if let Some(angle) = self.piece_angle {
            options.planes.piece_angle = Some(angle);
        }
        if let Some(steps) = self.steps {
            options.raymarch_steps = steps;
        }
        if self.jitter {
            options.raymarch_jitter = true;
        }
        if let Some(size) = self.shadow_map {
            options.shadow_resolution = size;
        }
        if let Some(radius) = self.pcf_radius {
            options.pcf_radius = radius;
        }
        if let Some(resolution) = self.scatter_resolution {
            options.scatter_resolution = resolution;
        }
        if self.refine_edges {
            options.refine_edges = true;
        }
    }
}

/// `shafts reference`.
#[derive(Clone, Debug, Args)]
pub struct ReferenceArgs {
    /// The scene: a RON file, a glTF file (`.gltf`, `.glb`: its lights and camera, or ones made up to frame it), or
    /// the name of a built-in sample scene (`default`, `benchmark`, `figure6a`, …).
    pub scene: PathBuf,
    /// The output image: `.exr` (linear radiance) or `.png` (tone-mapped like the renderer's display image).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Width in pixels (default: the scene's `image_size`).
    #[arg(long)]
    pub width: Option<u32>,
    /// Height in pixels (default: the scene's `image_size`).
    #[arg(long)]
    pub height: Option<u32>,
    /// Write the in-scattered radiance I_s alone.
    #[arg(long)]
    pub scatter_only: bool,
    /// Relative tolerance of the quadrature per pixel and light.
    #[arg(long, default_value_t = shafts_reference::ReferenceOptions::default().rel_tol)]
    pub tolerance: f64,
    /// Visibility samples per view ray, from which shadow edges are found by bisection.
    #[arg(long, default_value_t = shafts_reference::ReferenceOptions::default().visibility_samples)]
    pub visibility_samples: usize,
}

/// `shafts validate`.
#[derive(Clone, Debug, Args)]
pub struct ValidateArgs {
    /// The scene files to check.
    #[arg(required = true)]
    pub scenes: Vec<PathBuf>,
}

/// `shafts compare`.
#[derive(Clone, Debug, Args)]
pub struct CompareArgs {
    /// The image to judge (OpenEXR, linear).
    pub image: PathBuf,
    /// The reference (OpenEXR, linear), of the same size.
    pub reference: PathBuf,
    /// Also write where the error is, as a PNG: red where the image is brighter than the reference, blue where
    /// darker, full strength at a difference of 10% of the reference's RMS value ([`crate::metrics::difference_image`]).
    #[arg(long)]
    pub difference: Option<PathBuf>,
}

/// `shafts new`.
#[derive(Clone, Debug, Args)]
pub struct NewArgs {
    /// The glTF file (`.gltf`, `.glb`).
    pub input: PathBuf,
    /// The scene file to write (RON); its path to the glTF file is relative to where it is written.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `shafts bench`.
#[derive(Clone, Debug, Args)]
pub struct BenchArgs {
    /// A reduced sweep at a quarter of each scene's resolution (every sample scene: 4–6 min on lavapipe, 2 cores).
    #[arg(long)]
    pub quick: bool,
    /// Where to write bench.csv, bench.json, pareto.png and bench.md.
    #[arg(long, default_value = "bench")]
    pub out: PathBuf,
    /// Scene files or built-in scene names (default: figure6a, figure6b, figure6c and benchmark).
    pub scenes: Vec<PathBuf>,
    /// Override the image width (default: the scene's, a quarter of it with --quick).
    #[arg(long)]
    pub width: Option<u32>,
    /// Override the image height (default: the scene's, a quarter of it with --quick).
    #[arg(long)]
    pub height: Option<u32>,
    /// Measured frames per configuration, after the warm-up (default 15, 3 with --quick).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Measure in this process instead of in child processes of at most 24 configurations each. On lavapipe
    /// memory grows by about 10 MB per frame of a scene with geometry and is not given back (see
    /// `docs/benchmarks.md`), which a full sweep in one process cannot afford.
    #[arg(long)]
    pub in_process: bool,
    /// Internal: run as a worker measuring configurations `START..END` of the scene's sweep against this reference.
    #[arg(long, hide = true, requires_all = ["worker_range", "worker_out"])]
    pub worker_reference: Option<PathBuf>,
    /// Internal: the worker's configurations, `START..END`.
    #[arg(long, hide = true)]
    pub worker_range: Option<String>,
    /// Internal: where the worker writes its measurements.
    #[arg(long, hide = true)]
    pub worker_out: Option<PathBuf>,
}

/// How much of the stress sweep to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, serde::Serialize)]
pub enum StressLevel {
    /// Everything, up to 4096×4096.
    Full,
    /// Every case at reduced sizes (up to 512×512).
    Quick,
    /// The reduced sweep of the test suite: every kind of case, tiny images.
    Test,
}

/// `shafts stress`.
#[derive(Clone, Debug, Args)]
pub struct StressArgs {
    /// The reduced sweep (`--level quick`).
    #[arg(long)]
    pub quick: bool,
    /// The sweep's size; overrides `--quick`.
    #[arg(long, value_enum)]
    pub level: Option<StressLevel>,
}

impl StressArgs {
    /// The level asked for.
    pub fn level(&self) -> StressLevel {
        self.level.unwrap_or(if self.quick { StressLevel::Quick } else { StressLevel::Full })
    }
}
