//! `--dem` of `reach`, `footprint` and `raster`: the DEM that flown paths are checked against,
//! opened (and refused when missing or not in EPSG:4326, exit code 2) before anything is flown,
//! with the clearances the paths must keep (method §14.11, eq 89).

use std::path::PathBuf;

use clap::Args;

use super::CliError;
use crate::config::DEFAULT_DEM_CACHE_BYTES;
use crate::flight::reach::terrain::{
    Clearances, TerrainSettings, DEFAULT_CIRCUIT_CLEARANCE_M, DEFAULT_EN_ROUTE_CLEARANCE_M,
};
use crate::geodesy::LocalFrame;
use crate::terrain::statement::{ground_check, GroundError};
use crate::terrain::DemCache;

/// The `--dem` flag and the clearances.
#[derive(Debug, Clone, Args)]
pub struct DemArg {
    /// DEM to check paths against: any GDAL raster or VRT in EPSG:4326, e.g.
    /// data/dem/reachmap.vrt. Without it the answer is over a flat earth.
    #[arg(long)]
    pub dem: Option<PathBuf>,
    /// With --dem: height kept above the terrain en route (m, ≥ 0, default 150).
    #[arg(long, default_value_t = DEFAULT_EN_ROUTE_CLEARANCE_M, allow_hyphen_values = true)]
    pub terrain_clearance_m: f64,
    /// With --dem: height kept above the terrain inside the circuit area and at its key points
    /// (m, ≥ 0, at most --terrain-clearance-m, default 50).
    #[arg(long, default_value_t = DEFAULT_CIRCUIT_CLEARANCE_M, allow_hyphen_values = true)]
    pub circuit_clearance_m: f64,
}

/// An opened DEM and how paths are checked against it.
#[derive(Debug)]
pub struct CliTerrain {
    /// The DEM.
    pub dem: DemCache,
    /// The clearances and quality settings.
    pub settings: TerrainSettings,
}

impl DemArg {
    /// The opened DEM and the checked clearances, if `--dem` was given; a bad one is a usage
    /// error naming the flag.
    pub fn open(&self) -> Result<Option<CliTerrain>, CliError> {
        let Some(path) = self.dem.as_deref() else {
            return Ok(None);
        };
        let clearances = Clearances::new(self.terrain_clearance_m, self.circuit_clearance_m)
            .map_err(|e| {
                CliError::usage(format!(
                    "--{} {} is not {}",
                    e.field.replace('_', "-"),
                    e.value,
                    e.allowed.replace('_', "-")
                ))
            })?;
        let dem = DemCache::open(path, DEFAULT_DEM_CACHE_BYTES)
            .map_err(|e| CliError::usage(format!("--dem: {e}")))?;
        Ok(Some(CliTerrain {
            dem,
            settings: TerrainSettings {
                clearances,
                ..Default::default()
            },
        }))
    }
}

impl CliTerrain {
    /// Refuse an aircraft below the terrain at its position (usage error naming `--alt`).
    pub fn check_ground(&self, frame: &LocalFrame, alt_m: f64) -> Result<(), CliError> {
        match ground_check(&self.dem, frame, alt_m) {
            Ok(_) => Ok(()),
            Err(e @ GroundError::BelowTerrain { .. }) => Err(CliError::usage(format!("--alt {e}"))),
            Err(GroundError::Terrain(e)) => Err(CliError::Other(e.into())),
        }
    }
}
