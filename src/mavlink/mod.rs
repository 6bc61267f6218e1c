//! `reachmap mavlink`: a MAVLink bridge. It follows every vehicle on one link (telemetry in:
//! GLOBAL_POSITION_INT, VFR_HUD, WIND / WIND_COV, HIGH_LATENCY2), asks the service's
//! `GET /v1/reach` code for the reachable landing sites of each fresh state, and uploads the
//! best of them to the vehicle as its rally points (mission protocol, mission_type RALLY), with
//! a STATUSTEXT naming the best one when the set changes and at once when the engine fails.
//!
//! One file per concern: [`link`] (connection and reconnection), [`frame`] (framing and the
//! malformed-input count), [`telemetry`] (each vehicle's inputs and their ages), [`answer`]
//! (the reach query and the hysteresis), [`upload`] (the mission-upload state machine),
//! [`glide_speed`] (the autopilot's configured glide airspeed, asked by PARAM_REQUEST_READ),
//! [`statustext`], [`metrics`], [`fleet_push`] (`--server`), and [`bridge`] (the loop that ties
//! them together).

pub mod answer;
pub mod bridge;
pub mod fleet_push;
pub mod frame;
pub mod glide_speed;
pub mod link;
pub mod metrics;
pub mod statustext;
pub mod telemetry;
pub mod upload;

pub use bridge::{run, Config};
