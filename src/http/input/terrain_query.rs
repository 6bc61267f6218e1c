//! The terrain parameters of the reach, height, footprint, tile and raster routes: `terrain`
//! (`true` by default when the server has a DEM; `false` gives the flat-earth answer),
//! `terrain_clearance_m` and `circuit_clearance_m` (the server's defaults otherwise), validated
//! together (method §14.11, eq 89).

use std::sync::Arc;

use serde::Serialize;
use utoipa::ToSchema;

use super::params::QueryParams;
use super::spec::{closed, Kind, Param};
use crate::flight::reach::terrain::{Clearances, TerrainSettings};
use crate::http::error::ApiError;
use crate::terrain::statement::{ground_check, GroundError};
use crate::terrain::DemCache;

/// Largest clearance a query may ask for (m).
pub const MAX_CLEARANCE_M: f64 = 3000.0;

/// The terrain parameters of every route that checks paths: whether to check against the
/// server's DEM, the en-route clearance and the clearance inside the circuit area.
pub const TERRAIN_PARAMS: &[Param] = &[
    Param::query(
        "terrain",
        Kind::Boolean { default: true },
        "check the flown paths against the server's DEM (when it has one; true without one is refused); false gives the flat-earth answer",
    ),
    Param::query(
        "terrain_clearance_m",
        closed(0.0, MAX_CLEARANCE_M, "m", None),
        "height kept above the terrain until the circuit area (default: the server's terrain_clearance_m, 150)",
    ),
    Param::query(
        "circuit_clearance_m",
        closed(0.0, MAX_CLEARANCE_M, "m", None),
        "height kept above the terrain inside the circuit area and at its key points, at most terrain_clearance_m (default: the server's circuit_clearance_m, 50)",
    ),
];

/// The terrain a query is checked against.
#[derive(Debug, Clone)]
pub struct TerrainQuery {
    /// The DEM, when the server has one and the query did not turn it off.
    pub dem: Option<Arc<DemCache>>,
    /// The clearances and quality settings.
    pub settings: TerrainSettings,
    /// The server has a DEM (so its answers say how they used it).
    server_dem: bool,
}

/// The terrain settings as understood, echoed in answers of a server with a DEM.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TerrainEcho {
    /// Whether paths were checked against the DEM.
    pub terrain: bool,
    /// Height kept above the terrain en route, m.
    pub terrain_clearance_m: f64,
    /// Height kept above the terrain inside the circuit area and at its key points, m.
    pub circuit_clearance_m: f64,
    /// The DEM (when checked).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub terrain_dem: Option<String>,
}

impl TerrainQuery {
    /// Read the terrain parameters; failures are recorded in `q`. `terrain=true` on a server
    /// without a DEM is refused (422) rather than silently answered over a flat earth.
    /// `defaults` are the configured clearances, `server_dem` the server's DEM if it has one.
    pub fn parse(
        q: &mut QueryParams,
        defaults: Clearances,
        server_dem: Option<&Arc<DemCache>>,
    ) -> TerrainQuery {
        let asked = q.raw("terrain").map(|v| v.trim() == "true");
        let wanted = q.boolean("terrain");
        let en_route = q
            .number("terrain_clearance_m")
            .unwrap_or(defaults.en_route_m());
        let circuit = q
            .number("circuit_clearance_m")
            .unwrap_or(defaults.circuit_m().min(en_route));
        let clearances = match Clearances::new(en_route, circuit) {
            Ok(c) => c,
            Err(e) => {
                q.reject_range(e.field, format!("{} is not {}", e.value, e.allowed));
                defaults
            }
        };
        if asked == Some(true) && server_dem.is_none() {
            q.reject_range("terrain", "this server has no DEM (serve --dem)");
        }
        TerrainQuery {
            dem: server_dem.cloned().filter(|_| wanted),
            settings: TerrainSettings {
                clearances,
                ..Default::default()
            },
            server_dem: server_dem.is_some(),
        }
    }

    /// The echo, `None` on a server without a DEM (its answers are as they always were).
    pub fn echo(&self) -> Option<TerrainEcho> {
        if !self.server_dem {
            return None;
        }
        Some(TerrainEcho {
            terrain: self.dem.is_some(),
            terrain_clearance_m: self.settings.clearances.en_route_m(),
            circuit_clearance_m: self.settings.clearances.circuit_m(),
            terrain_dem: self.dem.as_ref().map(|d| d.path().to_string()),
        })
    }

    /// Refuse an aircraft below the terrain at its position (422 naming `alt_m`). Blocking: reads
    /// the DEM.
    pub fn check_ground(
        &self,
        frame: &crate::geodesy::LocalFrame,
        alt_m: f64,
    ) -> Result<(), ApiError> {
        let Some(dem) = &self.dem else {
            return Ok(());
        };
        match ground_check(dem, frame, alt_m) {
            Ok(_) => Ok(()),
            Err(e @ GroundError::BelowTerrain { .. }) => {
                Err(ApiError::out_of_range("alt_m", e.to_string()))
            }
            Err(GroundError::Terrain(e)) => Err(ApiError::internal_from("DEM read", e)),
        }
    }
}
