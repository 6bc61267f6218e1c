//! Raster map products of the reachable-height field: XYZ Web-Mercator tile maths,
//! colour and Terrarium PNG tiles, the legend, TileJSON, GeoTIFF export and a byte-bounded tile
//! cache. The field itself comes from the pure core (`crate::flight::reach::height`); this
//! module only samples it on pixel grids and encodes the result.
//!
//! The folders, innermost first: [`grid`] (where the pixels are: XYZ tiles, lon/lat rasters,
//! TileJSON), [`field`] (what each pixel's value is: landing targets, the sampled field, the map
//! of one aircraft and wind case), [`encode`] (pixels to bytes: colour ramp, PNG, Terrarium,
//! legend, GeoTIFF) and [`serve`] (the caches and ETags of the tile service).

pub mod encode;
pub mod field;
pub mod grid;
pub mod serve;
