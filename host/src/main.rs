//! The `vpf` command: simulations of the paper's setups and of scenario files.
//!
//! `vpf sim --scenario NAME|FILE`, `vpf run --port PATH --scenario NAME|FILE`, `vpf hil`,
//! `vpf render`, `vpf scenarios`, `vpf demo`, `vpf bench`. An error prints one line `vpf: error: ...` on
//! stderr. Bad input (a scenario name or file it refuses, naming the file and the field; a bad
//! argument or port) exits with status 2, like clap's usage errors; any other failure with 1.

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

mod cli;

fn main() {
    if let Err(e) = cli::main() {
        eprintln!("vpf: error: {}", cli::one_line(&format!("{e:#}")));
        std::process::exit(cli::exit_code(&e));
    }
}
