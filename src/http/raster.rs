//! `GET /v1/raster?aircraft=&wind_case=&bbox=W,S,E,N&res_m=&format=`: the reachable-height field
//! as a Float32 GeoTIFF (EPSG:4326, nodata −9999), tiled or Cloud-Optimized, written through GDAL.

use std::sync::Arc;

use axum::extract::{Query, State};
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::Response;
use axum::routing::get;
use axum::Router;

use super::error::ApiError;
use super::input::map_speeds::{MapSpeeds, SPEED_PARAMS};
use super::input::params::QueryParams;
use super::input::spec::{closed, Kind, Param, BBOX_PARTS};
use super::input::terrain_query::{TerrainQuery, TERRAIN_PARAMS};
use super::state::AppState;
use super::tiles::{cached_response, map_speeds, reach_map, MAP_AIRCRAFT, MAP_WIND_CASE};
use crate::situation::answer::SpeedsFlown;
use crate::terrain::statement::raster_metadata;
use crate::tiles::encode::geotiff::{geotiff_bytes, Layout};
use crate::tiles::field::reach_map::TerrainFieldError;
use crate::tiles::grid::raster_grid::RasterGrid;
use crate::tiles::grid::xyz::Bounds;

/// Largest raster served over HTTP, cells (the CLI allows `raster_grid::MAX_PIXELS`).
pub const MAX_HTTP_PIXELS: u64 = 1 << 20;

/// Largest terrain-aware raster served over HTTP, cells: each cell walks the DEM under its glide
/// (0.14 ms of CPU per cell in a debug build over the Cumberland ridges: 15 008 cells in 2.1 s,
/// docs/terrain.md), so 256 × 256 cells stay inside the request deadline; the CLI's
/// `raster --dem` has no such limit.
pub const MAX_HTTP_TERRAIN_PIXELS: u64 = 1 << 16;

/// The query parameters of `GET /v1/raster`.
pub const RASTER_PARAMS: &[Param] = &[
    MAP_AIRCRAFT,
    MAP_WIND_CASE,
    BBOX,
    Param::required(
        "res_m",
        closed(10.0, 100_000.0, "m", None),
        "cell size at the box's mid latitude (a grid above the HTTP cell limit is refused, 422)",
    ),
    Param::query(
        "format",
        Kind::OneOf {
            values: Layout::NAMES,
            default: Some("gtiff"),
        },
        "gtiff: a tiled GeoTIFF; cog: a Cloud-Optimized GeoTIFF (256-pixel tiles, overviews) for \
         HTTP range reads",
    ),
];

/// The terrain-aware products' grid: the reachable height on each cell and how it was found.
pub struct GridField {
    /// Required altitude AMSL per cell (row-major, north row first; `None`: not reachable below
    /// the cap).
    pub values: Vec<Option<f64>>,
    /// The map's cap (m AMSL).
    pub cap_alt_m: f64,
    /// How the terrain was used and the speeds flown, as raster metadata items.
    pub metadata: Vec<(&'static str, String)>,
    /// The configured airspeeds flown (absent: the model's own).
    pub speeds: Option<SpeedsFlown>,
}

/// `bbox=W,S,E,N` of the map products over a box.
pub const BBOX: Param = Param::required(
    "bbox",
    Kind::List {
        parts: BBOX_PARTS,
        unit: "degrees",
    },
    "box W,S,E,N",
);

/// The grid of `bbox` (`W,S,E,N`) at `res_m` that an HTTP map product may be computed on: at
/// most [`MAX_HTTP_PIXELS`] cells (else a 422 naming `res_m` and the way out).
pub fn http_grid([w, s, e, n]: [f64; 4], res_m: f64) -> Result<RasterGrid, ApiError> {
    let bounds =
        Bounds::new(w, s, e, n).map_err(|e| ApiError::out_of_range("bbox", e.to_string()))?;
    let grid = RasterGrid::new(bounds, res_m)
        .map_err(|e| ApiError::out_of_range("res_m", e.to_string()))?;
    if u64::from(grid.width) * u64::from(grid.height) > MAX_HTTP_PIXELS {
        return Err(ApiError::out_of_range(
            "res_m",
            format!("{}x{} cells is above the {MAX_HTTP_PIXELS} allowed over HTTP: raise res_m or shrink bbox", grid.width, grid.height),
        ));
    }
    Ok(grid)
}

/// The reachable-height field of (`aircraft`, `wind_case`) flown at `speeds` on `grid`: over the terrain when
/// `terrain` has a DEM (method §14.11, eq 90; at most [`MAX_HTTP_TERRAIN_PIXELS`] cells, else a
/// 422 naming `res_m`), the flat-earth map otherwise. On the solver threads, stopped at the
/// request's deadline.
pub async fn field_on_grid(
    state: &Arc<AppState>,
    aircraft: &str,
    wind_case: &str,
    grid: RasterGrid,
    terrain: TerrainQuery,
    speeds: &MapSpeeds,
) -> Result<GridField, ApiError> {
    let cells = u64::from(grid.width) * u64::from(grid.height);
    if terrain.dem.is_some() && cells > MAX_HTTP_TERRAIN_PIXELS {
        return Err(ApiError::out_of_range(
            "res_m",
            format!(
                "{}x{} cells is above the {MAX_HTTP_TERRAIN_PIXELS} a terrain-aware raster may have over HTTP: raise res_m, shrink bbox, use terrain=false or the CLI's raster --dem",
                grid.width, grid.height
            ),
        ));
    }
    let map = reach_map(state, aircraft, wind_case, speeds).await?;
    let flown = map.speeds();
    let speed_items = flown
        .as_ref()
        .map(SpeedsFlown::raster_metadata)
        .unwrap_or_default();
    state
        .compute
        .run(u64::MAX, move |deadline| {
            let cap_alt_m = map.cap_alt_m();
            match &terrain.dem {
                Some(dem) => {
                    let values = map
                        .raster_over_terrain(&grid, dem, &terrain.settings, deadline)
                        .map_err(|e| match e {
                            TerrainFieldError::Stopped(s) => ApiError::from(s),
                            other => ApiError::internal_from("terrain-aware raster", other),
                        })?;
                    Ok(GridField {
                        values,
                        cap_alt_m,
                        metadata: [
                            raster_metadata(Some((dem.path(), &terrain.settings))),
                            speed_items,
                        ]
                        .concat(),
                        speeds: flown,
                    })
                }
                None => Ok(GridField {
                    values: map.raster(&grid)?,
                    cap_alt_m,
                    metadata: [raster_metadata(None), speed_items].concat(),
                    speeds: flown,
                }),
            }
        })
        .await
}

/// The routes of this resource.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/v1/raster", get(raster))
}

/// `GET /v1/raster`.
pub async fn raster(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let mut q = QueryParams::of(pairs, &[RASTER_PARAMS, TERRAIN_PARAMS, SPEED_PARAMS]);
    let bbox = q.list("bbox");
    let res_m = q.number("res_m");
    let aircraft = q.text("aircraft");
    let wind_case = q.text("wind_case");
    let layout = q
        .one_of("format")
        .and_then(Layout::named)
        .unwrap_or_default();
    let terrain = TerrainQuery::parse(&mut q, state.config.clearances, state.terrain.as_ref());
    let speeds = map_speeds(&mut q, &state, aircraft.as_deref().unwrap_or_default());
    q.finish()?;
    let (Some([w, s, e, n]), Some(res_m), Some(aircraft), Some(wind_case)) =
        (bbox, res_m, aircraft, wind_case)
    else {
        return Err(ApiError::bad_param("bbox", "required"));
    };
    let grid = http_grid([w, s, e, n], res_m)?;
    let field = field_on_grid(&state, &aircraft, &wind_case, grid, terrain, &speeds).await?;
    let tif = state
        .compute
        .run(u64::MAX, move |_| {
            geotiff_bytes(&grid, &field.values, layout, &field.metadata).map_err(ApiError::from)
        })
        .await?;
    let mut resp = cached_response(&state, &headers, &tif, "image/tiff");
    resp.headers_mut().insert(
        header::CONTENT_DISPOSITION,
        HeaderValue::from_static(match layout {
            Layout::Tiled => "attachment; filename=\"reach.tif\"",
            Layout::Cog => "attachment; filename=\"reach.cog.tif\"",
        }),
    );
    Ok(resp)
}
