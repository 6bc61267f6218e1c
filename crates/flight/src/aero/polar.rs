//! The aircraft's sink polar (method §2–§3): sink rate against equivalent airspeed and load factor.
//!
//! A polar is parabolic (Vs_E = A V_E³ + B n²/V_E, from coefficients or from the drag geometry) or
//! measured (shape-preserving interpolation of points, turn sink by the constant-C_L rule
//! Vs(V, n) = n^{3/2} Vs(V/√n, 1)). The speed limits — and for a measured polar the span of its
//! points — bound every speed the model picks (best glide, speed to fly, turn speed).

use crate::aero::measured_polar::MeasuredPolar;
use crate::aero::parabola::{least_squares_parabola, ParabolicFit};
use crate::aero::polar_error::PolarError;
use crate::aero::turn_sink::TurnSinkCorrection;
use crate::numeric::minimize;
use crate::numeric::out_of_range::OutOfRange;

/// Sea-level standard density ρ0 (kg/m³), method §0.
pub const RHO0_KG_M3: f64 = 1.225;

/// Straight-flight speeds are never picked below this multiple of the stall speed (method §14.2:
/// the speed-to-fly search runs on [1.05 V_stall, V_NE]).
pub const STALL_MARGIN: f64 = 1.05;

/// Stall and never-exceed equivalent airspeeds (m/s) at the polar's weight, clean configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLimits {
    /// 1-g stall speed, EAS (m/s). In a turn at load factor n it scales with √n.
    pub stall_eas_mps: f64,
    /// Never-exceed speed V_NE, EAS (m/s).
    pub never_exceed_eas_mps: f64,
}

impl SpeedLimits {
    /// Check both speeds are finite, positive and that stall < V_NE / [`STALL_MARGIN`].
    pub fn validated(self) -> Result<SpeedLimits, PolarError> {
        OutOfRange::positive("stall_eas_mps", self.stall_eas_mps)?;
        OutOfRange::positive("never_exceed_eas_mps", self.never_exceed_eas_mps)?;
        if STALL_MARGIN * self.stall_eas_mps >= self.never_exceed_eas_mps {
            return Err(PolarError::OutOfRange(OutOfRange {
                field: "never_exceed_eas_mps",
                value: self.never_exceed_eas_mps,
                allowed: "> 1.05 × stall_eas_mps",
            }));
        }
        Ok(self)
    }

    /// Lowest EAS the model picks at load factor `n`: 1.05·V_stall·√n (method §14.2, §14.4).
    pub fn min_fly_eas_mps(&self, n: f64) -> f64 {
        STALL_MARGIN * self.stall_eas_mps * n.sqrt()
    }

    /// Clamp an EAS into [1.05·V_stall·√n, V_NE].
    pub fn clamp_eas(&self, v_eas_mps: f64, n: f64) -> f64 {
        v_eas_mps
            .max(self.min_fly_eas_mps(n))
            .min(self.never_exceed_eas_mps)
    }
}

/// Drag-polar geometry (method §2, paper Table 2): C_D = C_D0 + k C_L²/(π Ar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarGeometry {
    /// Zero-lift drag coefficient C_D0.
    pub cd0: f64,
    /// Wing reference area S (m²).
    pub wing_area_m2: f64,
    /// Aspect ratio Ar.
    pub aspect_ratio: f64,
    /// Induced-drag factor k = 1/e (Oswald efficiency e).
    pub k: f64,
    /// Weight W (N).
    pub weight_n: f64,
}

impl PolarGeometry {
    /// The parabolic coefficients (A, B) of method §2, eqs 4–5:
    /// A = ρ0 S C_D0/(2W) (s²/m²), B = 2kW/(π Ar ρ0 S) (m²/s²).
    pub fn coefficients(&self) -> Result<(f64, f64), PolarError> {
        let cd0 = OutOfRange::positive("cd0", self.cd0)?;
        let s = OutOfRange::positive("wing_area_m2", self.wing_area_m2)?;
        let ar = OutOfRange::positive("aspect_ratio", self.aspect_ratio)?;
        let k = OutOfRange::positive("k", self.k)?;
        let w = OutOfRange::positive("weight_n", self.weight_n)?;
        let a = RHO0_KG_M3 * s * cd0 / (2.0 * w);
        let b = 2.0 * k * w / (std::f64::consts::PI * ar * RHO0_KG_M3 * s);
        Ok((a, b))
    }
}

/// The best-glide (minimum sink ratio γ = Vs/V) point of a polar in still air, EAS (method §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BestGlide {
    /// Best-glide speed V_io, EAS (m/s), inside the speed limits.
    pub v_eas_mps: f64,
    /// Sink at V_io, EAS (m/s).
    pub sink_eas_mps: f64,
    /// Glide ratio G = L/D = V_io/Vs_io (distance per height, density independent).
    pub glide_ratio: f64,
}

/// The functional form behind a [`Polar`].
#[derive(Debug, Clone, PartialEq)]
enum Shape {
    /// Vs_E = a V_E³ + b n²/V_E (method §2).
    Parabolic { a: f64, b: f64 },
    /// PCHIP through measured 1-g points, n^{3/2} Vs(V/√n) in turns.
    Measured(MeasuredPolar),
}

/// An aircraft's sink polar with its speed limits and cached best-glide point.
///
/// ```
/// use reachmap_flight::aero::polar::{Polar, SpeedLimits};
/// let limits = SpeedLimits { stall_eas_mps: 28.0, never_exceed_eas_mps: 90.0 };
/// let c182 = Polar::parabolic(1.758145e-5, 79.5104, limits).unwrap();
/// assert!((c182.best_glide().glide_ratio - 13.3731).abs() < 1e-3);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Polar {
    shape: Shape,
    limits: SpeedLimits,
    best: BestGlide,
    fit: ParabolicFit,
    /// Per-bank factor on the turn sink from flight data (method §14.17); `None`: the rule alone.
    turn: Option<TurnSinkCorrection>,
}

impl Polar {
    /// Parabolic polar Vs_E = a V_E³ + b n²/V_E (method §2) with `a`, `b` > 0.
    pub fn parabolic(a: f64, b: f64, limits: SpeedLimits) -> Result<Polar, PolarError> {
        let a = OutOfRange::positive("a", a)?;
        let b = OutOfRange::positive("b", b)?;
        let limits = limits.validated()?;
        let shape = Shape::Parabolic { a, b };
        // V_io = (B/A)^{1/4} (method §3), clamped into the limits.
        let v = limits.clamp_eas((b / a).powf(0.25), 1.0);
        let best = best_glide_at(&shape, v);
        Ok(Polar {
            shape,
            limits,
            best,
            fit: ParabolicFit { a, b, rms_mps: 0.0 },
            turn: None,
        })
    }

    /// Measured polar from 1-g `(v_eas_mps, sink_mps)` points (≥ 3, distinct speeds, any order):
    /// Fritsch–Carlson PCHIP interpolation (no wiggles between points), best glide by Brent on
    /// Vs/V, turn sink by the constant-C_L rule; the least-squares parabola is kept beside it.
    /// Speeds are picked only inside both the limits and the span of the points.
    ///
    /// ```
    /// use reachmap_flight::aero::polar::{Polar, SpeedLimits};
    /// let limits = SpeedLimits { stall_eas_mps: 18.0, never_exceed_eas_mps: 56.0 };
    /// let pts = [(20.0, 0.75), (25.0, 0.76), (30.0, 0.95), (40.0, 1.8), (55.0, 3.8)];
    /// let ask = Polar::measured(&pts, limits).unwrap();
    /// assert!(ask.best_glide().glide_ratio > 30.0);
    /// ```
    pub fn measured(points: &[(f64, f64)], limits: SpeedLimits) -> Result<Polar, PolarError> {
        let limits = limits.validated()?;
        let measured = MeasuredPolar::new(points)?;
        let (v_first, v_last) = measured.speed_span();
        if limits.min_fly_eas_mps(1.0).max(v_first) >= limits.never_exceed_eas_mps.min(v_last) {
            return Err(PolarError::OutOfRange(OutOfRange {
                field: "points v_eas_mps",
                value: v_last,
                allowed: "a span overlapping [1.05 × stall_eas_mps, never_exceed_eas_mps]",
            }));
        }
        let fit = least_squares_parabola(points).ok_or(PolarError::OutOfRange(OutOfRange {
            field: "points v_eas_mps",
            value: v_first,
            allowed: "at least two distinct speeds",
        }))?;
        let mut polar = Polar {
            shape: Shape::Measured(measured),
            limits,
            best: BestGlide {
                v_eas_mps: v_first,
                sink_eas_mps: f64::NAN,
                glide_ratio: f64::NAN,
            },
            fit,
            turn: None,
        };
        let (lo, hi) = polar.speed_range_eas(1.0);
        let shape = &polar.shape;
        let (v, _) =
            minimize::minimize_scanned(|v| shape.sink_eas_mps(v, 1.0) / v, lo, hi, 64, 1e-9);
        polar.best = best_glide_at(&polar.shape, v);
        Ok(polar)
    }

    /// Parabolic polar from drag geometry (method §2, eqs 4–5).
    pub fn from_geometry(
        geometry: &PolarGeometry,
        limits: SpeedLimits,
    ) -> Result<Polar, PolarError> {
        let (a, b) = geometry.coefficients()?;
        Polar::parabolic(a, b, limits)
    }

    /// The same polar with every sink divided by `factor` ∈ (0, 1], so L/D is multiplied by it:
    /// the "safety glide-ratio factor" margin (plan with a fraction of the polar's L/D,
    /// method §14.12).
    pub fn with_glide_ratio_factor(&self, factor: f64) -> Result<Polar, PolarError> {
        if !(factor.is_finite() && factor > 0.0 && factor <= 1.0) {
            return Err(PolarError::OutOfRange(OutOfRange {
                field: "glide_ratio_factor",
                value: factor,
                allowed: "in (0, 1]",
            }));
        }
        let scaled = match &self.shape {
            Shape::Parabolic { a, b } => Polar::parabolic(a / factor, b / factor, self.limits),
            Shape::Measured(m) => {
                let points: Vec<(f64, f64)> = m.scaled(1.0 / factor).points().collect();
                Polar::measured(&points, self.limits)
            }
        }?;
        Ok(Polar {
            turn: self.turn.clone(),
            ..scaled
        })
    }

    /// The same polar with its turn sink multiplied by `correction`'s k(φ, V) at n = sec φ
    /// (method §14.17, eqs 88, 102); wings level (n = 1) nothing changes.
    pub fn with_turn_correction(&self, correction: TurnSinkCorrection) -> Polar {
        Polar {
            turn: Some(correction),
            ..self.clone()
        }
    }

    /// The same polar with the turn sink rule alone (no correction).
    pub fn without_turn_correction(&self) -> Polar {
        Polar {
            turn: None,
            ..self.clone()
        }
    }

    /// The turn-sink correction, if the polar carries one.
    pub fn turn_correction(&self) -> Option<&TurnSinkCorrection> {
        self.turn.as_ref()
    }

    /// The turn-sink factor k at load factor `n` and EAS `v_eas_mps` (1 without a correction, or
    /// wings level).
    fn turn_factor(&self, n: f64, v_eas_mps: f64) -> f64 {
        match &self.turn {
            Some(c) if n != 1.0 => c.factor(n, v_eas_mps),
            _ => 1.0,
        }
    }

    /// EAS range the model may pick at load factor `n`: [1.05 V_stall √n, V_NE], narrowed for a
    /// measured polar to the span of its points scaled by √n (the constant-C_L rule evaluates
    /// the 1-g polar at V/√n). Empty (lo > hi) when no speed is allowed.
    pub fn speed_range_eas(&self, n: f64) -> (f64, f64) {
        let lo = self.limits.min_fly_eas_mps(n);
        let hi = self.limits.never_exceed_eas_mps;
        match &self.shape {
            Shape::Parabolic { .. } => (lo, hi),
            Shape::Measured(m) => {
                let (first, last) = m.speed_span();
                (lo.max(first * n.sqrt()), hi.min(last * n.sqrt()))
            }
        }
    }

    /// Clamp an EAS into [`Polar::speed_range_eas`] at load factor `n`.
    pub fn clamp_eas(&self, v_eas_mps: f64, n: f64) -> f64 {
        let (lo, hi) = self.speed_range_eas(n);
        v_eas_mps.max(lo).min(hi)
    }

    /// Sink rate (m/s, EAS) at `v_eas_mps` and load factor `n`: A V³ + B n²/V (method §2), or for
    /// a measured polar n^{3/2} Vs(V/√n, 1) (constant-C_L rule, method §5); in a turn times the
    /// correction's k(φ, V) if the polar carries one (method §14.17, eqs 88, 102).
    pub fn sink_eas_mps(&self, v_eas_mps: f64, n: f64) -> f64 {
        self.shape.sink_eas_mps(v_eas_mps, n) * self.turn_factor(n, v_eas_mps)
    }

    /// Sink rate (m/s, true) at true airspeed `v_tas_mps`, load factor `n` and density ratio `sigma`:
    /// Vs_T(V_T) = Vs_E(√σ V_T)/√σ (method §2).
    pub fn sink_tas_mps(&self, v_tas_mps: f64, n: f64, sigma: f64) -> f64 {
        let root = sigma.sqrt();
        let v_eas = v_tas_mps * root;
        self.shape.sink_eas_mps(v_eas, n) * self.turn_factor(n, v_eas) / root
    }

    /// The still-air best-glide point (method §3), inside the speed limits.
    pub fn best_glide(&self) -> BestGlide {
        self.best
    }

    /// The speed limits the polar was built with.
    pub fn limits(&self) -> SpeedLimits {
        self.limits
    }

    /// `Some((A, B))` for a parabolic polar, `None` for a measured one.
    pub fn coefficients(&self) -> Option<(f64, f64)> {
        match self.shape {
            Shape::Parabolic { a, b } => Some((a, b)),
            Shape::Measured(_) => None,
        }
    }

    /// The least-squares parabola through the polar's points and its rms sink residual
    /// (the coefficients themselves, rms 0, for a parabolic polar).
    pub fn parabolic_fit(&self) -> ParabolicFit {
        self.fit
    }

    /// The measured points (ascending speed), empty for a parabolic polar.
    pub fn points(&self) -> Vec<(f64, f64)> {
        match &self.shape {
            Shape::Parabolic { .. } => Vec::new(),
            Shape::Measured(m) => m.points().collect(),
        }
    }
}

/// Best-glide record at speed `v_eas_mps` (n = 1).
fn best_glide_at(shape: &Shape, v_eas_mps: f64) -> BestGlide {
    let sink = shape.sink_eas_mps(v_eas_mps, 1.0);
    BestGlide {
        v_eas_mps,
        sink_eas_mps: sink,
        glide_ratio: v_eas_mps / sink,
    }
}

impl Shape {
    fn sink_eas_mps(&self, v_eas_mps: f64, n: f64) -> f64 {
        match self {
            Shape::Parabolic { a, b } => a * v_eas_mps.powi(3) + b * n * n / v_eas_mps,
            Shape::Measured(m) => {
                if n == 1.0 {
                    m.sink_1g(v_eas_mps)
                } else {
                    n.powf(1.5) * m.sink_1g(v_eas_mps / n.sqrt())
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{c182, C182_GEOMETRY, C182_LIMITS};

    fn rel(x: f64, y: f64) -> f64 {
        ((x - y) / y).abs()
    }

    #[test]
    fn spec_row1_c182_coefficients_from_geometry() {
        let (a, b) = C182_GEOMETRY.coefficients().unwrap();
        assert!(rel(a, 1.758145e-5) < 1e-4, "A = {a}");
        assert!(rel(b, 79.5104) < 1e-4, "B = {b}");
    }

    #[test]
    fn spec_row2_c182_best_glide() {
        let p = Polar::from_geometry(&C182_GEOMETRY, C182_LIMITS).unwrap();
        let bg = p.best_glide();
        assert!(rel(bg.v_eas_mps, 46.1150) < 1e-4, "{bg:?}");
        assert!(rel(bg.sink_eas_mps, 3.44835) < 1e-4, "{bg:?}");
        assert!(rel(bg.glide_ratio, 13.3731) < 1e-4, "{bg:?}");
        // Closed forms of method §3: γ_min = 2√(AB), Vs_io = 2 A^{1/4} B^{3/4}.
        let (a, b) = p.coefficients().unwrap();
        assert!(rel(1.0 / bg.glide_ratio, 2.0 * (a * b).sqrt()) < 1e-12);
        assert!(rel(bg.sink_eas_mps, 2.0 * a.powf(0.25) * b.powf(0.75)) < 1e-12);
    }

    #[test]
    fn table_b_of_the_paper_is_wrong() {
        // method §2: B = 5381.2 would give V_io = 132.3 m/s and L/D = 1.63.
        let a: f64 = 1.758e-5;
        let b: f64 = 5381.2;
        assert!(((b / a).powf(0.25) - 132.3).abs() < 0.1);
        assert!((1.0 / (2.0 * (a * b).sqrt()) - 1.63).abs() < 0.01);
    }

    #[test]
    fn load_factor_sink_follows_constant_cl_rule() {
        // Vs(V√n, n) = n^{3/2} Vs(V, 1) (method §5).
        let p = c182();
        let n = 1.0 / 45f64.to_radians().cos();
        let v = 50.0;
        let lhs = p.sink_eas_mps(v * n.sqrt(), n);
        let rhs = n.powf(1.5) * p.sink_eas_mps(v, 1.0);
        assert!(rel(lhs, rhs) < 1e-12);
    }

    #[test]
    fn tas_sink_scales_with_density() {
        // γ at a given EAS is density independent; Vs_T = Vs_E/√σ.
        let p = c182();
        let sigma: f64 = 0.742140;
        let v_e = 46.115;
        let v_t = v_e / sigma.sqrt();
        let vs_t = p.sink_tas_mps(v_t, 1.0, sigma);
        assert!(rel(vs_t, p.sink_eas_mps(v_e, 1.0) / sigma.sqrt()) < 1e-12);
        assert!(rel(v_t / vs_t, v_e / p.sink_eas_mps(v_e, 1.0)) < 1e-12);
    }

    #[test]
    fn glide_ratio_factor_scales_ld() {
        let p = c182().with_glide_ratio_factor(0.8).unwrap();
        assert!(rel(p.best_glide().glide_ratio, 0.8 * 13.3731) < 1e-4);
        assert!(rel(p.best_glide().v_eas_mps, 46.1150) < 1e-4);
        assert!(c182().with_glide_ratio_factor(1.5).is_err());
    }

    fn sampled(f: impl Fn(f64) -> f64, speeds: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
        speeds.map(|v| (v, f(v))).collect()
    }

    /// The C182's parabola coefficients (method §2): A (s²/m²) and B (m²/s²).
    const C182_A: f64 = 1.758145e-5;
    const C182_B: f64 = 79.5104;

    /// The C182 parabola A v³ + B / v sampled at `n` speeds `step` m/s apart from 30 m/s.
    fn c182_parabola(n: i32, step: f64) -> Vec<(f64, f64)> {
        sampled(
            |v| C182_A * v.powi(3) + C182_B / v,
            (0..n).map(|i| 30.0 + step * f64::from(i)),
        )
    }

    #[test]
    fn measured_from_parabola_recovers_best_glide() {
        // Points sampled from the C182 parabola every 5 m/s (30…85): V_io and L/D within 1e-3.
        let (a, b) = (C182_A, C182_B);
        let pts = c182_parabola(12, 5.0);
        let m = Polar::measured(&pts, C182_LIMITS).unwrap();
        let bg = m.best_glide();
        assert!(rel(bg.v_eas_mps, 46.1150) < 1e-3, "{bg:?}");
        assert!(rel(bg.glide_ratio, 13.3731) < 1e-3, "{bg:?}");
        let fit = m.parabolic_fit();
        assert!(
            rel(fit.a, a) < 1e-9 && rel(fit.b, b) < 1e-9 && fit.rms_mps < 1e-10,
            "{fit:?}"
        );
        assert_eq!(m.coefficients(), None);
        // Turn sink follows the constant-C_L rule and matches the parabola's n² form.
        let n: f64 = 1.0 / 45f64.to_radians().cos();
        let v = 46.1150 * n.sqrt();
        assert!(
            rel(
                m.sink_eas_mps(v, n),
                n.powf(1.5) * m.sink_eas_mps(46.1150, 1.0)
            ) < 1e-12
        );
        assert!(rel(m.sink_eas_mps(v, n), c182().sink_eas_mps(v, n)) < 1e-3);
        // PCHIP through 5 m/s spacing: sink within 0.25 % of the parabola everywhere in the span.
        let worst = (3000..8500)
            .map(|i| f64::from(i) / 100.0)
            .map(|v| rel(m.sink_eas_mps(v, 1.0), c182().sink_eas_mps(v, 1.0)))
            .fold(0.0, f64::max);
        assert!(worst < 2.5e-3, "worst sink error {worst}");
    }

    #[test]
    fn measured_speed_to_fly_matches_the_parabola() {
        use crate::aero::speed_to_fly::{speed_to_fly, SpeedPolicy};
        let pts = c182_parabola(23, 2.5);
        let m = Polar::measured(&pts, C182_LIMITS).unwrap();
        for (tail, cross) in [(-10.0, 0.0), (8.0, 0.0), (-5.0, 7.0)] {
            let exact = speed_to_fly(&c182(), 0.9, tail, cross, SpeedPolicy::Optimal).unwrap();
            let got = speed_to_fly(&m, 0.9, tail, cross, SpeedPolicy::Optimal).unwrap();
            // The optimum is flat: a 1e-5 change of G moves the speed by ~0.1 %, so compare G tightly
            // and the speed loosely (PCHIP sink error is ≤ 0.2 % at 5 m/s spacing).
            let g_err = rel(got.ground_glide_ratio(), exact.ground_glide_ratio());
            assert!(g_err < 1e-4, "{tail} {cross}: G error {g_err}");
            assert!(
                rel(got.v_eas_mps, exact.v_eas_mps) < 5e-3,
                "{tail} {cross}: {got:?} vs {exact:?}"
            );
        }
    }

    #[test]
    fn non_parabolic_measured_polar_reports_its_misfit() {
        // Vs = aV³ + b/V + c(V − 40)⁴: the parabola misfits it; the measured polar does not.
        let f = |v: f64| 1.758145e-5 * v.powi(3) + 79.5104 / v + 2e-6 * (v - 40.0).powi(4);
        let pts = sampled(f, (0..12).map(|i| 30.0 + 5.0 * f64::from(i)));
        let m = Polar::measured(&pts, C182_LIMITS).unwrap();
        assert!(m.parabolic_fit().rms_mps > 0.05, "{:?}", m.parabolic_fit());
        // Best glide of the true function by dense search.
        let (v_true, g_true) = (3000..8500)
            .map(|i| f64::from(i) / 100.0)
            .map(|v| (v, v / f(v)))
            .fold((0.0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        let bg = m.best_glide();
        assert!(rel(bg.glide_ratio, g_true) < 1e-3, "{bg:?} vs {g_true}");
        assert!(rel(bg.v_eas_mps, v_true) < 2e-2, "{bg:?} vs {v_true}");
    }

    #[test]
    fn measured_speeds_stay_inside_the_points() {
        let pts = [
            (35.0, 3.9),
            (40.0, 3.6),
            (46.0, 3.45),
            (55.0, 3.8),
            (65.0, 4.9),
        ];
        let m = Polar::measured(&pts, C182_LIMITS).unwrap();
        assert_eq!(m.speed_range_eas(1.0), (35.0, 65.0));
        let n = 1.5f64;
        let (lo, hi) = m.speed_range_eas(n);
        assert!((lo - 35.0 * n.sqrt()).abs() < 1e-12 && (hi - 65.0 * n.sqrt()).abs() < 1e-12);
        let err =
            Polar::measured(&[(10.0, 1.0), (12.0, 1.1), (20.0, 1.5)], C182_LIMITS).unwrap_err();
        assert!(err.to_string().contains("span overlapping"), "{err}");
        let scaled = m.with_glide_ratio_factor(0.5).unwrap();
        assert!(
            rel(
                scaled.best_glide().glide_ratio,
                0.5 * m.best_glide().glide_ratio
            ) < 1e-9
        );
    }

    #[test]
    fn bad_inputs_name_the_field() {
        for (a, b, field) in [
            (f64::NAN, 79.5, "a"),
            (1.7e-5, f64::INFINITY, "b"),
            (-1.0, 79.5, "a"),
        ] {
            match Polar::parabolic(a, b, C182_LIMITS) {
                Err(PolarError::OutOfRange(OutOfRange { field: f, .. })) => assert_eq!(f, field),
                other => panic!("expected error for {field}, got {other:?}"),
            }
        }
        let negative = SpeedLimits {
            stall_eas_mps: -28.0,
            never_exceed_eas_mps: 90.0,
        };
        let err = Polar::parabolic(1.7e-5, 79.5, negative).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("stall_eas_mps = -28 is out of range: must be finite and > 0"),
            "{err}"
        );
        let bad = SpeedLimits {
            stall_eas_mps: 50.0,
            never_exceed_eas_mps: 40.0,
        };
        let err = Polar::parabolic(1.7e-5, 79.5, bad).unwrap_err();
        assert!(err.to_string().contains("never_exceed_eas_mps"), "{err}");
        let geometry = PolarGeometry {
            k: f64::NAN,
            ..C182_GEOMETRY
        };
        let err = Polar::from_geometry(&geometry, C182_LIMITS).unwrap_err();
        assert!(err.to_string().starts_with("k = NaN"), "{err}");
    }
}
