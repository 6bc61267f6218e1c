//! Fitting the turn-sink correction to flight data (method §14.17, eqs 88, 102): steady banked
//! glides ([`TurnSample`]) against the polar's turn sink rule give the per-bank, per-speed
//! factors of a [`TurnSinkCorrection`].

use crate::aero::polar::Polar;
use crate::aero::turn_sink::{
    BankFactor, TurnSinkCorrection, TurnSinkError, MAX_BANK_RAD, SAME_BANK_RAD, SAME_SPEED_MPS,
};
use crate::numeric::out_of_range::OutOfRange;

/// One steady banked glide: bank, airspeed and sink (the `--turn-samples` columns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnSample {
    /// Bank φ (rad).
    pub bank_rad: f64,
    /// Airspeed, EAS (m/s).
    pub v_eas_mps: f64,
    /// Sink, EAS-equivalent (m/s, > 0).
    pub sink_mps: f64,
}

/// The fit at one bank of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct BankFit {
    /// The bank and its factors, one per speed of its samples (closer than [`SAME_SPEED_MPS`]:
    /// one speed) at their mean speed (method §14.17, eq 102).
    pub factor: BankFactor,
    /// Samples at it.
    pub samples: usize,
    /// Rms of measured − k × the rule (m/s).
    pub rms_mps: f64,
}

/// Fit k per bank and speed to `samples` against `polar`'s rule (without any correction it
/// carries): over the samples of each bank and speed, k = Σ Vs_meas·Vs_rule / Σ Vs_rule²
/// (method §14.17, eqs 88, 102). Every sample needs a bank in (0°, 75°], a positive sink and a
/// speed in the polar's range at its bank; at least two banks.
pub fn fit_turn_sink(polar: &Polar, samples: &[TurnSample]) -> Result<TurnSinkFit, TurnSinkError> {
    let plain = polar.without_turn_correction();
    let mut rows: Vec<(TurnSample, f64)> = Vec::with_capacity(samples.len());
    for (index, s) in samples.iter().enumerate() {
        if !(s.bank_rad.is_finite() && s.bank_rad > 0.0 && s.bank_rad <= MAX_BANK_RAD) {
            return Err(OutOfRange {
                field: "bank_deg",
                value: s.bank_rad.to_degrees(),
                allowed: "in (0, 75]",
            }
            .into());
        }
        OutOfRange::positive("sink_mps", s.sink_mps)?;
        let n = 1.0 / s.bank_rad.cos();
        let (lo, hi) = plain.speed_range_eas(n);
        if !(lo..=hi).contains(&s.v_eas_mps) {
            return Err(TurnSinkError::SpeedOutOfRange {
                index,
                v_eas_mps: s.v_eas_mps,
                bank_deg: s.bank_rad.to_degrees(),
                lo,
                hi,
            });
        }
        rows.push((*s, plain.sink_eas_mps(s.v_eas_mps, n)));
    }
    rows.sort_by(|a, b| a.0.bank_rad.total_cmp(&b.0.bank_rad));
    let mut groups: Vec<Vec<(TurnSample, f64)>> = Vec::new();
    for r in rows {
        match groups.last_mut() {
            Some(g) if r.0.bank_rad - g[0].0.bank_rad < SAME_BANK_RAD => g.push(r),
            _ => groups.push(vec![r]),
        }
    }
    if groups.len() < 2 {
        return Err(TurnSinkError::TooFewBanks {
            banks: groups.len(),
            first_deg: samples.first().map_or(0.0, |s| s.bank_rad.to_degrees()),
        });
    }
    let banks: Vec<BankFit> = groups.iter().map(|g| fit_bank(g)).collect();
    let points: Vec<(f64, Option<f64>, f64)> = banks
        .iter()
        .flat_map(|b| {
            let one = b.factor.points.len() == 1;
            b.factor
                .points
                .iter()
                .map(move |&(v, k)| (b.factor.bank_rad, (!one).then_some(v), k))
        })
        .collect();
    Ok(TurnSinkFit {
        correction: TurnSinkCorrection::with_speeds(&points)?,
        banks,
    })
}

/// The fit at one bank: `g` holds (sample, the rule's sink there), at least one; a factor per
/// speed (method §14.17, eq 102).
fn fit_bank(g: &[(TurnSample, f64)]) -> BankFit {
    let mut rows = g.to_vec();
    rows.sort_by(|a, b| a.0.v_eas_mps.total_cmp(&b.0.v_eas_mps));
    let mut speeds: Vec<Vec<(TurnSample, f64)>> = Vec::new();
    for r in rows {
        match speeds.last_mut() {
            Some(s) if r.0.v_eas_mps - s[0].0.v_eas_mps < SAME_SPEED_MPS => s.push(r),
            _ => speeds.push(vec![r]),
        }
    }
    let mut points = Vec::with_capacity(speeds.len());
    let mut sq = 0.0;
    for s in &speeds {
        let mr: f64 = s.iter().map(|(t, p)| t.sink_mps * p).sum();
        let rr: f64 = s.iter().map(|(_, p)| p * p).sum();
        let k = mr / rr;
        sq += s
            .iter()
            .map(|(t, p)| (t.sink_mps - k * p).powi(2))
            .sum::<f64>();
        let v = s.iter().map(|(t, _)| t.v_eas_mps).sum::<f64>() / s.len() as f64;
        points.push((v, k));
    }
    let count = g.len() as f64;
    BankFit {
        factor: BankFactor {
            bank_rad: g.iter().map(|(s, _)| s.bank_rad).sum::<f64>() / count,
            points,
        },
        samples: g.len(),
        rms_mps: (sq / count).sqrt(),
    }
}

/// A fitted correction and its per-bank detail.
#[derive(Debug, Clone, PartialEq)]
pub struct TurnSinkFit {
    /// The correction to store with the polar.
    pub correction: TurnSinkCorrection,
    /// One entry per bank, ascending.
    pub banks: Vec<BankFit>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::c182;

    /// Steady-turn samples `k` times the polar's turn sink (method §2, eq 3) at each (bank in
    /// degrees, EAS m/s, k).
    fn scaled_samples(p: &Polar, rows: &[(f64, f64, f64)]) -> Vec<TurnSample> {
        rows.iter()
            .map(|&(bank, v, k)| TurnSample {
                bank_rad: deg(bank),
                v_eas_mps: v,
                sink_mps: k * p.sink_eas_mps(v, 1.0 / deg(bank).cos()),
            })
            .collect()
    }

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    #[test]
    fn a_sweep_with_known_factors_is_fitted_back_and_used_by_the_polar() {
        // Samples 2 % and 3.3 % above the C182's sink (method §2, eq 3) at 30° and 60°, two speeds each.
        let p = c182();
        let samples = scaled_samples(
            &p,
            &[
                (30.0, 50.0, 1.02),
                (60.0, 66.0, 1.033),
                (30.0, 56.0, 1.02),
                (60.0, 70.0, 1.033),
            ],
        );
        let fit = fit_turn_sink(&p, &samples).unwrap();
        assert_eq!(fit.banks.len(), 2);
        // Two speeds 6 and 4 m/s apart: a factor at each (method §14.17, eq 102), both the same.
        for (b, k, speeds) in [
            (&fit.banks[0], 1.02, [50.0, 56.0]),
            (&fit.banks[1], 1.033, [66.0, 70.0]),
        ] {
            assert_eq!(b.factor.points.len(), 2, "{fit:?}");
            for (&(v, f), want_v) in b.factor.points.iter().zip(speeds) {
                assert!(
                    (f - k).abs() < 1e-12 && (v - want_v).abs() < 1e-12,
                    "{fit:?}"
                );
            }
        }
        assert!(fit
            .banks
            .iter()
            .all(|b| b.rms_mps < 1e-12 && b.samples == 2));
        let corrected = p.with_turn_correction(fit.correction.clone());
        let n60 = 1.0 / deg(60.0).cos();
        // Vs(66, 2) of method §2, eq 3: A·66³ + 4B/66 = 5.05460 + 4.81881 = 9.87341 m/s; × 1.033.
        assert!((p.sink_eas_mps(66.0, n60) - 9.87341).abs() < 1e-4);
        assert!((corrected.sink_eas_mps(66.0, n60) - 1.033 * 9.87341).abs() < 1e-4);
        assert_eq!(corrected.sink_eas_mps(50.0, 1.0), p.sink_eas_mps(50.0, 1.0));
        // A fit against a corrected polar fits the rule, not the correction on top of it.
        let again = fit_turn_sink(&corrected, &samples).unwrap();
        assert_eq!(again.correction, fit.correction);
        // The glide-ratio margin keeps the correction.
        let margin = corrected.with_glide_ratio_factor(0.5).unwrap();
        assert!((margin.sink_eas_mps(66.0, n60) - 2.0 * 1.033 * 9.87341).abs() < 1e-3);
    }

    #[test]
    fn a_factor_that_changes_with_speed_is_fitted_at_each_speed() {
        // At 45° 0.98 at 50 m/s, 1.0 at 55 m/s, 1.03 at 60 m/s; at 30° 1.01 at both speeds; at 20°
        // one speed only (48 and 48.5 m/s are one speed: one factor, method §14.17, eq 88).
        // Sinks of the C182 (method §2, eq 3).
        let p = c182();
        let samples = scaled_samples(
            &p,
            &[
                (45.0, 50.0, 0.98),
                (45.0, 55.0, 1.0),
                (45.0, 60.0, 1.03),
                (30.0, 50.0, 1.01),
                (30.0, 56.0, 1.01),
                (20.0, 48.0, 1.005),
                (20.0, 48.5, 1.005),
            ],
        );
        let fit = fit_turn_sink(&p, &samples).unwrap();
        assert_eq!(fit.banks[0].factor.points.len(), 1, "{fit:?}");
        assert!((fit.banks[0].factor.points[0].1 - 1.005).abs() < 1e-12);
        assert!((fit.banks[0].factor.points[0].0 - 48.25).abs() < 1e-12);
        let b45 = &fit.banks[2].factor;
        let want = [(50.0, 0.98), (55.0, 1.0), (60.0, 1.03)];
        assert_eq!(b45.points.len(), 3, "{b45:?}");
        for (&(v, k), (wv, wk)) in b45.points.iter().zip(want) {
            assert!((v - wv).abs() < 1e-12 && (k - wk).abs() < 1e-12, "{b45:?}");
        }
        assert!(fit.banks.iter().all(|b| b.rms_mps < 1e-12));
        let c = &fit.correction;
        let n45 = 1.0 / deg(45.0).cos();
        // Linear in EAS between the bank's speeds, held beyond the slowest and the fastest.
        assert!((c.factor(n45, 55.0) - 1.0).abs() < 1e-12);
        assert!((c.factor(n45, 52.5) - 0.99).abs() < 1e-12);
        assert!((c.factor(n45, 57.5) - 1.015).abs() < 1e-12);
        assert!((c.factor(n45, 45.0) - 0.98).abs() < 1e-12);
        assert!((c.factor(n45, 70.0) - 1.03).abs() < 1e-12);
        // 37.5° is half way from 30° (1.01) to 45° (0.98 at 50 m/s): 0.995.
        assert!((c.factor(1.0 / deg(37.5).cos(), 50.0) - 0.995).abs() < 1e-12);
        // The polar's turn sink at 60 m/s, 45°: 1.03 (A·60³ + 2B/60) = 1.03 × 6.447940 m/s.
        let corrected = p.with_turn_correction(c.clone());
        assert!((p.sink_eas_mps(60.0, n45) - 6.447940).abs() < 1e-5);
        assert!((corrected.sink_eas_mps(60.0, n45) - 1.03 * 6.447940).abs() < 1e-5);
        // In true airspeed at σ = 0.8 the factor is the one at the EAS, 60 m/s.
        let root = 0.8f64.sqrt();
        let tas = corrected.sink_tas_mps(60.0 / root, n45, 0.8);
        assert!((tas - 1.03 * 6.447940 / root).abs() < 1e-5, "{tas}");
        // The profile's points round-trip: (bank, speed, factor) rebuild the same correction.
        let pts: Vec<(f64, Option<f64>, f64)> = c
            .banks()
            .iter()
            .flat_map(|b| {
                let one = b.points.len() == 1;
                b.points
                    .iter()
                    .map(move |&(v, k)| (b.bank_rad, (!one).then_some(v), k))
            })
            .collect();
        assert_eq!(&TurnSinkCorrection::with_speeds(&pts).unwrap(), c);
        // A bank given twice at one speed, or once with and once without a speed, is refused.
        let twice = [(deg(30.0), Some(50.0), 1.0), (deg(30.0), Some(50.0), 1.1)];
        assert!(TurnSinkCorrection::with_speeds(&twice).is_err());
        let mixed = [(deg(30.0), None, 1.0), (deg(30.0), Some(50.0), 1.1)];
        assert!(TurnSinkCorrection::with_speeds(&mixed).is_err());
        let bad_speed = [(deg(30.0), Some(-5.0), 1.0)];
        assert!(TurnSinkCorrection::with_speeds(&bad_speed).is_err());
    }

    #[test]
    fn bad_sweeps_are_errors_naming_the_problem() {
        let p = c182();
        let at = |bank: f64, v: f64, sink: f64| TurnSample {
            bank_rad: deg(bank),
            v_eas_mps: v,
            sink_mps: sink,
        };
        let one_bank = [at(30.0, 50.0, 4.3), at(30.0, 55.0, 4.6)];
        let e = fit_turn_sink(&p, &one_bank).unwrap_err();
        assert_eq!(
            e.to_string(),
            "turn samples cover 1 bank(s) (30.0°): at least two different banks are needed"
        );
        let e = fit_turn_sink(&p, &[at(30.0, 50.0, -4.3), at(45.0, 55.0, 5.0)]).unwrap_err();
        assert!(e.to_string().contains("sink_mps"), "{e}");
        let e = fit_turn_sink(&p, &[at(30.0, 50.0, 4.3), at(80.0, 55.0, 5.0)]).unwrap_err();
        assert!(e.to_string().contains("bank_deg"), "{e}");
        // 1.05 × 28.81 × √2 = 42.78 m/s at 60°.
        let e = fit_turn_sink(&p, &[at(30.0, 50.0, 4.3), at(60.0, 40.0, 5.0)]).unwrap_err();
        assert!(e.to_string().contains("[42.8, 90.0]"), "{e}");
    }
}
