//! A terrain grid as the core sees it: elevation posts on a regular lattice of the local tangent
//! plane, and for each cell between four posts its highest corner.
//!
//! Between its posts a DEM is read as the bilinear surface through them (the shells' sampling),
//! and a bilinear surface never rises above its highest corner: the highest corner of every cell a
//! path crosses bounds the terrain under the whole path, ridge tops included.

use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::vec2::Vec2;

/// A cell of a grid, named by its lowest-index corner post: the cell spans posts
/// `(col, row)`, `(col + 1, row)`, `(col, row + 1)` and `(col + 1, row + 1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Cell {
    /// Column of the corner post.
    pub col: i64,
    /// Row of the corner post.
    pub row: i64,
}

/// Where a grid's posts lie in the local plane: post `(col, row)` is at
/// `origin + (col · col_step_m, row · row_step_m)` (east, north).
///
/// A latitude/longitude raster is exactly such a lattice in the shells' local frame, whose east
/// and north scales are constant (metres per degree at the frame's origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    origin: Vec2,
    col_step_m: f64,
    row_step_m: f64,
}

impl GridGeometry {
    /// A lattice with post `(0, 0)` at `origin`, `col_step_m` metres east per column and
    /// `row_step_m` metres north per row (negative for a north-up raster whose rows run south).
    pub fn new(origin: Vec2, col_step_m: f64, row_step_m: f64) -> Result<Self, OutOfRange> {
        OutOfRange::all_finite([("origin.x", origin.x), ("origin.y", origin.y)])?;
        for (field, value) in [("col_step_m", col_step_m), ("row_step_m", row_step_m)] {
            if !(value.is_finite() && value != 0.0) {
                return Err(OutOfRange {
                    field,
                    value,
                    allowed: "finite and non-zero",
                });
            }
        }
        Ok(GridGeometry {
            origin,
            col_step_m,
            row_step_m,
        })
    }

    /// Fractional lattice coordinates `(column, row)` of the local point `p`.
    pub fn lattice(&self, p: Vec2) -> (f64, f64) {
        (
            (p.x - self.origin.x) / self.col_step_m,
            (p.y - self.origin.y) / self.row_step_m,
        )
    }

    /// The local position of lattice coordinates `(column, row)`.
    pub fn position(&self, col: f64, row: f64) -> Vec2 {
        Vec2::new(
            self.origin.x + col * self.col_step_m,
            self.origin.y + row * self.row_step_m,
        )
    }

    /// The cell containing the local point `p` (a point on a cell edge belongs to the cell above
    /// it in lattice coordinates).
    pub fn cell_of(&self, p: Vec2) -> Cell {
        let (c, r) = self.lattice(p);
        Cell {
            col: floor_i64(c),
            row: floor_i64(r),
        }
    }

    /// The lattice of blocks of `cols` × `rows` cells: its cell `(I, J)` holds the cells
    /// `(I·cols .. I·cols + cols, J·rows .. J·rows + rows)` of this one.
    pub fn pooled(&self, cols: i64, rows: i64) -> Result<GridGeometry, OutOfRange> {
        let origin = self.position(0.0, 0.0);
        GridGeometry::new(
            origin,
            self.position(cols as f64, 0.0).x - origin.x,
            self.position(0.0, rows as f64).y - origin.y,
        )
    }

    /// East size of a cell (m).
    pub fn col_step_m(&self) -> f64 {
        self.col_step_m.abs()
    }

    /// North size of a cell (m).
    pub fn row_step_m(&self) -> f64 {
        self.row_step_m.abs()
    }

    /// The cell size stated for a check on this lattice: the longer side of a cell (m).
    pub fn cell_m(&self) -> f64 {
        self.col_step_m().max(self.row_step_m())
    }
}

/// `x.floor() as i64` without the library call `floor` is on a baseline x86-64: the cast
/// truncates toward zero (saturating, NaN to 0), one less where that rounded a negative
/// non-integer up.
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// Terrain heights on a lattice of posts, cell by cell.
///
/// Implementations read a DEM (the shells, through GDAL) or a synthetic field (tests); the core
/// never sees the file.
pub trait TerrainGrid {
    /// A failure to read the grid (I/O in a shell; [`std::convert::Infallible`] for a grid in
    /// memory). Unknown terrain is not an error.
    type Error: std::error::Error + 'static;

    /// Where the posts lie in the local plane of the path being checked.
    fn geometry(&self) -> GridGeometry;

    /// The highest of the cell's four corner posts (m AMSL), `Ok(None)` when the terrain of the
    /// cell is unknown: a corner outside the grid or on nodata.
    fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, Self::Error>;

    /// The highest post of the `cols` × `rows` cells from `first` (columns and rows upward in
    /// lattice index), `Ok(None)` when any of them is unknown: a max-pooled cell. Cell by cell
    /// unless the grid reads its posts more directly.
    fn block_top_m(&self, first: Cell, cols: i64, rows: i64) -> Result<Option<f64>, Self::Error> {
        let mut top = f64::NEG_INFINITY;
        for row in first.row..first.row + rows {
            for col in first.col..first.col + cols {
                match self.cell_top_m(Cell { col, row })? {
                    Some(z) => top = top.max(z),
                    None => return Ok(None),
                }
            }
        }
        Ok(Some(top))
    }

    /// The first and last cell (inclusive, lowest lattice indices first) of a box outside which
    /// every cell is unknown, if the grid has such a box: a sweep stops its rays where they
    /// leave it. `None` (the default): any cell may be known.
    fn known_cells(&self) -> Option<(Cell, Cell)> {
        None
    }

    /// The source cell size (m) of every cell outside [`Self::known_cells`], when they all have
    /// the same one: a walk then passes over the cells out there without visiting each (they are
    /// all unknown). `None` (the default): they are visited one by one.
    fn unknown_cell_m(&self) -> Option<f64> {
        None
    }

    /// Cells per side of the blocks of [`Self::pooled_cover_m`] when the grid keeps that
    /// max-pooled cover (method §14.11, eq 98), so a pre-walk can bound a path's terrain block by
    /// block instead of cell by cell; `None` (the default): it does not, and paths are walked cell
    /// by cell.
    fn pool_cells(&self) -> Option<i64> {
        None
    }

    /// For block `block` of the lattice pooled by `n` = [`Self::pool_cells`] (block `(I, J)` holds
    /// the cells `(I·n .. I·n + n, J·n .. J·n + n)`): the highest post of every cell within one
    /// cell of the block (its cells and the ring around them) and the source cell size those cells
    /// share (m); `Ok(None)` when one of them is unknown or their source cells differ. From the
    /// cells themselves unless the grid keeps the cover.
    fn pooled_cover_m(&self, block: Cell) -> Result<Option<(f64, f64)>, Self::Error> {
        let Some(n) = self.pool_cells() else {
            return Ok(None);
        };
        let first = Cell {
            col: block.col * n - 1,
            row: block.row * n - 1,
        };
        let source_m = self.source_cell_m(first);
        for row in first.row..first.row + n + 2 {
            for col in first.col..first.col + n + 2 {
                if self.source_cell_m(Cell { col, row }).to_bits() != source_m.to_bits() {
                    return Ok(None);
                }
            }
        }
        Ok(self
            .block_top_m(first, n + 2, n + 2)?
            .map(|top| (top, source_m)))
    }

    /// The cell size of the data behind `cell` (m): the lattice's own unless the grid resamples a
    /// coarser source (a mosaic that paints a coarse DEM onto a fine lattice), in which case the
    /// coarse source's, because that is the resolution at which peaks were seen.
    fn source_cell_m(&self, cell: Cell) -> f64 {
        let _ = cell;
        self.geometry().cell_m()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_and_position_are_inverse_and_cells_floor() {
        let g = GridGeometry::new(Vec2::new(-1000.0, 500.0), 75.0, -92.5).unwrap();
        let p = Vec2::new(-1000.0 + 2.5 * 75.0, 500.0 - 3.25 * 92.5);
        let (c, r) = g.lattice(p);
        assert!((c - 2.5).abs() < 1e-12 && (r - 3.25).abs() < 1e-12);
        let q = g.position(c, r);
        assert!((q - p).norm() < 1e-9);
        assert_eq!(g.cell_of(p), Cell { col: 2, row: 3 });
        assert_eq!(
            g.cell_of(Vec2::new(-1001.0, 501.0)),
            Cell { col: -1, row: -1 }
        );
        assert_eq!(g.cell_m(), 92.5);
    }

    #[test]
    fn floor_i64_is_the_floor_cast() {
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            -1.0,
            -1.5,
            2.0,
            1e15 + 0.5,
            -1e15 - 0.5,
            4.5e18,
            -4.5e18,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            -f64::EPSILON,
        ] {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
    }

    #[test]
    fn degenerate_lattices_are_refused() {
        assert_eq!(
            GridGeometry::new(Vec2::ZERO, 0.0, 1.0).unwrap_err().field,
            "col_step_m"
        );
        assert_eq!(
            GridGeometry::new(Vec2::ZERO, 1.0, f64::NAN)
                .unwrap_err()
                .field,
            "row_step_m"
        );
        assert_eq!(
            GridGeometry::new(Vec2::new(f64::INFINITY, 0.0), 1.0, 1.0)
                .unwrap_err()
                .field,
            "origin.x"
        );
    }
}
