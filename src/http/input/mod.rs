//! Turning a request into validated input: the shared flight situation of the reach and
//! footprint routes, query-string parameters, the map routes' airspeeds, the unit-aware parameter names both read, JSON bodies with problem+json rejections, and the
//! wind-case body.

pub mod flight_query;
pub mod json_body;
pub mod map_speeds;
pub mod params;
pub mod spec;
pub mod terrain_query;
pub mod units;
pub mod wind_case;
