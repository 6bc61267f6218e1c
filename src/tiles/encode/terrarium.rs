//! Terrarium elevation encoding (Mapzen/AWS terrain tiles): a height in metres packed in the RGB
//! bytes of a PNG pixel as `h = R·256 + G + B/256 − 32768`, resolution 1/256 m, range
//! [−32768, 32768) m. MapLibre reads it as `raster-dem` with `encoding: "terrarium"`, QGIS as
//! `interpretation=terrariumterrain`.

use super::png_encode::{encode as encode_png, Effort, Pixels, PngError};
use super::rgb24;

/// Offset added before packing, metres.
const OFFSET_M: f64 = 32_768.0;
/// Steps per metre (B is the 1/256 m byte).
const STEPS_PER_M: f64 = 256.0;

/// Pack `h_m` into Terrarium RGB, rounding to the nearest 1/256 m and clamping to the range.
///
/// ```
/// use reachmap::tiles::encode::terrarium::{decode, encode};
/// assert_eq!(encode(0.0), [128, 0, 0]);
/// assert_eq!(decode(encode(1234.5)), 1234.5);
/// ```
pub fn encode(h_m: f64) -> [u8; 3] {
    rgb24::pack((h_m + OFFSET_M) * STEPS_PER_M)
}

/// Unpack Terrarium RGB into metres: `R·256 + G + B/256 − 32768`.
pub fn decode(rgb: [u8; 3]) -> f64 {
    f64::from(rgb24::unpack(rgb)) / STEPS_PER_M - OFFSET_M
}

/// The Terrarium PNG of `width` × `height` heights (m, row-major, top row first), as the
/// numeric reach tiles are: RGB, `None` (no data) the `(0, 0, 0)` colour marked transparent
/// (a height at or below −32 768 m would be too). Fast-encoded: these tiles are rendered on every
/// request, not cached.
pub fn heights_png(width: u32, height: u32, heights: &[Option<f64>]) -> Result<Vec<u8>, PngError> {
    let px = Pixels::keyed_rgb(width, height, heights.iter().copied(), encode);
    encode_png(&px, Effort::Fast)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapzen_reference_pixels() {
        // Mapzen documentation examples: (128, 0, 0) is sea level; (0, 0, 0) is −32768 m.
        assert_eq!(decode([128, 0, 0]), 0.0);
        assert_eq!(decode([0, 0, 0]), -32_768.0);
        // 8848 m (Everest): 8848 + 32768 = 41616 = 162·256 + 144.
        assert_eq!(encode(8848.0), [162, 144, 0]);
        // −10.5 m: 32757.5 = 127·256 + 245 + 128/256.
        assert_eq!(encode(-10.5), [127, 245, 128]);
    }

    #[test]
    fn round_trip_is_within_half_a_step_and_out_of_range_clamps() {
        rgb24::assert_round_trips_and_clamps(encode, decode, 0.5 / 256.0 + 1e-12);
    }
}
