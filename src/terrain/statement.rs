//! What an answer says about the terrain it was checked against: per landing option whether the
//! flown path is blocked and where it came closest, the DEM and its cell size there, and whether
//! the check could vouch for the path (`checked`), only at a coarse resolution (`coarse`), or not
//! at all because part of the path lies outside the DEM or over nodata (`unknown`); and the check
//! that the aircraft is above the ground at all.

use crate::rounding;
use serde::Serialize;
use utoipa::ToSchema;

use super::{DemCache, DemGrid, TerrainError};
use crate::flight::reach::terrain::{FootprintCut, TerrainSettings};
use crate::flight::reach::TerrainCheck;
use crate::geodesy::LocalFrame;

/// An aircraft less than this (m) above the DEM's surface at its position, or below it, is
/// refused: that close to the ground it is not gliding anywhere, and the DEM itself is only good
/// to a few metres (Copernicus GLO-30 states 4 m, SRTM 16 m absolute vertical error at 90 %).
pub const GROUND_TOLERANCE_M: f64 = 10.0;

/// The terrain fields of one landing option (flattened into the option's JSON).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct OptionTerrain {
    /// `checked` (every cell under the path known, at most the coarse threshold), `coarse`
    /// (some cell coarser: peaks between its posts are not seen) or `unknown` (part of the path
    /// over no data: not taken as sea level, not checked there).
    pub terrain: &'static str,
    /// The path comes closer to the terrain than the clearance that applies there; such an
    /// option is not reachable.
    pub terrain_blocked: bool,
    /// Height of the path above the terrain at the critical point, m.
    #[serde(serialize_with = "rounding::ser::spare_metres_opt")]
    pub min_clearance_m: Option<f64>,
    /// The clearance that applies at the critical point, m: en route or inside the circuit area.
    #[serde(serialize_with = "rounding::ser::metres")]
    pub required_clearance_m: f64,
    /// Critical point latitude, degrees.
    #[serde(serialize_with = "rounding::ser::coordinate_opt")]
    pub critical_lat: Option<f64>,
    /// Critical point longitude, degrees.
    #[serde(serialize_with = "rounding::ser::coordinate_opt")]
    pub critical_lon: Option<f64>,
    /// Terrain the path was held against there (the highest post of the cell), m AMSL.
    #[serde(serialize_with = "rounding::ser::metres_opt")]
    pub critical_terrain_m: Option<f64>,
    /// The path's altitude there, m AMSL.
    #[serde(serialize_with = "rounding::ser::metres_opt")]
    pub critical_path_alt_m: Option<f64>,
    /// The DEM checked against.
    pub terrain_dem: String,
    /// Largest cell of the data under the path, m.
    #[serde(serialize_with = "rounding::ser::metres")]
    pub terrain_cell_m: f64,
}

/// The metadata items a raster of the reachable height carries to say how it used the terrain
/// (`gdalinfo` lists them): `TERRAIN` is `checked` (method §14.11, eq 90, against `TERRAIN_DEM`
/// with `TERRAIN_CLEARANCE_M` en route and `CIRCUIT_CLEARANCE_M` in the circuit area) or `off`
/// (the flat-earth field).
pub fn raster_metadata(checked: Option<(&str, &TerrainSettings)>) -> Vec<(&'static str, String)> {
    let mut items = vec![("REQUIRED_ALT", "m AMSL".to_string())];
    match checked {
        Some((dem, settings)) => items.extend([
            ("TERRAIN", "checked".to_string()),
            ("TERRAIN_DEM", dem.to_string()),
            (
                "TERRAIN_CLEARANCE_M",
                settings.clearances.en_route_m().to_string(),
            ),
            (
                "CIRCUIT_CLEARANCE_M",
                settings.clearances.circuit_m().to_string(),
            ),
        ]),
        None => items.push(("TERRAIN", "off".to_string())),
    }
    items
}

/// The state word of a check: `unknown` wins over `coarse`, which wins over `checked`.
pub fn status(known: bool, coarse: bool) -> &'static str {
    match (known, coarse) {
        (false, _) => "unknown",
        (true, true) => "coarse",
        (true, false) => "checked",
    }
}

impl OptionTerrain {
    /// The fields of `check`, made in `frame`, against `dem`.
    pub fn new(check: &TerrainCheck, frame: &LocalFrame, dem: &DemCache) -> Self {
        let at = check.critical.map(|c| frame.to_latlon(c.position));
        OptionTerrain {
            terrain: status(check.first_unknown.is_none(), check.coarse),
            terrain_blocked: check.blocked,
            min_clearance_m: check.min_clearance_m(),
            required_clearance_m: check.required_clearance_m,
            critical_lat: at.map(|p| p.lat_deg),
            critical_lon: at.map(|p| p.lon_deg),
            critical_terrain_m: check.critical.map(|c| c.terrain_m),
            critical_path_alt_m: check.critical.map(|c| c.path_alt_m),
            terrain_dem: dem.path().to_string(),
            terrain_cell_m: check.cell_m,
        }
    }
}

/// The terrain fields of one footprint sample cut at terrain plus clearance: `terrain` (the state
/// word), `terrain_cut`, the cut point (`cut_lat`, `cut_lon`, `cut_terrain_m`, `cut_alt_m`) when
/// cut, and `terrain_cell_m`.
pub fn cut_fields(
    cut: &FootprintCut,
    frame: &LocalFrame,
) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    m.insert("terrain".into(), status(cut.known, cut.coarse).into());
    m.insert("terrain_cut".into(), cut.cut.is_some().into());
    m.insert("terrain_cell_m".into(), rounding::metres(cut.cell_m).into());
    if let Some(c) = cut.cut {
        let at = frame.to_latlon(c.position);
        m.insert("cut_lat".into(), rounding::coordinate(at.lat_deg).into());
        m.insert("cut_lon".into(), rounding::coordinate(at.lon_deg).into());
        m.insert("cut_terrain_m".into(), rounding::metres(c.terrain_m).into());
        m.insert("cut_alt_m".into(), rounding::metres(c.path_alt_m).into());
    }
    m
}

/// Why an aircraft's position cannot be answered for.
#[derive(Debug, thiserror::Error)]
pub enum GroundError {
    /// The altitude is below the terrain there (plus [`GROUND_TOLERANCE_M`]).
    #[error(
        "{alt_m} m is below the terrain at the aircraft's position ({terrain_m:.0} m AMSL in \
         {dem}) plus {GROUND_TOLERANCE_M} m"
    )]
    BelowTerrain {
        /// The altitude given (m AMSL).
        alt_m: f64,
        /// The terrain there (m AMSL).
        terrain_m: f64,
        /// The DEM.
        dem: String,
    },
    /// The DEM could not be read.
    #[error(transparent)]
    Terrain(#[from] TerrainError),
}

/// The terrain under the aircraft at the origin of `frame` (m AMSL, `None` where unknown), or
/// [`GroundError::BelowTerrain`] when `alt_m` is below it plus [`GROUND_TOLERANCE_M`].
pub fn ground_check(
    dem: &DemCache,
    frame: &LocalFrame,
    alt_m: f64,
) -> Result<Option<f64>, GroundError> {
    let grid = DemGrid::new(dem, frame)?;
    let terrain_m = grid.elevation_m(crate::flight::Vec2::ZERO)?;
    if let Some(z) = terrain_m {
        if alt_m < z + GROUND_TOLERANCE_M {
            return Err(GroundError::BelowTerrain {
                alt_m,
                terrain_m: z,
                dem: dem.path().to_string(),
            });
        }
    }
    Ok(terrain_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_wins_over_coarse_over_checked() {
        assert_eq!(status(false, true), "unknown");
        assert_eq!(status(false, false), "unknown");
        assert_eq!(status(true, true), "coarse");
        assert_eq!(status(true, false), "checked");
    }
}
