//! `GET /v1/terrain/{z}/{x}/{y}.terrarium.png` (and `@2x`) and `GET /v1/terrain/tilejson.json`:
//! the configured DEM (`serve --dem`) as Terrarium XYZ tiles, for the dashboard's hillshade
//! (a MapLibre `raster-dem` source). Each pixel is the DEM pixel under its centre
//! ([`dem_tile`]), read through the shared DEM block cache on the solver threads; nodata is
//! transparent. Tiles outside the DEM or below the zoom where a tile would read too many DEM
//! blocks are 404, as is every route of a server without a DEM. Strong ETag and the tiles'
//! `Cache-Control`; no cache of rendered terrain tiles (a tile is re-read from the block cache,
//! milliseconds, and re-encoded).

use std::sync::Arc;

use axum::extract::{Path, State};
use axum::http::request::Parts;
use axum::http::HeaderMap;
use axum::response::Response;
use axum::routing::get;
use axum::Router;

use super::error::ApiError;
use super::input::spec::{Kind, Param};
use super::public_url::base_url;
use super::state::AppState;
use super::tiles::{cached_response, parse_address};
use crate::terrain::DemCache;
use crate::tiles::encode::terrarium;
use crate::tiles::field::dem::{dem_bounds, dem_tile, zoom_range};
use crate::tiles::grid::tilejson::{Layer, TileJson};

/// The `{y}` segment of a terrain tile (its `{z}` and `{x}` are the reach tiles').
pub const TERRAIN_Y: &[Param] = &[Param::path(
    "y",
    Kind::Text { default: None },
    "row 0 ..< 2^z and format: <row>.terrarium.png (256 px) or <row>@2x.terrarium.png (512 px)",
)];

/// The routes of this resource.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/v1/terrain/tilejson.json", get(tilejson))
        .route("/v1/terrain/{z}/{x}/{y}", get(tile))
}

/// The server's DEM, or the 404 of a server without one.
fn dem(state: &AppState) -> Result<Arc<DemCache>, ApiError> {
    state.terrain.clone().ok_or_else(|| {
        ApiError::NotFound("this server has no DEM (start it with `serve --dem FILE`)".to_string())
    })
}

/// `GET /v1/terrain/{z}/{x}/{y}.terrarium.png`: one Terrarium tile of the DEM.
pub async fn tile(
    State(state): State<Arc<AppState>>,
    Path((z, x, y)): Path<(String, String, String)>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let (id, size, layer) = parse_address(&z, &x, &y)?;
    if layer != Layer::Terrarium {
        return Err(ApiError::bad_param(
            "y",
            format!("`{y}` is not <row>[@2x].terrarium.png"),
        ));
    }
    let dem = dem(&state)?;
    let (min_zoom, _) = zoom_range(dem.geo_transform()[1].abs());
    let inside = dem_bounds(&dem).is_ok_and(|b| b.intersects(&id.bounds()));
    if id.z < min_zoom || !inside {
        return Err(ApiError::NotFound(format!(
            "terrain tile {}/{}/{} has no data (zoom {min_zoom}+ inside the DEM)",
            id.z, id.x, id.y
        )));
    }
    let png = state
        .compute
        .run(u64::MAX, move |_| {
            let heights =
                dem_tile(&dem, id, size).map_err(|e| ApiError::internal_from("DEM read", e))?;
            Ok(terrarium::heights_png(size, size, &heights)?)
        })
        .await?;
    Ok(cached_response(&state, &headers, &png, "image/png"))
}

/// `GET /v1/terrain/tilejson.json`: TileJSON 3.0.0 of the terrain tiles (the dashboard adds
/// its hillshade when this is found).
pub async fn tilejson(
    State(state): State<Arc<AppState>>,
    parts: Parts,
) -> Result<Response, ApiError> {
    let dem = dem(&state)?;
    let (min_zoom, max_zoom) = zoom_range(dem.geo_transform()[1].abs());
    let bounds = dem_bounds(&dem).map_err(|e| ApiError::internal_from("DEM bounds", e))?;
    let doc = TileJson::for_dem(&base_url(&state.config, &parts), bounds, min_zoom, max_zoom)?;
    let body = serde_json::to_vec(&doc)?;
    Ok(cached_response(
        &state,
        &parts.headers,
        &body,
        "application/json",
    ))
}
