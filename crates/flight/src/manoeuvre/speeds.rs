//! Configured airspeeds (method §14.16): an autopilot or a pilot that glides at a set EAS rather
//! than the speed to fly, and turns at a set EAS rather than the constant-C_L speed. Both are
//! checked against the speeds the model may fly (method §2, eq 66) and applied to a [`Descent`]
//! as its straight-leg [`SpeedPolicy::Fixed`] and its turn model's airspeed.

use crate::aero::polar::Polar;
use crate::aero::speed_to_fly::SpeedPolicy;
use crate::manoeuvre::descent::Descent;
use crate::manoeuvre::integrate::StraightMode;

/// The configured airspeeds; `None` keeps the model's own choice.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Speeds {
    /// Straight legs at this EAS (m/s) whatever the wind and altitude; `None`: the model's policy
    /// (speed to fly, or best glide in the paper model).
    pub glide_eas_mps: Option<f64>,
    /// Turns at this EAS (m/s); `None`: constant C_L from the glide speed, V·√(sec φ) (method §5,
    /// eq 25), with V the fixed glide speed when one is set, else V_io.
    pub turn_eas_mps: Option<f64>,
}

/// The airspeeds and bank one answer's path is flown at (method §14.16), so that a simulator or
/// an autopilot can fly exactly what was computed: the turn, then the straight leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedSchedule {
    /// The turn's airspeed, EAS (m/s); a turn of 0 flies no turn.
    pub turn_eas_mps: f64,
    /// The turn's steady bank (rad).
    pub bank_rad: f64,
    /// The straight leg's EAS where it starts, after the turn's exit speed change (m/s).
    pub leg_start_eas_mps: f64,
    /// The straight leg's EAS where it ends, at the floor or the join point (m/s): the start's
    /// under a fixed glide speed, else the speed to fly there (it changes with altitude and wind).
    pub leg_end_eas_mps: f64,
    /// What the straight leg holds: the heading after the turn, or that ground track.
    pub straight: StraightMode,
}

/// A configured speed outside the polar's speed range: names the field and the range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SpeedsError {
    /// The glide speed is outside [1.05 V_stall, V_NE] (a measured polar: and its points).
    #[error("glide_eas_mps {value} is outside the polar's speed range [{lo:.1}, {hi:.1}] m/s EAS (1.05 × stall to never-exceed)")]
    Glide {
        /// The speed given (m/s EAS).
        value: f64,
        /// Slowest allowed (m/s EAS).
        lo: f64,
        /// Fastest allowed (m/s EAS).
        hi: f64,
    },
    /// The turn speed is outside [1.05 V_stall √(sec φ), V_NE] at the turn's bank.
    #[error("turn_eas_mps {value} is outside the polar's speed range at {bank_deg:.1}° bank [{lo:.1}, {hi:.1}] m/s EAS (1.05 × stall × √(sec φ) to never-exceed)")]
    Turn {
        /// The speed given (m/s EAS).
        value: f64,
        /// The bank (degrees).
        bank_deg: f64,
        /// Slowest allowed at that bank (m/s EAS).
        lo: f64,
        /// Fastest allowed (m/s EAS).
        hi: f64,
    },
}

impl Speeds {
    /// The glide speeds allowed (EAS, m/s): the polar's range at n = 1 (method §2, eq 66).
    pub fn glide_range_eas(polar: &Polar) -> (f64, f64) {
        polar.speed_range_eas(1.0)
    }

    /// The turn speeds allowed at `bank_rad` (EAS, m/s): the polar's range at n = sec φ, whose
    /// floor is the stall speed grown by √n (method §2, eq 66).
    pub fn turn_range_eas(polar: &Polar, bank_rad: f64) -> (f64, f64) {
        polar.speed_range_eas(1.0 / bank_rad.cos())
    }

    /// `Ok` when the glide speed, if any, is in [`Self::glide_range_eas`].
    pub fn check_glide(&self, polar: &Polar) -> Result<(), SpeedsError> {
        let Some(value) = self.glide_eas_mps else {
            return Ok(());
        };
        let (lo, hi) = Self::glide_range_eas(polar);
        if (lo..=hi).contains(&value) {
            Ok(())
        } else {
            Err(SpeedsError::Glide { value, lo, hi })
        }
    }

    /// `Ok` when the turn speed, if any, is in [`Self::turn_range_eas`] at `bank_rad`.
    pub fn check_turn(&self, polar: &Polar, bank_rad: f64) -> Result<(), SpeedsError> {
        let Some(value) = self.turn_eas_mps else {
            return Ok(());
        };
        let (lo, hi) = Self::turn_range_eas(polar, bank_rad);
        if (lo..=hi).contains(&value) {
            Ok(())
        } else {
            Err(SpeedsError::Turn {
                value,
                bank_deg: bank_rad.to_degrees(),
                lo,
                hi,
            })
        }
    }

    /// The turn airspeed to configure at `bank_rad` (EAS, m/s): the given one, else the
    /// constant-C_L speed of the fixed glide speed, V·√(sec φ) kept inside the range (method §5,
    /// eq 25); `None` when neither is set (the turn model's own V_io √(sec φ)).
    pub fn turn_speed_eas_mps(&self, polar: &Polar, bank_rad: f64) -> Option<f64> {
        self.turn_eas_mps.or_else(|| {
            let n = 1.0 / bank_rad.cos();
            self.glide_eas_mps.map(|v| polar.clamp_eas(v * n.sqrt(), n))
        })
    }

    /// The airspeeds the landing circuit is flown at, EAS (m/s): the glide speed, else best
    /// glide V_io, on the straight legs, and [`Self::turn_speed_eas_mps`] of that glide speed at
    /// the circuit bank `bank_rad` in its turns (method §14.16, eq 92).
    pub fn circuit_eas_mps(&self, polar: &Polar, bank_rad: f64) -> (f64, f64) {
        let glide = self.glide_eas_mps.unwrap_or(polar.best_glide().v_eas_mps);
        let at_glide = Speeds {
            glide_eas_mps: Some(glide),
            ..*self
        };
        let turn = at_glide
            .turn_speed_eas_mps(polar, bank_rad)
            .unwrap_or(glide);
        (glide, turn)
    }

    /// `descent` flown at these speeds: [`Self::applied`] once both are checked (the glide
    /// speed first).
    pub fn apply(&self, descent: Descent) -> Result<Descent, SpeedsError> {
        self.check_glide(&descent.polar)?;
        self.check_turn(&descent.polar, descent.turn_model.bank_rad)?;
        Ok(self.applied(descent))
    }

    /// The speeds `descent` flies (method §14.16): its fixed glide speed, if its straight-leg
    /// policy is [`SpeedPolicy::Fixed`], and its turn model's airspeed, if set. At the turn
    /// model's bank these give the descent's own turn speed, and so the circuit the descent's
    /// speeds fly there ([`Self::circuit_eas_mps`]).
    pub fn of_descent(descent: &Descent) -> Speeds {
        Speeds {
            glide_eas_mps: match descent.policy {
                SpeedPolicy::Fixed { v_eas_mps } => Some(v_eas_mps),
                SpeedPolicy::Optimal | SpeedPolicy::BestGlide => None,
            },
            turn_eas_mps: descent.turn_model.v_eas_mps,
        }
    }

    /// `descent` with the fixed glide speed as its straight-leg policy and the turn speed of
    /// [`Self::turn_speed_eas_mps`] in its turn model, unchecked: for speeds checked already
    /// (a speed outside the range is an error of the first leg or turn flown).
    pub fn applied(&self, descent: Descent) -> Descent {
        let mut d = descent;
        if let Some(v_eas_mps) = self.glide_eas_mps {
            d.policy = SpeedPolicy::Fixed { v_eas_mps };
        }
        if let Some(v) = self.turn_speed_eas_mps(&d.polar, d.turn_model.bank_rad) {
            d.turn_model.v_eas_mps = Some(v);
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::physics::Physics;
    use crate::aero::wind::Wind;
    use crate::manoeuvre::turn::TurnModel;
    use crate::test_support::{c182, c182_descent};

    fn descent() -> Descent {
        Descent {
            turn_model: TurnModel::instant(45f64.to_radians()),
            ..c182_descent(Wind::Calm, Physics::ENERGY)
        }
    }

    #[test]
    fn no_speeds_leave_the_descent_as_it_is() {
        let d = Speeds::default().apply(descent()).unwrap();
        assert_eq!(d.policy, SpeedPolicy::Optimal);
        assert_eq!(d.turn_model, descent().turn_model);
    }

    #[test]
    fn a_glide_speed_fixes_the_legs_and_turns_at_its_constant_lift_speed() {
        // 52 m/s at 45°: 52·2^{1/4} = 61.8388 m/s (method §5, eq 25 with V = 52).
        let d = Speeds {
            glide_eas_mps: Some(52.0),
            turn_eas_mps: None,
        }
        .apply(descent())
        .unwrap();
        assert_eq!(d.policy, SpeedPolicy::Fixed { v_eas_mps: 52.0 });
        let v = d.turn_model.v_eas_mps.unwrap();
        assert!((v - 61.8388).abs() < 1e-4, "{v}");
        assert_eq!(d.turn_model.speed_eas_mps(&d.polar), Ok(v));
        // Near V_NE the constant-lift speed is capped at it (90.03 m/s).
        let fast = Speeds {
            glide_eas_mps: Some(85.0),
            turn_eas_mps: None,
        }
        .apply(descent())
        .unwrap();
        assert_eq!(fast.turn_model.v_eas_mps, Some(90.03));
    }

    #[test]
    fn a_descent_flies_the_speeds_applied_to_it() {
        assert_eq!(Speeds::of_descent(&descent()), Speeds::default());
        let bank = descent().turn_model.bank_rad;
        for (glide, turn) in [
            (Some(52.0), None),
            (None, Some(58.0)),
            (Some(50.0), Some(58.0)),
        ] {
            let given = Speeds {
                glide_eas_mps: glide,
                turn_eas_mps: turn,
            };
            let of = Speeds::of_descent(&given.apply(descent()).unwrap());
            assert_eq!(of.glide_eas_mps, glide);
            // 52 m/s at 45°: the constant-lift 52·2^{1/4} = 61.8388 m/s (method §5, eq 25).
            let want_turn = turn.unwrap_or(61.8388);
            assert!(
                (of.turn_eas_mps.unwrap() - want_turn).abs() < 1e-4,
                "{of:?}"
            );
            let polar = c182();
            assert_eq!(
                of.circuit_eas_mps(&polar, bank),
                given.circuit_eas_mps(&polar, bank)
            );
        }
    }

    #[test]
    fn a_turn_speed_is_used_as_given() {
        let d = Speeds {
            glide_eas_mps: Some(50.0),
            turn_eas_mps: Some(58.0),
        }
        .apply(descent())
        .unwrap();
        assert_eq!(d.turn_model.v_eas_mps, Some(58.0));
    }

    #[test]
    fn speeds_outside_the_range_name_the_field_and_the_range() {
        // C182: 1.05 × 28.81 = 30.25 m/s to V_NE 90.03; at 45° the floor is 30.25·√(√2) = 35.97.
        let glide = |v| Speeds {
            glide_eas_mps: Some(v),
            turn_eas_mps: None,
        };
        for v in [30.0, 90.5, f64::NAN] {
            let e = glide(v).apply(descent()).unwrap_err();
            assert!(matches!(e, SpeedsError::Glide { .. }), "{e}");
            assert!(
                e.to_string().starts_with("glide_eas_mps ")
                    && e.to_string().contains("[30.3, 90.0] m/s EAS"),
                "{e}"
            );
        }
        let turn = |v| Speeds {
            glide_eas_mps: None,
            turn_eas_mps: Some(v),
        };
        // 35 m/s flies at 45° above the clean stall (30.25 would be 1.05 × stall wings level)
        // but below the stall grown by √n.
        let e = turn(35.0).apply(descent()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "turn_eas_mps 35 is outside the polar's speed range at 45.0° bank [36.0, 90.0] m/s EAS (1.05 × stall × √(sec φ) to never-exceed)"
        );
        assert!(turn(36.0).apply(descent()).is_ok());
        assert!(turn(91.0).apply(descent()).is_err());
    }
}
