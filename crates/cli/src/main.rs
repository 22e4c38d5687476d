//! `shafts`: the command line of the shafts renderer. See `shafts --help`, and the `shafts_cli` library docs.

use clap::Parser;
use std::process::ExitCode;

fn main() -> anyhow::Result<ExitCode> {
    shafts_cli::run(shafts_cli::args::Cli::parse())
}
