//! Glide lookup tables per (aircraft, wind case, model), for straight-glide queries in O(1), and
//! their repeated inversion for the reachable-height field.

pub mod fingerprint;
pub mod glide_table;
pub mod inverse;
