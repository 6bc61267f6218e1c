//! A sampled field as colour, Terrarium or terrain-RGB PNG tiles.

use crate::tiles::field::sample::FieldGrid;

use super::colour_ramp::ColourRamp;
use super::png_encode::{encode_rgb_keyed, encode_rgba, PngError};
use super::{terrain_rgb, terrarium};

/// The colour PNG of a sampled field on `ramp` (transparent where unreachable or above the cap).
pub fn colour_png(grid: &FieldGrid, ramp: &ColourRamp) -> Result<Vec<u8>, PngError> {
    let px: Vec<u8> = grid.altitudes().flat_map(|h| ramp.colour(h)).collect();
    encode_rgba(grid.width, grid.height, &px)
}

/// The Terrarium PNG of a sampled field: RGB = Terrarium(required altitude), opaque; pixels
/// with nothing reachable are `(0, 0, 0)`, transparent (RGBA `(0, 0, 0, 0)` once decoded).
pub fn terrarium_png(grid: &FieldGrid) -> Result<Vec<u8>, PngError> {
    numeric_png(grid, terrarium::encode)
}

/// The terrain-RGB PNG of a sampled field, like [`terrarium_png`] with Mapbox's packing.
pub fn terrain_rgb_png(grid: &FieldGrid) -> Result<Vec<u8>, PngError> {
    numeric_png(grid, terrain_rgb::encode)
}

/// RGB = `encode`(required altitude), opaque; `(0, 0, 0)`, transparent, where nothing is
/// reachable. No altitude encodes to `(0, 0, 0)`: that is −32 768 m in Terrarium and −10 000 m
/// in terrain-RGB, and required altitudes are at or above a landing site (≥ −500 m).
fn numeric_png(grid: &FieldGrid, encode: fn(f64) -> [u8; 3]) -> Result<Vec<u8>, PngError> {
    let px: Vec<u8> = grid
        .altitudes()
        .flat_map(|h| h.map_or([0, 0, 0], encode))
        .collect();
    encode_rgb_keyed(grid.width, grid.height, &px, [0, 0, 0])
}
