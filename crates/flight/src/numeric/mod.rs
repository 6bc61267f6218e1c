//! Numerical building blocks of the core: planar vectors, constants, the shared range error,
//! bracketed roots, bounded minimisation, quadrature, linear least squares, a fast bearing for
//! inner loops and the caller's stop signal for long computations.

pub mod fast_bearing;
pub(crate) mod gauss_legendre;
pub(crate) mod least_squares;
pub(crate) mod minimize;
pub mod out_of_range;
pub(crate) mod root;
pub mod stop;
pub mod units;
pub mod vec2;
