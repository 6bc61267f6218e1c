//! Pixels to bytes: the colour ramp and its legend, PNG, Terrarium and terrain-RGB encoding,
//! GeoTIFF export, isolines of the field.

pub mod colour_ramp;
pub mod contours;
pub mod field_png;
pub mod geotiff;
pub mod legend;
pub mod png_encode;
mod rgb24;
pub mod terrain_rgb;
pub mod terrarium;
