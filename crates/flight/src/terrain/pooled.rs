//! A terrain grid max-pooled by whole cells: each pooled cell is a block of `cols` × `rows` cells
//! of a finer grid and its top is the highest post of the block, so it is never below the terrain
//! of any fine cell inside it (a coarser grid that still never shaves a ridge top). An area
//! sweep (`reach::terrain_sweep`) walks it at the pixel size of a map tile instead of the DEM's.
//!
//! Tops are remembered in a window of pooled cells given at construction (the area being swept);
//! outside it every read goes to the fine grid.

use std::cell::RefCell;

use super::grid::{Cell, GridGeometry, TerrainGrid};
use crate::numeric::out_of_range::OutOfRange;
use crate::Vec2;

/// Not yet read, in the memo.
const UNREAD: f64 = f64::NAN;
/// Unknown terrain, in the memo.
const UNKNOWN: f64 = f64::NEG_INFINITY;

/// `fine` pooled by `cols` × `rows` cells; see the module docs.
#[derive(Debug)]
pub struct PooledGrid<'g, G> {
    fine: &'g G,
    cols: i64,
    rows: i64,
    geometry: GridGeometry,
    /// First pooled cell of the memo window and its size in cells.
    window: (Cell, i64, i64),
    memo: RefCell<Vec<f64>>,
}

impl<'g, G: TerrainGrid> PooledGrid<'g, G> {
    /// `fine` pooled by `cols` × `rows` (each ≥ 1) cells, remembering the tops of the pooled
    /// cells over the local box `min`..`max`.
    pub fn new(
        fine: &'g G,
        cols: i64,
        rows: i64,
        min: Vec2,
        max: Vec2,
    ) -> Result<Self, OutOfRange> {
        for (field, value) in [("cols", cols), ("rows", rows)] {
            if value < 1 {
                return Err(OutOfRange {
                    field,
                    value: value as f64,
                    allowed: "≥ 1",
                });
            }
        }
        let geometry = fine.geometry().pooled(cols, rows)?;
        let (a, b) = (geometry.cell_of(min), geometry.cell_of(max));
        let first = Cell {
            col: a.col.min(b.col),
            row: a.row.min(b.row),
        };
        let (n_cols, n_rows) = ((a.col - b.col).abs() + 1, (a.row - b.row).abs() + 1);
        let cells = usize::try_from(n_cols * n_rows).unwrap_or(0);
        Ok(PooledGrid {
            fine,
            cols,
            rows,
            geometry,
            window: (first, n_cols, n_rows),
            memo: RefCell::new(vec![UNREAD; cells]),
        })
    }

    /// The fine cell at the lowest-index corner of pooled cell `cell`.
    fn first_fine(&self, cell: Cell) -> Cell {
        Cell {
            col: cell.col * self.cols,
            row: cell.row * self.rows,
        }
    }

    fn slot(&self, cell: Cell) -> Option<usize> {
        let (first, n_cols, n_rows) = self.window;
        let (c, r) = (cell.col - first.col, cell.row - first.row);
        ((0..n_cols).contains(&c) && (0..n_rows).contains(&r)).then(|| (r * n_cols + c) as usize)
    }
}

impl<G: TerrainGrid> TerrainGrid for PooledGrid<'_, G> {
    type Error = G::Error;

    fn geometry(&self) -> GridGeometry {
        self.geometry
    }

    fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, G::Error> {
        let slot = self.slot(cell);
        if let Some(i) = slot {
            let z = self.memo.borrow()[i];
            if !z.is_nan() {
                return Ok((z != UNKNOWN).then_some(z));
            }
        }
        let top = self
            .fine
            .block_top_m(self.first_fine(cell), self.cols, self.rows)?;
        if let Some(i) = slot {
            self.memo.borrow_mut()[i] = top.unwrap_or(UNKNOWN);
        }
        Ok(top)
    }

    /// The pooled cells that hold a cell of the fine grid's box: every other block lies wholly
    /// outside it, so it is unknown.
    fn known_cells(&self) -> Option<(Cell, Cell)> {
        let (a, b) = self.fine.known_cells()?;
        Some((
            Cell {
                col: a.col.div_euclid(self.cols),
                row: a.row.div_euclid(self.rows),
            },
            Cell {
                col: (b.col + 1).div_euclid(self.cols),
                row: (b.row + 1).div_euclid(self.rows),
            },
        ))
    }

    /// The coarsest source cell at the block's corners (a mosaic changes source between them), and
    /// at least the pooled cell itself is not claimed finer than the fine grid's.
    fn source_cell_m(&self, cell: Cell) -> f64 {
        let f = self.first_fine(cell);
        [
            (0, 0),
            (self.cols - 1, 0),
            (0, self.rows - 1),
            (self.cols - 1, self.rows - 1),
        ]
        .into_iter()
        .map(|(dc, dr)| {
            self.fine.source_cell_m(Cell {
                col: f.col + dc,
                row: f.row + dr,
            })
        })
        .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    /// Posts z = col + 10·row on a 100 m × −80 m lattice, unknown at column 7.
    struct Ramp;

    impl TerrainGrid for Ramp {
        type Error = Infallible;
        fn geometry(&self) -> GridGeometry {
            GridGeometry::new(Vec2::new(-1000.0, 800.0), 100.0, -80.0).unwrap()
        }
        fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, Infallible> {
            let known = cell.col != 7 && cell.col + 1 != 7;
            Ok(known.then(|| (cell.col + 1) as f64 + 10.0 * (cell.row + 1) as f64))
        }
    }

    /// A pooled cell's top is the largest fine top inside it (here its far corner), its lattice
    /// scales the fine one, a block touching the unknown column is unknown, and reads inside and
    /// outside the memo window agree.
    #[test]
    fn pooled_top_is_the_largest_fine_top_of_the_block() {
        let g = PooledGrid::new(
            &Ramp,
            3,
            2,
            Vec2::new(-1000.0, -500.0),
            Vec2::new(0.0, 800.0),
        )
        .unwrap();
        let geo = g.geometry();
        assert_eq!((geo.col_step_m(), geo.row_step_m()), (300.0, 160.0));
        assert_eq!(
            geo.cell_of(Vec2::new(-1000.0 + 301.0, 800.0 - 161.0)),
            Cell { col: 1, row: 1 }
        );
        for _ in 0..2 {
            // Fine cells (0..3, 2..4): top at (3, 4) = 3 + 40.
            assert_eq!(g.cell_top_m(Cell { col: 0, row: 1 }).unwrap(), Some(43.0));
            // Fine columns 6..9 touch column 7.
            assert_eq!(g.cell_top_m(Cell { col: 2, row: 0 }).unwrap(), None);
            // Outside the window (row 40): read through.
            assert_eq!(
                g.cell_top_m(Cell { col: 1, row: 40 }).unwrap(),
                Some(6.0 + 820.0)
            );
        }
        assert!(PooledGrid::new(&Ramp, 0, 2, Vec2::ZERO, Vec2::ZERO).is_err());
    }
}
