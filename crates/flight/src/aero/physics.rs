//! What the glide conserves: the point-mass, small-angle model of method §5–§9 as written, or
//! the energy-consistent model of the corrected method (method §9a, `docs/validation.md` findings
//! 2, 4 and 5, measured against JSBSim).
//!
//! The energy-consistent model adds three terms the small-angle model leaves out:
//! 1. **Kinetic-energy ledger.** Changing the true airspeed from V_a to V_b costs the height
//!    Δh = (V_b² − V_a²)/(2g) (negative: height returned): at a turn's entry (present airspeed →
//!    turn speed V_φ) and exit (V_φ → the new leg's speed to fly).
//! 2. **Shear and commanded speed changes while descending.** A change Δw_h of the wind along the
//!    heading shifts the airspeed by −Δw_h (the aircraft's inertia keeps its ground speed); making
//!    it good costs V_T·Δw_h/g of height, and so does a change ΔV_T of the commanded airspeed
//!    (the speed to fly re-evaluated with the wind; the TAS change of a constant-EAS descent is
//!    not one: the polar contains it). With q = d(w_h + V_T,cmd)/dh the sink becomes
//!    **Vs_eff = Vs / (1 + (V_T/g)·q)** (dh < 0 when descending: a tailwind growing toward the
//!    ground, q < 0, costs height).
//! 3. **Horizontal airspeed** √(V_T² − Vs²) (= V_T cos γ) instead of V_T on straight legs.
//!
//! The paper (`--model paper`, method §12 rows 4–6) uses [`Physics::SmallAngle`].

use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::units::G0;

/// Smallest accepted 1 + (V_T/g)·q: below it the shear would more than double the sink.
pub const MIN_SINK_DIVISOR: f64 = 0.5;

/// Which physics a glide is computed with (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Physics {
    /// method §5–§9 as written: horizontal speed = airspeed, speed changes free, no shear term.
    SmallAngle,
    /// The energy-consistent model: terms 1–3 of the module docs.
    Energy {
        /// The aircraft's airspeed when the plan starts (EAS, m/s); `None` = the speed to fly
        /// on the present heading at the present altitude.
        start_eas_mps: Option<f64>,
    },
}

impl Physics {
    /// The energy-consistent model starting at the speed to fly (the corrected model's default).
    pub const ENERGY: Physics = Physics::Energy {
        start_eas_mps: None,
    };

    /// Height (m) the change of true airspeed from `from_tas_mps` to `to_tas_mps` costs:
    /// (V_b² − V_a²)/(2g) (term 1; negative when slowing down), 0 for `SmallAngle`.
    pub fn speed_change_height_m(self, from_tas_mps: f64, to_tas_mps: f64) -> f64 {
        match self {
            Physics::SmallAngle => 0.0,
            Physics::Energy { .. } => {
                (to_tas_mps * to_tas_mps - from_tas_mps * from_tas_mps) / (2.0 * G0)
            }
        }
    }

    /// Horizontal component of the airspeed on a straight leg: √(V_T² − Vs²) (term 3), or V_T
    /// for `SmallAngle`.
    pub fn horizontal_tas_mps(self, v_tas_mps: f64, sink_tas_mps: f64) -> f64 {
        match self {
            Physics::SmallAngle => v_tas_mps,
            Physics::Energy { .. } => (v_tas_mps * v_tas_mps - sink_tas_mps * sink_tas_mps)
                .max(0.0)
                .sqrt(),
        }
    }

    /// The factor the sink is multiplied by, 1/(1 + (V_T/g)·q) (term 2), for true airspeed
    /// `v_tas_mps` and q = `dv_dh_per_s` = d(w_h + V_T,cmd)/dh (1/s); 1 for `SmallAngle`. Fails
    /// when the shear would more than double the sink (1 + (V_T/g)·q < [`MIN_SINK_DIVISOR`]).
    pub fn sink_factor(self, v_tas_mps: f64, dv_dh_per_s: f64) -> Result<f64, OutOfRange> {
        match self {
            Physics::SmallAngle => Ok(1.0),
            Physics::Energy { .. } => {
                let divisor = 1.0 + v_tas_mps / G0 * dv_dh_per_s;
                if divisor.is_finite() && divisor >= MIN_SINK_DIVISOR {
                    Ok(1.0 / divisor)
                } else {
                    Err(OutOfRange {
                        field: "wind shear (V_T/g)·d(w_t + V_T)/dh",
                        value: divisor - 1.0,
                        allowed: "≥ −0.5 (a shear that more than doubles the sink)",
                    })
                }
            }
        }
    }

    /// Whether the energy terms are on.
    pub fn is_energy(self) -> bool {
        matches!(self, Physics::Energy { .. })
    }

    /// Check the start airspeed: finite and positive when given.
    pub fn validated(self) -> Result<Physics, OutOfRange> {
        if let Physics::Energy {
            start_eas_mps: Some(v),
        } = self
        {
            OutOfRange::positive("start_eas_mps", v)?;
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_change_costs_the_kinetic_energy() {
        // 46.115 → 54.84 m/s (C182 best glide → V_φ at 45°, method §5, σ = 1):
        // (54.84² − 46.115²)/(2 · 9.80665) = (3007.4256 − 2126.5932)/19.6133 = 44.9100 m.
        let e = Physics::ENERGY;
        assert!((e.speed_change_height_m(46.115, 54.84) - 44.9100).abs() < 1e-4);
        assert!(
            (e.speed_change_height_m(54.84, 46.115) + e.speed_change_height_m(46.115, 54.84)).abs()
                < 1e-12
        );
        assert_eq!(Physics::SmallAngle.speed_change_height_m(46.0, 60.0), 0.0);
    }

    #[test]
    fn horizontal_speed_is_v_cos_gamma() {
        // Best glide V = 46.1150, Vs = 3.44835 (method §3): γ = atan(Vs/√(V² − Vs²)),
        // horizontal = V cos(asin(Vs/V)) = 45.98590 (0.28 % less).
        let h = Physics::ENERGY.horizontal_tas_mps(46.1150, 3.44835);
        let gamma = (3.44835f64 / 46.1150).asin();
        assert!((h - 46.1150 * gamma.cos()).abs() < 1e-9);
        assert!((h - 45.98590).abs() < 1e-4);
        assert_eq!(Physics::SmallAngle.horizontal_tas_mps(46.0, 3.0), 46.0);
    }

    #[test]
    fn sink_factor_for_a_shear() {
        // 10 m/s more tailwind per 1000 m lower (q = +0.01 /s with dh > 0 upward, i.e. the tail
        // component grows with height): at 50 m/s, 1 + 50/9.80665 · 0.01 = 1.0509858.
        let f = Physics::ENERGY.sink_factor(50.0, 0.01).unwrap();
        assert!((f - 1.0 / 1.050_985_8).abs() < 1e-7, "{f}");
        let g = Physics::ENERGY.sink_factor(50.0, -0.01).unwrap();
        assert!((g - 1.0 / 0.949_014_2).abs() < 1e-7, "{g}");
        assert_eq!(Physics::SmallAngle.sink_factor(50.0, 0.5).unwrap(), 1.0);
        assert!(Physics::ENERGY.sink_factor(50.0, -0.2).is_err());
        assert!(Physics::ENERGY.sink_factor(50.0, f64::NAN).is_err());
    }

    #[test]
    fn start_speed_is_validated() {
        let bad = Physics::Energy {
            start_eas_mps: Some(-3.0),
        };
        assert_eq!(bad.validated().unwrap_err().field, "start_eas_mps");
        assert!(Physics::ENERGY.validated().is_ok());
        assert!(Physics::Energy {
            start_eas_mps: Some(50.0)
        }
        .validated()
        .is_ok());
    }
}
