//! Gauss–Legendre quadrature rules (exact for polynomials of degree 2N − 1), used for altitude
//! integrals of straight glides (method §6 generalised) and the phase-1 position of roll-rate turns
//! (method §7).

/// Positive abscissae and weights of the 8-point rule on [−1, 1] (the rule is symmetric).
pub(crate) const GL8: [(f64, f64); 4] = [
    (1.834_346_424_956_497_8e-1, 3.626_837_833_783_616_6e-1),
    (5.255_324_099_163_29e-1, 3.137_066_458_778_869e-1),
    (7.966_664_774_136_267e-1, 2.223_810_344_533_744_3e-1),
    (9.602_898_564_975_362e-1, 1.012_285_362_903_770_6e-1),
];

/// Positive abscissae and weights of the 16-point rule on [−1, 1] (the rule is symmetric).
pub(crate) const GL16: [(f64, f64); 8] = [
    (9.501_250_983_763_744e-2, 1.894_506_104_550_686_4e-1),
    (2.816_035_507_792_589e-1, 1.826_034_150_449_236_4e-1),
    (4.580_167_776_572_274e-1, 1.691_565_193_950_026_5e-1),
    (6.178_762_444_026_438e-1, 1.495_959_888_165_767e-1),
    (7.554_044_083_550_03e-1, 1.246_289_712_555_340_7e-1),
    (8.656_312_023_878_318e-1, 9.515_851_168_249_26e-2),
    (9.445_750_230_732_326e-1, 6.225_352_393_864_746e-2),
    (9.894_009_349_916_499e-1, 2.715_245_941_175_417_6e-2),
];

/// The nodes `x` and scaled weights `w` of `rule` mapped onto `[a, b]`: ∫ₐᵇ f ≈ Σ w f(x).
pub(crate) fn nodes(rule: &[(f64, f64)], a: f64, b: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
    let mid = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    rule.iter()
        .flat_map(move |&(x, w)| [(mid - half * x, half * w), (mid + half * x, half * w)])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(rule: &[(f64, f64)], f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        nodes(rule, a, b).map(|(x, w)| w * f(x)).sum()
    }

    #[test]
    fn weights_sum_to_interval_length() {
        assert!((integrate(&GL8, |_| 1.0, 2.0, 5.0) - 3.0).abs() < 1e-14);
        assert!((integrate(&GL16, |_| 1.0, -1.0, 1.0) - 2.0).abs() < 1e-14);
    }

    #[test]
    fn exact_for_highest_degree_polynomial() {
        // ∫₀¹ x^15 dx = 1/16 (8 points), ∫₀¹ x^31 dx = 1/32 (16 points).
        assert!((integrate(&GL8, |x| x.powi(15), 0.0, 1.0) - 1.0 / 16.0).abs() < 1e-14);
        assert!((integrate(&GL16, |x| x.powi(31), 0.0, 1.0) - 1.0 / 32.0).abs() < 1e-14);
    }

    #[test]
    fn integrates_a_smooth_function() {
        let exact = 1.0 - 1f64.cos();
        assert!((integrate(&GL8, f64::sin, 0.0, 1.0) - exact).abs() < 1e-15);
    }
}
