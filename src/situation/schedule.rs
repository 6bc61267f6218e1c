//! The speed schedule of one answer's path as the CLI and HTTP print it (method §14.16): what a
//! simulator or an autopilot flies to reproduce the answer.

use crate::rounding;
use serde::Serialize;
use utoipa::ToSchema;

use crate::flight::manoeuvre::integrate::StraightMode;
use crate::flight::manoeuvre::speeds::{SpeedSchedule, Speeds};
use crate::flight::Polar;

/// The turn's airspeed and bank, then the straight leg's airspeed at its start and end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct ScheduleEcho {
    /// The turn's airspeed, m/s EAS.
    #[serde(serialize_with = "rounding::ser::speed")]
    pub turn_eas_mps: f64,
    /// The turn's bank, degrees.
    #[serde(serialize_with = "rounding::ser::degrees")]
    pub bank_deg: f64,
    /// The straight leg's airspeed where it starts (after the turn), m/s EAS.
    #[serde(serialize_with = "rounding::ser::speed")]
    pub leg_start_eas_mps: f64,
    /// The straight leg's airspeed where it ends (the floor or the join point), m/s EAS.
    #[serde(serialize_with = "rounding::ser::speed")]
    pub leg_end_eas_mps: f64,
    /// What the straight leg holds: `heading` (drifting) or `track` (crabbing).
    pub leg_holds: &'static str,
}

impl From<SpeedSchedule> for ScheduleEcho {
    fn from(s: SpeedSchedule) -> Self {
        ScheduleEcho {
            turn_eas_mps: s.turn_eas_mps,
            bank_deg: s.bank_rad.to_degrees(),
            leg_start_eas_mps: s.leg_start_eas_mps,
            leg_end_eas_mps: s.leg_end_eas_mps,
            leg_holds: match s.straight {
                StraightMode::ConstantHeading => "heading",
                StraightMode::HoldTrack => "track",
            },
        }
    }
}

/// The landing circuit's airspeeds and bank (method §14.16, eq 92), stated with a reach option
/// when the circuit is flown at another bank than the flight's turns, whose schedule then does
/// not give them: its turns' airspeed at the circuit bank, and its legs'.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct CircuitScheduleEcho {
    /// The circuit's bank, degrees.
    #[serde(serialize_with = "rounding::ser::degrees")]
    pub bank_deg: f64,
    /// The airspeed of its turns at that bank, m/s EAS.
    #[serde(serialize_with = "rounding::ser::speed")]
    pub turn_eas_mps: f64,
    /// The airspeed of its legs (downwind, base, final), m/s EAS: the glide speed, else best
    /// glide.
    #[serde(serialize_with = "rounding::ser::speed")]
    pub leg_eas_mps: f64,
}

impl CircuitScheduleEcho {
    /// The circuit schedule of `speeds` on `polar` at `circuit_bank_rad`, `None` when that is
    /// the flight's own bank `flight_bank_rad` (the options' schedules are as they were).
    pub fn of(
        speeds: &Speeds,
        polar: &Polar,
        circuit_bank_rad: f64,
        flight_bank_rad: f64,
    ) -> Option<Self> {
        if (circuit_bank_rad - flight_bank_rad).abs() <= 1e-12 {
            return None;
        }
        let (leg_eas_mps, turn_eas_mps) = speeds.circuit_eas_mps(polar, circuit_bank_rad);
        Some(CircuitScheduleEcho {
            bank_deg: circuit_bank_rad.to_degrees(),
            turn_eas_mps,
            leg_eas_mps,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::test_support::c182;

    #[test]
    fn a_circuit_at_another_bank_states_its_own_speeds() {
        let polar = c182();
        let (b30, b45) = (30f64.to_radians(), 45f64.to_radians());
        let none = Speeds::default();
        assert_eq!(CircuitScheduleEcho::of(&none, &polar, b45, b45), None);
        // Best glide V_io = 46.115 m/s on the legs; the constant-lift turn V_io·√(sec 30°)
        // = 46.115 × 1.07457 = 49.554 m/s (method §5, eq 25).
        let c = CircuitScheduleEcho::of(&none, &polar, b30, b45).unwrap();
        assert!((c.leg_eas_mps - 46.115).abs() < 1e-3, "{c:?}");
        assert!((c.turn_eas_mps - 49.554).abs() < 1e-3, "{c:?}");
        assert!((c.bank_deg - 30.0).abs() < 1e-12);
        // A glide speed of 52 m/s and a given turn speed of 58 m/s are flown as given.
        let set = Speeds {
            glide_eas_mps: Some(52.0),
            turn_eas_mps: Some(58.0),
        };
        let c = CircuitScheduleEcho::of(&set, &polar, b30, b45).unwrap();
        assert_eq!((c.leg_eas_mps, c.turn_eas_mps), (52.0, 58.0));
    }
}
