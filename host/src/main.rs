//! The `vpf` command: simulations of the paper's setups and of scenario files.
//!
//! `vpf sim --scenario NAME|FILE`, `vpf scenarios`, `vpf demo`. Errors print a message naming the
//! problem and exit with status 1 (usage errors: 2).

mod cli;

fn main() {
    if let Err(e) = cli::main() {
        eprintln!("vpf: error: {e:#}");
        std::process::exit(1);
    }
}
