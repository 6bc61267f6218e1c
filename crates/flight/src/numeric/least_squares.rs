//! Linear least squares by Householder QR (nalgebra): the x minimising ‖A x − y‖₂ from A = QR,
//! R x = Qᵀy, without forming the normal equations AᵀA x = Aᵀy, whose condition number is the
//! square of A's (Golub & Van Loan, Matrix Computations, §5.3), so a fit over a narrow speed span
//! keeps twice the digits.

use nalgebra::{DMatrix, DVector};

/// A column whose QR diagonal |r_kk| is below this fraction of its norm lies, to ten digits, in
/// the span of the columns before it: the design is taken as rank-deficient.
const RANK_TOLERANCE: f64 = 1e-10;

/// The coefficients x minimising Σᵢ (yᵢ − Σₖ aᵢₖ xₖ)² over `rows` of `([aᵢ₀ … aᵢ₍ₙ₋₁₎], yᵢ)`.
/// `None` with fewer rows than unknowns, a non-finite entry, or columns dependent to within
/// [`RANK_TOLERANCE`] (the minimiser is then not unique).
pub(crate) fn least_squares<const N: usize>(rows: &[([f64; N], f64)]) -> Option<[f64; N]> {
    if N == 0 || rows.len() < N {
        return None;
    }
    let finite = rows
        .iter()
        .all(|(a, y)| y.is_finite() && a.iter().all(|x| x.is_finite()));
    if !finite {
        return None;
    }
    let design = DMatrix::from_fn(rows.len(), N, |i, k| rows[i].0[k]);
    let norms: Vec<f64> = (0..N).map(|k| design.column(k).norm()).collect();
    let mut rhs = DVector::from_iterator(rows.len(), rows.iter().map(|(_, y)| *y));
    let qr = design.qr();
    let r = qr.r();
    let independent = (0..N).all(|k| r[(k, k)].abs() > RANK_TOLERANCE * norms[k]);
    if !independent {
        return None;
    }
    qr.q_tr_mul(&mut rhs);
    let x = r.solve_upper_triangular(&rhs.rows(0, N))?;
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(x.iter()) {
        *o = *v;
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_square_system_exactly() {
        // 2x + y = 5, x − y = 1 ⇒ x = 2, y = 1.
        let x = least_squares(&[([2.0, 1.0], 5.0), ([1.0, -1.0], 1.0)]).unwrap();
        assert!(
            (x[0] - 2.0).abs() < 1e-15 && (x[1] - 1.0).abs() < 1e-15,
            "{x:?}"
        );
    }

    #[test]
    fn fits_a_line_through_scattered_points() {
        // y ≈ c + m t at t = 0, 1, 2, 3 with y = 1, 2, 2, 4: by hand the normal equations are
        // 4c + 6m = 9, 6c + 14m = 18 ⇒ m = 0.9, c = 0.9.
        let rows: Vec<([f64; 2], f64)> = [1.0, 2.0, 2.0, 4.0]
            .iter()
            .enumerate()
            .map(|(t, &y)| ([1.0, t as f64], y))
            .collect();
        let x = least_squares(&rows).unwrap();
        assert!(
            (x[0] - 0.9).abs() < 1e-14 && (x[1] - 0.9).abs() < 1e-14,
            "{x:?}"
        );
    }

    #[test]
    fn rank_deficient_or_short_or_non_finite_designs_have_no_answer() {
        assert!(least_squares(&[([1.0, 2.0], 1.0), ([2.0, 4.0], 2.0)]).is_none());
        assert!(least_squares(&[([1.0, 2.0], 1.0)]).is_none());
        assert!(least_squares(&[([1.0, 0.0], f64::NAN), ([0.0, 1.0], 1.0)]).is_none());
        assert!(least_squares::<1>(&[([0.0], 1.0)]).is_none());
    }
}
