//! The `tophammer` command line.
fn main() {}
