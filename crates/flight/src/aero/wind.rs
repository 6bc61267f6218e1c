//! The wind model (method §8): calm, constant, or a profile of knots interpolated in components.
//!
//! Wind is an air-mass velocity (toward east / north, m/s). A profile interpolates (u, v) linearly in
//! altitude between knots (never angles) and holds the end knots constant beyond them.

use crate::Vec2;
use thiserror::Error;

/// Height of the "2000 ft" rule-of-thumb knot above the ground (m).
pub const RULE_OF_THUMB_HEIGHT_M: f64 = 609.6;

/// Air-mass velocity from the meteorological form "from `from_rad` at `speed_mps`" (method §0):
/// w = −s (sin θ, cos θ). Wind from 270° at 10 kt is (+5.144, 0).
///
/// ```
/// use reachmap_flight::aero::wind::from_met;
/// let w = from_met(270f64.to_radians(), 10.0);
/// assert!((w.x - 10.0).abs() < 1e-12 && w.y.abs() < 1e-12);
/// ```
pub fn from_met(from_rad: f64, speed_mps: f64) -> Vec2 {
    Vec2::heading(from_rad) * -speed_mps
}

/// A bad wind input: names the field and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WindError {
    /// A scalar input outside its allowed range (NaN and ±∞ included).
    #[error("{field} = {value} is out of range: must be {allowed}")]
    OutOfRange {
        /// The offending field (with the knot index for profiles).
        field: String,
        /// Its value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A profile needs at least one knot.
    #[error("wind profile is empty: needs at least one knot")]
    Empty,
}

/// One knot of a wind profile, meteorological form (method §8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindKnot {
    /// Altitude AMSL (m); knots must be strictly ascending.
    pub alt_m: f64,
    /// Direction the wind blows from (radians clockwise from true north).
    pub from_rad: f64,
    /// Wind speed (m/s, ≥ 0).
    pub speed_mps: f64,
}

/// Which hemisphere the rule-of-thumb profile is for: the surface wind backs (NH) or veers (SH).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Hemisphere {
    /// Northern: surface wind 30° anticlockwise (backed) of the 2000 ft wind.
    #[default]
    Northern,
    /// Southern: surface wind 30° clockwise (veered) of the 2000 ft wind.
    Southern,
}

/// A wind profile: knots at ascending altitudes with air-mass velocities (method §8).
#[derive(Debug, Clone, PartialEq)]
pub struct WindProfile {
    alts_m: Vec<f64>,
    winds: Vec<Vec2>,
}

impl WindProfile {
    /// A profile from knots (altitudes strictly ascending, finite; speeds finite and ≥ 0;
    /// method §8).
    pub fn new(knots: &[WindKnot]) -> Result<WindProfile, WindError> {
        if knots.is_empty() {
            return Err(WindError::Empty);
        }
        let mut alts_m = Vec::with_capacity(knots.len());
        let mut winds = Vec::with_capacity(knots.len());
        for (i, k) in knots.iter().enumerate() {
            let bad = |field: &str, value: f64, allowed| WindError::OutOfRange {
                field: format!("knot {i} {field}"),
                value,
                allowed,
            };
            if !k.alt_m.is_finite() {
                return Err(bad("alt_m", k.alt_m, "finite"));
            }
            if let Some(&prev) = alts_m.last() {
                if k.alt_m <= prev {
                    return Err(bad("alt_m", k.alt_m, "above the previous knot's alt_m"));
                }
            }
            if !k.from_rad.is_finite() {
                return Err(bad("from_rad", k.from_rad, "finite"));
            }
            if !(k.speed_mps.is_finite() && k.speed_mps >= 0.0) {
                return Err(bad("speed_mps", k.speed_mps, "finite and ≥ 0"));
            }
            alts_m.push(k.alt_m);
            winds.push(from_met(k.from_rad, k.speed_mps));
        }
        Ok(WindProfile { alts_m, winds })
    }

    /// The "2000 ft rule of thumb" (method §8, paper ref [10]): from the wind (`from_rad`,
    /// `speed_mps`) 609.6 m above `ground_alt_m`, the surface wind is 2/3 as strong and backed 30°
    /// (northern hemisphere; veered in the southern).
    pub fn rule_of_thumb(
        from_rad: f64,
        speed_mps: f64,
        ground_alt_m: f64,
        hemisphere: Hemisphere,
    ) -> Result<WindProfile, WindError> {
        let turn = 30f64.to_radians();
        let surface_from = match hemisphere {
            Hemisphere::Northern => from_rad - turn,
            Hemisphere::Southern => from_rad + turn,
        };
        WindProfile::new(&[
            WindKnot {
                alt_m: ground_alt_m,
                from_rad: surface_from.rem_euclid(std::f64::consts::TAU),
                speed_mps: speed_mps * 2.0 / 3.0,
            },
            WindKnot {
                alt_m: ground_alt_m + RULE_OF_THUMB_HEIGHT_M,
                from_rad,
                speed_mps,
            },
        ])
    }

    /// Knot altitudes (ascending, m AMSL): the breakpoints where the profile's slope changes.
    pub fn knot_alts_m(&self) -> &[f64] {
        &self.alts_m
    }

    /// Air-mass velocity at `alt_m`: linear in components between knots, constant outside
    /// (method §8).
    pub fn at(&self, alt_m: f64) -> Vec2 {
        self.segment(alt_m).at(alt_m)
    }

    /// Shear dw/dh at `alt_m` ((m/s)/m per component): the slope of the segment holding `alt_m`
    /// (the one above at a knot), zero below the first and above the last knot (method §8).
    pub fn shear_at(&self, alt_m: f64) -> Vec2 {
        self.segment(alt_m).shear()
    }

    /// The piece of the profile holding `alt_m` (the one above at a knot; below the first and
    /// above the last knot the constant wind there).
    pub fn segment(&self, alt_m: f64) -> WindSegment {
        let i = self.alts_m.partition_point(|&h| h <= alt_m);
        let n = self.alts_m.len();
        if i == 0 {
            return WindSegment::constant(f64::NEG_INFINITY, self.alts_m[0], self.winds[0]);
        }
        if i == n {
            return WindSegment::constant(self.alts_m[n - 1], f64::INFINITY, self.winds[n - 1]);
        }
        WindSegment::between(
            self.alts_m[i - 1],
            self.alts_m[i],
            self.winds[i - 1],
            self.winds[i],
        )
    }

    /// ∫ w(h) dh from `alt_lo_m` to `alt_hi_m` (exact: trapezoid rule on the knots inside,
    /// method §8).
    pub fn integral_dh(&self, alt_lo_m: f64, alt_hi_m: f64) -> Vec2 {
        if alt_hi_m < alt_lo_m {
            return -self.integral_dh(alt_hi_m, alt_lo_m);
        }
        let mut total = Vec2::ZERO;
        let mut h_prev = alt_lo_m;
        let mut w_prev = self.at(alt_lo_m);
        let inside = self
            .alts_m
            .iter()
            .copied()
            .filter(|&h| h > alt_lo_m && h < alt_hi_m);
        for h in inside.chain(std::iter::once(alt_hi_m)) {
            let w = self.at(h);
            total += (w_prev + w) * (0.5 * (h - h_prev));
            h_prev = h;
            w_prev = w;
        }
        total
    }
}

/// One piece of a wind: the altitudes [lo, hi) over which it is linear in the components, and
/// its winds at both ends (method §8); unbounded and constant outside a profile's knots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindSegment {
    lo_m: f64,
    hi_m: f64,
    /// The wind at `lo_m` (at every height of an unbounded piece).
    w_lo: Vec2,
    /// dw/dh over the piece ((m/s)/m; zero for an unbounded one).
    shear: Vec2,
}

impl WindSegment {
    /// The piece [lo, hi) with winds `w_lo`, `w_hi` at its ends (finite and lo < hi).
    fn between(lo_m: f64, hi_m: f64, w_lo: Vec2, w_hi: Vec2) -> Self {
        WindSegment {
            lo_m,
            hi_m,
            w_lo,
            shear: (w_hi - w_lo) * (1.0 / (hi_m - lo_m)),
        }
    }

    /// The constant wind `w` over [lo, hi).
    fn constant(lo_m: f64, hi_m: f64, w: Vec2) -> Self {
        WindSegment {
            lo_m,
            hi_m,
            w_lo: w,
            shear: Vec2::ZERO,
        }
    }

    /// Whether `alt_m` lies in this piece (the piece [`WindProfile::segment`] gives for it).
    pub fn contains(&self, alt_m: f64) -> bool {
        self.lo_m <= alt_m && alt_m < self.hi_m
    }

    /// Air-mass velocity at `alt_m` in this piece (m/s): w(lo) + (dw/dh)·(h − lo).
    pub fn at(&self, alt_m: f64) -> Vec2 {
        if self.shear == Vec2::ZERO {
            return self.w_lo;
        }
        self.w_lo + self.shear * (alt_m - self.lo_m)
    }

    /// Shear dw/dh of this piece ((m/s)/m; zero where it is unbounded).
    pub fn shear(&self) -> Vec2 {
        self.shear
    }
}

/// The wind a computation flies in.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Wind {
    /// No wind.
    #[default]
    Calm,
    /// The same air-mass velocity at every altitude (m/s).
    Constant(Vec2),
    /// A height-varying profile.
    Profile(WindProfile),
}

impl Wind {
    /// Air-mass velocity at `alt_m` (m/s, toward east / north, method §0 convention).
    pub fn at(&self, alt_m: f64) -> Vec2 {
        match self {
            Wind::Calm => Vec2::ZERO,
            Wind::Constant(w) => *w,
            Wind::Profile(p) => p.at(alt_m),
        }
    }

    /// The piece of the wind holding `alt_m` ([`WindProfile::segment`]; a uniform wind is one
    /// piece).
    pub fn segment(&self, alt_m: f64) -> WindSegment {
        match self {
            Wind::Profile(p) => p.segment(alt_m),
            _ => WindSegment::constant(f64::NEG_INFINITY, f64::INFINITY, self.at(alt_m)),
        }
    }

    /// Shear dw/dh at `alt_m` ((m/s)/m; zero unless a profile, see [`WindProfile::shear_at`]).
    pub fn shear_at(&self, alt_m: f64) -> Vec2 {
        match self {
            Wind::Profile(p) => p.shear_at(alt_m),
            _ => Vec2::ZERO,
        }
    }

    /// Altitudes where the wind's slope changes (empty unless a profile).
    pub fn breakpoints_m(&self) -> &[f64] {
        match self {
            Wind::Profile(p) => p.knot_alts_m(),
            _ => &[],
        }
    }

    /// Whether the wind is the same at every altitude (calm or constant).
    pub fn is_uniform(&self) -> bool {
        !matches!(self, Wind::Profile(_))
    }

    /// Whether the air is still at every altitude (calm, or no knot with any speed): a glide's
    /// motion then does not depend on its direction (method §6 with w(h) ≡ 0).
    pub fn is_still(&self) -> bool {
        match self {
            Wind::Calm => true,
            Wind::Constant(w) => *w == Vec2::ZERO,
            Wind::Profile(p) => p.winds.iter().all(|w| *w == Vec2::ZERO),
        }
    }

    /// Wind drift while descending from `alt_start_m` to `alt_end_m` at a constant sink `sink_mps`
    /// (method §8, eq 50): Δp = ∫_{h_end}^{h_start} w(h)/Vs dh, exact for the piecewise-linear
    /// profile. No height change is no drift (whatever `sink_mps`, so a zero-angle turn drifts
    /// nothing).
    pub fn drift_constant_sink(&self, alt_start_m: f64, alt_end_m: f64, sink_mps: f64) -> Vec2 {
        let dh = alt_start_m - alt_end_m;
        if dh == 0.0 {
            return Vec2::ZERO;
        }
        match self {
            Wind::Calm => Vec2::ZERO,
            Wind::Constant(w) => *w * (dh / sink_mps),
            Wind::Profile(p) => p.integral_dh(alt_end_m, alt_start_m) * (1.0 / sink_mps),
        }
    }

    /// Check every component is finite (a `Constant` wind can carry NaN).
    pub fn validated(&self) -> Result<&Wind, WindError> {
        if let Wind::Constant(w) = self {
            for (field, value) in [("wind.x", w.x), ("wind.y", w.y)] {
                if !value.is_finite() {
                    return Err(WindError::OutOfRange {
                        field: field.to_string(),
                        value,
                        allowed: "finite",
                    });
                }
            }
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::numeric::units::KT_MPS as KT;

    fn close(a: Vec2, b: Vec2, tol: f64) -> bool {
        (a - b).norm() < tol
    }

    #[test]
    fn shear_is_the_segment_slope() {
        // Knots 100 m: 2 m/s from 180°, 600 m: 12 m/s from 270° ⇒ w = (0, 2) → (12, 0) over 500 m.
        let w = Wind::Profile(crate::test_support::profile(&[
            (100.0, 180.0, 2.0),
            (600.0, 270.0, 12.0),
        ]));
        assert!(close(w.shear_at(300.0), Vec2::new(0.024, -0.004), 1e-12));
        assert!(close(w.shear_at(100.0), Vec2::new(0.024, -0.004), 1e-12));
        assert_eq!(w.shear_at(50.0), Vec2::ZERO);
        assert_eq!(w.shear_at(600.0), Vec2::ZERO);
        assert_eq!(
            Wind::Constant(Vec2::new(3.0, 1.0)).shear_at(10.0),
            Vec2::ZERO
        );
    }

    /// A segment kept while the altitude stays in it is the one looked up afresh (the turn's
    /// pieces keep theirs), with the hand-derived winds of `shear_is_the_segment_slope`: (0, 2)
    /// at 100 m, (12, 0) at 600 m, so (6, 1) halfway.
    #[test]
    fn a_kept_segment_is_the_one_looked_up() {
        let w = Wind::Profile(crate::test_support::profile(&[
            (100.0, 180.0, 2.0),
            (600.0, 270.0, 12.0),
            (900.0, 270.0, 20.0),
        ]));
        assert!(close(
            w.segment(350.0).at(350.0),
            Vec2::new(6.0, 1.0),
            1e-12
        ));
        let mut kept = w.segment(1000.0);
        let mut changes = 0;
        for step in 0..=1100 {
            let h = 1000.0 - f64::from(step);
            if !kept.contains(h) {
                kept = w.segment(h);
                changes += 1;
            }
            assert_eq!(kept, w.segment(h), "{h} m");
            assert_eq!(kept.at(h), w.at(h), "{h} m");
            assert_eq!(kept.shear(), w.shear_at(h), "{h} m");
        }
        assert_eq!(changes, 3, "into 600-900 m, 100-600 m and below 100 m");
        let constant = Wind::Constant(Vec2::new(3.0, 1.0));
        assert!(constant.segment(-500.0).contains(40_000.0));
        assert_eq!(constant.segment(10.0).at(7000.0), Vec2::new(3.0, 1.0));
    }

    #[test]
    fn from_met_matches_spec_example() {
        let w = from_met(270f64.to_radians(), 10.0 * KT);
        assert!(close(w, Vec2::new(5.144, 0.0), 1e-3), "{w:?}");
        let n = from_met(0.0, 3.0);
        assert!(close(n, Vec2::new(0.0, -3.0), 1e-12));
    }

    #[test]
    fn rule_of_thumb_knots() {
        // 2000 ft wind 270/15 m/s over ground at 100 m: surface 240/10 m/s (NH), 300/10 (SH).
        let p = WindProfile::rule_of_thumb(270f64.to_radians(), 15.0, 100.0, Hemisphere::Northern)
            .unwrap();
        assert_eq!(p.knot_alts_m(), &[100.0, 709.6]);
        assert!(close(
            p.at(100.0),
            from_met(240f64.to_radians(), 10.0),
            1e-12
        ));
        assert!(close(
            p.at(709.6),
            from_met(270f64.to_radians(), 15.0),
            1e-12
        ));
        let s = WindProfile::rule_of_thumb(270f64.to_radians(), 15.0, 100.0, Hemisphere::Southern)
            .unwrap();
        assert!(close(
            s.at(100.0),
            from_met(300f64.to_radians(), 10.0),
            1e-12
        ));
        // Backing across north stays in [0, 2π).
        let p =
            WindProfile::rule_of_thumb(10f64.to_radians(), 9.0, 0.0, Hemisphere::Northern).unwrap();
        assert!(close(p.at(0.0), from_met(340f64.to_radians(), 6.0), 1e-12));
    }

    #[test]
    fn profile_interpolates_components_not_angles() {
        // From 350° at 10 and from 010° at 10: the midpoint is from 000° at 10·cos 10°, not a
        // 10 m/s wind from 180° (which angle interpolation across the wrap would give).
        let p = WindProfile::new(&[
            WindKnot {
                alt_m: 0.0,
                from_rad: 350f64.to_radians(),
                speed_mps: 10.0,
            },
            WindKnot {
                alt_m: 1000.0,
                from_rad: 10f64.to_radians(),
                speed_mps: 10.0,
            },
        ])
        .unwrap();
        let mid = p.at(500.0);
        assert!(
            close(mid, Vec2::new(0.0, -10.0 * 10f64.to_radians().cos()), 1e-12),
            "{mid:?}"
        );
        // A quarter of the way: exact component mix.
        let expect = p.at(0.0) * 0.75 + p.at(1000.0) * 0.25;
        assert!(close(p.at(250.0), expect, 1e-12));
        // Constant extrapolation.
        assert_eq!(p.at(-50.0), p.at(0.0));
        assert_eq!(p.at(5000.0), p.at(1000.0));
    }

    #[test]
    fn drift_integral_is_exact_trapezoid() {
        // Three knots; ∫ from 100 to 1600 computed by hand from the components.
        let p = WindProfile::new(&[
            WindKnot {
                alt_m: 0.0,
                from_rad: 270f64.to_radians(),
                speed_mps: 4.0,
            },
            WindKnot {
                alt_m: 1000.0,
                from_rad: 270f64.to_radians(),
                speed_mps: 10.0,
            },
            WindKnot {
                alt_m: 1500.0,
                from_rad: 180f64.to_radians(),
                speed_mps: 6.0,
            },
        ])
        .unwrap();
        // u: 4 → 10 over 0–1000, 10 → 0 over 1000–1500, 0 above. v: 0, 0 → 6 over 1000–1500, 6 above.
        // ∫u from 100 to 1600 = (4.6 + 10)/2·900 + (10 + 0)/2·500 + 0 = 6570 + 2500.
        // ∫v = 0 + 3·500 + 6·100 = 2100.
        let i = p.integral_dh(100.0, 1600.0);
        assert!(close(i, Vec2::new(9070.0, 2100.0), 1e-9), "{i:?}");
        assert!(close(p.integral_dh(1600.0, 100.0), -i, 1e-12));
        let wind = Wind::Profile(p);
        let d = wind.drift_constant_sink(1600.0, 100.0, 5.0);
        assert!(close(d, Vec2::new(9070.0, 2100.0) * 0.2, 1e-9));
        let c = Wind::Constant(Vec2::new(3.0, -1.0));
        assert!(close(
            c.drift_constant_sink(900.0, 400.0, 2.5),
            Vec2::new(600.0, -200.0),
            1e-12
        ));
    }

    #[test]
    fn bad_knots_name_the_field() {
        let ok = WindKnot {
            alt_m: 0.0,
            from_rad: 0.0,
            speed_mps: 1.0,
        };
        assert_eq!(WindProfile::new(&[]), Err(WindError::Empty));
        let cases = [
            (
                WindKnot {
                    alt_m: f64::NAN,
                    ..ok
                },
                "knot 1 alt_m",
            ),
            (WindKnot { alt_m: -1.0, ..ok }, "knot 1 alt_m"),
            (
                WindKnot {
                    alt_m: 5.0,
                    from_rad: f64::INFINITY,
                    ..ok
                },
                "knot 1 from_rad",
            ),
            (
                WindKnot {
                    alt_m: 5.0,
                    speed_mps: -2.0,
                    ..ok
                },
                "knot 1 speed_mps",
            ),
        ];
        for (knot, field) in cases {
            match WindProfile::new(&[ok, knot]) {
                Err(WindError::OutOfRange { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        let err = Wind::Constant(Vec2::new(f64::NAN, 0.0))
            .validated()
            .unwrap_err();
        assert!(err.to_string().starts_with("wind.x = NaN"), "{err}");
    }
}
