//! Fuzz the CSV reader with the shared property of `kdfem_fuzz_msd::check`.
#![no_main]

use kdfem::msd_io::Format;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| kdfem_fuzz_msd::check(data, Format::Csv));
