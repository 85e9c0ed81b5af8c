//! The property every MSD fuzz target checks: arbitrary text never panics; whatever parses is a
//! valid history that survives our writers unchanged. Uses `parse_str`, which stops before the
//! joint-angle mapping.

use kdfem::msd_io::{self, Format, Kinematics};
use std::path::Path;

/// Parse `data` as `format` and check validity and the AnyBody-text and CSV round trips.
pub fn check(data: &[u8], format: Format) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let name = Path::new("fuzz.input");
    if let Ok(Kinematics::SurfaceNodes(h)) = msd_io::parse_str(text, name, format) {
        assert!(h.validate().is_ok(), "a parsed history must be valid: {:?}", h.validate());
        // Meta keys that are not one name part are sanitised by the writer (documented), so
        // only check the round trip when every key is writable as it is.
        let writable = h
            .meta
            .keys()
            .all(|k| !k.is_empty() && k != "Notes" && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
        if writable {
            match msd_io::parse_str(&msd_io::write_anybody(&h), name, Format::AnyBody) {
                Ok(Kinematics::SurfaceNodes(back)) => assert_eq!(back, h),
                other => panic!("our own output did not read back: {other:?}"),
            }
        }
        let mut plain = h.clone();
        plain.initial.clear();
        plain.meta.clear();
        plain.notes.clear();
        match msd_io::parse_str(&msd_io::write_csv(&plain), name, Format::Csv) {
            Ok(Kinematics::SurfaceNodes(back)) => assert_eq!(back, plain),
            other => panic!("our own CSV did not read back: {other:?}"),
        }
    }
}
