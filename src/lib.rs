//! reachmap: where can an engine-out fixed-wing aircraft still land?
//!
//! The crate is a functional core and imperative shells around it:
//! [`flight`] is the pure flight-performance math (no I/O, no async, no GDAL); everything else
//! (aircraft profiles, catalogue, terrain, tiles, HTTP, CLI) depends on it and never the reverse.
#![deny(missing_docs)]

pub mod aircraft;
pub mod catalogue;
pub mod cli;
pub mod config;
pub mod fleet;
pub use reachmap_flight as flight;
pub mod geodesy;
pub mod http;
pub mod mavlink;
pub mod priority;
pub mod qgc_plan;
pub mod rounding;
pub mod situation;
pub mod terrain;
pub mod tiles;
