//! The speed schedule of one answer's path as the CLI and HTTP print it (method §14.16): what a
//! simulator or an autopilot flies to reproduce the answer.

use crate::rounding;
use serde::Serialize;
use utoipa::ToSchema;

use crate::flight::manoeuvre::integrate::StraightMode;
use crate::flight::manoeuvre::speeds::SpeedSchedule;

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
