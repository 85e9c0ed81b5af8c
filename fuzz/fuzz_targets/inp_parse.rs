//! Fuzz the deck parser: no panic on any text, and parse(write(d)) == d whenever write succeeds.
#![no_main]

use kdfem::inp::{self, Dialect, ParseOptions};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    // Includes stay cards: arbitrary input must not make the fuzzer read files.
    let opts = ParseOptions { resolve_includes: false, missing_includes_ok: false };
    let name = Path::new("fuzz.inp");
    let Ok(deck) = inp::parse_str_with(text, name, &opts) else { return };
    let _ = inp::resolve(&deck);
    for dialect in [Dialect::Abaqus, Dialect::Calculix] {
        let Ok(s) = inp::write(&deck, dialect) else { continue };
        let back = match inp::parse_str_with(&s, name, &opts) {
            Ok(b) => b,
            Err(e) => panic!("written deck does not parse: {e}\n{s:?}"),
        };
        let want = if dialect == Dialect::Calculix && inp::is_hierarchical(&deck) {
            match deck.flattened() {
                Ok(f) => f,
                Err(e) => panic!("write succeeded but flattening failed: {e}"),
            }
        } else {
            deck.clone()
        };
        assert!(back == want, "round trip differs ({dialect:?}):\n{text:?}\n->\n{s:?}");
    }
});
