//! Raster map products of the reachable-height field (issue 6): XYZ Web-Mercator tile maths,
//! colour and Terrarium PNG tiles, the legend, TileJSON, GeoTIFF export and a byte-bounded tile
//! cache. The field itself comes from the pure core (`crate::flight::reach::height`); this
//! module only samples it on pixel grids and encodes the result.

pub mod block_field;
pub mod cache;
pub mod colour_ramp;
pub mod etag;
pub mod geotiff;
pub mod legend;
pub mod png_encode;
pub mod raster_grid;
pub mod reach_map;
pub mod render;
pub mod service;
pub mod terrarium;
pub mod tilejson;
pub mod xyz;
