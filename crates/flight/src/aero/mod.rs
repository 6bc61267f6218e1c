//! The aircraft and the air it glides through: the standard atmosphere, the sink polar (closed
//! form, measured, or fitted from flight data, with a turn-sink correction from banked glides),
//! the speed to fly, the wind, and what the glide conserves (small-angle or energy-consistent
//! physics).

pub mod atmosphere;
pub mod measured_polar;
pub mod parabola;
pub mod physics;
pub mod polar;
pub mod polar_error;
pub mod polar_fit;
pub mod speed_to_fly;
pub mod turn_sink;
pub mod turn_sink_fit;
pub mod wind;
