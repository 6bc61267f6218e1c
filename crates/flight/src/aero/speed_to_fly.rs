//! Speed to fly in wind (method §4, §14.2): the airspeed that maximises ground distance per height.
//!
//! Along-track wind on a parabolic polar: the exact quintic root (Newton). Crosswind (holding a ground
//! track by crabbing) or a polar without a closed form: Brent maximisation of the ground glide ratio
//! on [1.05 V_stall, V_NE].

use crate::aero::polar::Polar;
use crate::numeric::minimize;
use crate::numeric::out_of_range::OutOfRange;
use crate::Vec2;
use thiserror::Error;

/// Winds at or above this fraction of the true best-glide speed are rejected (method §4).
pub const MAX_WIND_FRACTION: f64 = 0.9;

/// Which airspeed the glide is flown at.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SpeedPolicy {
    /// Still-air best-glide speed V_io whatever the wind (method §6, eq 34).
    BestGlide,
    /// Speed to fly for the wind: method §4 quintic along track, method §14.2 with crosswind.
    #[default]
    Optimal,
    /// One configured EAS on every straight leg, whatever the wind and altitude (an autopilot's
    /// glide speed, method §14.16); it must lie in [`Polar::speed_range_eas`] at n = 1.
    Fixed {
        /// The straight legs' airspeed, EAS (m/s).
        v_eas_mps: f64,
    },
}

impl SpeedPolicy {
    /// The airspeed this policy flies in still air (EAS, m/s): the fixed speed, else best glide
    /// V_io (method §3, eq 8; the speed to fly of method §4 is V_io without wind).
    pub fn still_air_eas_mps(&self, polar: &Polar) -> f64 {
        match *self {
            SpeedPolicy::Fixed { v_eas_mps } => v_eas_mps,
            SpeedPolicy::BestGlide | SpeedPolicy::Optimal => polar.best_glide().v_eas_mps,
        }
    }
}

/// The chosen airspeed and the resulting motion for one wind case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedToFly {
    /// Airspeed, EAS (m/s).
    pub v_eas_mps: f64,
    /// Airspeed, TAS (m/s).
    pub v_tas_mps: f64,
    /// True sink rate at that speed, n = 1 (m/s).
    pub sink_tas_mps: f64,
    /// Ground speed along the track: w_t + √(V_T² − w_c²) (m/s, method §14.2).
    pub ground_speed_mps: f64,
    /// Heading minus track: ψ = χ + crab with crab = −asin(w_c/V_T) (radians; 0 without crosswind).
    pub crab_rad: f64,
}

impl SpeedToFly {
    /// Ground glide ratio: ground distance per height lost (ground speed / sink, G_g of
    /// method §14.2).
    pub fn ground_glide_ratio(&self) -> f64 {
        self.ground_speed_mps / self.sink_tas_mps
    }
}

/// Why no speed to fly could be chosen.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpeedToFlyError {
    /// A scalar input outside its allowed range (NaN and ±∞ included).
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
    /// The wind is comparable to the airspeed: no safe solution (method §4, |v̂| ≥ 0.9).
    #[error(
        "wind speed {wind_mps:.2} m/s is out of range: must be below 0.9 × best-glide TAS = {limit_mps:.2} m/s"
    )]
    WindTooStrong {
        /// Magnitude of the wind (tail and cross components), m/s.
        wind_mps: f64,
        /// 0.9 × the true best-glide speed at this density, m/s.
        limit_mps: f64,
    },
}

/// The method §4 quintic root: the V̂ = V/V_io solving V̂⁵ + (3/2)v̂V̂⁴ − V̂ − v̂/2 = 0 connected
/// to V̂ = 1, for the normalised tailwind v̂ = w_t √σ / V_io (tailwind positive). `None` for
/// |v̂| ≥ 0.9 or NaN.
///
/// Newton from V̂₀ = 1 − v̂/4 (method §4).
///
/// ```
/// let v = reachmap_flight::aero::speed_to_fly::quintic_root(-0.5).unwrap();
/// assert!((v - 1.203993).abs() < 1e-6);
/// ```
pub fn quintic_root(v_hat: f64) -> Option<f64> {
    if v_hat.is_nan() || v_hat.abs() >= MAX_WIND_FRACTION {
        return None;
    }
    let mut x = 1.0 - v_hat / 4.0;
    for _ in 0..50 {
        let x3 = x * x * x;
        let p = x3 * x * x + 1.5 * v_hat * x3 * x - x - 0.5 * v_hat;
        let dp = 5.0 * x3 * x + 6.0 * v_hat * x3 - 1.0;
        let step = p / dp;
        x -= step;
        if step.abs() <= 1e-15 * x.abs() {
            break;
        }
    }
    (x.is_finite() && x > 0.0 && x > -v_hat).then_some(x)
}

/// Choose the airspeed for a glide at density ratio `sigma` with wind components `tail_mps`
/// (w·ĥ(χ), tailwind positive) and `cross_mps` (w·r̂(χ), from the left positive) on track χ.
///
/// `Fixed`: the configured EAS (an error outside the polar's speed range).
/// `Optimal`: exact method §4 quintic when the crosswind is zero and the polar is parabolic, else
/// Brent on G_g(V) = (w_t + √(V² − w_c²))/Vs_T(V) (method §14.2). The EAS is clamped to
/// [1.05 V_stall, V_NE] (and to the span of a measured polar's points, [`Polar::speed_range_eas`]).
/// For a constant-heading glide pass `cross_mps = 0`: the cross component then only drifts the
/// track.
pub fn speed_to_fly(
    polar: &Polar,
    sigma: f64,
    tail_mps: f64,
    cross_mps: f64,
    policy: SpeedPolicy,
) -> Result<SpeedToFly, SpeedToFlyError> {
    OutOfRange::positive("sigma", sigma)?;
    OutOfRange::all_finite([("tail_mps", tail_mps), ("cross_mps", cross_mps)])?;
    let root_sigma = sigma.sqrt();
    let best = polar.best_glide();
    let limit_mps = MAX_WIND_FRACTION * best.v_eas_mps / root_sigma;
    let wind_mps = tail_mps.hypot(cross_mps);
    if wind_mps >= limit_mps {
        return Err(SpeedToFlyError::WindTooStrong {
            wind_mps,
            limit_mps,
        });
    }
    let v_eas_mps = match policy {
        SpeedPolicy::BestGlide => best.v_eas_mps,
        SpeedPolicy::Fixed { v_eas_mps } => {
            let (lo, hi) = polar.speed_range_eas(1.0);
            if !(lo..=hi).contains(&v_eas_mps) {
                return Err(SpeedToFlyError::OutOfRange(OutOfRange {
                    field: "glide_eas_mps",
                    value: v_eas_mps,
                    allowed: "within the polar's speed range at n = 1 (1.05 × stall to V_NE)",
                }));
            }
            v_eas_mps
        }
        SpeedPolicy::Optimal => match polar.coefficients() {
            Some((a, b)) if cross_mps == 0.0 => {
                // The unclamped V_io = (B/A)^{1/4} normalises the quintic; should it sit outside the
                // limits far enough that |v̂| ≥ 0.9 although the wind check passed, search instead.
                let v_io = (b / a).powf(0.25);
                match quintic_root(tail_mps * root_sigma / v_io) {
                    Some(v_hat) => polar.clamp_eas(v_hat * v_io, 1.0),
                    None => search_optimal_eas(polar, sigma, tail_mps, cross_mps),
                }
            }
            _ => search_optimal_eas(polar, sigma, tail_mps, cross_mps),
        },
    };
    let v_tas_mps = v_eas_mps / root_sigma;
    if v_tas_mps <= cross_mps.abs() {
        return Err(SpeedToFlyError::WindTooStrong {
            wind_mps,
            limit_mps,
        });
    }
    let along_mps = (v_tas_mps * v_tas_mps - cross_mps * cross_mps).sqrt();
    Ok(SpeedToFly {
        v_eas_mps,
        v_tas_mps,
        sink_tas_mps: polar.sink_tas_mps(v_tas_mps, 1.0, sigma),
        ground_speed_mps: tail_mps + along_mps,
        crab_rad: -(cross_mps / v_tas_mps).asin(),
    })
}

/// [`speed_to_fly`] holding ground track `track_rad` in the air-mass velocity `wind`
/// (method §14.2): tail component w_t = **w**·ĥ(χ), cross component w_c = **w**·r̂(χ), crabbing
/// into it.
pub fn speed_to_fly_on_track(
    polar: &Polar,
    sigma: f64,
    wind: Vec2,
    track_rad: f64,
    policy: SpeedPolicy,
) -> Result<SpeedToFly, SpeedToFlyError> {
    let tail_mps = wind.dot(Vec2::heading(track_rad));
    let cross_mps = wind.dot(Vec2::right_of(track_rad));
    speed_to_fly(polar, sigma, tail_mps, cross_mps, policy)
}

/// Half-width (m/s) of the finite differences that polish the Brent optimum.
const POLISH_DV_MPS: f64 = 1e-4;

/// Brent maximisation of the ground glide ratio G_g(V) = (w_t + √(V_T² − w_c²))/Vs_T(V_T) over EAS in
/// [max(1.05 V_stall, |w_c|√σ), V_NE] (method §14.2; a measured polar also stays inside its
/// points), after a coarse scan so a measured polar's local optima cannot trap it, then two Newton
/// steps on dG_g/dV = 0 by central differences: comparing values locates a flat optimum only to
/// √ε relative (~1e-6 m/s), which the kinetic-energy ledger (V·δV/g of height) would feel; the
/// slope's root is good to ~1e-9 m/s. Returns the EAS.
fn search_optimal_eas(polar: &Polar, sigma: f64, tail_mps: f64, cross_mps: f64) -> f64 {
    let root_sigma = sigma.sqrt();
    let (lo, hi) = polar.speed_range_eas(1.0);
    // V_T must exceed |w_c| to hold the track at all.
    let lo = lo.max(cross_mps.abs() * root_sigma * (1.0 + 1e-9)).min(hi);
    let neg_ground_glide = |v_eas: f64| {
        let v_tas = v_eas / root_sigma;
        let along = (v_tas * v_tas - cross_mps * cross_mps).sqrt();
        -(tail_mps + along) / polar.sink_tas_mps(v_tas, 1.0, sigma)
    };
    let mut v = minimize::minimize_scanned(neg_ground_glide, lo, hi, 32, 1e-9).0;
    let h = POLISH_DV_MPS;
    for _ in 0..2 {
        if v - h < lo || v + h > hi {
            break;
        }
        let (down, mid, up) = (
            neg_ground_glide(v - h),
            neg_ground_glide(v),
            neg_ground_glide(v + h),
        );
        let curvature = (up - 2.0 * mid + down) / (h * h);
        let step = -(up - down) / (2.0 * h) / curvature;
        // Only a polish: a step beyond the difference width means the curvature is not to be
        // trusted (a measured polar's knot), so keep the Brent answer.
        if !(curvature > 0.0 && step.abs() <= h) {
            break;
        }
        v = (v + step).clamp(lo, hi);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::polar::{Polar, SpeedLimits};
    use crate::test_support::c182;

    use crate::numeric::units::KT_MPS as KT;

    /// The series of method §4, eq 14: the test oracle for small v̂.
    fn series(v: f64) -> f64 {
        1.0 - (v / 4.0)
            * (1.0 - 7.0 * v / 8.0 + 5.0 * v * v / 8.0 - 167.0 * v.powi(3) / 512.0
                + v.powi(4) / 16.0)
    }

    #[test]
    fn quintic_matches_spec_exact_values() {
        let table = [
            (-0.5, 1.203993),
            (-0.3, 1.099575),
            (-0.1, 1.027352),
            (0.1, 0.977039),
            (0.3, 0.941079),
            (0.5, 0.914568),
        ];
        for (v_hat, exact) in table {
            let r = quintic_root(v_hat).unwrap();
            assert!((r - exact).abs() < 1e-6, "v̂ = {v_hat}: {r}");
        }
        assert_eq!(quintic_root(0.0), Some(1.0));
    }

    #[test]
    fn quintic_agrees_with_series_oracle_for_small_wind() {
        for i in -25..=25 {
            let v_hat = f64::from(i) / 100.0;
            let r = quintic_root(v_hat).unwrap();
            assert!((r - series(v_hat)).abs() < 1e-5, "v̂ = {v_hat}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 256,
            rng_seed: proptest::test_runner::RngSeed::Fixed(2),
            ..proptest::prelude::ProptestConfig::default()
        })]
        /// Newton lands on the root of p connected to V̂ = 1: p(V̂) ≈ 0, V̂ > max(0, −v̂), and V̂ falls
        /// as the tailwind grows (tailwind ⇒ slower, headwind ⇒ faster).
        #[test]
        fn quintic_root_is_the_physical_root(v_hat in -0.8999f64..0.8999) {
            let x = quintic_root(v_hat).unwrap();
            let p = x.powi(5) + 1.5 * v_hat * x.powi(4) - x - 0.5 * v_hat;
            proptest::prop_assert!(p.abs() < 1e-12, "p = {}", p);
            proptest::prop_assert!(x > 0.0 && x > -v_hat);
            let y = quintic_root((v_hat + 1e-4).min(0.8999)).unwrap();
            proptest::prop_assert!(y <= x);
            proptest::prop_assert!((v_hat < 0.0) == (x > 1.0) || v_hat == 0.0);
        }
    }

    #[test]
    fn quintic_rejects_strong_wind() {
        for v_hat in [0.9, -0.9, 1.5, f64::NAN, f64::INFINITY] {
            assert_eq!(quintic_root(v_hat), None, "v̂ = {v_hat}");
        }
        assert!(quintic_root(0.8999).is_some());
        assert!(quintic_root(-0.8999).is_some());
    }

    #[test]
    fn spec_row3_ten_knot_head_and_tail() {
        let p = c182();
        let head = speed_to_fly(&p, 1.0, -10.0 * KT, 0.0, SpeedPolicy::Optimal).unwrap();
        let tail = speed_to_fly(&p, 1.0, 10.0 * KT, 0.0, SpeedPolicy::Optimal).unwrap();
        assert!((head.v_eas_mps - 47.537).abs() < 0.01, "{head:?}");
        assert!((tail.v_eas_mps - 44.945).abs() < 0.01, "{tail:?}");
        // The paper's numbers need ≈15 m/s, head and tail swapped.
        let head15 = speed_to_fly(&p, 1.0, -15.0, 0.0, SpeedPolicy::Optimal).unwrap();
        let tail15 = speed_to_fly(&p, 1.0, 15.0, 0.0, SpeedPolicy::Optimal).unwrap();
        assert!((head15.v_eas_mps - 51.22).abs() < 0.01);
        assert!((tail15.v_eas_mps - 43.22).abs() < 0.01);
    }

    #[test]
    fn density_uses_the_tas_consistent_v_hat() {
        // method §4: at 800 m, 10 kt gives 47.48 / 44.99 m/s EAS = 49.35 / 46.76 m/s TAS.
        let p = c182();
        let sigma = crate::aero::atmosphere::sigma(800.0);
        let head = speed_to_fly(&p, sigma, -10.0 * KT, 0.0, SpeedPolicy::Optimal).unwrap();
        let tail = speed_to_fly(&p, sigma, 10.0 * KT, 0.0, SpeedPolicy::Optimal).unwrap();
        assert!((head.v_eas_mps - 47.48).abs() < 0.01, "{head:?}");
        assert!((tail.v_eas_mps - 44.99).abs() < 0.01, "{tail:?}");
        assert!((head.v_tas_mps - 49.35).abs() < 0.01);
        assert!((tail.v_tas_mps - 46.76).abs() < 0.01);
        assert!((head.ground_speed_mps - (head.v_tas_mps - 10.0 * KT)).abs() < 1e-12);
    }

    #[test]
    fn on_track_resolves_the_wind_into_tail_and_cross_components() {
        // A 5 m/s wind toward north (from 180°): a pure tailwind on track 0, a crosswind from the
        // right on track 90° (w·r̂(π/2) = (0, 5)·(0, −1) = −5) and from the left on track 270°.
        let p = c182();
        let w = Vec2::new(0.0, 5.0);
        let pol = SpeedPolicy::Optimal;
        for (track_deg, tail, cross) in [(0.0f64, 5.0, 0.0), (90.0, 0.0, -5.0), (270.0, 0.0, 5.0)] {
            let got = speed_to_fly_on_track(&p, 0.8, w, track_deg.to_radians(), pol).unwrap();
            let want = speed_to_fly(&p, 0.8, tail, cross, pol).unwrap();
            assert!(
                (got.v_eas_mps - want.v_eas_mps).abs() < 1e-9,
                "{track_deg}°"
            );
            assert!(
                (got.ground_speed_mps - want.ground_speed_mps).abs() < 1e-9,
                "{track_deg}°"
            );
            assert!((got.crab_rad - want.crab_rad).abs() < 1e-12, "{track_deg}°");
        }
    }

    #[test]
    fn crosswind_search_without_crosswind_agrees_with_quintic() {
        let p = c182();
        for sigma in [1.0, 0.742140] {
            for tail in [-20.0, -10.0, -3.0, 0.0, 4.0, 12.0, 25.0] {
                let exact = speed_to_fly(&p, sigma, tail, 0.0, SpeedPolicy::Optimal).unwrap();
                let searched = search_optimal_eas(&p, sigma, tail, 0.0);
                assert!(
                    (searched - exact.v_eas_mps).abs() < 1e-6,
                    "σ {sigma} w_t {tail}: {searched} vs {}",
                    exact.v_eas_mps
                );
            }
        }
    }

    #[test]
    fn searched_speed_is_precise_enough_for_the_energy_ledger() {
        // The ledger charges V·δV/g of height for a speed error δV: the search must find the
        // quintic's root to ~1e-8 m/s (1e-7 m of height), not only to Brent's √ε.
        let p = c182();
        let mut worst: f64 = 0.0;
        for sigma in [1.0, 0.925424, 0.742140] {
            for k in 0..41 {
                let tail = -20.0 + f64::from(k);
                let exact = speed_to_fly(&p, sigma, tail, 0.0, SpeedPolicy::Optimal).unwrap();
                worst =
                    worst.max((search_optimal_eas(&p, sigma, tail, 0.0) - exact.v_eas_mps).abs());
            }
        }
        assert!(worst < 1e-8, "worst {worst}");
    }

    #[test]
    fn crosswind_speed_satisfies_the_stationarity_condition() {
        // method §14.2: Vs_T(V)·V/√(V² − w_c²) = (w_t + √(V² − w_c²))·Vs_T′(V), and ψ = χ
        // − asin(w_c/V).
        let p = c182();
        let (a, b) = p.coefficients().unwrap();
        let sigma: f64 = 0.9;
        let (tail, cross) = (-6.0, 9.0);
        let s = speed_to_fly(&p, sigma, tail, cross, SpeedPolicy::Optimal).unwrap();
        let v = s.v_tas_mps;
        let (a_t, b_t) = (sigma * a, b / sigma);
        let vs = a_t * v.powi(3) + b_t / v;
        let dvs = 3.0 * a_t * v * v - b_t / (v * v);
        let along = (v * v - cross * cross).sqrt();
        assert!(
            (vs * v / along - (tail + along) * dvs).abs() < 1e-6,
            "{s:?}"
        );
        assert!((s.sink_tas_mps - vs).abs() < 1e-12);
        assert!((s.ground_speed_mps - (tail + along)).abs() < 1e-12);
        assert!((s.crab_rad + (cross / v).asin()).abs() < 1e-15);
        // Crosswind costs ground speed, so the speed to fly rises above the no-crosswind one.
        let no_cross = speed_to_fly(&p, sigma, tail, 0.0, SpeedPolicy::Optimal).unwrap();
        assert!(s.v_eas_mps > no_cross.v_eas_mps);
    }

    #[test]
    fn best_glide_policy_ignores_wind() {
        let p = c182();
        let s = speed_to_fly(&p, 1.0, -8.0, 3.0, SpeedPolicy::BestGlide).unwrap();
        assert!((s.v_eas_mps - 46.1150).abs() < 1e-3);
        assert!((s.crab_rad + (3.0 / s.v_tas_mps).asin()).abs() < 1e-15);
    }

    #[test]
    fn strong_wind_is_rejected_with_the_limit() {
        let p = c182();
        let limit = 0.9 * 46.1150;
        let err = speed_to_fly(&p, 1.0, -limit - 0.01, 0.0, SpeedPolicy::Optimal).unwrap_err();
        assert!(
            matches!(err, SpeedToFlyError::WindTooStrong { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("0.9 × best-glide"), "{err}");
        let err = speed_to_fly(&p, 1.0, 30.0, 30.0, SpeedPolicy::Optimal).unwrap_err();
        assert!(matches!(err, SpeedToFlyError::WindTooStrong { .. }));
        assert!(speed_to_fly(&p, 1.0, -limit + 0.01, 0.0, SpeedPolicy::Optimal).is_ok());
    }

    #[test]
    fn non_finite_inputs_name_the_field() {
        let p = c182();
        let cases = [
            (f64::NAN, 0.0, 0.0, "sigma"),
            (0.0, 0.0, 0.0, "sigma"),
            (1.0, f64::INFINITY, 0.0, "tail_mps"),
            (1.0, 0.0, f64::NAN, "cross_mps"),
        ];
        for (sigma, tail, cross, field) in cases {
            match speed_to_fly(&p, sigma, tail, cross, SpeedPolicy::Optimal) {
                Err(SpeedToFlyError::OutOfRange(OutOfRange { field: f, .. })) => {
                    assert_eq!(f, field)
                }
                other => panic!("{field}: {other:?}"),
            }
        }
    }

    #[test]
    fn speed_is_clamped_to_the_limits() {
        let limits = SpeedLimits {
            stall_eas_mps: 28.0,
            never_exceed_eas_mps: 48.0,
        };
        let p = Polar::parabolic(1.758145e-5, 79.5104, limits).unwrap();
        let head = speed_to_fly(&p, 1.0, -15.0, 0.0, SpeedPolicy::Optimal).unwrap();
        assert_eq!(head.v_eas_mps, 48.0);
    }
}
