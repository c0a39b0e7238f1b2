//! Command-line parsing and the sub-commands of `vpf`.

mod demo;
mod sim;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use vpf_host::sim::scenario::Scenario;

/// Visual path following by direct feedback of a geometric constraint: simulator.
#[derive(Parser, Debug)]
#[command(name = "vpf", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Runs a scenario (closed loop: camera, estimator, link, firmware controller, robot).
    Sim(SimArgs),
    /// Lists the built-in scenarios.
    Scenarios,
    /// A complete run of the paper's 6.2 setup with FF+RT; prints the results.
    Demo {
        /// Output directory.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
}

/// Arguments of `vpf sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// A built-in scenario name (see `vpf scenarios`) or a TOML file.
    #[arg(long)]
    pub scenario: String,
    /// Output directory (default: out/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Monte Carlo: this many seeds (per noise level of a sweep), in parallel.
    #[arg(long)]
    pub runs: Option<usize>,
    /// Print metrics.json (or the Monte Carlo summary) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Use only the first N key images (a shortened run).
    #[arg(long)]
    pub keys: Option<usize>,
}

/// Parses the command line and runs the sub-command.
pub fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Sim(args) => sim::run(&args),
        Command::Scenarios => {
            for (name, description) in Scenario::list_builtins() {
                println!("{name:<18} {description}");
            }
            Ok(())
        }
        Command::Demo { out } => demo::run(&out),
    }
}
