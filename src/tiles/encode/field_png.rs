//! A sampled field as the pixels of colour, Terrarium or terrain-RGB PNG tiles.

use crate::tiles::field::sample::FieldGrid;

use super::colour_ramp::ColourRamp;
use super::png_encode::{Layout, Pixels};
use super::{terrain_rgb, terrarium};

/// The colour pixels of a sampled field on `ramp` (transparent where unreachable or above the
/// cap).
pub fn colour_pixels(grid: &FieldGrid, ramp: &ColourRamp) -> Pixels {
    Pixels {
        width: grid.width,
        height: grid.height,
        layout: Layout::Rgba,
        data: grid.altitudes().flat_map(|h| ramp.colour(h)).collect(),
    }
}

/// The Terrarium pixels of a sampled field: RGB = Terrarium(required altitude); pixels with
/// nothing reachable are `(0, 0, 0)`, transparent (RGBA `(0, 0, 0, 0)` once decoded).
pub fn terrarium_pixels(grid: &FieldGrid) -> Pixels {
    numeric_pixels(grid, terrarium::encode)
}

/// The terrain-RGB pixels of a sampled field, like [`terrarium_pixels`] with Mapbox's packing.
pub fn terrain_rgb_pixels(grid: &FieldGrid) -> Pixels {
    numeric_pixels(grid, terrain_rgb::encode)
}

/// RGB = `encode`(required altitude); `(0, 0, 0)`, transparent, where nothing is reachable. No
/// altitude encodes to `(0, 0, 0)`: that is −32 768 m in Terrarium and −10 000 m in terrain-RGB,
/// and required altitudes are at or above a landing site (≥ −500 m).
fn numeric_pixels(grid: &FieldGrid, encode: fn(f64) -> [u8; 3]) -> Pixels {
    Pixels::keyed_rgb(grid.width, grid.height, grid.altitudes(), encode)
}
