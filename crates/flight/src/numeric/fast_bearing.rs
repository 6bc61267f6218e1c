//! A compass bearing without the library `atan2`, for inner loops that take one bearing per
//! evaluation (the tile field looks up the glide table along the track to each join point).
//!
//! The first octant angle is reduced to |w| ≤ tan(π/12) by atan z = π/6 + atan((√3·z − 1)/(z + √3))
//! (one division either way) and then summed as the odd Taylor series of atan through w¹⁷; the
//! first omitted term bounds the error by tan(π/12)¹⁹/19 < 10⁻¹² rad (plus rounding), far below the table's 2° bearing
//! spacing. The quadrant is restored from the signs, giving the same convention as
//! [`crate::Vec2::bearing`]: radians clockwise from north.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI, TAU};

use crate::Vec2;

/// tan(π/12) = 2 − √3: the reduction threshold.
const TAN_PI_12: f64 = 0.267_949_192_431_122_7;

/// √3.
const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// atan(n/d) for 0 ≤ n ≤ d, d > 0, with one division: the reduced argument
/// (√3·z − 1)/(z + √3) is formed as (√3·n − d)/(n + √3·d).
#[inline]
fn atan_ratio(n: f64, d: f64) -> f64 {
    let (w, offset) = if n > TAN_PI_12 * d {
        ((SQRT_3 * n - d) / (n + SQRT_3 * d), FRAC_PI_6)
    } else {
        (n / d, 0.0)
    };
    let w2 = w * w;
    // w − w³/3 + w⁵/5 − … + w¹⁷/17, Horner in w².
    let series = 1.0
        + w2 * (-1.0 / 3.0
            + w2 * (1.0 / 5.0
                + w2 * (-1.0 / 7.0
                    + w2 * (1.0 / 9.0
                        + w2 * (-1.0 / 11.0
                            + w2 * (1.0 / 13.0 + w2 * (-1.0 / 15.0 + w2 * (1.0 / 17.0))))))));
    offset + w * series
}

/// Compass bearing of `v` in [0, 2π] (radians clockwise from north; 0 for the zero vector), within
/// 10⁻¹¹ rad of [`crate::Vec2::bearing`] (2π may come back where that gives a value just below it).
#[inline]
pub fn bearing_rad(v: Vec2) -> f64 {
    let (ax, ay) = (v.x.abs(), v.y.abs());
    if ax == 0.0 && ay == 0.0 {
        return 0.0;
    }
    // Angle from the north/south axis towards the east/west axis, in [0, π/2].
    let a = if ax <= ay {
        atan_ratio(ax, ay)
    } else {
        FRAC_PI_2 - atan_ratio(ay, ax)
    };
    match (v.x >= 0.0, v.y >= 0.0) {
        (true, true) => a,
        (true, false) => PI - a,
        (false, false) => PI + a,
        (false, true) => TAU - a,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_library_atan2_all_round() {
        let mut worst: f64 = 0.0;
        for k in 0..100_000 {
            let t = k as f64 * 0.000_062_831_9 + 1e-7;
            let r = 1.0 + 1e4 * (k % 97) as f64;
            let v = Vec2::new(r * t.sin(), r * t.cos());
            let mut d = (bearing_rad(v) - v.bearing()).abs();
            d = d.min(TAU - d);
            worst = worst.max(d);
        }
        assert!(worst < 1e-11, "worst {worst}");
    }

    #[test]
    fn axes_and_diagonals() {
        let cases = [
            (Vec2::new(0.0, 1.0), 0.0),
            (Vec2::new(1.0, 1.0), PI / 4.0),
            (Vec2::new(1.0, 0.0), FRAC_PI_2),
            (Vec2::new(1.0, -1.0), 3.0 * PI / 4.0),
            (Vec2::new(0.0, -3.0), PI),
            (Vec2::new(-2.0, -2.0), 5.0 * PI / 4.0),
            (Vec2::new(-1.0, 0.0), 3.0 * FRAC_PI_2),
            (Vec2::new(-1.0, 1.0), 7.0 * PI / 4.0),
            (Vec2::ZERO, 0.0),
        ];
        for (v, want) in cases {
            assert!((bearing_rad(v) - want).abs() < 2e-12, "{v:?}");
        }
    }
}
