//! The parabolic polar form Vs = aV³ + b/V (method §2) fitted to points: the least-squares
//! parabola through a measured polar or flight-test samples, and how well it fits.

/// The least-squares parabola Vs = aV³ + b/V through a polar and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParabolicFit {
    /// Coefficient a = A (s²/m²).
    pub a: f64,
    /// Coefficient b = B (m²/s²).
    pub b: f64,
    /// Root-mean-square sink residual of the fit (m/s); 0 for a parabolic polar.
    pub rms_mps: f64,
}

/// Least-squares parabola through `(v_eas_mps, sink_mps)` points: the (a, b) minimising
/// Σ(sink − aV³ − b/V)² (linear least squares, 2×2 normal equations) and its rms residual.
/// `None` with fewer than two distinct speeds (the normal matrix is singular).
pub fn least_squares_parabola(points: &[(f64, f64)]) -> Option<ParabolicFit> {
    let (mut s66, mut s22, mut sm2, mut r3, mut rm1) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(v, s) in points {
        let v3 = v * v * v;
        s66 += v3 * v3;
        s22 += v * v;
        sm2 += 1.0 / (v * v);
        r3 += s * v3;
        rm1 += s / v;
    }
    let det = s66 * sm2 - s22 * s22;
    if !(det.is_finite() && det > 1e-12 * s66 * sm2) {
        return None;
    }
    let a = (r3 * sm2 - rm1 * s22) / det;
    let b = (s66 * rm1 - s22 * r3) / det;
    let sse: f64 = points
        .iter()
        .map(|&(v, s)| (s - a * v * v * v - b / v).powi(2))
        .sum();
    Some(ParabolicFit {
        a,
        b,
        rms_mps: (sse / points.len() as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_squares_recovers_an_exact_parabola() {
        let (a, b) = (1.758145e-5, 79.5104);
        let pts: Vec<(f64, f64)> = (0..12)
            .map(|i| 30.0 + 5.0 * f64::from(i))
            .map(|v| (v, a * v.powi(3) + b / v))
            .collect();
        let fit = least_squares_parabola(&pts).unwrap();
        assert!(((fit.a - a) / a).abs() < 1e-9 && ((fit.b - b) / b).abs() < 1e-9);
        assert!(fit.rms_mps < 1e-10);
    }

    #[test]
    fn least_squares_matches_a_hand_solved_case() {
        // Two points determine the parabola exactly: a + b = 2 (V = 1) and 8a + b/2 = 5 (V = 2)
        // ⇒ 7.5a = 4, a = 8/15, b = 22/15.
        let fit = least_squares_parabola(&[(1.0, 2.0), (2.0, 5.0)]).unwrap();
        assert!((fit.a - 8.0 / 15.0).abs() < 1e-12, "{fit:?}");
        assert!((fit.b - 22.0 / 15.0).abs() < 1e-12);
        assert!(least_squares_parabola(&[(3.0, 1.0), (3.0, 1.1)]).is_none());
    }
}
