//! Brent's method for a bracketed root of a scalar function (Brent 1973, ch. 4): inverse
//! quadratic interpolation and secant steps, falling back to bisection, so it never leaves the
//! bracket and converges superlinearly on smooth functions. Used by the target-directed
//! reachability test (method §11: scan, then refine).

/// A root of `f` in `[lo, hi]` to `x_tol`, given `f(lo)` and `f(hi)` of opposite signs (or one
/// of them zero). Errors of `f` are passed through. Refines the method §11 1° scan.
pub fn brent_root<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    lo: f64,
    hi: f64,
    f_lo: f64,
    f_hi: f64,
    x_tol: f64,
) -> Result<f64, E> {
    let (mut a, mut b, mut fa, mut fb) = (lo, hi, f_lo, f_hi);
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..100 {
        if fb.signum() == fc.signum() {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * x_tol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Ok(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b)?;
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_cube_root_of_two() {
        let f = |x: f64| Ok::<_, ()>(x * x * x - 2.0);
        let r = brent_root(f, 0.0, 2.0, -2.0, 6.0, 1e-12).unwrap();
        assert!((r - 2f64.cbrt()).abs() < 1e-11, "{r}");
    }

    #[test]
    fn finds_root_of_cosine_and_passes_errors() {
        let r = brent_root(
            |x: f64| Ok::<_, ()>(x.cos()),
            1.0,
            2.0,
            1f64.cos(),
            2f64.cos(),
            1e-12,
        );
        assert!((r.unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-11);
        let e = brent_root(|_| Err("boom"), 0.0, 1.0, -1.0, 1.0, 1e-9);
        assert_eq!(e, Err("boom"));
    }
}
