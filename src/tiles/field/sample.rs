//! Sampling the reachable-height field (`flight::reach::height`) on pixel grids — XYZ tiles and
//! regular lon/lat rasters — and turning the samples into colour or Terrarium PNG tiles.
//!
//! Landing targets arrive as [`GeoTarget`]s (join points in latitude/longitude, computed once per
//! site in the site's own tangent plane, so runway headings keep their meaning). Each 16×16 pixel
//! block is evaluated in a tangent plane at its own centre: at zoom 10 a block is ~2.4 km across and
//! the plane's distortion stays far below 0.01 % of the glide distances (`geodesy` docs).

use crate::flight::manoeuvre::circuit::Circuit;
use crate::flight::reach::height::{CircuitTarget, ReachHeight, ReachHeightOptions};
use crate::flight::table::glide_table::GlideTable;
use crate::flight::Vec2;
use crate::geodesy::{LatLon, LocalFrame};

use super::block_field::BlockField;
use crate::tiles::encode::colour_ramp::ColourRamp;
use crate::tiles::encode::png_encode::{encode_rgba, PngError};
use crate::tiles::encode::terrarium;
use crate::tiles::grid::xyz::TileId;

/// Pixels per side of an evaluation block (one tangent plane, one ranked candidate list).
const BLOCK_PX: u32 = 16;

/// One landing direction of one site, with its join points in latitude/longitude.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoTarget {
    /// Index of the site in the caller's list.
    pub site_index: usize,
    /// Initial aiming point.
    pub iap: LatLon,
    /// Landing heading, radians clockwise from true north.
    pub landing_heading_rad: f64,
    /// Site elevation, metres AMSL.
    pub elevation_m: f64,
    /// Join points and altitudes AMSL in `CircuitTarget::from_joins` order.
    pub joins: [(LatLon, f64); 5],
}

impl GeoTarget {
    /// The target of landing on `landing_heading_rad` at `iap` with `circuit`.
    pub fn new(
        site_index: usize,
        iap: LatLon,
        landing_heading_rad: f64,
        elevation_m: f64,
        circuit: &Circuit,
    ) -> Self {
        let frame = LocalFrame::new(iap);
        let local = CircuitTarget::new(
            site_index,
            Vec2::ZERO,
            landing_heading_rad,
            elevation_m,
            circuit,
        );
        GeoTarget {
            site_index,
            iap,
            landing_heading_rad,
            elevation_m,
            joins: local.joins().map(|(p, h)| (frame.to_latlon(p), h)),
        }
    }

    /// The same target in the tangent plane `frame`.
    pub fn in_frame(&self, frame: &LocalFrame) -> CircuitTarget {
        CircuitTarget::from_joins(
            self.site_index,
            frame.to_local(self.iap),
            self.landing_heading_rad,
            self.elevation_m,
            self.joins.map(|(p, h)| (frame.to_local(p), h)),
        )
    }
}

/// Everything the field needs besides the pixel positions.
#[derive(Debug, Clone, Copy)]
pub struct FieldInputs<'a> {
    /// Candidate landing targets (the caller's spatial query around the area).
    pub targets: &'a [GeoTarget],
    /// The (aircraft, wind case) glide table.
    pub table: &'a GlideTable,
    /// Margins and turn allowance.
    pub options: ReachHeightOptions,
    /// Altitude cap, metres AMSL: above it a pixel is unreachable.
    pub cap_alt_m: f64,
}

/// A sampled field: one optional answer per pixel, row-major, top row first.
#[derive(Debug, Clone)]
pub struct FieldGrid {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Per pixel: the reachable height and its target (index into `FieldInputs::targets`).
    pub cells: Vec<Option<ReachHeight>>,
}

impl FieldGrid {
    /// The required altitudes, `None` where unreachable.
    pub fn altitudes(&self) -> impl Iterator<Item = Option<f64>> + '_ {
        self.cells.iter().map(|c| c.map(|r| r.required_alt_m))
    }
}

/// Sample the field on the pixel grid whose column `col` is centred on longitude
/// `columns_lon_deg[col]` and row `row` on latitude `rows_lat_deg[row]` (XYZ tiles and lon/lat
/// rasters both have such grids). Blocks of [`BLOCK_PX`]² pixels share one tangent plane and one
/// target ranking ([`BlockField`]); pixels are visited in serpentine order so that each starts
/// from its neighbour's winner.
pub fn sample(
    columns_lon_deg: &[f64],
    rows_lat_deg: &[f64],
    inputs: &FieldInputs<'_>,
) -> FieldGrid {
    let (width, height) = (columns_lon_deg.len(), rows_lat_deg.len());
    let mut cells = vec![None; width * height];
    let mut field = BlockField::new(inputs);
    let block = BLOCK_PX as usize;
    let (mut xs, mut ys) = (Vec::with_capacity(block), Vec::with_capacity(block));
    let mut winner: Option<usize> = None;
    for by in (0..height).step_by(block) {
        for bx in (0..width).step_by(block) {
            let (ex, ey) = ((bx + block).min(width), (by + block).min(height));
            let centre = LatLon::new(rows_lat_deg[(by + ey) / 2], columns_lon_deg[(bx + ex) / 2]);
            let frame = LocalFrame::new(centre);
            // The plane's x depends on longitude only and y on latitude only.
            xs.clear();
            xs.extend(
                columns_lon_deg[bx..ex]
                    .iter()
                    .map(|&lon| frame.to_local(LatLon::new(centre.lat_deg, lon)).x),
            );
            ys.clear();
            ys.extend(
                rows_lat_deg[by..ey]
                    .iter()
                    .map(|&lat| frame.to_local(LatLon::new(lat, centre.lon_deg)).y),
            );
            let radius_m = [xs[0], xs[xs.len() - 1]]
                .iter()
                .flat_map(|x| [ys[0], ys[ys.len() - 1]].map(|y| Vec2::new(*x, y).norm()))
                .fold(0.0, f64::max);
            field.set_block(&frame, radius_m);
            let mut hint = winner.and_then(|w| field.rank_of(w));
            for (r, &y) in ys.iter().enumerate() {
                let row = by + r;
                for i in 0..xs.len() {
                    let c = if r % 2 == 0 { i } else { xs.len() - 1 - i };
                    hint = match field.at(Vec2::new(xs[c], y), hint) {
                        Some((rank, cell)) => {
                            cells[row * width + bx + c] = Some(cell);
                            Some(rank)
                        }
                        None => None,
                    };
                }
            }
            winner = hint.map(|h| field.area_of(h));
        }
    }
    FieldGrid {
        width: width as u32,
        height: height as u32,
        cells,
    }
}

/// Sample the field over XYZ tile `tile` at `size` pixels (256, or 512 for `@2x`).
pub fn sample_tile(tile: TileId, size: u32, inputs: &FieldInputs<'_>) -> FieldGrid {
    let columns: Vec<f64> = (0..size)
        .map(|c| tile.pixel_centre(c, 0, size).lon_deg)
        .collect();
    let rows: Vec<f64> = (0..size)
        .map(|r| tile.pixel_centre(0, r, size).lat_deg)
        .collect();
    sample(&columns, &rows, inputs)
}

/// The colour PNG of a sampled field on `ramp` (transparent where unreachable or above the cap).
pub fn colour_png(grid: &FieldGrid, ramp: &ColourRamp) -> Result<Vec<u8>, PngError> {
    let px: Vec<u8> = grid.altitudes().flat_map(|h| ramp.colour(h)).collect();
    encode_rgba(grid.width, grid.height, &px)
}

/// The Terrarium PNG of a sampled field: RGB = Terrarium(required altitude), alpha 255; pixels
/// with nothing reachable are `(0, 0, 0, 0)`.
pub fn terrarium_png(grid: &FieldGrid) -> Result<Vec<u8>, PngError> {
    let px: Vec<u8> = grid
        .altitudes()
        .flat_map(|h| match h {
            Some(h) => {
                let [r, g, b] = terrarium::encode(h);
                [r, g, b, 255]
            }
            None => [0, 0, 0, 0],
        })
        .collect();
    encode_rgba(grid.width, grid.height, &px)
}
