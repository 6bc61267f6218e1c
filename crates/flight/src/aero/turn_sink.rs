//! Turn sink from flight data (method §14.17): a factor k(φ, V) on the polar's turn sink rule
//! (method §2, eq 3 for a parabolic polar; method §2, eq 65 for a measured one), fitted to steady
//! banked glides, so that Vs(V, sec φ) becomes k(φ, V)·Vs(V, sec φ). Per bank k is one factor per
//! speed the bank's samples were flown at, linear in the airspeed between those speeds.

use crate::numeric::out_of_range::OutOfRange;

/// Steepest bank accepted (radians): 75°, the limit of the turn models built on this sink.
pub const MAX_BANK_RAD: f64 = 75.0 * std::f64::consts::PI / 180.0;

/// Banks closer than this (rad, 0.01°) are one bank of a sweep.
pub const SAME_BANK_RAD: f64 = 0.01 * std::f64::consts::PI / 180.0;

/// Samples of one bank less than this apart in airspeed (m/s EAS, from the slowest of them) are
/// one speed of it and get one factor (method §14.17, eq 102): a factor per closer speed would
/// follow the samples' scatter, not the sink's change with speed.
pub const SAME_SPEED_MPS: f64 = 1.0;

/// The factor at one bank of a sweep: one value, or one per speed, linear in EAS between them.
#[derive(Debug, Clone, PartialEq)]
pub struct BankFactor {
    /// Bank φ (rad), in (0, 75°].
    pub bank_rad: f64,
    /// (EAS in m/s, factor k) in ascending EAS, distinct speeds: k linear in EAS between them
    /// and held beyond; one point: k at every speed.
    pub points: Vec<(f64, f64)>,
}

impl BankFactor {
    /// k at EAS `v_eas_mps`: linear between the points, held beyond the slowest and the fastest.
    fn at(&self, v_eas_mps: f64) -> f64 {
        let (first, last) = match (self.points.first(), self.points.last()) {
            (Some(f), Some(l)) => (*f, *l),
            _ => return 1.0,
        };
        if self.points.len() == 1 || v_eas_mps.is_nan() || v_eas_mps <= first.0 {
            return first.1;
        }
        for w in self.points.windows(2) {
            let ((v0, k0), (v1, k1)) = (w[0], w[1]);
            if v_eas_mps <= v1 {
                return k0 + (k1 - k0) * (v_eas_mps - v0) / (v1 - v0);
            }
        }
        last.1
    }
}

/// The factors k(φ, V) at the banks of a sweep: 1 wings level, linear in bank between the banks,
/// the last bank's factor beyond it; at each bank linear in EAS between its speeds (method
/// §14.17, eq 102).
#[derive(Debug, Clone, PartialEq)]
pub struct TurnSinkCorrection {
    /// Ascending distinct banks, factors finite and > 0.
    banks: Vec<BankFactor>,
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
    /// The correction through `(bank_rad, factor)` points (any order; banks distinct): one factor
    /// per bank at every speed.
    pub fn new(points: &[(f64, f64)]) -> Result<Self, TurnSinkError> {
        let pts: Vec<(f64, Option<f64>, f64)> = points.iter().map(|&(b, k)| (b, None, k)).collect();
        Self::with_speeds(&pts)
    }

    /// The correction through `(bank_rad, EAS, factor)` points (any order): the points of one bank
    /// are its factors at distinct speeds; a bank given without a speed has one factor, and then
    /// only that one point.
    pub fn with_speeds(points: &[(f64, Option<f64>, f64)]) -> Result<Self, TurnSinkError> {
        for &(bank, v, k) in points {
            if !(bank.is_finite() && bank > 0.0 && bank <= MAX_BANK_RAD) {
                return Err(OutOfRange {
                    field: "turn_sink bank",
                    value: bank,
                    allowed: "in (0°, 75°]",
                }
                .into());
            }
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(OutOfRange {
                        field: "turn_sink speed",
                        value: v,
                        allowed: "finite and > 0 m/s EAS",
                    }
                    .into());
                }
            }
            OutOfRange::positive("turn_sink factor", k)?;
        }
        let mut pts = points.to_vec();
        pts.sort_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then(a.1.unwrap_or(0.0).total_cmp(&b.1.unwrap_or(0.0)))
        });
        let mut banks: Vec<(BankFactor, bool)> = Vec::new();
        for (bank, v, k) in pts {
            match banks.last_mut() {
                Some((b, timed)) if bank - b.bank_rad < SAME_BANK_RAD => {
                    let last_v = b.points.last().map_or(0.0, |p| p.0);
                    if !*timed || v.is_none() || v.is_some_and(|v| v - last_v < 1e-9) {
                        return Err(OutOfRange {
                            field: "turn_sink banks",
                            value: bank.to_degrees(),
                            allowed: "each bank once, or once per distinct speed",
                        }
                        .into());
                    }
                    b.points.push((v.unwrap_or(0.0), k));
                }
                _ => banks.push((
                    BankFactor {
                        bank_rad: bank,
                        points: vec![(v.unwrap_or(0.0), k)],
                    },
                    v.is_some(),
                )),
            }
        }
        if banks.is_empty() {
            return Err(OutOfRange {
                field: "turn_sink banks",
                value: 0.0,
                allowed: "at least one bank",
            }
            .into());
        }
        Ok(TurnSinkCorrection {
            banks: banks.into_iter().map(|(b, _)| b).collect(),
        })
    }

    /// The banks and their factors, ascending bank.
    pub fn banks(&self) -> &[BankFactor] {
        &self.banks
    }

    /// k at load factor `n` = sec φ and EAS `v_eas_mps`: 1 for n ≤ 1, linear in φ from (0, 1)
    /// through the banks' factors at that speed, the last bank's beyond it (method §14.17,
    /// eqs 88, 102).
    pub fn factor(&self, n: f64, v_eas_mps: f64) -> f64 {
        if n.is_nan() || n <= 1.0 {
            return 1.0;
        }
        let bank = (1.0 / n).acos();
        let mut prev = (0.0, 1.0);
        for b in &self.banks {
            let k = b.at(v_eas_mps);
            if bank <= b.bank_rad {
                return prev.1 + (k - prev.1) * (bank - prev.0) / (b.bank_rad - prev.0);
            }
            prev = (b.bank_rad, k);
        }
        prev.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    #[test]
    fn the_factor_is_one_wings_level_linear_in_bank_and_held_beyond() {
        let c = TurnSinkCorrection::new(&[(deg(45.0), 1.02), (deg(30.0), 1.01)]).unwrap();
        assert_eq!(c.factor(1.0, 50.0), 1.0);
        // 15° is half way to the first bank (30°): 1.005; 37.5° half way between: 1.015; at any speed.
        for v in [40.0, 50.0, 70.0] {
            assert!((c.factor(1.0 / deg(15.0).cos(), v) - 1.005).abs() < 1e-12);
            assert!((c.factor(1.0 / deg(37.5).cos(), v) - 1.015).abs() < 1e-12);
            assert!((c.factor(1.0 / deg(60.0).cos(), v) - 1.02).abs() < 1e-12);
        }
        assert!(TurnSinkCorrection::new(&[]).is_err());
        assert!(TurnSinkCorrection::new(&[(deg(30.0), 1.0), (deg(30.0), 1.1)]).is_err());
        assert!(TurnSinkCorrection::new(&[(deg(30.0), -1.0)]).is_err());
    }
}
