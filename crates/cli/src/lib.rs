#![doc = include_str!("../README.md")]

pub mod args;
pub mod bench;
pub mod images;
pub mod memory;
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
        Command::Compare(a) => metrics::compare_files(&a).map(|_| ExitCode::SUCCESS),
        Command::Memory => {
            let gpu = render::gpu()?;
            let memory = memory::measure_memory(&gpu)?;
            println!("{} on {}", memory.line(), memory.adapter);
            Ok(ExitCode::SUCCESS)
        }
    }
}
