//! The standard atmosphere (method §1): density ratio σ(h) = ρ(h)/ρ0 and EAS ↔ TAS.
//!
//! Geometry (radii, distances, times, wind drift) needs true airspeed; the polar is naturally
//! written in equivalent airspeed. σ links the two: V_T = V_E/√σ.

use crate::numeric::units::G0;

/// Sea-level standard temperature (K).
const T0_K: f64 = 288.15;
/// Tropospheric lapse rate (K/m).
const LAPSE_K_PER_M: f64 = 0.0065;
/// Exponent of the tropospheric density ratio, g/(L·R) − 1 (method §1).
const SIGMA_EXPONENT: f64 = 4.255880;
/// Altitude of the tropopause (m); above it the ISA is isothermal.
const TROPOPAUSE_M: f64 = 11_000.0;
/// Specific gas constant of dry air (J/(kg K)).
const R_AIR: f64 = 287.05287;

/// ISA density ratio σ = ρ/ρ0 at `alt_m` metres AMSL (method §1).
///
/// Troposphere: σ = (T(h)/T0)^4.25588 with T(h) = 288.15 − 0.0065 h; above 11 km the
/// isothermal layer σ = σ(11 km)·exp(−g (h − 11 km)/(R T11)). A NaN altitude gives NaN.
///
/// ```
/// let s = reachmap_flight::aero::atmosphere::sigma(800.0);
/// assert!((s - 0.925424).abs() < 1e-6);
/// ```
pub fn sigma(alt_m: f64) -> f64 {
    if alt_m <= TROPOPAUSE_M {
        ((T0_K - LAPSE_K_PER_M * alt_m) / T0_K).powf(SIGMA_EXPONENT)
    } else {
        let t11_k = T0_K - LAPSE_K_PER_M * TROPOPAUSE_M;
        let sigma11 = (t11_k / T0_K).powf(SIGMA_EXPONENT);
        sigma11 * (-G0 * (alt_m - TROPOPAUSE_M) / (R_AIR * t11_k)).exp()
    }
}

/// True airspeed from equivalent airspeed at `alt_m` (ISA): V_T = V_E/√σ (method §0).
pub fn tas_from_eas(v_eas_mps: f64, alt_m: f64) -> f64 {
    v_eas_mps / sigma(alt_m).sqrt()
}

/// Equivalent airspeed from true airspeed at `alt_m` (ISA): V_E = √σ·V_T (method §0).
pub fn eas_from_tas(v_tas_mps: f64, alt_m: f64) -> f64 {
    v_tas_mps * sigma(alt_m).sqrt()
}

/// Which density model a computation uses.
///
/// `Isa` is the corrected model (TAS with σ(h), method §1, §14.1); `SeaLevel` is σ ≡ 1, the
/// paper's EAS-only formulation (`--model paper`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Atmosphere {
    /// International Standard Atmosphere density ratio σ(h).
    #[default]
    Isa,
    /// σ ≡ 1 at every altitude (the paper's formulation).
    SeaLevel,
}

impl Atmosphere {
    /// Density ratio σ at `alt_m` metres AMSL under this model (ISA of method §1, or σ ≡ 1).
    pub fn sigma(self, alt_m: f64) -> f64 {
        match self {
            Atmosphere::Isa => sigma(alt_m),
            Atmosphere::SeaLevel => 1.0,
        }
    }

    /// σ at `alt_m` from σ = `sigma_near` known at `near_m` within a few metres, without a power:
    /// in the troposphere σ(h)/σ(h₀) = (1 + ε)^n with ε = L(h₀ − h)/T(h₀), summed as
    /// exp(n·(ε − ε²/2 + ε³/3)) to its cubic term (|ε| < 10⁻⁴ leaves 10⁻¹⁷). Falls back to
    /// [`Atmosphere::sigma`] farther away or above the tropopause. For inner loops that march
    /// down in small steps (turn pieces).
    pub fn sigma_near(self, alt_m: f64, near_m: f64, sigma_near: f64) -> f64 {
        match self {
            Atmosphere::SeaLevel => 1.0,
            Atmosphere::Isa => {
                let eps = LAPSE_K_PER_M * (near_m - alt_m) / (T0_K - LAPSE_K_PER_M * near_m);
                if eps.abs() < 1e-4 && alt_m <= TROPOPAUSE_M && near_m <= TROPOPAUSE_M {
                    let y = SIGMA_EXPONENT * eps * (1.0 - eps * (0.5 - eps / 3.0));
                    sigma_near * (1.0 + y * (1.0 + y * (0.5 + y / 6.0)))
                } else {
                    sigma(alt_m)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigma_near_is_sigma_to_rounding() {
        for (h0, dh) in [
            (0.0, 0.57),
            (800.0, -0.3),
            (5000.0, 2.0),
            (10_999.0, 1.5),
            (11_500.0, 0.5),
        ] {
            let h = h0 - dh;
            let got = Atmosphere::Isa.sigma_near(h, h0, sigma(h0));
            assert!(
                (got / sigma(h) - 1.0).abs() < 1e-14,
                "{h0} {dh}: {got} vs {}",
                sigma(h)
            );
        }
        // Far away it is the power itself.
        assert_eq!(Atmosphere::Isa.sigma_near(100.0, 3000.0, 0.5), sigma(100.0));
        assert_eq!(Atmosphere::SeaLevel.sigma_near(100.0, 101.0, 0.3), 1.0);
    }

    #[test]
    fn sigma_matches_spec_table() {
        // method §1 table: (h, σ, 1/√σ).
        let table = [
            (0.0, 1.0, 1.0),
            (152.4, 0.985451, 1.007355),
            (609.6, 0.942773, 1.029903),
            (800.0, 0.925424, 1.039513),
            (1088.0, 0.899646, 1.054300),
            (3000.0, 0.742140, 1.160799),
        ];
        for (h, s, inv_sqrt) in table {
            assert!((sigma(h) - s).abs() < 1e-6, "σ({h}) = {}", sigma(h));
            assert!((tas_from_eas(1.0, h) - inv_sqrt).abs() < 1e-6);
            assert!((eas_from_tas(inv_sqrt, h) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn sigma_is_continuous_at_the_tropopause() {
        let below = sigma(TROPOPAUSE_M - 1e-6);
        let above = sigma(TROPOPAUSE_M + 1e-6);
        assert!((below - above).abs() < 1e-9);
        // ISA σ at 11 km is 0.297076 (ICAO Doc 7488 density 0.36392 kg/m³ / 1.225).
        assert!((sigma(TROPOPAUSE_M) - 0.36392 / 1.225).abs() < 1e-4);
    }

    #[test]
    fn sea_level_model_is_unity() {
        assert_eq!(Atmosphere::SeaLevel.sigma(3000.0), 1.0);
        assert_eq!(Atmosphere::Isa.sigma(3000.0), sigma(3000.0));
    }
}
