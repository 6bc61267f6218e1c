//! The layers around every route: the bounds on the request head, CORS, the write-key check,
//! request metrics, and the layer that turns every error status into a problem+json body.

pub mod auth;
pub mod cors;
pub mod head;
pub mod metrics;
pub mod problem_layer;
