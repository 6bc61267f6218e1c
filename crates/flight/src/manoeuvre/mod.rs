//! What the gliding aircraft flies: turns, straight glides, the descent that strings them
//! together, configured airspeeds, the landing circuit, and the RK4 reference integrator every
//! fast path is tested against.

pub mod circuit;
pub mod descent;
pub mod glide;
pub mod integrate;
pub mod speeds;
pub mod turn;
