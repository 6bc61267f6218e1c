//! The parabolic polar form Vs = aV³ + b/V (method §2) fitted to points: the least-squares
//! parabola through a measured polar or flight-test samples, and how well it fits.

use crate::numeric::least_squares::least_squares;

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
/// Σ(sink − aV³ − b/V)² (linear least squares, solved by QR) and its rms residual.
/// `None` with fewer than two distinct speeds (the columns V³ and 1/V are then dependent).
pub fn least_squares_parabola(points: &[(f64, f64)]) -> Option<ParabolicFit> {
    let rows: Vec<([f64; 2], f64)> = points
        .iter()
        .map(|&(v, s)| ([v * v * v, 1.0 / v], s))
        .collect();
    let [a, b] = least_squares(&rows)?;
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

    #[test]
    fn least_squares_matches_a_hand_solved_overdetermined_case() {
        // At V = 1, 2, 3 the columns are V³ = (1, 8, 27) and 1/V = (1, 1/2, 1/3); their cross
        // product ×6, e = (−65, 160, −45), is orthogonal to both. Sinks = 2V³ + 3/V + 0.01 e then
        // have the least-squares solution a = 2, b = 3 exactly, residual 0.01 e, so
        // rms = 0.01 √(65² + 160² + 45²) / √3 = 0.01 √(31850 / 3).
        let e = [-65.0, 160.0, -45.0];
        let pts: Vec<(f64, f64)> = [1.0, 2.0, 3.0]
            .iter()
            .zip(e)
            .map(|(&v, e): (&f64, f64)| (v, 2.0 * v.powi(3) + 3.0 / v + 0.01 * e))
            .collect();
        let fit = least_squares_parabola(&pts).unwrap();
        assert!(
            (fit.a - 2.0).abs() < 1e-13 && (fit.b - 3.0).abs() < 1e-13,
            "{fit:?}"
        );
        assert!((fit.rms_mps - 0.01 * (31850.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn least_squares_keeps_its_digits_over_a_narrow_speed_span() {
        // Eleven points of an exact parabola within 0.01 m/s of 50 m/s: V³ and 1/V are nearly
        // parallel there (sin of their angle ≈ 4 × std((V − 50)/50) ≈ 2.5e-4, so cond(A) ≈ 4e3
        // after column scaling). The 2×2 normal equations, conditioned as cond(A)², lose about
        // seven digits (4e-9 measured); the QR solve about four (2e-13).
        let (a, b) = (1.758145e-5, 79.5104);
        let pts: Vec<(f64, f64)> = (0..=10)
            .map(|i| 50.0 + 0.001 * f64::from(i))
            .map(|v| (v, a * v.powi(3) + b / v))
            .collect();
        let fit = least_squares_parabola(&pts).unwrap();
        let qr_error = ((fit.a - a) / a).abs().max(((fit.b - b) / b).abs());
        // The same fit by the normal equations and Cramer's rule.
        let (mut s66, mut s22, mut sm2, mut r3, mut rm1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(v, s) in &pts {
            let v3 = v * v * v;
            s66 += v3 * v3;
            s22 += v * v;
            sm2 += 1.0 / (v * v);
            r3 += s * v3;
            rm1 += s / v;
        }
        let det = s66 * sm2 - s22 * s22;
        let normal_a = (r3 * sm2 - rm1 * s22) / det;
        let normal_b = (s66 * rm1 - s22 * r3) / det;
        let normal_error = ((normal_a - a) / a).abs().max(((normal_b - b) / b).abs());
        assert!(qr_error < 1e-11, "QR: {qr_error:e}");
        assert!(normal_error > 1e-10, "normal equations: {normal_error:e}");
    }
}
