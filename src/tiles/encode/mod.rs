//! Pixels to bytes: the colour ramp and its legend, PNG, Terrarium and terrain-RGB encoding,
//! GeoTIFF export.

pub mod colour_ramp;
pub mod field_png;
pub mod geotiff;
pub mod legend;
pub mod png_encode;
pub mod terrain_rgb;
pub mod terrarium;
