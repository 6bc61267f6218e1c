//! The simple sites CSV importer: every site it accepts is well-formed (see `assert_site`), and
//! whatever it refuses is refused with the file and line.
#![no_main]

use libfuzzer_sys::fuzz_target;
use reachmap::catalogue::import::csv::read;

fuzz_target!(|data: &[u8]| {
    let _ = reachmap_fuzz::import(read, data, "csv");
});
