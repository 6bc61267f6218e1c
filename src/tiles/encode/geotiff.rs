//! GeoTIFF export of the reachable-height field through GDAL: one Float32 band of required
//! altitude AMSL (m), EPSG:4326, north-up geotransform, nodata = [`NODATA`] where nothing is
//! reachable below the cap. Written to a file, or to `/vsimem/` for HTTP responses, as a tiled
//! GeoTIFF or a Cloud-Optimized GeoTIFF (GDAL's COG driver: 256-pixel tiles, overviews, the
//! layout a client can read by HTTP range requests).

use std::path::Path;

use gdal::raster::{Buffer, RasterCreationOptions};
use gdal::spatial_ref::SpatialRef;
use gdal::{DriverManager, Metadata};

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

/// How the GeoTIFF is laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// A tiled, DEFLATE-compressed GeoTIFF (GDAL's GTiff driver).
    #[default]
    Tiled,
    /// A Cloud-Optimized GeoTIFF (GDAL's COG driver; overviews where the raster is larger than a
    /// tile).
    Cog,
}

impl Layout {
    /// Every layout's name, as `format=` and `--format` spell it.
    pub const NAMES: &'static [&'static str] = &["gtiff", "cog"];

    /// The layout named `name` (`gtiff`, `cog`).
    pub fn named(name: &str) -> Option<Layout> {
        match name {
            "gtiff" => Some(Layout::Tiled),
            "cog" => Some(Layout::Cog),
            _ => None,
        }
    }
}

/// Write `values` (row-major, north row first, `None` = unreachable) on `grid` to `path` in
/// `layout`, with `metadata` (name, value) as dataset metadata items (what the values assumed,
/// e.g. the terrain check; `gdalinfo` lists them).
pub fn write_geotiff(
    path: &Path,
    grid: &RasterGrid,
    values: &[Option<f64>],
    layout: Layout,
    metadata: &[(&str, String)],
) -> Result<(), GeoTiffError> {
    let expected = grid.width as usize * grid.height as usize;
    if values.len() != expected {
        return Err(GeoTiffError::Size {
            len: values.len(),
            expected,
        });
    }
    match layout {
        Layout::Tiled => {
            let driver = DriverManager::get_driver_by_name("GTiff")?;
            let options =
                RasterCreationOptions::from_iter(["COMPRESS=DEFLATE", "PREDICTOR=3", "TILED=YES"]);
            fill(
                driver.create_with_band_type_with_options::<f32, _>(
                    path,
                    grid.width as usize,
                    grid.height as usize,
                    1,
                    &options,
                )?,
                grid,
                values,
                metadata,
            )?;
        }
        Layout::Cog => {
            // The COG driver only copies: the band is written to memory first.
            let mem = DriverManager::get_driver_by_name("MEM")?.create_with_band_type::<f32, _>(
                "",
                grid.width as usize,
                grid.height as usize,
                1,
            )?;
            let mem = fill(mem, grid, values, metadata)?;
            let options = RasterCreationOptions::from_iter([
                "COMPRESS=DEFLATE",
                "PREDICTOR=YES",
                "BLOCKSIZE=256",
                "OVERVIEWS=AUTO",
                "RESAMPLING=NEAREST",
            ]);
            let cog = DriverManager::get_driver_by_name("COG")?;
            mem.create_copy(&cog, path, &options)?;
        }
    }
    Ok(())
}

/// Georeference `ds`, describe it with `metadata` and write the band of `values` into it.
fn fill(
    mut ds: gdal::Dataset,
    grid: &RasterGrid,
    values: &[Option<f64>],
    metadata: &[(&str, String)],
) -> Result<gdal::Dataset, GeoTiffError> {
    ds.set_geo_transform(&grid.geo_transform())?;
    for (name, value) in metadata {
        ds.set_metadata_item(name, value, "")?;
    }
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
    Ok(ds)
}

/// The GeoTIFF file of `values` on `grid` in `layout`, in memory (written through GDAL's
/// `/vsimem/`).
pub fn geotiff_bytes(
    grid: &RasterGrid,
    values: &[Option<f64>],
    layout: Layout,
    metadata: &[(&str, String)],
) -> Result<Vec<u8>, GeoTiffError> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let name = format!(
        "/vsimem/reachmap-{}-{}.tif",
        std::process::id(),
        SEQ.fetch_add(1, Ordering::Relaxed)
    );
    write_geotiff(Path::new(&name), grid, values, layout, metadata)?;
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
        write_geotiff(
            &path,
            &grid,
            &values,
            Layout::Tiled,
            &[("TERRAIN", "off".into())],
        )
        .unwrap();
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
        assert_eq!(ds.metadata_item("TERRAIN", "").as_deref(), Some("off"));
        let band = ds.rasterband(1).unwrap();
        assert_eq!(band.no_data_value(), Some(-9999.0));
        let buf = band.read_band_as::<f32>().unwrap();
        for (got, want) in buf.data().iter().zip(values.iter()) {
            assert_eq!(*got, want.map_or(NODATA, |h| h as f32));
        }
        let bytes = geotiff_bytes(&grid, &values, Layout::Tiled, &[]).unwrap();
        assert_eq!(&bytes[..4], b"II*\0");
    }

    /// GDAL's own check: a file the COG driver wrote and that keeps the COG layout reports
    /// `LAYOUT=COG` in its image-structure metadata (the reader verifies the ghost header and
    /// the tile order); its overviews and values read back.
    #[test]
    fn cog_keeps_the_cloud_optimized_layout_with_overviews_and_the_values() {
        // 0.5° × 0.3° at 100 m: 338 × 334 cells, more than one 256-pixel tile each way.
        let grid = RasterGrid::new(Bounds::new(-1.8, 52.6, -1.3, 52.9).unwrap(), 100.0).unwrap();
        assert!(grid.width > 256 && grid.height > 256);
        let n = grid.width as usize * grid.height as usize;
        let values: Vec<Option<f64>> = (0..n)
            .map(|i| (i % 11 != 0).then_some(50.0 + (i % 997) as f64))
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("reach.cog.tif");
        std::fs::write(
            &path,
            geotiff_bytes(
                &grid,
                &values,
                Layout::Cog,
                &[("TERRAIN", "checked".into())],
            )
            .unwrap(),
        )
        .unwrap();
        let ds = Dataset::open(&path).unwrap();
        assert_eq!(
            ds.metadata_item("LAYOUT", "IMAGE_STRUCTURE").as_deref(),
            Some("COG")
        );
        assert_eq!(ds.metadata_item("TERRAIN", "").as_deref(), Some("checked"));
        let tiled = dir.path().join("reach.tif");
        write_geotiff(&tiled, &grid, &values, Layout::Tiled, &[]).unwrap();
        assert_eq!(
            Dataset::open(&tiled)
                .unwrap()
                .metadata_item("LAYOUT", "IMAGE_STRUCTURE"),
            None,
            "a plain tiled GeoTIFF is not reported as COG"
        );
        let band = ds.rasterband(1).unwrap();
        assert_eq!(band.block_size(), (256, 256));
        assert!(band.overview_count().unwrap() >= 1);
        assert_eq!(band.no_data_value(), Some(-9999.0));
        let buf = band.read_band_as::<f32>().unwrap();
        for (got, want) in buf.data().iter().zip(values.iter()) {
            assert_eq!(*got, want.map_or(NODATA, |h| h as f32));
        }
        assert_eq!(Layout::named("cog"), Some(Layout::Cog));
        assert_eq!(Layout::named("tif"), None);
    }
}
