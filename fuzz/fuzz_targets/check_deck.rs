//! The checker on arbitrary deck text, in both dialects: it must report, never panic.
#![no_main]
use kdfem::check::{check_str, Options};
use kdfem::inp::Dialect;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for dialect in [Dialect::Abaqus, Dialect::Calculix] {
        let r = check_str(text, Path::new("fuzz.inp"), &Options { dialect });
        let _ = r.text();
        let _ = r.to_json();
    }
});
