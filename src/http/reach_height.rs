//! `GET /v1/reach/height?lat=&lon=&aircraft=&wind_case=`: the reachable height at a point
//! (docs/tiles.md) and the landing that achieves it; on a server with a DEM the lowest altitude
//! whose glide keeps the terrain clearances (method §14.11, eq 90), unless `terrain=false`.

use std::sync::Arc;

use axum::extract::{Query, State};
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;

use super::error::ApiError;
use super::input::map_speeds::SPEED_PARAMS;
use super::input::params::QueryParams;
use super::input::spec::{number, Param};
use super::input::terrain_query::{TerrainEcho, TerrainQuery, TERRAIN_PARAMS};
use super::state::AppState;
use super::tiles::{map_speeds, reach_map, MAP_AIRCRAFT, MAP_WIND_CASE};
use crate::flight::reach::terrain::TerrainHeight;
use crate::geodesy::{LatLon, LocalFrame};
use crate::situation::answer::SpeedsFlown;
use crate::situation::{LAT_DEG, LON_DEG};
use crate::terrain::statement::status;
use utoipa::ToSchema;

/// The routes of this resource.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/v1/reach/height", get(reach_height))
}

/// The query parameters of `GET /v1/reach/height`.
pub const HEIGHT_PARAMS: &[Param] = &[
    Param::required("lat", number(LAT_DEG, "degrees", None), "point latitude"),
    Param::required("lon", number(LON_DEG, "degrees", None), "point longitude"),
    MAP_AIRCRAFT,
    MAP_WIND_CASE,
];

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
    /// The configured airspeeds the answer is flown at (absent: the model's own speeds).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub speeds: Option<SpeedsFlown>,
    /// The terrain settings (on a server with a DEM).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub settings: Option<TerrainEcho>,
    /// What the terrain did to the answer (when checked and something is reachable).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub terrain_check: Option<HeightTerrain>,
}

/// The terrain fields of a reachable height.
#[derive(Debug, Serialize, ToSchema)]
pub struct HeightTerrain {
    /// `checked`, `coarse` or `unknown` (see `/v1/reach`).
    pub terrain_state: &'static str,
    /// The terrain raised the height above the flat-earth value.
    pub terrain_limited: bool,
    /// Where the flat-earth glide comes closest to its clearance: latitude, degrees.
    pub critical_lat: Option<f64>,
    /// Longitude, degrees.
    pub critical_lon: Option<f64>,
    /// The terrain held against there, m AMSL.
    pub critical_terrain_m: Option<f64>,
    /// The flat-earth glide's altitude there, m AMSL.
    pub critical_path_alt_m: Option<f64>,
    /// The clearance that applies there, m.
    pub required_clearance_m: f64,
    /// Largest cell of the data under the glide, m.
    pub terrain_cell_m: f64,
}

impl HeightTerrain {
    fn new(h: &TerrainHeight, frame: &LocalFrame) -> Self {
        let t = &h.flat_glide;
        let at = t.critical.map(|c| frame.to_latlon(c.position));
        HeightTerrain {
            terrain_state: status(t.first_unknown.is_none(), t.coarse),
            terrain_limited: h.limited(),
            critical_lat: at.map(|p| p.lat_deg),
            critical_lon: at.map(|p| p.lon_deg),
            critical_terrain_m: t.critical.map(|c| c.terrain_m),
            critical_path_alt_m: t.critical.map(|c| c.path_alt_m),
            required_clearance_m: t.required_clearance_m,
            terrain_cell_m: t.cell_m,
        }
    }
}

/// `GET /v1/reach/height`.
pub async fn reach_height(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Json<ReachHeightDto>, ApiError> {
    let mut q = QueryParams::of(pairs, &[HEIGHT_PARAMS, TERRAIN_PARAMS, SPEED_PARAMS]);
    let lat = q.number("lat");
    let lon = q.number("lon");
    let aircraft = q.text("aircraft");
    let wind_case = q.text("wind_case");
    let terrain = TerrainQuery::parse(&mut q, state.config.clearances, state.terrain.as_ref());
    let speeds = map_speeds(&mut q, &state, aircraft.as_deref().unwrap_or_default());
    q.finish()?;
    let (Some(lat), Some(lon), Some(aircraft), Some(wind_case)) = (lat, lon, aircraft, wind_case)
    else {
        return Err(ApiError::bad_param("lat/lon", "required"));
    };
    let map = reach_map(&state, &aircraft, &wind_case, &speeds).await?;
    let speeds = map.speeds();
    let cap_alt_m = map.cap_alt_m();
    let settings = terrain.echo();
    let p = LatLon::new(lat, lon);
    let r = state
        .compute
        .run(0, move |_| match &terrain.dem {
            Some(dem) => map
                .at_over_terrain(p, dem, &terrain.settings)
                .map(|r| r.map(|(r, t)| (r, Some(t))))
                .map_err(|e| ApiError::internal_from("terrain-aware reachable height", e)),
            None => Ok(map.at(p)?.map(|r| (r, None))),
        })
        .await?;
    let frame = LocalFrame::new(p);
    Ok(Json(match r {
        Some((r, t)) => ReachHeightDto {
            reachable: true,
            required_alt_m: Some(r.required_alt_m),
            site_id: Some(r.site_id),
            landing_heading_deg: Some(r.landing_heading_rad.to_degrees()),
            join_lat: Some(r.join.lat_deg),
            join_lon: Some(r.join.lon_deg),
            join_alt_m: Some(r.join_alt_m),
            cap_alt_m,
            speeds,
            settings,
            terrain_check: t.map(|t| HeightTerrain::new(&t, &frame)),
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
            speeds,
            settings,
            terrain_check: None,
        },
    }))
}
