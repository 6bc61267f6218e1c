//! A measured sink polar: shape-preserving (Fritsch–Carlson PCHIP) interpolation of sink against EAS
//! (method §2).
//!
//! PCHIP keeps the data's shape: monotone between monotone points and flat at a local extremum, so
//! there are no wiggles (no spurious minima) between points, which a cubic spline can produce.

use crate::aero::polar_error::PolarError;
use crate::numeric::out_of_range::OutOfRange;

/// Fewest points accepted for a measured polar.
pub const MIN_POINTS: usize = 3;

/// Sink against EAS through measured points, 1 g (n = 1).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MeasuredPolar {
    v_eas_mps: Vec<f64>,
    sink_mps: Vec<f64>,
    /// PCHIP derivatives dVs/dV at the points.
    slopes: Vec<f64>,
}

impl MeasuredPolar {
    /// Validate `points` (≥ 3, finite, positive, distinct speeds; any order) and build the interpolant.
    pub(crate) fn new(points: &[(f64, f64)]) -> Result<MeasuredPolar, PolarError> {
        if points.len() < MIN_POINTS {
            return Err(PolarError::OutOfRange(OutOfRange {
                field: "points",
                value: points.len() as f64,
                allowed: "at least 3 (v_eas_mps, sink_mps) points",
            }));
        }
        for &(v, s) in points {
            OutOfRange::positive("points v_eas_mps", v)?;
            OutOfRange::positive("points sink_mps", s)?;
        }
        let mut sorted = points.to_vec();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let Some(w) = sorted.windows(2).find(|w| w[1].0 <= w[0].0) {
            return Err(PolarError::OutOfRange(OutOfRange {
                field: "points v_eas_mps",
                value: w[1].0,
                allowed: "distinct speeds (fit repeated samples with `polar fit` first)",
            }));
        }
        let (v_eas_mps, sink_mps): (Vec<f64>, Vec<f64>) = sorted.into_iter().unzip();
        let slopes = pchip_slopes(&v_eas_mps, &sink_mps);
        Ok(MeasuredPolar {
            v_eas_mps,
            sink_mps,
            slopes,
        })
    }

    /// Lowest and highest measured speed (m/s EAS).
    pub(crate) fn speed_span(&self) -> (f64, f64) {
        (self.v_eas_mps[0], self.v_eas_mps[self.v_eas_mps.len() - 1])
    }

    /// The points, ascending in speed.
    pub(crate) fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.v_eas_mps
            .iter()
            .copied()
            .zip(self.sink_mps.iter().copied())
    }

    /// 1-g sink at `v_eas_mps`: the PCHIP Hermite cubic inside the points, the end tangent outside
    /// (C¹; the model itself never picks speeds outside the points).
    pub(crate) fn sink_1g(&self, v_eas_mps: f64) -> f64 {
        let v = &self.v_eas_mps;
        let last = v.len() - 1;
        if v_eas_mps <= v[0] {
            return self.sink_mps[0] + self.slopes[0] * (v_eas_mps - v[0]);
        }
        if v_eas_mps >= v[last] {
            return self.sink_mps[last] + self.slopes[last] * (v_eas_mps - v[last]);
        }
        let k = v.partition_point(|&x| x <= v_eas_mps) - 1;
        let h = v[k + 1] - v[k];
        let t = (v_eas_mps - v[k]) / h;
        let (t2, t3) = (t * t, t * t * t);
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        h00 * self.sink_mps[k]
            + h10 * h * self.slopes[k]
            + h01 * self.sink_mps[k + 1]
            + h11 * h * self.slopes[k + 1]
    }

    /// The same points with every sink multiplied by `factor`.
    pub(crate) fn scaled(&self, factor: f64) -> MeasuredPolar {
        MeasuredPolar {
            v_eas_mps: self.v_eas_mps.clone(),
            sink_mps: self.sink_mps.iter().map(|s| s * factor).collect(),
            slopes: self.slopes.iter().map(|s| s * factor).collect(),
        }
    }
}

/// Fritsch–Carlson monotone derivatives (Fritsch & Carlson 1980; the weighted harmonic mean of
/// Fritsch & Butland 1984 inside, the shape-preserving three-point formula at the ends, as SciPy's
/// `PchipInterpolator`): zero at a local extremum of the data, so the cubic never overshoots.
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let mut m = vec![0.0; n];
    for k in 1..n - 1 {
        if d[k - 1] * d[k] > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            m[k] = (w1 + w2) / (w1 / d[k - 1] + w2 / d[k]);
        }
    }
    let edge = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let m = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if m * d0 <= 0.0 {
            0.0
        } else if d0 * d1 < 0.0 && m.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            m
        }
    };
    if n == 2 {
        m[0] = d[0];
        m[1] = d[0];
    } else {
        m[0] = edge(h[0], h[1], d[0], d[1]);
        m[n - 1] = edge(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-parabolic polar: the C182 parabola plus a quartic bump, Vs = aV³ + b/V + c(V − V0)⁴.
    pub(crate) fn bumpy(v: f64) -> f64 {
        1.758145e-5 * v.powi(3) + 79.5104 / v + 2e-6 * (v - 40.0).powi(4)
    }

    #[test]
    fn interpolates_through_the_points() {
        let pts: Vec<(f64, f64)> = [30.0, 37.0, 45.0, 52.0, 61.0, 75.0]
            .iter()
            .map(|&v| (v, bumpy(v)))
            .collect();
        let m = MeasuredPolar::new(&pts).unwrap();
        for &(v, s) in &pts {
            assert!((m.sink_1g(v) - s).abs() < 1e-12);
        }
    }

    #[test]
    fn no_overshoot_between_points() {
        // Uneven spacing and a sharp minimum: each interval stays within its end values, and the
        // interpolant is monotone where the data are.
        let speeds = [
            28.0, 30.0, 34.0, 36.0, 38.5, 45.0, 47.0, 60.0, 62.0, 80.0, 90.0,
        ];
        let pts: Vec<(f64, f64)> = speeds.iter().map(|&v| (v, bumpy(v))).collect();
        let m = MeasuredPolar::new(&pts).unwrap();
        for w in pts.windows(2) {
            let (lo, hi) = (w[0].1.min(w[1].1), w[0].1.max(w[1].1));
            let rising = w[1].1 > w[0].1;
            let mut prev = w[0].1;
            for i in 1..=200 {
                let v = w[0].0 + (w[1].0 - w[0].0) * f64::from(i) / 200.0;
                let s = m.sink_1g(v);
                assert!(
                    s >= lo - 1e-12 && s <= hi + 1e-12,
                    "overshoot at {v}: {s} not in [{lo}, {hi}]"
                );
                assert!(
                    if rising {
                        s >= prev - 1e-12
                    } else {
                        s <= prev + 1e-12
                    },
                    "wiggle at {v}"
                );
                prev = s;
            }
        }
    }

    #[test]
    fn slopes_are_zero_at_a_data_extremum() {
        let pts = [(20.0, 1.0), (25.0, 0.7), (30.0, 0.9), (40.0, 1.5)];
        let m = MeasuredPolar::new(&pts).unwrap();
        assert_eq!(m.slopes[1], 0.0);
    }

    #[test]
    fn bad_points_name_the_field() {
        let err = MeasuredPolar::new(&[(30.0, 1.0), (40.0, 1.2)]).unwrap_err();
        assert!(err.to_string().starts_with("points = 2"), "{err}");
        let err = MeasuredPolar::new(&[(30.0, 1.0), (f64::NAN, 1.2), (50.0, 2.0)]).unwrap_err();
        assert!(
            err.to_string().starts_with("points v_eas_mps = NaN"),
            "{err}"
        );
        let err = MeasuredPolar::new(&[(30.0, 1.0), (40.0, -1.2), (50.0, 2.0)]).unwrap_err();
        assert!(err.to_string().starts_with("points sink_mps"), "{err}");
        let err = MeasuredPolar::new(&[(30.0, 1.0), (40.0, 1.2), (40.0, 2.0)]).unwrap_err();
        assert!(err.to_string().contains("distinct"), "{err}");
    }
}
