//! The GeoJSON importer: every site it accepts is well-formed (see `assert_site`), and whatever
//! it refuses is refused with the file and the feature.
#![no_main]

use libfuzzer_sys::fuzz_target;
use reachmap::catalogue::import::geojson::read;

fuzz_target!(|data: &[u8]| {
    let _ = reachmap_fuzz::import(read, data, "geojson");
});
