//! The vehicle's configured glide airspeed: the bridge asks the autopilot for ArduPilot's
//! engine-out glide speed, the parameter `ENGOUT_GLIDE_SPD` of its "Engine Failsafe Script"
//! Lua applet (`libraries/AP_Scripting/applets/`: "Optimal airspeed for gliding", m/s, range
//! 5–50, 0 until configured), with PARAM_REQUEST_READ, and a PARAM_VALUE in the polar's
//! speed range becomes the answers' `glide_eas_mps` (method §14.16). ArduPilot's airspeed
//! targets are equivalent airspeeds (its TECS scales them to true airspeed), so the value is
//! taken as EAS, in m/s as the parameter is. Without an answer after [`TRIES`] requests, with 0
//! or with a speed the polar cannot fly, the profile's default is kept and the log says so. The
//! vehicle's first answer waits for this (at most [`TRIES`] × [`ASK_EVERY`], 3 s).
//!
//! `AIRSPEED_CRUISE` (m/s) and the older `TRIM_ARSPD_CM` (cm/s) are not read instead: they are
//! the powered cruise target, which the script overwrites with `ENGOUT_GLIDE_SPD` only once it
//! has detected the engine failure; read before that, they would price every glide at the
//! cruise speed.

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{MavMessage, PARAM_REQUEST_READ_DATA, PARAM_VALUE_DATA};
use mavlink::types::CharArray;

/// The engine-out script's glide-speed parameter.
pub const PARAM_ID: &str = "ENGOUT_GLIDE_SPD";
/// Requests sent before the profile's default is kept.
pub const TRIES: u32 = 3;
/// Wait for a PARAM_VALUE before asking again.
pub const ASK_EVERY: Duration = Duration::from_secs(1);

/// Where a vehicle's glide speed stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GlideSpeed {
    /// Asked `tries` times; the next request is due at `next_at`.
    Asking {
        /// Requests sent so far.
        tries: u32,
        /// When the next one is due.
        next_at: Instant,
    },
    /// The vehicle's configured glide speed, m/s EAS.
    Configured(f64),
    /// No usable answer: the profile's default glide policy.
    ProfileDefault,
}

/// What [`GlideSpeed::poll`] asks the bridge to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Poll {
    /// Nothing now.
    Wait,
    /// Send [`request`].
    Ask,
    /// The last request went unanswered: say the profile's default is kept.
    GaveUp,
}

/// What a PARAM_VALUE of [`PARAM_ID`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Received {
    /// The glide speed to fly, m/s EAS.
    Configured(f64),
    /// 0: the script's glide speed is not configured.
    Unset,
    /// A speed outside the polar's range `[lo, hi]` (m/s EAS), not flown.
    OutOfRange {
        /// The value the vehicle sent.
        value: f64,
        /// Slowest allowed.
        lo: f64,
        /// Fastest allowed.
        hi: f64,
    },
}

impl GlideSpeed {
    /// A vehicle just found: its first request is due now.
    pub fn new(now: Instant) -> GlideSpeed {
        GlideSpeed::Asking {
            tries: 0,
            next_at: now,
        }
    }

    /// The glide speed the answers fly, m/s EAS (`None`: the profile's default).
    pub fn eas_mps(&self) -> Option<f64> {
        match self {
            GlideSpeed::Configured(v) => Some(*v),
            GlideSpeed::Asking { .. } | GlideSpeed::ProfileDefault => None,
        }
    }

    /// Whether a request is due at `now` (counted as sent), or the asking is over.
    pub fn poll(&mut self, now: Instant) -> Poll {
        let GlideSpeed::Asking { tries, next_at } = *self else {
            return Poll::Wait;
        };
        if now < next_at {
            Poll::Wait
        } else if tries >= TRIES {
            *self = GlideSpeed::ProfileDefault;
            Poll::GaveUp
        } else {
            *self = GlideSpeed::Asking {
                tries: tries + 1,
                next_at: now + ASK_EVERY,
            };
            Poll::Ask
        }
    }

    /// The vehicle's PARAM_VALUE `value` (m/s), checked against the polar's glide speed range
    /// `(lo, hi)` (m/s EAS). A later value (a changed parameter) replaces an earlier one.
    pub fn on_value(&mut self, value: f32, (lo, hi): (f64, f64)) -> Received {
        let value = f64::from(value);
        let received = if value == 0.0 {
            Received::Unset
        } else if (lo..=hi).contains(&value) {
            Received::Configured(value)
        } else {
            Received::OutOfRange { value, lo, hi }
        };
        *self = match received {
            Received::Configured(v) => GlideSpeed::Configured(v),
            Received::Unset | Received::OutOfRange { .. } => GlideSpeed::ProfileDefault,
        };
        received
    }
}

/// PARAM_REQUEST_READ of [`PARAM_ID`] by name (index −1) for `system`/`component`.
pub fn request(system: u8, component: u8) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: system,
        target_component: component,
        param_id: CharArray::from(PARAM_ID),
    })
}

/// Whether a PARAM_VALUE is [`PARAM_ID`]'s.
pub fn is_glide_speed(m: &PARAM_VALUE_DATA) -> bool {
    m.param_id.to_str() == Ok(PARAM_ID)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_asks_three_times_then_keeps_the_profile_default() {
        let t0 = Instant::now();
        let mut g = GlideSpeed::new(t0);
        assert_eq!(g.poll(t0), Poll::Ask);
        assert_eq!(g.poll(t0 + ASK_EVERY / 2), Poll::Wait);
        assert_eq!(g.poll(t0 + ASK_EVERY), Poll::Ask);
        assert_eq!(g.poll(t0 + 2 * ASK_EVERY), Poll::Ask);
        assert_eq!(g.poll(t0 + 3 * ASK_EVERY), Poll::GaveUp);
        assert_eq!(g, GlideSpeed::ProfileDefault);
        assert_eq!(g.poll(t0 + 4 * ASK_EVERY), Poll::Wait);
        assert_eq!(g.eas_mps(), None);
    }

    #[test]
    fn a_value_in_the_polar_range_is_flown_and_zero_or_out_of_range_is_not() {
        // C182: 1.05 × 28.81 = 30.25 to 90.03 m/s EAS.
        let range = (30.25, 90.03);
        let mut g = GlideSpeed::new(Instant::now());
        assert_eq!(g.on_value(52.0, range), Received::Configured(52.0));
        assert_eq!(g.eas_mps(), Some(52.0));
        assert_eq!(g.on_value(0.0, range), Received::Unset);
        assert_eq!(g.eas_mps(), None);
        assert!(matches!(
            g.on_value(20.0, range),
            Received::OutOfRange { value, .. } if value == 20.0
        ));
        assert_eq!(g, GlideSpeed::ProfileDefault);
    }

    #[test]
    fn the_request_names_the_parameter_and_the_vehicle() {
        let MavMessage::PARAM_REQUEST_READ(r) = request(7, 1) else {
            panic!("not a PARAM_REQUEST_READ");
        };
        assert_eq!(
            (r.target_system, r.target_component, r.param_index),
            (7, 1, -1)
        );
        assert_eq!(r.param_id.to_str(), Ok(PARAM_ID));
    }
}
