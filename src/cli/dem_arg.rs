//! `--dem` of `reach`, `footprint` and `raster`: the DEM that flown paths are checked against,
//! opened (and refused when missing or not in EPSG:4326, exit code 2) before anything is flown.

use std::path::PathBuf;

use clap::Args;

use super::CliError;
use crate::config::DEFAULT_DEM_CACHE_BYTES;
use crate::terrain::DemCache;

/// The `--dem` flag.
#[derive(Debug, Clone, Args)]
pub struct DemArg {
    /// DEM to check paths against: any GDAL raster or VRT in EPSG:4326, e.g.
    /// data/dem/reachmap.vrt (opened and checked; the answers are still flat-earth).
    #[arg(long)]
    pub dem: Option<PathBuf>,
}

impl DemArg {
    /// The opened DEM, if `--dem` was given; a bad one is a usage error naming the flag.
    pub fn open(&self) -> Result<Option<DemCache>, CliError> {
        self.dem
            .as_deref()
            .map(|p| DemCache::open(p, DEFAULT_DEM_CACHE_BYTES))
            .transpose()
            .map_err(|e| CliError::usage(format!("--dem: {e}")))
    }
}
