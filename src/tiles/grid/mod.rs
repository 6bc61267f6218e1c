//! Where the pixels are: XYZ Web-Mercator tile maths, regular lon/lat raster grids and the
//! TileJSON document describing a tile set.

pub mod raster_grid;
pub mod tilejson;
pub mod xyz;
