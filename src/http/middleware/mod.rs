//! The layers around every route: the write-key check, request metrics, and the layer that turns
//! every error status into a problem+json body.

pub mod auth;
pub mod metrics;
pub mod problem_layer;
