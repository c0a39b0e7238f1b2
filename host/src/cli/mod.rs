//! Command-line parsing and the sub-commands of `vpf`.

mod bench;
mod bench_accuracy;
mod bench_estimator;
mod bench_firmware;
mod bench_render;
mod demo;
mod estimate;
mod hil;
mod render;
mod run;
mod run_images;
mod sim;
mod teach;

use clap::{Parser, Subcommand};
use std::fmt;
use std::path::PathBuf;
use vpf_host::sim::run::World;
use vpf_host::sim::scenario::Scenario;

/// Exit status of `vpf` for bad input: a scenario name or file it refuses, a bad argument (clap's
/// own usage errors use it too).
pub const EXIT_BAD_INPUT: i32 = 2;

/// Exit status of `vpf` for any other failure (a run that fails, an output that cannot be written).
pub const EXIT_FAILURE: i32 = 1;

/// A problem with what the user gave (a scenario file or name, an argument, a port), told on
/// one line.
#[derive(Debug)]
pub struct BadInput(String);

impl BadInput {
    /// Bad input described by `problem` (its lines joined).
    pub fn new(problem: impl fmt::Display) -> Self {
        Self(one_line(&problem.to_string()))
    }
}

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// The exit status for `e`: [`EXIT_BAD_INPUT`] for [`BadInput`], else [`EXIT_FAILURE`].
pub fn exit_code(e: &anyhow::Error) -> i32 {
    if e.downcast_ref::<BadInput>().is_some() {
        EXIT_BAD_INPUT
    } else {
        EXIT_FAILURE
    }
}

/// `text` with its lines trimmed and joined by "; ".
pub fn one_line(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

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
    /// Runs a scenario's simulated world (camera, estimator, robot) against a real controller on
    /// a serial port, in wall-clock time; Ctrl-C stops the robot.
    Run(RunArgs),
    /// Runs a scenario with the firmware on the emulated board (QEMU mps2-an386) behind the link.
    Hil(hil::HilArgs),
    /// Builds a visual memory from an image sequence (key images, features, matches, m_ki).
    Teach(teach::TeachArgs),
    /// One measurement (m, f2, ...) from three images: target key, previous key, current.
    Estimate(estimate::EstimateArgs),
    /// Renders a scenario's teach drive as PNG frames with their true poses (poses.csv) and the
    /// camera's calibration.toml.
    Render(render::RenderArgs),
    /// Lists the built-in scenarios.
    Scenarios,
    /// A whole route from rendered images: the paper's 6.2 loop replayed from pixels
    /// (`paper-6.2-pixels`, about a minute); prints the results.
    Demo {
        /// Output directory.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
        /// Run the points simulator's `vpf-6.2-ffrtw` instead (a second).
        #[arg(long)]
        points: bool,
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
    /// The image front end per stage (pyramid, tracking, RANSAC) on 640x480 frames.
    Estimator(bench_estimator::EstimatorBenchArgs),
    /// RMS error of m from rendered frames, TT beside EG, for each camera kind.
    Accuracy(bench_accuracy::AccuracyBenchArgs),
    /// Milliseconds per rendered 640x480 frame for each kind of camera (median, p95).
    Render {
        /// Frames timed per camera.
        #[arg(long, default_value_t = 60)]
        frames: usize,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// What every command that runs a route takes: the scenario, the seed, where the outputs go and
/// how much of the route to run.
#[derive(clap::Args, Debug, Clone, PartialEq, Eq)]
pub struct RouteArgs {
    /// A built-in scenario name (see `vpf scenarios`) or a TOML file.
    #[arg(long)]
    pub scenario: String,
    /// Output directory (default: under out/, named after the scenario).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Use only the first N key images (a shortened run).
    #[arg(long)]
    pub keys: Option<usize>,
}

impl RouteArgs {
    /// The scenario with `--seed` and then `edit` applied, built into its world; `--keys` checked.
    /// Every problem is [`BadInput`].
    pub fn world(&self, edit: impl FnOnce(&mut Scenario)) -> Result<World, BadInput> {
        if matches!(self.keys, Some(0 | 1)) {
            return Err(BadInput::new("--keys must be at least 2"));
        }
        let (mut scenario, base) = Scenario::load(&self.scenario).map_err(BadInput::new)?;
        if let Some(seed) = self.seed {
            scenario.seed = seed;
        }
        edit(&mut scenario);
        World::build(&scenario, &base).map_err(BadInput::new)
    }

    /// `--out`, or `default` under out/.
    pub fn out_dir(&self, default: impl AsRef<std::path::Path>) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(default))
    }
}

/// Arguments of `vpf sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// Scenario, seed, output directory (default: out/<scenario name>), key images.
    #[command(flatten)]
    pub route: RouteArgs,
    /// Monte Carlo: this many seeds (per noise level of a sweep), in parallel.
    #[arg(long)]
    pub runs: Option<usize>,
    /// Print metrics.json (or the Monte Carlo summary) on stdout.
    #[arg(long)]
    pub json: bool,
    /// A measurement on fewer inliers is invalid (default: the scenario's `estimator.min_inliers`).
    #[arg(long)]
    pub min_inliers: Option<usize>,
}

/// Arguments of `vpf run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Serial port of the controller (e.g. /dev/ttyACM0, the Nucleo's ST-LINK port).
    #[arg(long)]
    pub port: String,
    /// Baud rate of the port (8N1).
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Scenario, seed, output directory (default: out/live-<scenario name>), key images.
    /// With `--memory` the scenario gives only the controller, estimator and rate settings.
    #[command(flatten)]
    pub route: RouteArgs,
    /// Replay this visual memory (a `vpf teach` output) instead of the simulated world's route;
    /// needs `--images`.
    #[arg(long, requires = "images")]
    pub memory: Option<PathBuf>,
    /// The camera: a directory of PNG/JPEG images, in name order (with `--memory`).
    #[arg(long, requires = "memory")]
    pub images: Option<PathBuf>,
    /// Frames per second of `--images` (default: the scenario's `rates.camera_hz`).
    #[arg(long, requires = "images")]
    pub fps: Option<f64>,
}

/// Parses the command line and runs the sub-command.
pub fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Sim(args) => sim::run(&args),
        Command::Run(args) => run::run(&args),
        Command::Hil(args) => hil::run(&args),
        Command::Teach(args) => teach::run(&args),
        Command::Estimate(args) => estimate::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Scenarios => {
            for (name, description) in Scenario::list_builtins() {
                println!("{name:<30} {description}");
            }
            Ok(())
        }
        Command::Demo { out, points } => demo::run(&out, points),
        Command::Bench {
            target: Some(BenchTarget::Firmware(args)),
            ..
        } => bench_firmware::run(&args),
        Command::Bench {
            target: Some(BenchTarget::Estimator(args)),
            ..
        } => bench_estimator::run(&args),
        Command::Bench {
            target: Some(BenchTarget::Accuracy(args)),
            ..
        } => bench_accuracy::run(&args),
        Command::Bench {
            target: Some(BenchTarget::Render { frames, json }),
            ..
        } => bench_render::run_render_bench(frames, json),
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
            "--min-inliers",
            "12",
        ])
        .unwrap();
        match cli.command {
            Command::Sim(a) => {
                assert_eq!(a.route.scenario, "paper-6.2-rt");
                assert_eq!((a.route.seed, a.runs, a.json), (Some(4), Some(3), true));
                assert_eq!(a.min_inliers, Some(12));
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
            matches!(demo.command, Command::Demo { out, points: false } if out == std::path::Path::new("out/demo"))
        );
    }

    #[test]
    fn run_arguments_parse_with_their_defaults() {
        let cli = Cli::try_parse_from([
            "vpf",
            "run",
            "--port",
            "/dev/ttyACM0",
            "--scenario",
            "x.toml",
        ])
        .unwrap();
        match cli.command {
            Command::Run(a) => {
                assert_eq!(
                    (a.port.as_str(), a.route.scenario.as_str()),
                    ("/dev/ttyACM0", "x.toml")
                );
                let r = a.route;
                assert_eq!((a.baud, r.keys, r.seed, r.out), (115_200, None, None, None));
            }
            other => panic!("{other:?}"),
        }
        assert!(Cli::try_parse_from(["vpf", "run", "--scenario", "x"]).is_err());
        assert!(Cli::try_parse_from([
            "vpf",
            "run",
            "--port",
            "p",
            "--scenario",
            "x",
            "--baud",
            "-3"
        ])
        .is_err());
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let args = |scenario: &str, keys: Option<usize>, runs: Option<usize>| SimArgs {
            route: RouteArgs {
                scenario: scenario.into(),
                out: Some(std::env::temp_dir().join("vpf-cli-test-unused")),
                seed: None,
                keys,
            },
            runs,
            json: false,
            min_inliers: None,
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
            route: RouteArgs {
                scenario: "paper-6.2-rt".into(),
                out: Some(dir.clone()),
                seed: Some(2),
                keys: Some(3),
            },
            runs: None,
            json: false,
            min_inliers: None,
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
        assert_eq!(m["frames_invalid"], 0);
        // --min-inliers above the scene's 12 points: every frame is invalid, the robot stops.
        let starved = SimArgs {
            min_inliers: Some(13),
            ..a
        };
        sim::run(&starved).unwrap();
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(m["frames_invalid"], m["frames"]);
        assert_eq!(m["measurement_loss"]["stops"], 1);
        assert_eq!(m["completed"], false);
        let a = SimArgs {
            min_inliers: None,
            ..starved
        };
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
