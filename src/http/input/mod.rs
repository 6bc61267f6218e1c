//! Turning a request into validated input: the shared flight situation of the reach and
//! footprint routes, query-string parameters, and JSON bodies with problem+json rejections.

pub mod flight_query;
pub mod json_body;
pub mod params;
