//! The `vpf` command.
fn main() {
    println!("vpf");
}
