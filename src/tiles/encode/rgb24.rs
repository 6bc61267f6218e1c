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
