//! A cached DEM as the core's [`TerrainGrid`] in one local frame: the posts are the pixel
//! centres (GDAL's pixel-is-area convention puts pixel `(c, r)`'s value at `(c + ½, r + ½)`),
//! the lattice the frame's constant east/north scales make of the latitude/longitude raster.
//!
//! A grid is made per check (it holds the last blocks it read, so a path that stays inside them
//! takes no lock); it reads through [`DemCache`], so it is blocking: call it from
//! `spawn_blocking` on an async runtime.

use std::cell::RefCell;
use std::sync::Arc;

use super::block_cache::{Cover, CoverKey, DemCache, PixelReader, COVER_CELLS};
use super::TerrainError;
use crate::flight::terrain::{Cell, GridGeometry, TerrainGrid};
use crate::flight::Vec2;
use crate::geodesy::LocalFrame;

/// [`DemCache`] seen from one local frame.
#[derive(Debug)]
pub struct DemGrid<'a> {
    dem: &'a DemCache,
    geometry: GridGeometry,
    reader: RefCell<PixelReader<'a>>,
    /// The cover chunk read last.
    cover: RefCell<Option<(CoverKey, Arc<Cover>)>>,
}

impl<'a> DemGrid<'a> {
    /// The DEM's post lattice in `frame`. Longitudes are not wrapped: a path across the
    /// antimeridian leaves a raster that ends there and meets unknown terrain.
    pub fn new(dem: &'a DemCache, frame: &LocalFrame) -> Result<Self, TerrainError> {
        let g = dem.geo_transform();
        let k = frame.metres_per_degree();
        let o = frame.origin();
        let origin = Vec2::new(
            (g[0] + 0.5 * g[1] - o.lon_deg) * k.x,
            (g[3] + 0.5 * g[5] - o.lat_deg) * k.y,
        );
        let geometry =
            GridGeometry::new(origin, g[1] * k.x, g[5] * k.y).map_err(|e| TerrainError::Gdal {
                path: dem.path().to_string(),
                message: format!("geotransform {g:?}: {e}"),
            })?;
        Ok(DemGrid {
            dem,
            geometry,
            reader: RefCell::new(PixelReader::new(dem)),
            cover: RefCell::new(None),
        })
    }

    /// Elevation of post `(col, row)` (m), `None` outside the raster or on nodata.
    pub fn post_m(&self, col: i64, row: i64) -> Result<Option<f64>, TerrainError> {
        self.reader.borrow_mut().pixel_m(col, row)
    }
}

impl DemGrid<'_> {
    /// The cell size (m) of data with `pps` pixels of the DEM per source pixel.
    fn source_m(&self, pps: (f64, f64)) -> f64 {
        (pps.0 * self.geometry.col_step_m()).max(pps.1 * self.geometry.row_step_m())
    }

    /// The bilinear surface through the posts at the local point `p` (m AMSL), `None` when a
    /// post of its cell is unknown: the terrain under the aircraft itself.
    pub fn elevation_m(&self, p: Vec2) -> Result<Option<f64>, TerrainError> {
        let (u, v) = self.geometry.lattice(p);
        let (c, r) = (u.floor(), v.floor());
        let (col, row) = (c as i64, r as i64);
        let mut z = [0.0; 4];
        for (i, (dc, dr)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
            match self.post_m(col + dc, row + dr)? {
                Some(v) => z[i] = v,
                None => return Ok(None),
            }
        }
        let (fx, fy) = (u - c, v - r);
        Ok(Some(
            z[0] * (1.0 - fx) * (1.0 - fy)
                + z[1] * fx * (1.0 - fy)
                + z[2] * (1.0 - fx) * fy
                + z[3] * fx * fy,
        ))
    }
}

impl TerrainGrid for DemGrid<'_> {
    type Error = TerrainError;

    fn geometry(&self) -> GridGeometry {
        self.geometry
    }

    fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, TerrainError> {
        self.reader
            .borrow_mut()
            .window_top_m(cell.col, cell.row, 1, 1)
    }

    fn block_top_m(&self, first: Cell, cols: i64, rows: i64) -> Result<Option<f64>, TerrainError> {
        self.reader
            .borrow_mut()
            .window_top_m(first.col, first.row, cols, rows)
    }

    /// The cells whose corner posts all lie in the raster (and one more each way).
    fn known_cells(&self) -> Option<(Cell, Cell)> {
        let (cols, rows) = self.dem.size();
        Some((
            Cell { col: -1, row: -1 },
            Cell {
                col: cols as i64 - 1,
                row: rows as i64 - 1,
            },
        ))
    }

    /// The lattice's own cell outside the raster, unless a mosaic source reaches out there.
    fn unknown_cell_m(&self) -> Option<f64> {
        let (cols, rows) = self.dem.size();
        self.dem
            .sources()
            .within(cols, rows)
            .then(|| self.source_m((1.0, 1.0)))
    }

    fn source_cell_m(&self, cell: Cell) -> f64 {
        let pps = match (usize::try_from(cell.col), usize::try_from(cell.row)) {
            (Ok(c), Ok(r)) => self.dem.sources().pixels_per_source_pixel(c, r),
            _ => (1.0, 1.0),
        };
        self.source_m(pps)
    }

    /// The DEM's cover (method §14.11, eq 98), kept by the cache for every grid of it.
    fn pool_cells(&self) -> Option<i64> {
        Some(COVER_CELLS)
    }

    fn pooled_cover_m(&self, block: Cell) -> Result<Option<(f64, f64)>, TerrainError> {
        let key = Cover::key_of(block.col, block.row);
        let mut held = self.cover.borrow_mut();
        let cover = match &*held {
            Some((k, c)) if *k == key => c,
            _ => &held.insert((key, self.dem.cover(key)?)).1,
        };
        Ok(cover
            .block(key, block.col, block.row)
            .map(|(top, pps)| (top, self.source_m(pps))))
    }
}
