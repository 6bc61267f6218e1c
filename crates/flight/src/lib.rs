//! The pure flight-performance core of reachmap (method §0–§11).
//!
//! No I/O, no async, no GDAL: an onboard autopilot can embed it. Units are SI; angles are radians,
//! clockwise from true north; positions are local east/north metres ([`Vec2`]).
//!
//! The folders, innermost first: [`numeric`] (vectors, units, root finding, quadrature),
//! [`aero`] (atmosphere, polar, speed to fly, wind, what the glide conserves), [`manoeuvre`]
//! (turns, straight glides, the descent, circuits, the reference integrator), [`table`] (glide
//! lookup tables and their inversion), [`reach`] (footprints, reachable sites, reachable
//! height) and [`terrain`] (the conservative terrain check of a flown path).
#![deny(missing_docs)]

pub mod aero;
pub mod manoeuvre;
pub mod numeric;
pub mod reach;
pub mod table;
pub mod terrain;
#[cfg(any(test, feature = "test-support"))]
pub mod test_support;

pub use aero::atmosphere::Atmosphere;
pub use aero::parabola::ParabolicFit;
pub use aero::physics::Physics;
pub use aero::polar::{BestGlide, Polar, PolarGeometry, SpeedLimits};
pub use aero::polar_error::PolarError;
pub use aero::speed_to_fly::{speed_to_fly, SpeedPolicy, SpeedToFly, SpeedToFlyError};
pub use aero::wind::{from_met, Hemisphere, Wind, WindError, WindKnot, WindProfile};
pub use manoeuvre::glide::{
    glide, height_for_track_distance, motion, GlideError, GlideSettings, Hold, LegMotion,
    StraightGlide,
};
pub use manoeuvre::integrate::{
    fly, FlightState, IntegrateError, IntegratorOptions, Manoeuvre, StraightMode, Trajectory,
};
pub use manoeuvre::speeds::{Speeds, SpeedsError};
pub use manoeuvre::turn::{
    turn, turn_at_tas, turn_speed_eas_mps, Side, Turn, TurnError, TurnModel,
};
pub use numeric::out_of_range::OutOfRange;
pub use numeric::vec2::Vec2;
