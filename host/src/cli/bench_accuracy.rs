//! `vpf bench accuracy`: the RMS error of m measured from rendered images, TT beside EG on the
//! same correspondences, for each camera kind (perspective, paracatadioptric, fisheye): a short
//! replay beside a taught segment with known poses (`vpf_host::vision::accuracy`).

use vpf_host::geometry::EstimatorKind;
use vpf_host::vision::accuracy::{builtin_cases, measure_accuracy, AccuracyFigures};

/// Arguments of `vpf bench accuracy`.
#[derive(clap::Args, Debug)]
pub struct AccuracyBenchArgs {
    /// Replay frames per camera.
    #[arg(long, default_value_t = 12)]
    pub frames: usize,
    /// The estimators: `planar`, `planar-linear` or `full`.
    #[arg(long, default_value = "planar")]
    pub estimator: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs the bench.
pub fn run(args: &AccuracyBenchArgs) -> anyhow::Result<()> {
    let estimator = match args.estimator.as_str() {
        "planar" => EstimatorKind::Planar,
        "planar-linear" => EstimatorKind::PlanarLinear,
        "full" => EstimatorKind::Full,
        other => {
            return Err(super::BadInput::new(format!(
                "--estimator {other:?}: expected planar, planar-linear or full"
            ))
            .into())
        }
    };
    let cases = builtin_cases()?;
    let figures: Vec<AccuracyFigures> = cases
        .iter()
        .map(|c| measure_accuracy(c, args.frames.max(2), estimator))
        .collect();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&figures)?);
        return Ok(());
    }
    println!(
        "vpf bench accuracy: m from rendered 640x480 frames ({} estimators), TT and EG on the same \
         correspondences; error = estimated m - true m of the poses",
        args.estimator
    );
    println!(
        "  {:<18} {:>7} {:>8} {:>10} {:>10} {:>10} {:>10}",
        "camera", "frames", "matches", "TT rms", "TT max", "EG rms", "EG max"
    );
    for f in &figures {
        println!(
            "  {:<18} {:>7} {:>8} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
            f.camera,
            format!("{}/{}", f.tt.frames.min(f.eg.frames), f.frames),
            f.median_matches,
            f.tt.rms,
            f.tt.max_abs,
            f.eg.rms,
            f.eg.max_abs
        );
    }
    Ok(())
}
