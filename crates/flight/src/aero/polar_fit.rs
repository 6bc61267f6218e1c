//! Robust identification of a measured polar from noisy `(v_eas_mps, sink_mps)` samples
//! (method §2): flight logs have uneven and repeated speeds, scatter and outliers.
//!
//! 1. Bin the samples by speed (the bins' mean speeds are where the clean points go); a bin's
//!    median sink is its robust location.
//! 2. Smooth: local quadratic regression (tricube LOESS) at each bin speed — of the bin medians on
//!    the first pass, of the kept samples afterwards — pooling scatter across neighbouring speeds.
//! 3. Shape: project the smoothed values onto convex sequences (weighted least squares subject to
//!    non-negative second divided differences, Hildreth's dual coordinate ascent): one minimum, no
//!    wiggles.
//! 4. Outliers: residuals of every sample against that curve give a robust scale
//!    σ̂ = 1.4826·median|r| (MAD); samples beyond max(`reject_sigmas`·σ̂, `min_reject_mps`) are
//!    dropped, and 2–4 repeat until the kept set settles.
//!
//! The clean points are the fitted curve at the bin speeds, ready for [`Polar::measured`]; the
//! least-squares parabola of the kept samples and its rms are reported beside them.

use crate::aero::parabola::{least_squares_parabola, ParabolicFit};
use crate::aero::polar::{Polar, SpeedLimits};
use crate::aero::polar_error::PolarError;
use crate::numeric::least_squares::least_squares;
use thiserror::Error;

/// Consistency factor of the MAD for a normal distribution.
const MAD_TO_SIGMA: f64 = 1.4826;

/// Outer reject-and-refit passes at most.
const MAX_PASSES: usize = 10;

/// Settings of the identification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarFitOptions {
    /// Width of a speed bin (m/s EAS).
    pub bin_width_mps: f64,
    /// Samples farther than this many robust standard deviations from the fitted curve are outliers.
    pub reject_sigmas: f64,
    /// ... but never closer than this to it (m/s): the floor for nearly noise-free data.
    pub min_reject_mps: f64,
    /// Half-width of the local-regression window as a fraction of the speed span.
    pub smoothing_fraction: f64,
}

impl Default for PolarFitOptions {
    /// 1 m/s bins, reject beyond max(3.5 σ̂, 0.05 m/s), window half-width 25 % of the span
    /// (over 30 seeds of the test case, 600 samples at σ = 0.1 m/s with 5 % outliers, the worst V_io
    /// error is 5.7 % at 10 %, 2.1 % at 20 %, 1.7 % at 25 % and 1.9 % at 35 %: variance against bias).
    fn default() -> Self {
        PolarFitOptions {
            bin_width_mps: 1.0,
            reject_sigmas: 3.5,
            min_reject_mps: 0.05,
            smoothing_fraction: 0.25,
        }
    }
}

/// The identified polar.
#[derive(Debug, Clone, PartialEq)]
pub struct PolarFitResult {
    /// Clean `(v_eas_mps, sink_mps)` points (ascending speed) for [`Polar::measured`].
    pub points: Vec<(f64, f64)>,
    /// Least-squares parabola Vs = aV³ + b/V of the kept samples and its rms residual.
    pub parabola: ParabolicFit,
    /// Robust scatter of the kept samples about the fitted curve, 1.4826·MAD (m/s).
    pub noise_mps: f64,
    /// Samples kept.
    pub samples_used: usize,
    /// Samples rejected as outliers.
    pub samples_rejected: usize,
}

impl PolarFitResult {
    /// The measured polar through the clean points, with `limits`.
    pub fn polar(&self, limits: SpeedLimits) -> Result<Polar, PolarError> {
        Polar::measured(&self.points, limits)
    }
}

/// Why no polar could be identified.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PolarFitError {
    /// A scalar input outside its allowed range (NaN and ±∞ included).
    #[error("{field} = {value} is out of range: must be {allowed}")]
    OutOfRange {
        /// The offending field (with the sample index for samples).
        field: String,
        /// Its value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The samples span too few speed bins to define a polar.
    #[error(
        "samples fill {bins} speed bins of {bin_width_mps} m/s: need at least 3 distinct bins"
    )]
    TooFewBins {
        /// Bins with samples.
        bins: usize,
        /// The bin width used (m/s).
        bin_width_mps: f64,
    },
}

/// Identify a measured polar from `samples` of `(v_eas_mps, sink_mps)` (see the module doc).
pub fn fit_polar(
    samples: &[(f64, f64)],
    options: &PolarFitOptions,
) -> Result<PolarFitResult, PolarFitError> {
    check(options, samples)?;
    let mut sorted = samples.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut kept = vec![true; sorted.len()];
    let too_few = |bins: usize| PolarFitError::TooFewBins {
        bins,
        bin_width_mps: options.bin_width_mps,
    };

    // Pass 0 smooths the bin medians (robust while outliers are in); later passes the kept samples.
    let mut bins = bin(&sorted, &kept, options.bin_width_mps);
    if bins.len() < 3 {
        return Err(too_few(bins.len()));
    }
    let medians: Vec<(f64, f64, f64)> = bins
        .iter()
        .map(|b| (b.v_mps, b.sink_mps, b.weight))
        .collect();
    let mut curve = fit_curve(&bins, &medians, options);
    let mut noise = 0.0;
    for _ in 0..MAX_PASSES {
        let residuals: Vec<f64> = sorted
            .iter()
            .map(|&(v, s)| s - interpolate(&bins, &curve, v))
            .collect();
        let mut abs_kept: Vec<f64> = residuals
            .iter()
            .zip(&kept)
            .filter(|(_, &k)| k)
            .map(|(r, _)| r.abs())
            .collect();
        noise = MAD_TO_SIGMA * median(&mut abs_kept);
        let limit = (options.reject_sigmas * noise).max(options.min_reject_mps);
        let next: Vec<bool> = residuals.iter().map(|r| r.abs() <= limit).collect();
        let candidate = bin(&sorted, &next, options.bin_width_mps);
        if candidate.len() < 3 {
            break;
        }
        let settled = next == kept;
        kept = next;
        bins = candidate;
        let data: Vec<(f64, f64, f64)> = sorted
            .iter()
            .zip(&kept)
            .filter(|(_, &k)| k)
            .map(|(&(v, s), _)| (v, s, 1.0))
            .collect();
        curve = fit_curve(&bins, &data, options);
        if settled {
            break;
        }
    }
    let kept_samples: Vec<(f64, f64)> = sorted
        .iter()
        .zip(&kept)
        .filter(|(_, &k)| k)
        .map(|(&p, _)| p)
        .collect();
    let parabola = least_squares_parabola(&kept_samples).ok_or(too_few(bins.len()))?;
    let points = bins
        .iter()
        .zip(&curve)
        .map(|(b, &s)| (b.v_mps, s))
        .collect();
    Ok(PolarFitResult {
        points,
        parabola,
        noise_mps: noise,
        samples_used: kept_samples.len(),
        samples_rejected: sorted.len() - kept_samples.len(),
    })
}

/// The convex smooth curve at the bin speeds: local quadratic regression of `data` (v, sink, weight)
/// with a tricube window of half-width `smoothing_fraction` × span (widened where it holds fewer than
/// three bins), then the convex projection weighted by the bin counts.
fn fit_curve(bins: &[Bin], data: &[(f64, f64, f64)], options: &PolarFitOptions) -> Vec<f64> {
    let span = bins[bins.len() - 1].v_mps - bins[0].v_mps;
    let h0 = (options.smoothing_fraction * span).max(2.0 * options.bin_width_mps);
    let smoothed: Vec<Bin> = bins
        .iter()
        .map(|b| {
            let mut h = h0;
            while bins
                .iter()
                .filter(|o| (o.v_mps - b.v_mps).abs() < h)
                .count()
                < 3
            {
                h *= 1.25;
            }
            Bin {
                sink_mps: local_quadratic(data, b.v_mps, h),
                ..*b
            }
        })
        .collect();
    convex_fit(&smoothed)
}

/// Value at `x0` of the weighted least-squares quadratic through `data` (v, sink, weight) with
/// tricube weights (1 − |u|³)³, u = (v − x0)/h (Cleveland 1979), solved by QR on rows scaled by
/// √weight; the weighted mean where fewer than three distinct speeds carry weight.
fn local_quadratic(data: &[(f64, f64, f64)], x0: f64, h: f64) -> f64 {
    // In powers of d = (v − x0)/h the constant term is the value at x0.
    let rows: Vec<([f64; 3], f64)> = data
        .iter()
        .filter_map(|&(v, s, w)| {
            let d = (v - x0) / h;
            let kernel = (1.0 - d.abs().powi(3)).powi(3) * w;
            (d.abs() < 1.0 && kernel > 0.0).then(|| {
                let r = kernel.sqrt();
                ([r, r * d, r * d * d], r * s)
            })
        })
        .collect();
    if let Some([value, _, _]) = least_squares(&rows) {
        return value;
    }
    let weight: f64 = rows.iter().map(|(a, _)| a[0] * a[0]).sum();
    if weight > 0.0 {
        rows.iter().map(|(a, y)| a[0] * y).sum::<f64>() / weight
    } else {
        f64::NAN
    }
}

fn check(options: &PolarFitOptions, samples: &[(f64, f64)]) -> Result<(), PolarFitError> {
    let bad = |field: String, value: f64, allowed| PolarFitError::OutOfRange {
        field,
        value,
        allowed,
    };
    let w = options.bin_width_mps;
    if !(w.is_finite() && w > 0.0) {
        return Err(bad("bin_width_mps".into(), w, "finite and > 0"));
    }
    let k = options.reject_sigmas;
    if !(k.is_finite() && k >= 1.0) {
        return Err(bad("reject_sigmas".into(), k, "finite and ≥ 1"));
    }
    let m = options.min_reject_mps;
    if !(m.is_finite() && m >= 0.0) {
        return Err(bad("min_reject_mps".into(), m, "finite and ≥ 0"));
    }
    let f = options.smoothing_fraction;
    if !(f.is_finite() && f > 0.0 && f <= 1.0) {
        return Err(bad("smoothing_fraction".into(), f, "in (0, 1]"));
    }
    for (i, &(v, s)) in samples.iter().enumerate() {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!("sample {i} v_eas_mps"), v, "finite and > 0"));
        }
        if !s.is_finite() {
            return Err(bad(format!("sample {i} sink_mps"), s, "finite"));
        }
    }
    Ok(())
}

/// One speed bin: mean speed, sink (median, or the fitted curve), and weight (samples in it).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bin {
    v_mps: f64,
    sink_mps: f64,
    weight: f64,
}

/// Group the kept samples (sorted by speed) into bins of `width` by floor(v / width); each bin's
/// sink is its median.
fn bin(sorted: &[(f64, f64)], kept: &[bool], width: f64) -> Vec<Bin> {
    let mut bins = Vec::new();
    let mut group: Vec<(f64, f64)> = Vec::new();
    let mut current = f64::NAN;
    let mut flush = |group: &mut Vec<(f64, f64)>| {
        if group.is_empty() {
            return;
        }
        let n = group.len() as f64;
        let v_mps = group.iter().map(|p| p.0).sum::<f64>() / n;
        let sink_mps = median(&mut group.iter().map(|p| p.1).collect::<Vec<_>>());
        bins.push(Bin {
            v_mps,
            sink_mps,
            weight: n,
        });
        group.clear();
    };
    for (&(v, s), _) in sorted.iter().zip(kept).filter(|(_, &k)| k) {
        let key = (v / width).floor();
        if key != current {
            flush(&mut group);
            current = key;
        }
        group.push((v, s));
    }
    flush(&mut group);
    bins
}

/// Median of `values` (reorders them); 0 for an empty slice.
fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Weighted least-squares convex fit: minimise Σ wᵢ(fᵢ − yᵢ)² subject to every second divided
/// difference aₖ·f = f₋/h₋ − f(1/h₋ + 1/h₊) + f₊/h₊ ≥ 0. Hildreth (1957) dual coordinate ascent:
/// f = y + W⁻¹Aᵀλ, λ ≥ 0, one constraint at a time until no multiplier moves.
fn convex_fit(bins: &[Bin]) -> Vec<f64> {
    let n = bins.len();
    let mut f: Vec<f64> = bins.iter().map(|b| b.sink_mps).collect();
    if n < 3 {
        return f;
    }
    let coeffs: Vec<[f64; 3]> = (1..n - 1)
        .map(|i| {
            let h0 = bins[i].v_mps - bins[i - 1].v_mps;
            let h1 = bins[i + 1].v_mps - bins[i].v_mps;
            [1.0 / h0, -(1.0 / h0 + 1.0 / h1), 1.0 / h1]
        })
        .collect();
    let denom: Vec<f64> = coeffs
        .iter()
        .enumerate()
        .map(|(k, a)| (0..3).map(|j| a[j] * a[j] / bins[k + j].weight).sum())
        .collect();
    let scale = f.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
    let mut lambda = vec![0.0; n - 2];
    for _ in 0..200_000 {
        let mut moved = 0.0f64;
        for (k, a) in coeffs.iter().enumerate() {
            let value: f64 = (0..3).map(|j| a[j] * f[k + j]).sum();
            let new = (lambda[k] - value / denom[k]).max(0.0);
            let delta = new - lambda[k];
            if delta != 0.0 {
                lambda[k] = new;
                for j in 0..3 {
                    let step = delta * a[j] / bins[k + j].weight;
                    f[k + j] += step;
                    moved = moved.max(step.abs());
                }
            }
        }
        if moved <= 1e-13 * scale {
            break;
        }
    }
    f
}

/// Linear interpolation of the fitted curve at `v` (constant beyond the end bins).
fn interpolate(bins: &[Bin], curve: &[f64], v: f64) -> f64 {
    let i = bins.partition_point(|b| b.v_mps <= v);
    if i == 0 {
        return curve[0];
    }
    if i == bins.len() {
        return curve[bins.len() - 1];
    }
    let (b0, b1) = (bins[i - 1], bins[i]);
    let t = (v - b0.v_mps) / (b1.v_mps - b0.v_mps);
    curve[i - 1] * (1.0 - t) + curve[i] * t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-parabolic light-aircraft polar: Vs = aV³ + b/V + c(V − V0)⁴.
    fn truth(v: f64) -> f64 {
        1.758145e-5 * v.powi(3) + 79.5104 / v + 2e-6 * (v - 40.0).powi(4)
    }

    const LIMITS: SpeedLimits = SpeedLimits {
        stall_eas_mps: 26.0,
        never_exceed_eas_mps: 90.0,
    };

    /// Numerical Recipes' 64-bit LCG: deterministic, no crate.
    struct Lcg(u64);

    impl Lcg {
        fn uniform(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        /// Standard normal by Box–Muller.
        fn normal(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    }

    /// Noisy flight-log-like samples: uneven speeds (denser at low speed), one in ten at exactly
    /// repeated speeds, Gaussian scatter σ = `noise`, and `outlier_fraction` gross errors of ±1–3 m/s.
    fn samples(seed: u64, n: usize, noise: f64, outlier_fraction: f64) -> Vec<(f64, f64)> {
        let mut rng = Lcg(seed);
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let u = rng.uniform();
            let v = if i % 10 == 0 {
                // Repeated speeds: a pilot holding 45 or 60 m/s.
                if i % 20 == 0 {
                    45.0
                } else {
                    60.0
                }
            } else {
                30.0 + 55.0 * u.powf(1.3)
            };
            let mut s = truth(v) + noise * rng.normal();
            if rng.uniform() < outlier_fraction {
                let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                s += sign * (1.0 + 2.0 * rng.uniform());
            }
            out.push((v, s));
        }
        out
    }

    /// Best glide of the true polar by dense search on [30, 85].
    fn true_best() -> (f64, f64) {
        (30_000..85_000)
            .map(|i| f64::from(i) / 1000.0)
            .map(|v| (v, v / truth(v)))
            .fold((0.0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc })
    }

    #[test]
    fn recovers_best_glide_from_noisy_samples_with_outliers() {
        let (v_true, g_true) = true_best();
        for seed in 1..=12 {
            let s = samples(seed, 600, 0.1, 0.05);
            let fit = fit_polar(&s, &PolarFitOptions::default()).unwrap();
            let bg = fit.polar(LIMITS).unwrap().best_glide();
            let g_err = (bg.glide_ratio - g_true).abs() / g_true;
            let v_err = (bg.v_eas_mps - v_true).abs() / v_true;
            assert!(
                g_err < 0.01,
                "seed {seed}: L/D {} vs {g_true} ({g_err:.4})",
                bg.glide_ratio
            );
            assert!(
                v_err < 0.02,
                "seed {seed}: V_io {} vs {v_true} ({v_err:.4})",
                bg.v_eas_mps
            );
            // Outliers found, the noise estimated.
            assert!(
                fit.samples_rejected >= 15,
                "seed {seed}: {} rejected",
                fit.samples_rejected
            );
            assert!(
                (fit.noise_mps - 0.1).abs() < 0.03,
                "seed {seed}: noise {}",
                fit.noise_mps
            );
        }
    }

    #[test]
    fn clean_points_are_convex_with_one_minimum() {
        let fit = fit_polar(&samples(7, 600, 0.1, 0.05), &PolarFitOptions::default()).unwrap();
        let p = &fit.points;
        assert!(p.windows(2).all(|w| w[1].0 > w[0].0));
        for w in p.windows(3) {
            let s0 = (w[1].1 - w[0].1) / (w[1].0 - w[0].0);
            let s1 = (w[2].1 - w[1].1) / (w[2].0 - w[1].0);
            assert!(s1 >= s0 - 1e-9, "not convex at {:?}", w[1]);
        }
    }

    #[test]
    fn parabola_misfit_is_reported() {
        // Noise-free samples of the non-parabolic truth: the parabola misfits by more than noise.
        let s: Vec<(f64, f64)> = (0..100)
            .map(|i| 30.0 + 0.55 * f64::from(i))
            .map(|v| (v, truth(v)))
            .collect();
        let fit = fit_polar(&s, &PolarFitOptions::default()).unwrap();
        assert_eq!(fit.samples_rejected, 0);
        assert!(fit.parabola.rms_mps > 0.05, "{:?}", fit.parabola);
        // What remains is the smoother's own bias on a curved polar, millimetres per second.
        assert!(fit.noise_mps < 0.01, "{}", fit.noise_mps);
        let direct = least_squares_parabola(&s).unwrap();
        assert_eq!(fit.parabola, direct);
    }

    /// Equal-weight bins at the given (v, sink) points.
    fn unit_bins(points: &[(f64, f64)]) -> Vec<Bin> {
        points
            .iter()
            .map(|&(v, s)| Bin {
                v_mps: v,
                sink_mps: s,
                weight: 1.0,
            })
            .collect()
    }

    #[test]
    fn convex_fit_leaves_convex_data_alone_and_projects_the_rest() {
        let bins = unit_bins(&[(1.0, 3.0), (2.0, 1.0), (3.0, 0.0), (4.0, 1.0)]);
        assert_eq!(convex_fit(&bins), vec![3.0, 1.0, 0.0, 1.0]);
        // A single bump: the equal-weight projection of (0, 1, 0) onto convex sequences on an even
        // grid is the constant 1/3 (the mean), by hand: minimise (a−0)² + (a−1)² + (a−0)².
        let bump = unit_bins(&[(1.0, 0.0), (2.0, 1.0), (3.0, 0.0)]);
        let f = convex_fit(&bump);
        assert!(f.iter().all(|x| (x - 1.0 / 3.0).abs() < 1e-9), "{f:?}");
    }

    #[test]
    fn local_quadratic_reproduces_a_quadratic_and_falls_back_to_the_mean() {
        // Any weighted least-squares quadratic through exact samples of s = 2 − 0.3 v + 0.01 v² is
        // that quadratic: at v = 12, 2 − 3.6 + 1.44 = −0.16.
        let data: Vec<(f64, f64, f64)> = [8.0, 9.5, 11.0, 12.5, 13.0, 15.0]
            .iter()
            .map(|&v| (v, 2.0 - 0.3 * v + 0.01 * v * v, 1.0 + v / 10.0))
            .collect();
        assert!((local_quadratic(&data, 12.0, 5.0) - -0.16).abs() < 1e-13);
        // Two distinct speeds in the window: the kernel-weighted mean. Both lie at |u| = 1/2,
        // kernel (7/8)³ each, so the mean of 1 and 3 with weights 1 and 3 is 2.5.
        let two = [(11.0, 1.0, 1.0), (13.0, 3.0, 3.0), (20.0, 9.0, 1.0)];
        assert!((local_quadratic(&two, 12.0, 2.0) - 2.5).abs() < 1e-14);
        assert!(local_quadratic(&two, 30.0, 2.0).is_nan());
    }

    #[test]
    fn bad_input_names_the_field() {
        let ok = PolarFitOptions::default();
        let err = fit_polar(&[(30.0, 1.0), (f64::NAN, 1.0)], &ok).unwrap_err();
        assert!(
            err.to_string().starts_with("sample 1 v_eas_mps = NaN"),
            "{err}"
        );
        let err = fit_polar(&[(30.0, f64::INFINITY)], &ok).unwrap_err();
        assert!(err.to_string().starts_with("sample 0 sink_mps"), "{err}");
        let err = fit_polar(&[(30.0, 1.0), (30.2, 1.1), (31.5, 1.2)], &ok).unwrap_err();
        assert!(
            matches!(err, PolarFitError::TooFewBins { bins: 2, .. }),
            "{err}"
        );
        let bad = PolarFitOptions {
            bin_width_mps: 0.0,
            ..ok
        };
        assert!(fit_polar(&[], &bad)
            .unwrap_err()
            .to_string()
            .starts_with("bin_width_mps"));
        let bad = PolarFitOptions {
            reject_sigmas: f64::NAN,
            ..ok
        };
        assert!(fit_polar(&[], &bad)
            .unwrap_err()
            .to_string()
            .starts_with("reject_sigmas"));
    }
}
