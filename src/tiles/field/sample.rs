//! Sampling the reachable-height field (`flight::reach::height`) on pixel grids — XYZ tiles and
//! regular lon/lat rasters.
//!
//! Each 16×16 pixel block is evaluated in a tangent plane at its own centre: at zoom 10 a block is
//! ~2.4 km across and the plane's distortion stays far below 0.01 % of the glide distances
//! (`geodesy` docs).

use crate::flight::reach::height::ReachHeight;
use crate::flight::reach::terrain_sweep::SweepShortfall;
use crate::flight::table::fingerprint::TableMismatch;
use crate::flight::Vec2;
use crate::geodesy::{LatLon, LocalFrame};
use crate::tiles::grid::xyz::TileId;

use super::block_field::BlockField;
use super::inputs::FieldInputs;

/// Pixels per side of an evaluation block (one tangent plane, one ranked candidate list).
pub const BLOCK_PX: u32 = 16;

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

/// The block of pixels from column `bx` and row `by` of a grid with these column longitudes
/// and row latitudes: its end column and row (exclusive) and its tangent plane, centred on its
/// middle pixel.
pub fn block_frame(
    columns_lon_deg: &[f64],
    rows_lat_deg: &[f64],
    bx: usize,
    by: usize,
) -> (usize, usize, LocalFrame) {
    let block = BLOCK_PX as usize;
    let ex = (bx + block).min(columns_lon_deg.len());
    let ey = (by + block).min(rows_lat_deg.len());
    let centre = LatLon::new(rows_lat_deg[(by + ey) / 2], columns_lon_deg[(bx + ex) / 2]);
    (ex, ey, LocalFrame::new(centre))
}

/// Sample the field on the pixel grid whose column `col` is centred on longitude
/// `columns_lon_deg[col]` and row `row` on latitude `rows_lat_deg[row]` (XYZ tiles and lon/lat
/// rasters both have such grids). Blocks of [`BLOCK_PX`]² pixels share one tangent plane and one
/// target ranking ([`BlockField`]); pixels are visited in serpentine order so that each starts
/// from its neighbour's winner. An error if the table is not the descent's
/// ([`FieldInputs::check_table`]).
pub fn sample(
    columns_lon_deg: &[f64],
    rows_lat_deg: &[f64],
    inputs: &FieldInputs<'_>,
) -> Result<FieldGrid, TableMismatch> {
    let mut flat = |_: usize, _: usize, _: usize, _: usize| Ok(SweepShortfall::NONE);
    let (grid, _) = sample_raised(
        columns_lon_deg,
        rows_lat_deg,
        inputs,
        &mut flat,
        &mut || Ok(()),
    )?;
    Ok(grid)
}

/// [`sample`] with each target's value raised by `raise(target, join, col, row)` at pixel
/// (`col`, `row`) ([`BlockField::at_raised`]: the terrain-aware field), `before_row` asked
/// before each row of blocks (a deadline); with it, per pixel, whether the winner's raise met
/// unknown terrain.
pub fn sample_raised<E: From<TableMismatch>>(
    columns_lon_deg: &[f64],
    rows_lat_deg: &[f64],
    inputs: &FieldInputs<'_>,
    raise: &mut impl FnMut(usize, usize, usize, usize) -> Result<SweepShortfall, E>,
    before_row: &mut impl FnMut() -> Result<(), E>,
) -> Result<(FieldGrid, Vec<bool>), E> {
    let (width, height) = (columns_lon_deg.len(), rows_lat_deg.len());
    let mut cells = vec![None; width * height];
    let mut unknown = vec![false; width * height];
    let mut field = BlockField::new(inputs)?;
    let block = BLOCK_PX as usize;
    let (mut xs, mut ys) = (Vec::with_capacity(block), Vec::with_capacity(block));
    let mut winner: Option<usize> = None;
    for by in (0..height).step_by(block) {
        before_row()?;
        for bx in (0..width).step_by(block) {
            let (ex, ey, frame) = block_frame(columns_lon_deg, rows_lat_deg, bx, by);
            let centre = frame.origin();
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
                    let col = bx + c;
                    let mut at = |t: usize, j: usize| raise(t, j, col, row);
                    hint = match field.at_raised(Vec2::new(xs[c], y), hint, &mut at)? {
                        Some((rank, cell, raised)) => {
                            cells[row * width + col] = Some(cell);
                            unknown[row * width + col] = raised.unknown;
                            Some(rank)
                        }
                        None => None,
                    };
                }
            }
            winner = hint.map(|h| field.area_of(h));
        }
    }
    Ok((
        FieldGrid {
            width: width as u32,
            height: height as u32,
            cells,
        },
        unknown,
    ))
}

/// Sample the field over XYZ tile `tile` at `size` pixels (256, or 512 for `@2x`); an error if
/// the table is not the descent's.
pub fn sample_tile(
    tile: TileId,
    size: u32,
    inputs: &FieldInputs<'_>,
) -> Result<FieldGrid, TableMismatch> {
    let (columns, rows) = tile_axes(tile, size);
    sample(&columns, &rows, inputs)
}

/// The longitudes of the pixel columns and the latitudes of the pixel rows of XYZ tile `tile` at
/// `size` pixels.
pub fn tile_axes(tile: TileId, size: u32) -> (Vec<f64>, Vec<f64>) {
    let columns = (0..size)
        .map(|c| tile.pixel_centre(c, 0, size).lon_deg)
        .collect();
    let rows = (0..size)
        .map(|r| tile.pixel_centre(0, r, size).lat_deg)
        .collect();
    (columns, rows)
}
