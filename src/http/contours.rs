//! `GET /v1/contours/{aircraft}/{wind_case}.geojson?bbox=W,S,E,N&interval_m=&res_m=`: isolines
//! of the reachable-height field (required altitude AMSL every `interval_m`) as a GeoJSON
//! FeatureCollection of MultiLineStrings, for a GIS to style as vectors. Over the server's DEM
//! when it has one (the terrain-aware field, method §14.11, eq 90), unless `terrain=false`.

use crate::rounding::coordinate;
use std::sync::Arc;

use axum::extract::{Path, Query, State};
use axum::http::HeaderMap;
use axum::response::Response;
use axum::routing::get;
use axum::Router;
use serde_json::{json, Value};

use super::error::ApiError;
use super::input::map_speeds::SPEED_PARAMS;
use super::input::params::QueryParams;
use super::input::spec::{closed, Param};
use super::input::terrain_query::{TerrainQuery, TERRAIN_PARAMS};
use super::raster::{field_on_grid, http_grid, BBOX};
use super::state::AppState;
use super::tiles::{cached_response, map_speeds};
use crate::tiles::encode::contours::{isolines, levels, ContourError};

/// The query parameters of the contour route.
pub const CONTOUR_PARAMS: &[Param] = &[
    BBOX,
    Param::query(
        "interval_m",
        closed(10.0, 5000.0, "m", Some(100.0)),
        "altitude between isolines (levels are its multiples; too many levels over the box is a 422)",
    ),
    Param::query(
        "res_m",
        closed(10.0, 100_000.0, "m", Some(250.0)),
        "cell size of the field the lines are traced on (a grid above the HTTP cell limit is refused, 422)",
    ),
];

/// The routes of this resource.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/v1/contours/{aircraft}/{wind_case}", get(contours))
}

/// `GET /v1/contours/{aircraft}/{wind_case}.geojson`.
pub async fn contours(
    State(state): State<Arc<AppState>>,
    Path((aircraft, file)): Path<(String, String)>,
    Query(pairs): Query<Vec<(String, String)>>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let wind_case = file
        .strip_suffix(".geojson")
        .ok_or_else(|| {
            ApiError::bad_param("wind_case", format!("`{file}` does not end in .geojson"))
        })?
        .to_string();
    let mut q = QueryParams::of(pairs, &[CONTOUR_PARAMS, TERRAIN_PARAMS, SPEED_PARAMS]);
    let bbox = q.list("bbox");
    let interval_m = q.number("interval_m");
    let res_m = q.number("res_m");
    let terrain = TerrainQuery::parse(&mut q, state.config.clearances, state.terrain.as_ref());
    let speeds = map_speeds(&mut q, &state, &aircraft);
    q.finish()?;
    let (Some(bbox), Some(interval_m), Some(res_m)) = (bbox, interval_m, res_m) else {
        return Err(ApiError::bad_param("bbox", "required"));
    };
    let grid = http_grid(bbox, res_m)?;
    let echo = terrain.echo();
    let field = field_on_grid(&state, &aircraft, &wind_case, grid, terrain, &speeds).await?;
    let body = state
        .compute
        .run(u64::MAX, move |_| {
            let cap_m = field.cap_alt_m;
            let levels = levels(&field.values, interval_m, cap_m).map_err(contour_error)?;
            let lines = isolines(&grid, &field.values, cap_m, &levels).map_err(contour_error)?;
            let features: Vec<Value> = lines
                .iter()
                .filter(|l| !l.lines.is_empty())
                .map(|l| {
                    let coordinates: Vec<Vec<[f64; 2]>> = l
                        .lines
                        .iter()
                        .map(|line| {
                            line.iter()
                                .map(|p| [coordinate(p.lon_deg), coordinate(p.lat_deg)])
                                .collect()
                        })
                        .collect();
                    json!({
                        "type": "Feature",
                        "properties": {"required_alt_m": l.alt_m, "interval_m": interval_m},
                        "geometry": {"type": "MultiLineString", "coordinates": coordinates},
                    })
                })
                .collect();
            let mut doc = json!({
                "type": "FeatureCollection",
                "features": features,
                "cap_alt_m": cap_m,
                "res_m": res_m,
            });
            if let Some(echo) = echo {
                doc["terrain"] = serde_json::to_value(echo)?;
            }
            if let Some(echo) = &field.speeds {
                doc["speeds"] = serde_json::to_value(echo)?;
            }
            serde_json::to_vec(&doc).map_err(ApiError::from)
        })
        .await?;
    Ok(cached_response(
        &state,
        &headers,
        &body,
        "application/geo+json",
    ))
}

/// A contour failure: too many levels is the caller's (422 naming `interval_m`), a size mismatch
/// the server's.
fn contour_error(e: ContourError) -> ApiError {
    match e {
        ContourError::TooManyLevels { .. } => ApiError::out_of_range("interval_m", e.to_string()),
        ContourError::Size { .. } => ApiError::internal_from("isolines", e),
    }
}
