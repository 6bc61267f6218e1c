//! Reachable-height map tiles: colour PNG and Terrarium XYZ tiles, TileJSON 3.0
//! and the legend, with strong ETags (`If-None-Match` → 304), `Cache-Control` from the config,
//! an in-memory tile cache bounded in bytes, and 404 for tiles outside the data bounds (so
//! MapLibre overscales the parent) — never a 500 for any address.
//!
//! Also the shared resolution of `{aircraft}/{wind_case}` into a cached [`ReachMap`], used by the
//! point and raster resources.

use std::sync::Arc;
use std::time::Instant;

use axum::extract::{Path, State};
use axum::http::request::Parts;
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;

use super::error::ApiError;
use super::glide_tables::TableKey;
use super::input::map_speeds::{MapSpeeds, SPEED_PARAMS};
use super::input::params::QueryParams;
use super::input::spec::{Kind, Param};
use super::input::terrain_query::{TerrainQuery, TERRAIN_PARAMS};
use super::public_url::base_url;
use super::state::AppState;
use crate::aircraft::Aircraft;
use crate::catalogue::landing::LandingFilter;
use crate::flight::reach::height::ReachHeightOptions;
use crate::geodesy::{LatLon, LocalFrame};
use crate::situation::{circuit_speeds_note, Model};
use crate::tiles::encode::colour_ramp::ColourRamp;
use crate::tiles::encode::field_png::{colour_pixels, terrain_rgb_pixels, terrarium_pixels};
use crate::tiles::encode::legend::legend_png;
use crate::tiles::encode::png_encode::{encode, Effort};
use crate::tiles::field::reach_map::{ReachMap, TerrainFieldError};
use crate::tiles::grid::tilejson::{Layer, TileJson, TileTerrain, TERRAIN_UNKNOWN};
use crate::tiles::grid::xyz::{Bounds, TileId, MAX_LAT_DEG, MAX_ZOOM};
use crate::tiles::serve::etag::{etag_of, if_none_match_hits, weak_etag_of};
use crate::tiles::serve::tile::{TerrainKey, Tile, TileKey};

/// Lowest zoom served: a z5 tile is ~1000 km wide; below that a tile would gather thousands of
/// sites (clients overscale down from here, TileJSON `minzoom`).
pub const MIN_ZOOM: u8 = 5;
/// Highest zoom advertised in TileJSON (clients overscale beyond; deeper tiles are still served).
pub const MAX_ADVERTISED_ZOOM: u8 = 14;

/// `aircraft=` of the map routes given in the query (point height, raster).
pub const MAP_AIRCRAFT: Param = Param::query(
    "aircraft",
    Kind::Text {
        default: Some("c182"),
    },
    "aircraft profile id (GET /v1/aircraft)",
);
/// `wind_case=` of the map routes given in the query.
pub const MAP_WIND_CASE: Param = Param::query(
    "wind_case",
    Kind::Text {
        default: Some("calm"),
    },
    "wind case id (GET /v1/wind-cases)",
);
/// The `{aircraft}/{wind_case}` path segments of the tile routes.
pub const MAP_PATH: &[Param] = &[
    Param::path(
        "aircraft",
        Kind::Text { default: None },
        "aircraft profile id (GET /v1/aircraft)",
    ),
    Param::path(
        "wind_case",
        Kind::Text { default: None },
        "wind case id (GET /v1/wind-cases)",
    ),
];
/// The `{z}/{x}/{y}` path segments of a tile (after [`MAP_PATH`]).
pub const TILE_PATH: &[Param] = &[
    Param::path(
        "z",
        Kind::Integer {
            min: 0,
            max: MAX_ZOOM as u64,
            default: None,
        },
        "zoom (tiles below the minimum zoom of the TileJSON are 404)",
    ),
    Param::path(
        "x",
        Kind::Integer {
            min: 0,
            max: u32::MAX as u64,
            default: None,
        },
        "column, 0 ..< 2^z",
    ),
    Param::path(
        "y",
        Kind::Text { default: None },
        "row 0 ..< 2^z and format: <row>.png (colour, 256 px), <row>@2x.png (512 px), \
         <row>[@2x].terrarium.png (Terrarium) or <row>[@2x].terrainrgb.png (Mapbox terrain-RGB)",
    ),
];
/// The query parameters of the TileJSON route (with the terrain and speed parameters, which its
/// tile URLs then carry).
pub const TILEJSON_QUERY: &[Param] = &[Param::query(
    "encoding",
    Kind::OneOf {
        values: Layer::NAMES,
        default: Some("colour"),
    },
    "which tiles the TileJSON points at",
)];

/// `Server-Timing` of a tile (W3C Server Timing): milliseconds waiting for a solver thread,
/// sampling the field and encoding the PNG when it was rendered, or `cache;desc=hit` when it
/// came from the tile cache.
const SERVER_TIMING: header::HeaderName = header::HeaderName::from_static("server-timing");

/// The routes of this resource.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/v1/tiles/legend.png", get(legend))
        .route(
            "/v1/tiles/{aircraft}/{wind_case}/tilejson.json",
            get(tilejson),
        )
        .route("/v1/tiles/{aircraft}/{wind_case}/{z}/{x}/{y}", get(tile))
}

/// The cached map of (`aircraft`, `wind_case`) flown at `speeds` over the current catalogue,
/// built on first use (off the async threads) on the `corrected` glide table of the shared cache
/// (`AppState::glide_tables`) at its glide speed. Unknown aircraft or wind case: 404; catalogue
/// loading: 503; configured speeds at which no site has a circuit: 422 naming the speed.
pub async fn reach_map(
    state: &Arc<AppState>,
    aircraft: &str,
    wind_case: &str,
    speeds: &MapSpeeds,
) -> Result<Arc<ReachMap>, ApiError> {
    Ok(generation_map(state, aircraft, wind_case, speeds).await?.1)
}

/// The map speeds of `aircraft` given in `q` (see [`MapSpeeds::parse`]).
pub fn map_speeds(q: &mut QueryParams, state: &AppState, aircraft: &str) -> MapSpeeds {
    MapSpeeds::parse(q, state.aircraft(aircraft).as_deref())
}

/// [`reach_map`] with the generation of the catalogue snapshot it is drawn from (what the
/// tiles rendered from it are cached under).
async fn generation_map(
    state: &Arc<AppState>,
    aircraft: &str,
    wind_case: &str,
    speeds: &MapSpeeds,
) -> Result<(u64, Arc<ReachMap>), ApiError> {
    if !state.is_ready() {
        return Err(ApiError::NotReady);
    }
    let case = state
        .wind_cases()
        .get(wind_case)
        .cloned()
        .ok_or_else(|| ApiError::NotFound(format!("no wind case `{wind_case}`")))?;
    let wind_key = case.wind_key();
    let wind = case
        .wind()
        .ok_or_else(|| {
            ApiError::out_of_range("wind_case", "its knots do not make a valid wind profile")
        })?
        .wind();
    let profile = state
        .aircraft(aircraft)
        .ok_or_else(|| ApiError::NotFound(format!("no aircraft `{aircraft}`")))?;
    let catalogue = state.catalogue();
    let generation = catalogue.generation();
    let key = speeds.key();
    let map = match state.tiles.cached_map(generation, aircraft, wind_case, key) {
        Some(map) => map,
        None => {
            let (st, profile) = (state.clone(), profile.clone());
            let (aircraft, wind_case, flown) =
                (aircraft.to_string(), wind_case.to_string(), speeds.speeds);
            state
                .compute
                .run(u64::MAX, move |_| {
                    st.tiles.map(generation, &aircraft, &wind_case, key, || {
                        let filter = LandingFilter::default();
                        let sites = catalogue.index.sites().iter().filter(|s| filter.accepts(s));
                        let key = TableKey {
                            aircraft: aircraft.clone(),
                            wind: wind_key,
                            model: "corrected",
                            glide_eas_bits: flown.glide_eas_mps.map(f64::to_bits),
                        };
                        let table = st
                            .glide_tables
                            .get_or_build(&key, || {
                                Model::Corrected.table_descent(
                                    &profile,
                                    wind.clone(),
                                    flown.glide_eas_mps,
                                )
                            })
                            .map_err(|e| ApiError::out_of_range("aircraft", e.to_string()))?;
                        Ok(ReachMap::new(
                            sites,
                            ReachMap::descent_of(&profile, wind, &flown),
                            table,
                            ReachHeightOptions::default(),
                            ColourRamp::default_ramp().cap_alt_m(),
                        ))
                    })
                })
                .await?
        }
    };
    no_circuit_at(&map, speeds, &profile)?;
    Ok((generation, map))
}

/// A 422 naming the speed given when `map` has no site because no circuit can be flown at its
/// speeds (method §14.16, eq 92: its turns would leave no base leg), rather than an empty map.
fn no_circuit_at(map: &ReachMap, speeds: &MapSpeeds, aircraft: &Aircraft) -> Result<(), ApiError> {
    let name = match speeds.given {
        (_, Some(_)) => "turn_eas_mps",
        (Some(_), None) => "glide_eas_mps",
        (None, None) => return Ok(()),
    };
    if map.data_bounds().is_some() || map.skipped_sites() == 0 {
        return Ok(());
    }
    let bank_rad = aircraft.default_bank_rad;
    Err(ApiError::out_of_range(
        name,
        format!(
            "no site has a landing circuit at {:.1}° bank{}: its 90° turns lose more than the base leg leaves",
            bank_rad.to_degrees(),
            circuit_speeds_note(&speeds.speeds, &aircraft.polar, bank_rad)
        ),
    ))
}

/// A `200` with `bytes`, `content_type`, a strong ETag and the configured `Cache-Control`, or
/// `304` when `If-None-Match` matches.
pub fn cached_response(
    state: &AppState,
    req: &HeaderMap,
    bytes: &[u8],
    content_type: &'static str,
) -> Response {
    tagged_response(state, req, &etag_of(bytes), bytes, content_type)
}

/// [`cached_response`] with the given `etag`.
fn tagged_response(
    state: &AppState,
    req: &HeaderMap,
    etag: &str,
    bytes: &[u8],
    content_type: &'static str,
) -> Response {
    let mut headers = HeaderMap::new();
    if let Ok(v) = HeaderValue::from_str(etag) {
        headers.insert(header::ETAG, v);
    }
    if let Ok(v) = HeaderValue::from_str(&state.config.tile_cache_control) {
        headers.insert(header::CACHE_CONTROL, v);
    }
    let hit = req
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| if_none_match_hits(v, etag));
    if hit {
        return (StatusCode::NOT_MODIFIED, headers).into_response();
    }
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    (StatusCode::OK, headers, bytes.to_vec()).into_response()
}

/// `GET /v1/tiles/legend.png`: the colour ramp with its altitudes.
pub async fn legend(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let png = legend_png(&ColourRamp::default_ramp())?;
    Ok(cached_response(&state, &headers, &png, "image/png"))
}

/// A tile index segment: decimal digits only (no sign, no spaces), so `+5` and `5` are not two
/// addresses of one tile.
fn parse_index<T: std::str::FromStr>(seg: &str) -> Option<T> {
    if seg.is_empty() || !seg.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    seg.parse().ok()
}

/// The `{y}` segment: `<row>[@2x].<suffix>` with a [`Layer::suffix`] (`123.png`,
/// `123@2x.terrarium.png`, `123.terrainrgb.png`, …): the row, the pixel size and the layer.
pub fn parse_y(seg: &str) -> Option<(u32, u32, Layer)> {
    // Longest suffix first: every numeric suffix also ends in `.png`.
    let (stem, layer) = Layer::ALL
        .into_iter()
        .rev()
        .find_map(|l| Some((seg.strip_suffix(&format!(".{}", l.suffix()))?, l)))?;
    let (num, size) = match stem.strip_suffix("@2x") {
        Some(n) => (n, 512),
        None => (stem, 256),
    };
    Some((parse_index(num)?, size, layer))
}

/// The `{z}/{x}/{y}` of a tile URL: the tile, its size in pixels (256 or 512) and its layer; a
/// malformed or out-of-range address is a 400 naming the segment.
pub fn parse_address(z: &str, x: &str, y: &str) -> Result<(TileId, u32, Layer), ApiError> {
    let z: u8 = parse_index(z)
        .ok_or_else(|| ApiError::bad_param("z", format!("`{z}` is not a zoom 0 ..= {MAX_ZOOM}")))?;
    let x: u32 = parse_index(x)
        .ok_or_else(|| ApiError::bad_param("x", format!("`{x}` is not a tile column")))?;
    let (y, size, layer) = parse_y(y).ok_or_else(|| {
        ApiError::bad_param(
            "y",
            format!("`{y}` is not <row>[@2x].png, <row>[@2x].terrarium.png or <row>[@2x].terrainrgb.png"),
        )
    })?;
    let id = TileId::new(z, x, y).map_err(|e| ApiError::bad_param("z/x/y", e.to_string()))?;
    Ok((id, size, layer))
}

/// The terrain a tile is checked against, as cached: the DEM and the clearances (bits).
fn terrain_key(terrain: &TerrainQuery) -> Option<TerrainKey> {
    let dem = terrain.dem.as_ref()?;
    let c = terrain.settings.clearances;
    Some(TerrainKey {
        dem: dem.path().to_string(),
        en_route_bits: c.en_route_m().to_bits(),
        circuit_bits: c.circuit_m().to_bits(),
    })
}

/// `GET /v1/tiles/{aircraft}/{wind_case}/{z}/{x}/{y}.png` (and `@2x`, `.terrarium.png`); on a
/// server with a DEM the terrain-aware value (method §14.11, eqs 90, 93) unless `terrain=false`,
/// with the clearances of the query.
pub async fn tile(
    State(state): State<Arc<AppState>>,
    Path((aircraft, wind_case, z, x, y)): Path<(String, String, String, String, String)>,
    axum::extract::Query(pairs): axum::extract::Query<Vec<(String, String)>>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let mut q = QueryParams::of(pairs, &[TERRAIN_PARAMS, SPEED_PARAMS]);
    let terrain = TerrainQuery::parse(&mut q, state.config.clearances, state.terrain.as_ref());
    let speeds = map_speeds(&mut q, &state, &aircraft);
    q.finish()?;
    let (id, size, layer) = parse_address(&z, &x, &y)?;
    let (z, x, y) = (id.z, id.x, id.y);
    let (generation, map) = generation_map(&state, &aircraft, &wind_case, &speeds).await?;
    let inside = map
        .data_bounds()
        .is_some_and(|b| b.intersects(&id.bounds()));
    if z < MIN_ZOOM || !inside {
        return Err(ApiError::NotFound(format!(
            "tile {z}/{x}/{y} has no data (zoom {MIN_ZOOM}+ inside the data bounds)"
        )));
    }
    let key = TileKey {
        generation,
        aircraft,
        wind_case,
        zxy: (z, x, y),
        size,
        layer,
        terrain: terrain_key(&terrain),
        speeds: speeds.key(),
    };
    let salt = [
        key.terrain
            .as_ref()
            .map_or_else(Vec::new, TerrainKey::etag_salt),
        key.speeds.etag_salt(),
    ]
    .concat();
    let salt = (!salt.is_empty()).then_some(salt);
    let sweeps = state.sweeps.clone();
    let (tile, timing) = match state.tiles.cached_tile(&key) {
        Some(t) => (t, "cache;desc=hit".to_string()),
        None => {
            let asked = Instant::now();
            let (tile, pixels, wait_ms, field_ms, encode_ms) = state
                .compute
                .run(u64::MAX, move |deadline| {
                    let t0 = Instant::now();
                    let grid = match &terrain.dem {
                        Some(dem) => {
                            map.tile_over_terrain(
                                id,
                                size,
                                dem,
                                &sweeps,
                                &terrain.settings,
                                deadline,
                            )
                            .map_err(|e| match e {
                                TerrainFieldError::Stopped(s) => ApiError::from(s),
                                other => ApiError::internal_from("terrain-aware tile", other),
                            })?
                            .0
                        }
                        None => map.tile(id, size)?.0,
                    };
                    let t1 = Instant::now();
                    let pixels = match layer {
                        Layer::Colour => colour_pixels(&grid, &ColourRamp::default_ramp()),
                        Layer::Terrarium => terrarium_pixels(&grid),
                        Layer::TerrainRgb => terrain_rgb_pixels(&grid),
                    };
                    let tile = Tile {
                        etag: match &salt {
                            Some(salt) => weak_etag_of(&[pixels.data.as_slice(), salt].concat()),
                            None => weak_etag_of(&pixels.data),
                        },
                        png: encode(&pixels, Effort::Fast).map_err(ApiError::from)?,
                    };
                    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
                    Ok((tile, pixels, ms(t0 - asked), ms(t1 - t0), ms(t1.elapsed())))
                })
                .await?;
            let tile = Arc::new(tile);
            state.tiles.store_tile(key, tile.clone(), Some(pixels));
            (
                tile,
                format!(
                    "wait;dur={wait_ms:.3}, field;dur={field_ms:.3}, encode;dur={encode_ms:.3}"
                ),
            )
        }
    };
    let mut response = tagged_response(&state, &headers, &tile.etag, &tile.png, "image/png");
    if let Ok(v) = HeaderValue::from_str(&timing) {
        response.headers_mut().insert(SERVER_TIMING, v);
    }
    Ok(response)
}

/// The terrain statement of a layer and the query its tile URLs carry, on a server with a DEM
/// (`None` without one: the document is as it always was).
fn tile_terrain(terrain: &TerrainQuery, centre: LatLon) -> Option<(TileTerrain, String)> {
    let echo = terrain.echo()?;
    let Some(dem) = &terrain.dem else {
        let t = TileTerrain {
            terrain: "off",
            terrain_clearance_m: echo.terrain_clearance_m,
            circuit_clearance_m: echo.circuit_clearance_m,
            terrain_dem: None,
            terrain_cell_m: None,
            terrain_bounds: None,
            terrain_unknown: None,
        };
        return Some((t, "?terrain=false".to_string()));
    };
    let g = dem.geo_transform();
    let k = LocalFrame::new(centre).metres_per_degree();
    let t = TileTerrain {
        terrain: "checked",
        terrain_clearance_m: echo.terrain_clearance_m,
        circuit_clearance_m: echo.circuit_clearance_m,
        terrain_dem: echo.terrain_dem,
        terrain_cell_m: Some((g[1] * k.x).abs().max((g[5] * k.y).abs())),
        terrain_bounds: Some(dem.edges_deg()),
        terrain_unknown: Some(TERRAIN_UNKNOWN),
    };
    let query = format!(
        "?terrain_clearance_m={}&circuit_clearance_m={}",
        echo.terrain_clearance_m, echo.circuit_clearance_m
    );
    Some((t, query))
}

/// `GET /v1/tiles/{aircraft}/{wind_case}/tilejson.json`: TileJSON 3.0.0 of the colour tiles
/// (`?encoding=terrarium` for the Terrarium ones), centred on the data, absolute URLs from
/// [`base_url`] (never the request's `Host`), with an ETag and the tiles' `Cache-Control`.
pub async fn tilejson(
    State(state): State<Arc<AppState>>,
    Path((aircraft, wind_case)): Path<(String, String)>,
    axum::extract::Query(pairs): axum::extract::Query<Vec<(String, String)>>,
    parts: Parts,
) -> Result<Response, ApiError> {
    let mut q = QueryParams::of(pairs, &[TILEJSON_QUERY, TERRAIN_PARAMS, SPEED_PARAMS]);
    let layer = q
        .one_of("encoding")
        .and_then(Layer::named)
        .unwrap_or(Layer::Colour);
    let terrain = TerrainQuery::parse(&mut q, state.config.clearances, state.terrain.as_ref());
    let speeds = map_speeds(&mut q, &state, &aircraft);
    q.finish()?;
    let map = reach_map(&state, &aircraft, &wind_case, &speeds).await?;
    let (Some(b), Some(centre)) = (map.data_bounds(), map.data_centre()) else {
        return Err(ApiError::NotFound(
            "no landing sites in the catalogue".to_string(),
        ));
    };
    let bounds = Bounds::new(
        b.west_deg.max(-180.0),
        b.south_deg.max(-MAX_LAT_DEG),
        b.east_deg.min(180.0),
        b.north_deg.min(MAX_LAT_DEG),
    )
    .map_err(|e| ApiError::internal_from("TileJSON bounds", e))?;
    let doc = TileJson::for_layer(
        &base_url(&state.config, &parts),
        &aircraft,
        &wind_case,
        layer,
        bounds,
        MIN_ZOOM,
        MAX_ADVERTISED_ZOOM,
    )?
    .with_centre(centre.lon_deg, centre.lat_deg);
    let doc = match tile_terrain(&terrain, centre) {
        Some((t, query)) => doc.with_terrain(t, &query),
        None => doc,
    };
    let doc = match map.speeds() {
        Some(t) => doc.with_speeds(t, &speeds.query_pairs()),
        None => doc,
    };
    let body = serde_json::to_vec(&doc).map_err(|e| ApiError::internal_from("TileJSON", e))?;
    Ok(cached_response(
        &state,
        &parts.headers,
        &body,
        "application/json",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y_segment_forms() {
        assert_eq!(parse_y("340.png"), Some((340, 256, Layer::Colour)));
        assert_eq!(parse_y("340@2x.png"), Some((340, 512, Layer::Colour)));
        assert_eq!(parse_y("7.terrarium.png"), Some((7, 256, Layer::Terrarium)));
        assert_eq!(
            parse_y("7@2x.terrarium.png"),
            Some((7, 512, Layer::Terrarium))
        );
        assert_eq!(
            parse_y("7.terrainrgb.png"),
            Some((7, 256, Layer::TerrainRgb))
        );
        for bad in [
            "340",
            "340.jpg",
            ".png",
            "-1.png",
            "3a.png",
            "99999999999.png",
        ] {
            assert_eq!(parse_y(bad), None, "{bad}");
        }
    }

    #[test]
    fn tile_address_plus_5_refused_in_every_segment() {
        assert!(parse_address("5", "10", "11.png").is_ok());
        for (z, x, y) in [
            ("+5", "10", "11.png"),
            ("5", "+10", "11.png"),
            ("5", "10", "+11.png"),
            (" 5", "10", "11.png"),
            ("5", "-0", "11.png"),
            ("", "10", "11.png"),
        ] {
            match parse_address(z, x, y) {
                Err(ApiError::BadRequest(p)) => assert_eq!(p.len(), 1, "{z}/{x}/{y}"),
                other => panic!("{z}/{x}/{y}: {other:?}"),
            }
        }
    }
}
