//! The answers: glide footprints, which landing sites can be reached (solved exactly or read off a
//! glide table) and with how much to spare, and the reachable-height field of the tiles.

pub mod bounds;
pub(crate) mod exact;
pub mod footprint;
pub mod height;
pub mod query;
pub mod rank;
pub mod table;
pub mod terrain;
pub mod terrain_sweep;

pub use exact::*;
pub use query::*;
