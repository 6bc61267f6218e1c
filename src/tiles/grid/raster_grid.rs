//! A regular latitude/longitude raster over a bounding box at a requested ground resolution,
//! the grid of the GeoTIFF export: square-ish cells of `res_m` metres at the box's mid latitude
//! (EPSG:4326, north-up, origin at the north-west corner).

use crate::geodesy::LatLon;

use super::xyz::Bounds;

/// Largest raster accepted, pixels (16 Mpx, 64 MB of Float32).
pub const MAX_PIXELS: u64 = 4096 * 4096;

/// Metres per degree of latitude used for the cell size (mean meridian degree).
const M_PER_DEG_LAT: f64 = 111_132.0;

/// Why a raster grid is rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RasterGridError {
    /// The resolution is not finite or not positive.
    #[error("res_m = {0} out of range: must be finite and > 0")]
    Resolution(f64),
    /// The raster would be larger than [`MAX_PIXELS`].
    #[error("bbox at res_m = {res_m} gives {width}x{height} pixels, above the limit of {MAX_PIXELS}: raise res_m or shrink bbox")]
    TooLarge {
        /// The requested resolution.
        res_m: f64,
        /// Columns.
        width: u64,
        /// Rows.
        height: u64,
    },
}

/// The raster's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterGrid {
    /// The area covered (cells may extend up to one cell beyond the east and south edges).
    pub bounds: Bounds,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Cell width, degrees of longitude.
    pub dlon_deg: f64,
    /// Cell height, degrees of latitude.
    pub dlat_deg: f64,
}

impl RasterGrid {
    /// The grid covering `bounds` with cells of about `res_m` metres.
    pub fn new(bounds: Bounds, res_m: f64) -> Result<Self, RasterGridError> {
        if !(res_m.is_finite() && res_m > 0.0) {
            return Err(RasterGridError::Resolution(res_m));
        }
        let dlat_deg = res_m / M_PER_DEG_LAT;
        let coslat = bounds.centre().lat_deg.to_radians().cos().max(0.01);
        let dlon_deg = dlat_deg / coslat;
        let width = ((bounds.east_deg - bounds.west_deg) / dlon_deg)
            .ceil()
            .max(1.0) as u64;
        let height = ((bounds.north_deg - bounds.south_deg) / dlat_deg)
            .ceil()
            .max(1.0) as u64;
        if width * height > MAX_PIXELS {
            return Err(RasterGridError::TooLarge {
                res_m,
                width,
                height,
            });
        }
        Ok(RasterGrid {
            bounds,
            width: width as u32,
            height: height as u32,
            dlon_deg,
            dlat_deg,
        })
    }

    /// The GDAL geotransform `[x0, dx, 0, y0, 0, −dy]` (north-up, pixel corners).
    pub fn geo_transform(&self) -> [f64; 6] {
        [
            self.bounds.west_deg,
            self.dlon_deg,
            0.0,
            self.bounds.north_deg,
            0.0,
            -self.dlat_deg,
        ]
    }

    /// The centre of cell `(col, row)` (row 0 at the north edge).
    pub fn pixel_centre(&self, col: u32, row: u32) -> LatLon {
        LatLon::new(
            self.bounds.north_deg - (f64::from(row) + 0.5) * self.dlat_deg,
            self.bounds.west_deg + (f64::from(col) + 0.5) * self.dlon_deg,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hundred_metre_cells_at_fifty_two_north() {
        let b = Bounds::new(-1.5, 52.7, -1.2, 52.9).unwrap();
        let g = RasterGrid::new(b, 100.0).unwrap();
        // 0.2° of latitude = 22 226 m → 223 rows; 0.3° of longitude at 52.8° = 20 174 m → 202 columns.
        assert_eq!((g.width, g.height), (202, 223));
        let gt = g.geo_transform();
        assert_eq!((gt[0], gt[3]), (-1.5, 52.9));
        let c = g.pixel_centre(0, 0);
        assert!((c.lat_deg - (52.9 - 50.0 / M_PER_DEG_LAT)).abs() < 1e-12);
    }

    #[test]
    fn bad_resolution_and_huge_rasters_are_errors() {
        let b = Bounds::new(-10.0, 40.0, 10.0, 60.0).unwrap();
        assert_eq!(
            RasterGrid::new(b, 0.0),
            Err(RasterGridError::Resolution(0.0))
        );
        assert!(matches!(
            RasterGrid::new(b, 10.0),
            Err(RasterGridError::TooLarge { .. })
        ));
    }
}
