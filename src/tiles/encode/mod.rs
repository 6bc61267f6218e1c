//! Pixels to bytes: the colour ramp and its legend, PNG and Terrarium encoding, GeoTIFF export.

pub mod colour_ramp;
pub mod field_png;
pub mod geotiff;
pub mod legend;
pub mod png_encode;
pub mod terrarium;
