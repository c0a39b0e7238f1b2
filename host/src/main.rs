//! The `vpf` command: simulations of the paper's setups and of scenario files.
//!
//! `vpf sim --scenario NAME|FILE`, `vpf run --port PATH --scenario NAME|FILE`, `vpf scenarios`,
//! `vpf demo`. Errors print a message naming the problem and exit with status 1 (usage errors,
//! and a scenario or port that cannot be used: 2).

mod cli;

fn main() {
    if let Err(e) = cli::main() {
        eprintln!("vpf: error: {e:#}");
        let usage = e.downcast_ref::<cli::UsageError>().is_some();
        std::process::exit(if usage { 2 } else { 1 });
    }
}
