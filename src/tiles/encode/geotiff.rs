//! GeoTIFF export of the reachable-height field through GDAL: one Float32 band of required
//! altitude AMSL (m), EPSG:4326, north-up geotransform, nodata = [`NODATA`] where nothing is
//! reachable below the cap. Written to a file, or to `/vsimem/` for HTTP responses.

use std::path::Path;

use gdal::raster::{Buffer, RasterCreationOptions};
use gdal::spatial_ref::SpatialRef;
use gdal::DriverManager;

use crate::tiles::grid::raster_grid::RasterGrid;

/// The nodata value of the band.
pub const NODATA: f32 = -9999.0;

/// Why a GeoTIFF could not be written.
#[derive(Debug, thiserror::Error)]
pub enum GeoTiffError {
    /// The value count is not `width × height`.
    #[error("raster has {len} values, expected {expected}")]
    Size {
        /// Values given.
        len: usize,
        /// Values needed.
        expected: usize,
    },
    /// GDAL failed.
    #[error("GDAL: {0}")]
    Gdal(#[from] gdal::errors::GdalError),
}

/// Write `values` (row-major, north row first, `None` = unreachable) on `grid` to `path`.
pub fn write_geotiff(
    path: &Path,
    grid: &RasterGrid,
    values: &[Option<f64>],
) -> Result<(), GeoTiffError> {
    let expected = grid.width as usize * grid.height as usize;
    if values.len() != expected {
        return Err(GeoTiffError::Size {
            len: values.len(),
            expected,
        });
    }
    let driver = DriverManager::get_driver_by_name("GTiff")?;
    let options =
        RasterCreationOptions::from_iter(["COMPRESS=DEFLATE", "PREDICTOR=3", "TILED=YES"]);
    let mut ds = driver.create_with_band_type_with_options::<f32, _>(
        path,
        grid.width as usize,
        grid.height as usize,
        1,
        &options,
    )?;
    ds.set_geo_transform(&grid.geo_transform())?;
    ds.set_spatial_ref(&SpatialRef::from_epsg(4326)?)?;
    let mut band = ds.rasterband(1)?;
    band.set_no_data_value(Some(f64::from(NODATA)))?;
    let data: Vec<f32> = values
        .iter()
        .map(|v| v.map_or(NODATA, |h| h as f32))
        .collect();
    let shape = (grid.width as usize, grid.height as usize);
    band.write((0, 0), shape, &mut Buffer::new(shape, data))?;
    ds.flush_cache()?;
    Ok(())
}

/// The GeoTIFF file of `values` on `grid`, in memory (written through GDAL's `/vsimem/`).
pub fn geotiff_bytes(grid: &RasterGrid, values: &[Option<f64>]) -> Result<Vec<u8>, GeoTiffError> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let name = format!(
        "/vsimem/reachmap-{}-{}.tif",
        std::process::id(),
        SEQ.fetch_add(1, Ordering::Relaxed)
    );
    write_geotiff(Path::new(&name), grid, values)?;
    Ok(gdal::vsi::get_vsi_mem_file_bytes_owned(&name)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiles::grid::xyz::Bounds;
    use gdal::Dataset;

    #[test]
    fn written_raster_reads_back_with_georeference_nodata_and_values() {
        let grid = RasterGrid::new(Bounds::new(-1.5, 52.7, -1.4, 52.75).unwrap(), 500.0).unwrap();
        let n = grid.width as usize * grid.height as usize;
        let values: Vec<Option<f64>> = (0..n)
            .map(|i| (i % 7 != 0).then_some(100.0 + i as f64 * 0.5))
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("reach.tif");
        write_geotiff(&path, &grid, &values).unwrap();
        let ds = Dataset::open(&path).unwrap();
        assert_eq!(
            ds.raster_size(),
            (grid.width as usize, grid.height as usize)
        );
        let gt = ds.geo_transform().unwrap();
        for (a, b) in gt.iter().zip(grid.geo_transform().iter()) {
            assert!((a - b).abs() < 1e-12);
        }
        assert_eq!(ds.spatial_ref().unwrap().auth_code().unwrap(), 4326);
        let band = ds.rasterband(1).unwrap();
        assert_eq!(band.no_data_value(), Some(-9999.0));
        let buf = band.read_band_as::<f32>().unwrap();
        for (got, want) in buf.data().iter().zip(values.iter()) {
            assert_eq!(*got, want.map_or(NODATA, |h| h as f32));
        }
        let bytes = geotiff_bytes(&grid, &values).unwrap();
        assert_eq!(&bytes[..4], b"II*\0");
    }
}
