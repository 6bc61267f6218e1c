//! Brent's bounded scalar minimisation (golden section with parabolic steps), used for best glide and
//! speed to fly on polars without a closed form (method §14.2).

/// Golden-section fraction (3 − √5)/2.
const GOLDEN: f64 = 0.381_966_011_250_105_1;

/// Minimise `f` on `[lo, hi]` to an abscissa tolerance of `x_tol` (plus √ε relative);
/// returns `(x_min, f(x_min))`. `f` must be finite on the interval; a NaN value is treated as +∞.
///
/// Brent (1973), "Algorithms for Minimization without Derivatives", ch. 5 (`fmin`).
pub(crate) fn minimize(f: impl Fn(f64) -> f64, lo: f64, hi: f64, x_tol: f64) -> (f64, f64) {
    let eval = |x: f64| {
        let y = f(x);
        if y.is_nan() {
            f64::INFINITY
        } else {
            y
        }
    };
    let sqrt_eps = f64::EPSILON.sqrt();
    let (mut a, mut b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let mut x = a + GOLDEN * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = eval(x);
    let (mut fw, mut fv) = (fx, fx);
    let mut d: f64 = 0.0;
    let mut e: f64 = 0.0;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let tol = sqrt_eps * x.abs() + x_tol / 3.0;
        let t2 = 2.0 * tol;
        if (x - m).abs() <= t2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol {
            // Fit a parabola through x, w, v.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let r = e;
            e = d;
            if p.abs() < (0.5 * q * r).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < t2 || b - u < t2 {
                    d = if x < m { tol } else { -tol };
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLDEN * e;
        }
        let u = if d.abs() >= tol {
            x + d
        } else if d > 0.0 {
            x + tol
        } else {
            x - tol
        };
        let fu = eval(u);
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    // The ends are candidates too: the minimum of a monotone function sits on the boundary.
    let (flo, fhi) = (eval(lo), eval(hi));
    if flo < fx && flo <= fhi {
        (lo, flo)
    } else if fhi < fx {
        (hi, fhi)
    } else {
        (x, fx)
    }
}

/// Minimise `f` on `[lo, hi]` when it may have several local minima: sample `samples` + 1 evenly spaced
/// points, then run [`minimize`] on the two intervals around the best sample (method §14.2).
pub(crate) fn minimize_scanned(
    f: impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    samples: usize,
    x_tol: f64,
) -> (f64, f64) {
    let n = samples.max(2);
    let step = (hi - lo) / n as f64;
    let best = (0..=n)
        .map(|i| (i, f(lo + step * i as f64)))
        .filter(|(_, y)| !y.is_nan())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(i, _)| i);
    let a = lo + step * best.saturating_sub(1) as f64;
    let b = (lo + step * (best + 1) as f64).min(hi);
    minimize(f, a, b, x_tol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_interior_minimum_of_a_quartic() {
        // (x − 1.3)^4 + 0.5(x − 1.3)^2 has its minimum at 1.3.
        let (x, fx) = minimize(
            |x| (x - 1.3f64).powi(4) + 0.5 * (x - 1.3f64).powi(2),
            -4.0,
            7.0,
            1e-12,
        );
        assert!((x - 1.3).abs() < 1e-7, "x = {x}");
        assert!(fx.abs() < 1e-13);
    }

    #[test]
    fn scan_finds_the_global_of_two_minima() {
        // Local minimum near 1 (value 0.5), global near 4 (value 0).
        let f = |x: f64| ((x - 1.0).powi(2) + 0.5).min((x - 4.0).powi(2));
        let (x, _) = minimize_scanned(f, 0.0, 5.0, 32, 1e-12);
        assert!((x - 4.0).abs() < 1e-7, "x = {x}");
    }

    #[test]
    fn finds_boundary_minimum_of_a_monotone_function() {
        let (x, _) = minimize(|x| x, 2.0, 5.0, 1e-12);
        assert_eq!(x, 2.0);
        let (x, _) = minimize(|x| -x, 2.0, 5.0, 1e-12);
        assert_eq!(x, 5.0);
    }

    #[test]
    fn minimum_of_v_cubed_plus_b_over_v_matches_closed_form() {
        // Vs/V = A V² + B/V² has its minimum at (B/A)^{1/4} (method §3).
        let (a, b) = (1.758145e-5, 79.5104);
        let (x, _) = minimize(|v| a * v * v + b / (v * v), 20.0, 90.0, 1e-10);
        let exact: f64 = (b / a).powf(0.25);
        assert!((x - exact).abs() / exact < 1e-7, "x = {x}");
    }
}
