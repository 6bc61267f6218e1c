//! Turn sink from flight data (method §14.17): a per-bank factor k(φ) on the polar's turn sink
//! rule (method §2, eq 3 for a parabolic polar; method §2, eq 65 for a measured one), fitted to
//! steady banked glides, so that Vs(V, sec φ) becomes k(φ)·Vs(V, sec φ).

use crate::aero::polar::Polar;
use crate::manoeuvre::turn::MAX_BANK_RAD;
use crate::numeric::out_of_range::OutOfRange;

/// Banks closer than this (rad, 0.01°) are one bank of a sweep.
const SAME_BANK_RAD: f64 = 0.01 * std::f64::consts::PI / 180.0;

/// The factors k(φ) at the banks of a sweep: 1 wings level, linear in bank between the banks, the
/// last bank's factor beyond it.
#[derive(Debug, Clone, PartialEq)]
pub struct TurnSinkCorrection {
    /// (bank φ in rad, factor k), ascending distinct banks in (0, 75°], factors finite and > 0.
    points: Vec<(f64, f64)>,
}

/// Why a correction or a fit cannot be made; names the field and its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TurnSinkError {
    /// A value outside its range (NaN and ±∞ included).
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
    /// Samples of fewer than two banks: no bank dependence can be fitted.
    #[error("turn samples cover {banks} bank(s) ({first_deg:.1}°): at least two different banks are needed")]
    TooFewBanks {
        /// Distinct banks found.
        banks: usize,
        /// The first sample's bank (degrees).
        first_deg: f64,
    },
    /// A sample's speed is outside the polar's speed range at its bank, where no sink is predicted.
    #[error("turn sample {index}: v_eas_mps {v_eas_mps} is outside the polar's speed range at {bank_deg:.1}° bank [{lo:.1}, {hi:.1}] m/s EAS")]
    SpeedOutOfRange {
        /// The sample's index (0-based).
        index: usize,
        /// Its speed (m/s EAS).
        v_eas_mps: f64,
        /// Its bank (degrees).
        bank_deg: f64,
        /// Slowest speed of the range (m/s EAS).
        lo: f64,
        /// Fastest (m/s EAS).
        hi: f64,
    },
}

impl TurnSinkCorrection {
    /// The correction through `(bank_rad, factor)` points (any order; banks distinct).
    pub fn new(points: &[(f64, f64)]) -> Result<Self, TurnSinkError> {
        let mut pts = points.to_vec();
        for &(bank, k) in &pts {
            if !(bank.is_finite() && bank > 0.0 && bank <= MAX_BANK_RAD) {
                return Err(OutOfRange {
                    field: "turn_sink bank",
                    value: bank,
                    allowed: "in (0°, 75°]",
                }
                .into());
            }
            if !(k.is_finite() && k > 0.0) {
                return Err(OutOfRange {
                    field: "turn_sink factor",
                    value: k,
                    allowed: "finite and > 0",
                }
                .into());
            }
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if pts.is_empty() || pts.windows(2).any(|w| w[1].0 - w[0].0 < SAME_BANK_RAD) {
            return Err(OutOfRange {
                field: "turn_sink banks",
                value: pts.len() as f64,
                allowed: "at least one bank, each bank once",
            }
            .into());
        }
        Ok(TurnSinkCorrection { points: pts })
    }

    /// The (bank in rad, factor) points, ascending bank.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// k at load factor `n` = sec φ: 1 for n ≤ 1, linear in φ from (0, 1) through the points,
    /// the last factor beyond the last bank (method §14.17, eq 88).
    pub fn factor(&self, n: f64) -> f64 {
        if n.is_nan() || n <= 1.0 {
            return 1.0;
        }
        let bank = (1.0 / n).acos();
        let mut prev = (0.0, 1.0);
        for &(b, k) in &self.points {
            if bank <= b {
                return prev.1 + (k - prev.1) * (bank - prev.0) / (b - prev.0);
            }
            prev = (b, k);
        }
        prev.1
    }
}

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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BankFit {
    /// The bank (rad).
    pub bank_rad: f64,
    /// Samples at it.
    pub samples: usize,
    /// The fitted factor k: least squares of measured = k × the rule.
    pub factor: f64,
    /// Rms of measured − k × the rule (m/s).
    pub rms_mps: f64,
}

/// A fitted correction and its per-bank detail.
#[derive(Debug, Clone, PartialEq)]
pub struct TurnSinkFit {
    /// The correction to store with the polar.
    pub correction: TurnSinkCorrection,
    /// One entry per bank, ascending.
    pub banks: Vec<BankFit>,
}

/// Fit k(φ) per bank to `samples` against `polar`'s rule (without any correction it carries):
/// k = Σ Vs_meas·Vs_rule / Σ Vs_rule² over the samples of each bank (method §14.17, eq 88).
/// Every sample needs a bank in (0°, 75°], a positive sink and a speed in the polar's range at
/// its bank; at least two banks.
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
        if !(s.sink_mps.is_finite() && s.sink_mps > 0.0) {
            return Err(OutOfRange {
                field: "sink_mps",
                value: s.sink_mps,
                allowed: "finite and > 0",
            }
            .into());
        }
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
    let banks: Vec<BankFit> = groups
        .iter()
        .map(|g| {
            let mp: f64 = g.iter().map(|(s, p)| s.sink_mps * p).sum();
            let pp: f64 = g.iter().map(|(_, p)| p * p).sum();
            let k = mp / pp;
            let sq: f64 = g.iter().map(|(s, p)| (s.sink_mps - k * p).powi(2)).sum();
            BankFit {
                bank_rad: g.iter().map(|(s, _)| s.bank_rad).sum::<f64>() / g.len() as f64,
                samples: g.len(),
                factor: k,
                rms_mps: (sq / g.len() as f64).sqrt(),
            }
        })
        .collect();
    let points: Vec<(f64, f64)> = banks.iter().map(|b| (b.bank_rad, b.factor)).collect();
    Ok(TurnSinkFit {
        correction: TurnSinkCorrection::new(&points)?,
        banks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::c182;

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    #[test]
    fn the_factor_is_one_wings_level_linear_in_bank_and_held_beyond() {
        let c = TurnSinkCorrection::new(&[(deg(45.0), 1.02), (deg(30.0), 1.01)]).unwrap();
        assert_eq!(c.factor(1.0), 1.0);
        // 15° is half way to the first bank (30°): 1.005; 37.5° half way between: 1.015.
        assert!((c.factor(1.0 / deg(15.0).cos()) - 1.005).abs() < 1e-12);
        assert!((c.factor(1.0 / deg(37.5).cos()) - 1.015).abs() < 1e-12);
        assert!((c.factor(1.0 / deg(60.0).cos()) - 1.02).abs() < 1e-12);
        assert!(TurnSinkCorrection::new(&[]).is_err());
        assert!(TurnSinkCorrection::new(&[(deg(30.0), 1.0), (deg(30.0), 1.1)]).is_err());
        assert!(TurnSinkCorrection::new(&[(deg(30.0), -1.0)]).is_err());
    }

    #[test]
    fn a_sweep_with_known_factors_is_fitted_back_and_used_by_the_polar() {
        // Samples 2 % and 3.3 % above the C182's sink (method §2, eq 3) at 30° and 60°, two speeds each.
        let p = c182();
        let sample = |bank: f64, v: f64, k: f64| TurnSample {
            bank_rad: deg(bank),
            v_eas_mps: v,
            sink_mps: k * p.sink_eas_mps(v, 1.0 / deg(bank).cos()),
        };
        let samples = [
            sample(30.0, 50.0, 1.02),
            sample(60.0, 66.0, 1.033),
            sample(30.0, 56.0, 1.02),
            sample(60.0, 70.0, 1.033),
        ];
        let fit = fit_turn_sink(&p, &samples).unwrap();
        assert_eq!(fit.banks.len(), 2);
        assert!((fit.banks[0].factor - 1.02).abs() < 1e-12, "{fit:?}");
        assert!((fit.banks[1].factor - 1.033).abs() < 1e-12);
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
