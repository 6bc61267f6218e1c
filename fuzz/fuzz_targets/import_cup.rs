//! The SeeYou `.cup` importer (and its coordinate and distance parsers): every site it accepts is
//! well-formed (see `assert_site`), and whatever it refuses is refused with the file and line.
#![no_main]

use libfuzzer_sys::fuzz_target;
use reachmap::catalogue::import::cup::{parse_coordinate, parse_distance_m, read};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        for digits in [2, 3] {
            if let Some(deg) = parse_coordinate(text, digits) {
                assert!(deg.is_finite() && deg.abs() < 1000.0, "{text:?} -> {deg}");
            }
        }
        if let Some(m) = parse_distance_m(text) {
            assert!(m.is_finite(), "{text:?} -> {m} m");
        }
    }
    let _ = reachmap_fuzz::import(read, data, "cup");
});
