//! The physical constants and unit conversions of SPEC_MATH §0, defined once for the core and
//! its callers.

/// Standard gravity g (m/s²), SPEC_MATH §0.
pub const G0: f64 = 9.80665;

/// One knot in m/s (1852 m per hour), SPEC_MATH §0.
pub const KT_MPS: f64 = 1852.0 / 3600.0;
