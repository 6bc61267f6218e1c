//! A 24-bit unsigned step count in a pixel's RGB bytes, R the high byte: the packing the
//! terrain-RGB and Terrarium elevation encodings share (each with its own offset and step).

/// The largest count three bytes hold, 2²⁴ − 1.
const MAX_STEPS: f64 = 16_777_215.0;

/// `steps` rounded to the nearest whole count, clamped to [0, 2²⁴ − 1], as `[R, G, B]`.
pub(super) fn pack(steps: f64) -> [u8; 3] {
    let steps = steps.round().clamp(0.0, MAX_STEPS) as u32;
    [(steps >> 16) as u8, (steps >> 8) as u8, steps as u8]
}

/// The count `[R, G, B]` holds: R·65536 + G·256 + B.
pub(super) fn unpack(rgb: [u8; 3]) -> u32 {
    u32::from(rgb[0]) << 16 | u32::from(rgb[1]) << 8 | u32::from(rgb[2])
}

/// The checks an elevation encoding on this packing passes: heights from −6434 m to 6431 m
/// come back within `within_m` (its half step), and heights far outside its range clamp to the
/// lowest and the highest pixel.
#[cfg(test)]
pub(super) fn assert_round_trips_and_clamps(
    encode: fn(f64) -> [u8; 3],
    decode: fn([u8; 3]) -> f64,
    within_m: f64,
) {
    for i in -2000..2000 {
        let h = f64::from(i) * 3.217;
        assert!((decode(encode(h)) - h).abs() <= within_m, "{h}");
    }
    assert_eq!(encode(-1e9), [0, 0, 0]);
    assert_eq!(encode(1e9), [255, 255, 255]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_big_endian_rounded_and_clamped() {
        // 188480 = 2·65536 + 224·256 + 64.
        assert_eq!(pack(188_480.0), [2, 224, 64]);
        assert_eq!(unpack([2, 224, 64]), 188_480);
        assert_eq!(pack(255.5), [0, 1, 0], "half rounds away from zero");
        assert_eq!(pack(-3.0), [0, 0, 0]);
        assert_eq!(pack(1e12), [255, 255, 255]);
        assert_eq!(unpack([255, 255, 255]), 16_777_215);
    }
}
