//! What a [`GlideTable`](crate::table::glide_table::GlideTable) was built from, compared exactly
//! with the descent it is read for: a table of another polar, wind or model gives heights that
//! look plausible and are wrong, so using one is an error ([`TableMismatch`]), not a comment.
//!
//! The straight-glide entries (cumulative distance, glide ratio, crab angle, airspeed) depend on
//! the polar, the wind, the atmosphere, the speed policy (a fixed glide speed included) and
//! whether the physics is the small-angle or the energy-consistent one — not on the energy
//! physics' start airspeed, which only prices the first speed change and is flown by the caller.
//! The turn table depends on the turn model as well (bank, roll rate, turn airspeed).

use crate::aero::atmosphere::Atmosphere;
use crate::aero::polar::Polar;
use crate::aero::speed_to_fly::SpeedPolicy;
use crate::aero::wind::Wind;
use crate::manoeuvre::descent::Descent;
use crate::manoeuvre::turn::TurnModel;

/// Everything a table's entries depend on (see the module docs), kept by value and compared
/// with `==` (floating-point inputs bit for bit, up to the sign of zero).
#[derive(Debug, Clone, PartialEq)]
pub struct TableFingerprint {
    polar: Polar,
    wind: Wind,
    atmosphere: Atmosphere,
    policy: SpeedPolicy,
    /// Energy-consistent (true) or small-angle (false) physics.
    energy: bool,
    turn_model: TurnModel,
}

/// A table used for a descent it was not built for: names the first input that differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the glide table was built for another {differs} than the descent it is used for")]
pub struct TableMismatch {
    /// `polar`, `wind`, `atmosphere`, `speed policy`, `physics` or `turn model`; `descent` for a
    /// table built from a bare integrand or with a turn table of its own, which serves none.
    pub differs: &'static str,
}

impl TableFingerprint {
    /// The fingerprint of a table built for `descent`.
    pub fn of(descent: &Descent) -> Self {
        TableFingerprint {
            polar: descent.polar.clone(),
            wind: descent.wind.clone(),
            atmosphere: descent.atmosphere,
            policy: descent.policy,
            energy: descent.physics.is_energy(),
            turn_model: descent.turn_model,
        }
    }

    /// `Ok` when the straight-glide entries are those of `descent` (everything but the turn
    /// model), else the first input that differs.
    pub fn check_glides(&self, descent: &Descent) -> Result<(), TableMismatch> {
        let differs = if self.polar != descent.polar {
            "polar"
        } else if self.wind != descent.wind {
            "wind"
        } else if self.atmosphere != descent.atmosphere {
            "atmosphere"
        } else if self.policy != descent.policy {
            "speed policy"
        } else if self.energy != descent.physics.is_energy() {
            "physics"
        } else {
            return Ok(());
        };
        Err(TableMismatch { differs })
    }

    /// `Ok` when every entry, the turn table included, is that of `descent`.
    pub fn check(&self, descent: &Descent) -> Result<(), TableMismatch> {
        self.check_glides(descent)?;
        if self.turn_model != descent.turn_model {
            return Err(TableMismatch {
                differs: "turn model",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::physics::Physics;
    use crate::aero::wind::from_met;
    use crate::test_support::c182_descent;

    fn descent() -> Descent {
        Descent {
            turn_model: TurnModel::instant(0.7),
            ..c182_descent(Wind::Constant(from_met(4.7, 8.0)), Physics::ENERGY)
        }
    }

    #[test]
    fn each_input_is_named_when_it_differs() {
        let f = TableFingerprint::of(&descent());
        assert_eq!(f.check(&descent()), Ok(()));
        type Change = fn(&mut Descent);
        let changed: [(&str, Change); 8] = [
            ("polar", |d| {
                d.polar = d.polar.with_glide_ratio_factor(0.9).unwrap()
            }),
            ("wind", |d| d.wind = Wind::Constant(from_met(4.7, 8.000001))),
            ("atmosphere", |d| d.atmosphere = Atmosphere::SeaLevel),
            ("speed policy", |d| d.policy = SpeedPolicy::BestGlide),
            ("speed policy", |d| {
                d.policy = SpeedPolicy::Fixed { v_eas_mps: 50.0 }
            }),
            ("physics", |d| d.physics = Physics::SmallAngle),
            ("turn model", |d| {
                d.turn_model = TurnModel::instant(0.7000001)
            }),
            ("turn model", |d| d.turn_model.v_eas_mps = Some(60.0)),
        ];
        for (name, change) in changed {
            let mut d = descent();
            change(&mut d);
            assert_eq!(f.check(&d), Err(TableMismatch { differs: name }));
            assert_eq!(f.check_glides(&d).is_ok(), name == "turn model", "{name}");
        }
    }

    #[test]
    fn the_start_airspeed_is_not_part_of_the_table() {
        let f = TableFingerprint::of(&descent());
        let mut d = descent();
        d.physics = Physics::Energy {
            start_eas_mps: Some(55.0),
        };
        assert_eq!(f.check(&d), Ok(()));
    }
}
