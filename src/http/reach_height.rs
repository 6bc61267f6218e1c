//! `GET /v1/reach/height?lat=&lon=&aircraft=&wind_case=`: the reachable height at a point
//! (docs/tiles.md) and the landing that achieves it.

use std::sync::Arc;

use axum::extract::{Query, State};
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;

use super::error::ApiError;
use super::input::params::QueryParams;
use super::input::spec::{number, query_names, Param};
use super::state::AppState;
use super::tiles::{reach_map, MAP_AIRCRAFT, MAP_WIND_CASE};
use crate::geodesy::LatLon;
use crate::situation::{LAT_DEG, LON_DEG};
use utoipa::ToSchema;

/// The routes of this resource.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/v1/reach/height", get(reach_height))
}

/// The query parameters of `GET /v1/reach/height`.
pub const HEIGHT_PARAMS: &[Param] = &[LAT, LON, MAP_AIRCRAFT, MAP_WIND_CASE];

const LAT: Param = Param::required("lat", number(LAT_DEG, "degrees", None), "point latitude");
const LON: Param = Param::required("lon", number(LON_DEG, "degrees", None), "point longitude");

/// The answer; the landing fields are `null` when nothing is reachable at or below the cap.
#[derive(Debug, Serialize, ToSchema)]
pub struct ReachHeightDto {
    /// Whether any site is reachable from at or below `cap_alt_m`.
    pub reachable: bool,
    /// Minimum altitude AMSL from which a straight glide reaches a circuit join point (m).
    pub required_alt_m: Option<f64>,
    /// Catalogue id of the site that achieves it.
    pub site_id: Option<String>,
    /// Its landing heading, degrees true.
    pub landing_heading_deg: Option<f64>,
    /// Join point latitude, degrees.
    pub join_lat: Option<f64>,
    /// Join point longitude, degrees.
    pub join_lon: Option<f64>,
    /// Join point altitude AMSL (m).
    pub join_alt_m: Option<f64>,
    /// The altitude cap of the map (m AMSL).
    pub cap_alt_m: f64,
}

/// `GET /v1/reach/height`.
pub async fn reach_height(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Json<ReachHeightDto>, ApiError> {
    let mut q = QueryParams::new(pairs, &query_names(&[HEIGHT_PARAMS]));
    let lat = q.number(&LAT);
    let lon = q.number(&LON);
    let aircraft = q.text(&MAP_AIRCRAFT);
    let wind_case = q.text(&MAP_WIND_CASE);
    q.finish()?;
    let (Some(lat), Some(lon), Some(aircraft), Some(wind_case)) = (lat, lon, aircraft, wind_case)
    else {
        return Err(ApiError::bad_param("lat/lon", "required"));
    };
    let map = reach_map(&state, &aircraft, &wind_case).await?;
    let cap_alt_m = map.cap_alt_m();
    let r = state
        .compute
        .run(0, move |_| Ok(map.at(LatLon::new(lat, lon))?))
        .await?;
    Ok(Json(match r {
        Some(r) => ReachHeightDto {
            reachable: true,
            required_alt_m: Some(r.required_alt_m),
            site_id: Some(r.site_id),
            landing_heading_deg: Some(r.landing_heading_rad.to_degrees()),
            join_lat: Some(r.join.lat_deg),
            join_lon: Some(r.join.lon_deg),
            join_alt_m: Some(r.join_alt_m),
            cap_alt_m,
        },
        None => ReachHeightDto {
            reachable: false,
            required_alt_m: None,
            site_id: None,
            landing_heading_deg: None,
            join_lat: None,
            join_lon: None,
            join_alt_m: None,
            cap_alt_m,
        },
    }))
}
