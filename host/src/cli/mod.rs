//! Command-line parsing and the sub-commands of `vpf`.

mod bench;
mod bench_firmware;
mod demo;
mod hil;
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
    /// Runs a scenario with the firmware on the emulated board (QEMU mps2-an386) behind the link.
    Hil(hil::HilArgs),
    /// Lists the built-in scenarios.
    Scenarios,
    /// A whole route of the paper's 6.2 set-up with FF+RT and the project's extensions
    /// (`vpf-6.2-ffrtw`); prints the results.
    Demo {
        /// Output directory.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
    /// Speed figures (medians and ratios measured side by side): estimators, controller tick,
    /// closed-loop runs.
    #[command(args_conflicts_with_subcommands = true)]
    Bench {
        /// `firmware`: the firmware's cost on the emulated board instead.
        #[command(subcommand)]
        target: Option<BenchTarget>,
        /// Scenario of the closed-loop runs.
        #[arg(long, default_value = "paper-6.2-rt")]
        scenario: String,
        /// Closed-loop runs (seeds 1..=N).
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// What `vpf bench` measures besides its default figures.
#[derive(Subcommand, Debug)]
enum BenchTarget {
    /// Instructions per control tick and per frame on the emulated board (QEMU), flash and RAM.
    Firmware(bench_firmware::FirmwareBenchArgs),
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
        Command::Hil(args) => hil::run(&args),
        Command::Scenarios => {
            for (name, description) in Scenario::list_builtins() {
                println!("{name:<18} {description}");
            }
            Ok(())
        }
        Command::Demo { out } => demo::run(&out),
        Command::Bench {
            target: Some(BenchTarget::Firmware(args)),
            ..
        } => bench_firmware::run(&args),
        Command::Bench {
            target: None,
            scenario,
            runs,
            json,
        } => bench::run_bench(&scenario, runs, json),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_arguments_parse() {
        let cli = Cli::try_parse_from([
            "vpf",
            "sim",
            "--scenario",
            "paper-6.2-rt",
            "--seed",
            "4",
            "--runs",
            "3",
            "--json",
        ])
        .unwrap();
        match cli.command {
            Command::Sim(a) => {
                assert_eq!(a.scenario, "paper-6.2-rt");
                assert_eq!((a.seed, a.runs, a.json), (Some(4), Some(3), true));
            }
            other => panic!("{other:?}"),
        }
        assert!(Cli::try_parse_from(["vpf", "sim"]).is_err());
        assert!(Cli::try_parse_from(["vpf", "sim", "--scenario", "x", "--seed", "-1"]).is_err());
        let bench = Cli::try_parse_from(["vpf", "bench", "--runs", "2"]).unwrap();
        assert!(matches!(
            bench.command,
            Command::Bench { runs: 2, json: false, ref scenario, .. } if scenario == "paper-6.2-rt"
        ));
        assert!(bench::run_bench("no-such-scenario", 1, true).is_err());
        let demo = Cli::try_parse_from(["vpf", "demo"]).unwrap();
        assert!(
            matches!(demo.command, Command::Demo { out } if out == std::path::Path::new("out/demo"))
        );
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let args = |scenario: &str, keys: Option<usize>, runs: Option<usize>| SimArgs {
            scenario: scenario.into(),
            out: Some(std::env::temp_dir().join("vpf-cli-test-unused")),
            seed: None,
            runs,
            json: false,
            keys,
        };
        let e = sim::run(&args("no-such-scenario", None, None)).unwrap_err();
        assert!(e.to_string().contains("neither a built-in"), "{e}");
        let e = sim::run(&args("paper-6.2-rt", Some(1), None)).unwrap_err();
        assert!(e.to_string().contains("--keys"), "{e}");
        let e = sim::run(&args("paper-6.2-rt", None, Some(0))).unwrap_err();
        assert!(e.to_string().contains("--runs"), "{e}");
        let bad = std::env::temp_dir().join(format!("vpf-bad-{}.toml", std::process::id()));
        std::fs::write(&bad, "name = 3\n").unwrap();
        let e = sim::run(&args(&bad.display().to_string(), None, None)).unwrap_err();
        assert!(e.to_string().contains("name"), "{e}");
        std::fs::remove_file(&bad).ok();
    }

    #[test]
    fn a_short_run_writes_its_files() {
        let dir = std::env::temp_dir().join(format!("vpf-cli-run-{}", std::process::id()));
        let a = SimArgs {
            scenario: "paper-6.2-rt".into(),
            out: Some(dir.clone()),
            seed: Some(2),
            runs: None,
            json: false,
            keys: Some(3),
        };
        sim::run(&a).unwrap();
        for f in [
            "metrics.json",
            "trajectory.csv",
            "switches.csv",
            "path.svg",
            "errors.svg",
            "velocities.svg",
            "measurement.svg",
        ] {
            assert!(dir.join(f).exists(), "{f}");
        }
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(m["key_images_total"], 3);
        // A Monte Carlo of two seeds writes the summary.
        let mc = SimArgs { runs: Some(2), ..a };
        sim::run(&mc).unwrap();
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s["runs"], 2);
        assert_eq!(s["levels"][0]["runs"], 2);
        std::fs::remove_dir_all(&dir).ok();
    }
}
