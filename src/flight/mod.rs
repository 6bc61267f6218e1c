//! The pure flight-performance core (SPEC_MATH §0–§11).
//!
//! No I/O, no async, no GDAL: an onboard autopilot can embed it. Units are SI; angles are radians,
//! clockwise from true north; positions are local east/north metres ([`Vec2`]).

pub mod atmosphere;
pub mod circuit;
pub mod descent;
pub mod envelope;
pub mod fast_bearing;
pub mod footprint;
mod gauss_legendre;
pub mod glide;
pub mod integrate;
pub mod measured_polar;
mod minimize;
pub mod out_of_range;
pub mod physics;
pub mod polar;
pub mod polar_fit;
pub mod reach;
pub mod reach_height;
pub mod reach_table;
mod root;
pub mod speed_to_fly;
pub mod table_inverse;
pub mod turn;
pub mod units;
pub mod vec2;
pub mod wind;

pub use atmosphere::Atmosphere;
pub use glide::{
    glide_heading, glide_track, height_for_track_distance, GlideError, GlideSettings, LegMotion,
    StraightGlide,
};
pub use integrate::{
    fly, FlightState, IntegrateError, IntegratorOptions, Manoeuvre, StraightMode, Trajectory,
};
pub use out_of_range::OutOfRange;
pub use physics::Physics;
pub use polar::{BestGlide, ParabolicFit, Polar, PolarError, PolarGeometry, SpeedLimits};
pub use speed_to_fly::{speed_to_fly, SpeedPolicy, SpeedToFly, SpeedToFlyError};
pub use turn::{turn, turn_at_tas, turn_speed_eas_mps, Side, Turn, TurnError, TurnModel};
pub use vec2::Vec2;
pub use wind::{from_met, Hemisphere, Wind, WindError, WindKnot, WindProfile};
