//! Mapbox terrain-RGB elevation encoding: a height in metres packed in the RGB bytes of a PNG
//! pixel as `h = −10000 + (R·65536 + G·256 + B)·0.1`, resolution 0.1 m, range
//! [−10000, 1 667 721.5] m. MapLibre reads it as `raster-dem` with `encoding: "mapbox"`.

use super::rgb24;

/// Offset added before packing, metres.
const OFFSET_M: f64 = 10_000.0;
/// Metres per step.
const STEP_M: f64 = 0.1;

/// Pack `h_m` into terrain-RGB, rounding to the nearest 0.1 m and clamping to the range.
///
/// ```
/// use reachmap::tiles::encode::terrain_rgb::{decode, encode};
/// assert_eq!(encode(0.0), [1, 134, 160]);
/// assert!((decode(encode(1234.5)) - 1234.5).abs() < 1e-9);
/// ```
pub fn encode(h_m: f64) -> [u8; 3] {
    rgb24::pack((h_m + OFFSET_M) / STEP_M)
}

/// Unpack terrain-RGB into metres: `−10000 + (R·65536 + G·256 + B)·0.1`.
pub fn decode(rgb: [u8; 3]) -> f64 {
    f64::from(rgb24::unpack(rgb)) * STEP_M - OFFSET_M
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapbox_reference_pixels() {
        // Mapbox's documentation: (1, 134, 160) is sea level, (0, 0, 0) is −10000 m.
        assert!(decode([1, 134, 160]).abs() < 1e-9);
        assert_eq!(decode([0, 0, 0]), -10_000.0);
        // 8848 m: (8848 + 10000)·10 = 188480 = 2·65536 + 224·256 + 64.
        assert_eq!(encode(8848.0), [2, 224, 64]);
        assert_eq!(encode(-10.5), [1, 134, 55]);
    }

    #[test]
    fn round_trip_is_within_half_a_step_and_out_of_range_clamps() {
        rgb24::assert_round_trips_and_clamps(encode, decode, 0.05 + 1e-9);
    }
}
