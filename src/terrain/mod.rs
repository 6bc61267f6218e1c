//! Terrain elevation behind traits, so nothing outside this module sees GDAL: [`Terrain`] (one
//! interpolated elevation, for the catalogue's cross-check) implemented by [`GdalDem`] (GeoTIFF,
//! SRTM `.hgt`, VRT mosaics, anything GDAL reads), and the core's
//! [`TerrainGrid`](crate::flight::terrain::TerrainGrid) implemented by [`DemGrid`] over a shared,
//! bounded block cache ([`DemCache`]) for the path checks of the service and the CLI.
//!
//! Reads are blocking file I/O: on the async runtime they run in `spawn_blocking`.

mod block_cache;
mod gdal_dem;
mod grid;
pub mod statement;

pub use block_cache::{Block, BlockKey, CacheStats, DemCache, PixelReader};
pub use gdal_dem::{GdalDem, VrtSources};
pub use grid::DemGrid;

use crate::geodesy::LatLon;

/// A terrain failure.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    /// The DEM file does not exist.
    #[error("DEM {path}: no such file")]
    Missing {
        /// The DEM path.
        path: String,
    },
    /// The raster is rotated or sheared (its geotransform has cross terms): its cells are not a
    /// latitude/longitude lattice.
    #[error("DEM {path}: rotated geotransform {geo_transform:?}; warp it north-up with `gdalwarp -t_srs EPSG:4326 {path} out.tif`")]
    Rotated {
        /// The DEM path.
        path: String,
        /// GDAL's six coefficients.
        geo_transform: [f64; 6],
    },
    /// GDAL could not open or read the file.
    #[error("DEM {path}: {message}")]
    Gdal {
        /// The DEM path.
        path: String,
        /// GDAL's message.
        message: String,
    },
    /// The DEM's coordinate reference system is not geographic latitude/longitude on WGS84 (or
    /// GRS80), the only one sampled directly.
    #[error(
        "DEM {path}: unsupported CRS {crs:?}; only geographic WGS84 (EPSG:4326) is supported: \
         reproject with `gdalwarp -t_srs EPSG:4326 {path} out.tif`"
    )]
    UnsupportedCrs {
        /// The DEM path.
        path: String,
        /// The CRS name GDAL reports (empty when the file has none).
        crs: String,
    },
    /// A non-finite coordinate was asked for.
    #[error("position ({lat_deg}, {lon_deg}) is not finite")]
    NotFinite {
        /// Latitude asked for.
        lat_deg: f64,
        /// Longitude asked for.
        lon_deg: f64,
    },
}

/// Ground elevation (metres AMSL) at a position.
pub trait Terrain {
    /// Bilinearly interpolated elevation at `p`, `Ok(None)` outside the DEM or on nodata.
    fn elevation_m(&self, p: LatLon) -> Result<Option<f64>, TerrainError>;
}
