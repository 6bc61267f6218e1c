//! `GET /v1/reach/height?lat=&lon=&aircraft=&wind_case=`: the reachable height at a point
//! (docs/tiles.md) and the landing that achieves it.

use std::sync::Arc;

use axum::extract::{Query, State};
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;

use super::error::ApiError;
use super::input::params::QueryParams;
use super::state::AppState;
use super::tiles::reach_map;
use crate::geodesy::LatLon;

/// The routes of this resource.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/v1/reach/height", get(reach_height))
}

/// The answer; the landing fields are `null` when nothing is reachable at or below the cap.
#[derive(Debug, Serialize)]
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
    let mut q = QueryParams::new(pairs, &["lat", "lon", "aircraft", "wind_case"]);
    let lat = q.req_f64("lat", -90.0..=90.0);
    let lon = q.req_f64("lon", -180.0..=180.0);
    let aircraft = q.raw("aircraft").unwrap_or("c182").to_string();
    let wind_case = q.raw("wind_case").unwrap_or("calm").to_string();
    q.finish()?;
    let (Some(lat), Some(lon)) = (lat, lon) else {
        return Err(ApiError::bad_param("lat/lon", "required"));
    };
    let map = reach_map(&state, &aircraft, &wind_case).await?;
    let cap_alt_m = map.cap_alt_m();
    let r = tokio::task::spawn_blocking(move || map.at(LatLon::new(lat, lon))).await??;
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
