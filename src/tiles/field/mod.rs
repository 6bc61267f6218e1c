//! What each pixel's value is: the reachable-height field of the core sampled on pixel grids,
//! block by block, and the map of one (aircraft, wind case) that owns the landing targets.

pub mod block_field;
pub mod dem;
pub mod inputs;
pub mod reach_map;
pub mod sample;
pub mod sweep_cache;
