//! The `shafts` command line, as a library: every command is a function that takes its argument struct, so that
//! tests and other programs can run commands without a process.
//!
//! ```
//! use shafts_cli::args::{Cli, Command};
//! use shafts_cli::reference::{Reference, ReferenceOptions};
//! use clap::Parser;
//!
//! // The ground truth of the benchmark scene (floor, sphere, spot light) at 6×4 pixels, on the CPU.
//! let (scene, _warnings) = shafts_scene::embedded::load("benchmark")?;
//! let camera = shafts_render::camera_for(&scene.camera, 6, 4);
//! let options = ReferenceOptions { progress: false, ..ReferenceOptions::default() };
//! let image = Reference::new(&scene, options).render(&camera, 6, 4)?;
//! assert_eq!(image.scatter.len(), 24);
//! assert!(image.scatter.iter().all(|c| c.is_finite() && c.min_element() >= 0.0));
//! assert!(image.stats.hits > 0); // the floor
//!
//! // The same command line the binary parses; `shafts_cli::run` would execute it.
//! let cli = Cli::parse_from(["shafts", "reference", "benchmark", "-o", "truth.exr", "--width", "64"]);
//! assert!(matches!(cli.command, Command::Reference(ref a) if a.width == Some(64)));
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! # Commands
//!
//! | command | function | writes |
//! |---|---|---|
//! | `shafts render SCENE -o OUT.png\|OUT.exr` | [`render::render`] | the display image (PNG) or linear radiance (EXR); I_s alone with `--scatter-only` |
//! | `shafts reference SCENE -o OUT.exr` | [`reference::reference`] | the f64 ground truth, linear (EXR) or tone-mapped (PNG) |
//! | `shafts validate SCENE...` | [`validate::validate`] | nothing: every problem on stdout, non-zero exit on any |
//! | `shafts new MODEL.glb -o SCENE.ron` | [`scenes::new_scene`] | a RON scene made from a glTF file |
//! | `shafts bench [--quick] [--out DIR] [SCENES...]` | [`bench::bench`] | `DIR/bench.csv`, `bench.json`, `pareto.png`, `bench.md` |
//! | `shafts stress [--quick]` | [`stress::stress`] | nothing: a report on stdout, non-zero exit on any failure |
//! | `shafts memory` | [`bench::measure_memory`] | nothing: the renderer's GPU memory at 1920×1080 |
//!
//! A SCENE is a RON file, a glTF file (`.gltf` or `.glb`, opened as [`shafts_scene::Scene::from_gltf`] makes a
//! scene of it: its lights and camera, or ones made up to frame it), or the name of a sample scene built into the
//! binary (`default`, `benchmark`, `figure6a`, …). Progress bars go to stderr, and appear only for work that takes more than a second.
//!
//! # Conventions
//!
//! Images are written row by row from the top. Linear images (EXR) are scene-referred radiance in the lights'
//! units per steradian (cd/m² for candela), before exposure and tone mapping, exactly what
//! [`shafts_render::Renderer::read_linear`] returns; PNGs are sRGB display images. Errors are [`anyhow`] errors
//! whose chain names the file, position and field for scene problems, and `mesa-vulkan-drivers` when no GPU
//! adapter exists.

pub mod args;
pub mod bench;
pub mod images;
pub mod metrics;
pub mod plot;
mod progress;
pub mod reference;
pub mod render;
pub mod scenes;
pub mod stress;
pub mod validate;

use args::{Cli, Command};
use std::process::ExitCode;

/// Runs a parsed command line; the exit code is a failure when `validate` finds a problem or `stress` a failure.
///
/// # Errors
///
/// Whatever the command fails with.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let ok = |b: bool| if b { ExitCode::SUCCESS } else { ExitCode::FAILURE };
    match cli.command {
        Command::Render(a) => render::render(&a).map(|_| ExitCode::SUCCESS),
        Command::Reference(a) => reference::reference(&a).map(|_| ExitCode::SUCCESS),
        Command::Validate(a) => Ok(ok(validate::validate(&a).is_ok())),
        Command::New(a) => scenes::new_scene(&a).map(|_| ExitCode::SUCCESS),
        Command::Bench(a) if a.worker_reference.is_some() => bench::run_worker(&a).map(|_| ExitCode::SUCCESS),
        Command::Bench(a) => bench::bench(&a).map(|_| ExitCode::SUCCESS),
        Command::Stress(a) => stress::stress(&a).map(|r| ok(r.passed())),
        Command::Memory => {
            let gpu = render::gpu()?;
            let memory = bench::measure_memory(&gpu)?;
            println!("{} on {}", memory.line(), memory.adapter);
            Ok(ExitCode::SUCCESS)
        }
    }
}
