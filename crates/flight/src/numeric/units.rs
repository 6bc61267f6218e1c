//! The physical constants and unit conversions of method §0, defined once for the core and
//! its callers.

/// Standard gravity g (m/s²), method §0.
pub const G0: f64 = 9.80665;

/// One knot in m/s (1852 m per hour), method §0.
pub const KT_MPS: f64 = 1852.0 / 3600.0;
