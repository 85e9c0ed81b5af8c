//! Deck parse / write throughput (filled in with the parser).
fn main() {}
