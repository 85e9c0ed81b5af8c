//! Fuzz the `kdfem sweep` study reader: no panic on any text, and every case of a study that parses has a
//! 16-digit id and the values the study file allows.
#![no_main]

use kdfem::sweep::study::{parse, ACTIVITIES, TISSUES};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(study) = parse(text, Path::new("fuzz.toml")) else { return };
    assert!(!study.cases.is_empty());
    for c in &study.cases {
        assert_eq!(c.id().len(), 16);
        assert!(ACTIVITIES.contains(&c.activity.as_str()) && TISSUES.contains(&c.tissue.as_str()), "{c:?}");
    }
});
