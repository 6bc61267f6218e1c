//! The conservative terrain check of a flown path: the lowest height of the path above the
//! terrain it crosses, and where that is.
//!
//! The path is a polyline of the local plane whose altitude is linear between its vertices (a
//! straight glide is one piece; a turn is its chord pieces). Each piece is walked cell by cell
//! through the grid with the traversal of Amanatides & Woo (1987, "A fast voxel traversal
//! algorithm"), which visits every cell the piece passes through (at a corner crossing also one
//! of the two side cells), and each cell's terrain is its highest corner
//! ([`TerrainGrid::cell_top_m`]), never an interpolated value that shaves a ridge top. Within a
//! cell the path is lowest at the end where it leaves (or enters, if it climbs), so the clearance
//! of a cell is that end's altitude minus the cell's top.
//!
//! What the answer guarantees, against the bilinear surface through the posts: it is never above
//! the true lowest clearance (every point of the path lies in a visited cell and the surface in a
//! cell is below its top), and it is below it by at most one cell's relief (top minus lowest
//! corner) plus the height the path loses across one cell.
//!
//! What no grid can guarantee: a peak between the posts. A coarse DEM (the shipped world DEM has
//! 5′ ≈ 9 km cells whose values are averages, not maxima) misses them, so the answer states the
//! cell size of the data it was checked on and flags it `coarse` above [`QualitySettings`]'
//! threshold, adding that setting's vertical allowance to the terrain of every coarse cell.

use super::grid::{Cell, GridGeometry, TerrainGrid};
use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::vec2::Vec2;

/// Cell size above which a check is marked coarse (m): 1 km, an order of magnitude above the
/// 1″–3″ (30–90 m) DEMs that resolve the ridges a glide path meets.
pub const COARSE_CELL_M: f64 = 1000.0;

/// Most cells one check may visit: a 1 000 km path over 30 m cells (a bound against a runaway
/// input, far beyond any glide).
pub const MAX_CELLS: u64 = 100_000_000;

/// A vertex of a flown path: a local position and the altitude there (m AMSL).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// East/north metres in the grid's local plane.
    pub position: Vec2,
    /// Altitude (m AMSL); linear in distance between vertices.
    pub alt_m: f64,
}

/// How a check states the quality of the DEM it used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualitySettings {
    /// Source cells larger than this (m) make the check `coarse`.
    pub coarse_cell_m: f64,
    /// Metres added to the terrain of every coarse cell (≥ 0): the height a peak may rise above
    /// the highest post around it at that resolution.
    pub coarse_allowance_m: f64,
}

impl Default for QualitySettings {
    /// Coarse above [`COARSE_CELL_M`], no allowance: a coarse check is flagged, not padded (an
    /// allowance that covers hills blocks every flat-country circuit; docs/terrain.md measures it).
    fn default() -> Self {
        QualitySettings {
            coarse_cell_m: COARSE_CELL_M,
            coarse_allowance_m: 0.0,
        }
    }
}

impl QualitySettings {
    /// The settings, checked: a positive finite threshold and a finite allowance ≥ 0.
    pub fn new(coarse_cell_m: f64, coarse_allowance_m: f64) -> Result<Self, OutOfRange> {
        OutOfRange::positive("coarse_cell_m", coarse_cell_m)?;
        if !(coarse_allowance_m.is_finite() && coarse_allowance_m >= 0.0) {
            return Err(OutOfRange {
                field: "coarse_allowance_m",
                value: coarse_allowance_m,
                allowed: "finite and ≥ 0",
            });
        }
        Ok(QualitySettings {
            coarse_cell_m,
            coarse_allowance_m,
        })
    }
}

/// Where a path comes closest to the terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalPoint {
    /// The local position.
    pub position: Vec2,
    /// The terrain the path was held against there (m AMSL): the cell's highest corner, plus the
    /// coarse allowance on a coarse cell.
    pub terrain_m: f64,
    /// The path's altitude there (m AMSL).
    pub path_alt_m: f64,
}

impl CriticalPoint {
    /// Height of the path above the terrain there (m; negative: through it).
    pub fn clearance_m(&self) -> f64 {
        self.path_alt_m - self.terrain_m
    }
}

/// The terrain check of one path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathClearance {
    /// Lowest clearance over the cells of known terrain; `None` when no crossed cell is known.
    pub critical: Option<CriticalPoint>,
    /// The first point of the path over unknown terrain (outside the DEM, nodata), if any.
    pub first_unknown: Option<Vec2>,
    /// The largest source cell the path crossed (m): the resolution the check can vouch for.
    pub cell_m: f64,
    /// `cell_m` is above the coarse threshold.
    pub coarse: bool,
    /// The allowance added to the coarse cells (m; 0 when none is coarse).
    pub allowance_m: f64,
    /// Cells visited (a block of a pre-walk's cover counts as one).
    pub cells: u64,
}

impl PathClearance {
    /// The lowest clearance over known terrain (m), if any terrain was known.
    pub fn min_clearance_m(&self) -> Option<f64> {
        self.critical.map(|c| c.clearance_m())
    }

    /// Every crossed cell had known terrain.
    pub fn is_known(&self) -> bool {
        self.first_unknown.is_none()
    }
}

/// A failed check: a bad path, or the grid could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ClearanceError<E: std::error::Error + 'static> {
    /// A path vertex is not finite.
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
    /// The path may cross more than [`MAX_CELLS`] cells.
    #[error(
        "the path may cross {cells} grid cells, more than the {MAX_CELLS} one check may visit"
    )]
    TooManyCells {
        /// The bound on the cells the path crosses.
        cells: u64,
    },
    /// The grid failed to read.
    #[error("terrain grid: {0}")]
    Grid(#[source] E),
}

/// Check `path` against `grid`: the lowest clearance over the highest corners of the cells it
/// crosses, the first unknown point and the DEM-quality statement (see the module head).
///
/// A single vertex checks the cell under it.
pub fn path_clearance<G: TerrainGrid>(
    grid: &G,
    path: &[PathPoint],
    quality: &QualitySettings,
) -> Result<PathClearance, ClearanceError<G::Error>> {
    validate(grid, path)?;
    let positions: Vec<Vec2> = path.iter().map(|p| p.position).collect();
    let mut walk = CellWalk::new(grid, &positions, quality, WalkCells::AtOnce)?;
    let mut critical: Option<CriticalPoint> = None;
    for (k, (a, b)) in pieces(path).enumerate() {
        if let Some(here) = walk.piece_critical(grid, k, a.alt_m, b.alt_m)? {
            if critical.is_none_or(|c| here.clearance_m() < c.clearance_m()) {
                critical = Some(here);
            }
        }
    }
    Ok(walk.clearance(critical))
}

/// A known cell a piece of a path crosses: its top (the coarse allowance added) and the
/// parameter interval the piece spends in it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CellTop {
    top_m: f64,
    t0: f64,
    t1: f64,
}

/// The cells the pieces of a path cross, walked once from the vertex positions alone: all a check
/// states about the DEM (unknown terrain, cell size, coarse), and each piece's known cells with
/// their highest top, so a piece's clearance is taken once its vertex altitudes are known and is
/// bounded below before (method §14.11, eq 94). A piece may be bounded from the grid's max-pooled
/// cover first and its cells walked only when they are asked for (method §14.11, eq 98).
#[derive(Debug, Clone, PartialEq)]
pub struct CellWalk {
    pieces: Vec<Piece>,
    cells: Vec<CellTop>,
    first_unknown: Option<Vec2>,
    cell_m: f64,
    allowance_m: f64,
    quality: QualitySettings,
    visited: u64,
    /// The lattice of the cover's blocks, when pieces are bounded from it.
    blocks: Option<GridGeometry>,
    /// The grid's box of known cells and the source cell size of every cell past it.
    outside: Option<((Cell, Cell), f64)>,
    /// Leading pieces still bounded together by the cover of the box around them (0: none).
    head: usize,
}

/// A piece of a walked path: its vertex positions, its cells in [`CellWalk::cells`] once walked
/// (`None` while only its cover is known), and the highest top of its known cells (`-∞` when
/// none is known), or the cover's bound on it.
#[derive(Debug, Clone, PartialEq)]
struct Piece {
    a: Vec2,
    b: Vec2,
    cells: Option<std::ops::Range<usize>>,
    top_m: f64,
}

/// When [`CellWalk::new`] walks the cells of a piece.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WalkCells {
    /// All of them, at once.
    AtOnce,
    /// Where the grid's max-pooled cover bounds the piece (method §14.11, eq 98), only when
    /// asked ([`CellWalk::walk_piece`], [`CellWalk::piece_critical`]); elsewhere at once. The
    /// first `head` pieces (the many short chords of a turn) are bounded together first, from
    /// the cover of the box around them ([`CellWalk::head`]), and each from its own blocks only
    /// once that is asked for ([`CellWalk::open_head`]).
    WhenAsked {
        /// Leading pieces bounded together.
        head: usize,
    },
}

/// Most blocks of the cover the box around a head may hold for it to be bounded as one (a turn
/// of the 3″ DEM's 4 × 4-cell blocks spans two or three a side).
const HEAD_BOX_BLOCKS: u64 = 16;

/// The cover blocks a pre-walk read last: the short pieces of a turn mostly lie in one block,
/// and each piece starts in the block the one before ended in.
#[derive(Debug, Default)]
struct CoverReads {
    /// The block read last and its cover (the allowance added on a coarse source).
    last: Option<(Cell, Option<(f64, f64)>)>,
    /// The block of the last piece's end.
    end_block: Option<(Vec2, Cell)>,
}

impl CoverReads {
    /// The cover of `block` (method §14.11, eq 98): its top, the coarse allowance added on a
    /// coarse source, and its source cell size; `None` when unknown or of mixed sources.
    fn read<G: TerrainGrid>(
        &mut self,
        grid: &G,
        block: Cell,
        quality: &QualitySettings,
    ) -> Result<Option<(f64, f64)>, G::Error> {
        if let Some((at, c)) = self.last {
            if at == block {
                return Ok(c);
            }
        }
        let c = grid.pooled_cover_m(block)?.map(|(z, source_m)| {
            let coarse = source_m > quality.coarse_cell_m;
            let allowance_m = if coarse {
                quality.coarse_allowance_m
            } else {
                0.0
            };
            (z + allowance_m, source_m)
        });
        self.last = Some((block, c));
        Ok(c)
    }

    /// The cover's bound on the piece `a → b` over the blocks of `blocks` it crosses: their
    /// highest top, largest source cell and count; `None` once one of them is unknown or mixes
    /// sources.
    fn piece<G: TerrainGrid>(
        &mut self,
        grid: &G,
        blocks: &GridGeometry,
        a: Vec2,
        b: Vec2,
        quality: &QualitySettings,
    ) -> Result<Option<(f64, f64, u64)>, G::Error> {
        let first = match self.end_block {
            Some((p, block)) if p == a => block,
            _ => blocks.cell_of(a),
        };
        let end = blocks.cell_of(b);
        self.end_block = Some((b, end));
        let mut cover: Option<(f64, f64, u64)> = Some((f64::NEG_INFINITY, 0.0, 0));
        let mut visit = |block: Cell, _: f64, _: f64| -> Result<(), G::Error> {
            let Some((top, cell_m, count)) = cover else {
                return Ok(());
            };
            cover = self
                .read(grid, block, quality)?
                .map(|(z, source_m)| (top.max(z), cell_m.max(source_m), count + 1));
            Ok(())
        };
        if first == end {
            visit(first, 0.0, 1.0)?;
        } else {
            traverse_lattice(blocks, a, b, &mut visit)?;
        }
        Ok(cover)
    }

    /// The cover's bound on every piece of the polyline through `positions` at once (method
    /// §14.11, eq 98 over the box around them: each piece's blocks lie in it): the highest top
    /// of the box's blocks, their source cell and count; `None` when the box holds more than
    /// [`HEAD_BOX_BLOCKS`] or one of them is unknown or of another source cell size.
    fn boxed<G: TerrainGrid>(
        &mut self,
        grid: &G,
        blocks: &GridGeometry,
        positions: &[Vec2],
        quality: &QualitySettings,
    ) -> Result<Option<(f64, f64, u64)>, G::Error> {
        let (lo, hi) = positions.iter().fold(
            (
                Vec2::new(f64::INFINITY, f64::INFINITY),
                Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
            ),
            |(lo, hi), p| {
                (
                    Vec2::new(lo.x.min(p.x), lo.y.min(p.y)),
                    Vec2::new(hi.x.max(p.x), hi.y.max(p.y)),
                )
            },
        );
        // A block's column depends on x alone and its row on y alone.
        let (c0, c1) = (blocks.cell_of(lo), blocks.cell_of(hi));
        let cols = c0.col.min(c1.col)..=c0.col.max(c1.col);
        let rows = c0.row.min(c1.row)..=c0.row.max(c1.row);
        let count = (c0.col.abs_diff(c1.col) + 1) * (c0.row.abs_diff(c1.row) + 1);
        if count > HEAD_BOX_BLOCKS {
            return Ok(None);
        }
        let mut top = f64::NEG_INFINITY;
        let mut source: Option<f64> = None;
        for row in rows {
            for col in cols.clone() {
                match self.read(grid, Cell { col, row }, quality)? {
                    Some((z, source_m)) if source.is_none_or(|s| s == source_m) => {
                        top = top.max(z);
                        source = Some(source_m);
                    }
                    _ => return Ok(None),
                }
            }
        }
        Ok(source.map(|source_m| (top, source_m, count)))
    }
}

impl CellWalk {
    /// Walk the pieces of the polyline through `positions` (a lone position is one piece from
    /// itself to itself) through `grid`, each cell held at its highest corner plus the coarse
    /// allowance on a coarse cell, the cells of a piece when `when` says.
    ///
    /// With [`WalkCells::WhenAsked`] a piece whose blocks of the grid's cover
    /// ([`TerrainGrid::pooled_cover_m`]) are all known and of one source cell each is bounded by
    /// their highest top until its cells are asked for (method §14.11, eq 98), and the head by
    /// the blocks of its box when they are all known and of one source cell. The statement
    /// (unknown terrain, cell size, allowance) is the full walk's either way: the cells such a
    /// piece crosses lie in its blocks' covers.
    pub fn new<G: TerrainGrid>(
        grid: &G,
        positions: &[Vec2],
        quality: &QualitySettings,
        when: WalkCells,
    ) -> Result<Self, ClearanceError<G::Error>> {
        let most = validate_positions(grid, positions)?;
        let (blocks, head) = match (when, grid.pool_cells()) {
            (WalkCells::WhenAsked { head }, Some(n)) => (Some(grid.geometry().pooled(n, n)?), head),
            _ => (None, 0),
        };
        // Cells are kept only for the pieces walked: all of them without a cover.
        let cells = if blocks.is_some() { 0 } else { most };
        let mut walk = CellWalk {
            pieces: Vec::with_capacity(positions.len()),
            cells: Vec::with_capacity(usize::try_from(cells).unwrap_or(0)),
            first_unknown: None,
            cell_m: 0.0,
            allowance_m: 0.0,
            quality: *quality,
            visited: 0,
            blocks,
            outside: grid.known_cells().zip(grid.unknown_cell_m()),
            head: 0,
        };
        let mut reads = CoverReads::default();
        let head = head.min(positions.len().saturating_sub(1));
        if let (Some(blocks), true) = (&blocks, head > 1) {
            let boxed = reads
                .boxed(grid, blocks, &positions[..=head], quality)
                .map_err(ClearanceError::Grid)?;
            if let Some((top_m, cell_m, count)) = boxed {
                walk.note_cover(cell_m, count);
                walk.pieces
                    .extend(pieces(&positions[..=head]).map(|(a, b)| Piece {
                        a,
                        b,
                        cells: None,
                        top_m,
                    }));
                walk.head = head;
            }
        }
        for (a, b) in pieces(positions).skip(walk.head) {
            walk.push_piece(grid, a, b, &mut reads)?;
        }
        Ok(walk)
    }

    /// Add the piece `a → b`: bounded from its blocks' cover where they serve, else walked.
    fn push_piece<G: TerrainGrid>(
        &mut self,
        grid: &G,
        a: Vec2,
        b: Vec2,
        reads: &mut CoverReads,
    ) -> Result<(), ClearanceError<G::Error>> {
        let Some(blocks) = self.blocks else {
            return self.push_walked(grid, a, b);
        };
        // A piece wholly past the known cells is passed over by its walk at once.
        let geometry = grid.geometry();
        if self
            .past_known(geometry.cell_of(a), geometry.cell_of(b))
            .is_some()
        {
            return self.push_walked(grid, a, b);
        }
        match self.cover_top(grid, &blocks, reads, a, b)? {
            Some(top_m) => {
                self.pieces.push(Piece {
                    a,
                    b,
                    cells: None,
                    top_m,
                });
                Ok(())
            }
            None => self.push_walked(grid, a, b),
        }
    }

    /// The cover's bound on the piece `a → b` (method §14.11, eq 98), its blocks counted in the
    /// statement; `None` when one of its blocks does not serve (it must be walked).
    fn cover_top<G: TerrainGrid>(
        &mut self,
        grid: &G,
        blocks: &GridGeometry,
        reads: &mut CoverReads,
        a: Vec2,
        b: Vec2,
    ) -> Result<Option<f64>, ClearanceError<G::Error>> {
        let cover = reads
            .piece(grid, blocks, a, b, &self.quality)
            .map_err(ClearanceError::Grid)?;
        Ok(cover.map(|(top_m, cell_m, count)| {
            self.note_cover(cell_m, count);
            top_m
        }))
    }

    /// Count `blocks` of the cover read, of source cells of `cell_m`, in the statement.
    fn note_cover(&mut self, cell_m: f64, blocks: u64) {
        self.visited += blocks;
        self.cell_m = self.cell_m.max(cell_m);
        if cell_m > self.quality.coarse_cell_m {
            self.allowance_m = self.quality.coarse_allowance_m;
        }
    }

    /// The leading pieces still bounded together and the cover's bound on them (m AMSL), if any.
    pub fn head(&self) -> Option<(std::ops::Range<usize>, f64)> {
        (self.head > 0).then(|| (0..self.head, self.pieces[0].top_m))
    }

    /// Bound each piece of the head from its own blocks' cover (method §14.11, eq 98): the
    /// pieces, each with its own top now ([`Self::piece_top_m`]).
    pub fn open_head<G: TerrainGrid>(
        &mut self,
        grid: &G,
    ) -> Result<std::ops::Range<usize>, ClearanceError<G::Error>> {
        let head = std::mem::take(&mut self.head);
        let Some(blocks) = self.blocks else {
            return Ok(0..head);
        };
        let mut reads = CoverReads::default();
        for k in 0..head {
            let Piece {
                a, b, ref cells, ..
            } = self.pieces[k];
            if cells.is_some() {
                continue;
            }
            match self.cover_top(grid, &blocks, &mut reads, a, b)? {
                Some(top_m) => self.pieces[k].top_m = top_m,
                None => {
                    self.walk_piece(grid, k)?;
                }
            }
        }
        Ok(0..head)
    }

    /// Walk the piece `a → b` cell by cell and add it.
    fn push_walked<G: TerrainGrid>(
        &mut self,
        grid: &G,
        a: Vec2,
        b: Vec2,
    ) -> Result<(), ClearanceError<G::Error>> {
        let (cells, top_m) = self.walk_cells(grid, a, b)?;
        self.pieces.push(Piece {
            a,
            b,
            cells: Some(cells),
            top_m,
        });
        Ok(())
    }

    /// The source cell size of the cells past the known ones when every cell of the rectangle
    /// from `from` to `to` lies past them: a walk from `from` toward `to` meets only those.
    fn past_known(&self, from: Cell, to: Cell) -> Option<f64> {
        let ((lo, hi), source_m) = self.outside?;
        let (c0, c1) = (from.col.min(to.col), from.col.max(to.col));
        let (r0, r1) = (from.row.min(to.row), from.row.max(to.row));
        let away = c1 < lo.col || c0 > hi.col || r1 < lo.row || r0 > hi.row;
        away.then_some(source_m)
    }

    /// Walk `a → b` cell by cell: its known cells appended to `cells`, their range and highest
    /// top, and the statement updated.
    fn walk_cells<G: TerrainGrid>(
        &mut self,
        grid: &G,
        a: Vec2,
        b: Vec2,
    ) -> Result<(std::ops::Range<usize>, f64), ClearanceError<G::Error>> {
        let first = self.cells.len();
        let quality = self.quality;
        let mut top = f64::NEG_INFINITY;
        // Past the box of known cells, where every cell is unknown and of one source size, the
        // rest of the piece is passed over once its first unknown point is stated: it stays out
        // of the box if the rectangle from its cell to the last one does.
        let geometry = grid.geometry();
        let (start, end) = (geometry.cell_of(a), geometry.cell_of(b));
        if let Some(source_m) = self.past_known(start, end) {
            self.pass_over(lerp(a, b, 0.0), start, end, source_m);
            return Ok((first..first, top));
        }
        let mut visit = |cell: Cell, t0: f64, t1: f64| -> Result<bool, G::Error> {
            if let Some(source_m) = self.past_known(cell, end) {
                self.pass_over(lerp(a, b, t0), cell, end, source_m);
                return Ok(false);
            }
            self.visited += 1;
            let source_m = grid.source_cell_m(cell);
            self.cell_m = self.cell_m.max(source_m);
            let coarse = source_m > quality.coarse_cell_m;
            let Some(top_m) = grid.cell_top_m(cell)? else {
                if self.first_unknown.is_none() {
                    self.first_unknown = Some(lerp(a, b, t0));
                }
                return Ok(true);
            };
            let allowance_m = if coarse {
                self.allowance_m = quality.coarse_allowance_m;
                quality.coarse_allowance_m
            } else {
                0.0
            };
            let top_m = top_m + allowance_m;
            top = top.max(top_m);
            self.cells.push(CellTop { top_m, t0, t1 });
            Ok(true)
        };
        traverse_lattice_while(&geometry, a, b, &mut visit).map_err(ClearanceError::Grid)?;
        Ok((first..self.cells.len(), top))
    }

    /// State the cells from `from` to `to`, all past the known ones and of `source_m`, as
    /// visited: unknown from `at` on.
    fn pass_over(&mut self, at: Vec2, from: Cell, to: Cell, source_m: f64) {
        if self.first_unknown.is_none() {
            self.first_unknown = Some(at);
        }
        self.visited += from.col.abs_diff(to.col) + from.row.abs_diff(to.row) + 1;
        self.cell_m = self.cell_m.max(source_m);
    }

    /// Pieces walked.
    pub fn piece_count(&self) -> usize {
        self.pieces.len()
    }

    /// The highest terrain (m AMSL) of the known cells piece `k` crosses (or a bound on it from
    /// the cover, for a piece not walked cell by cell yet), `None` when it crosses none: the
    /// path there clears the terrain by at least its lower end's altitude minus this.
    pub fn piece_top_m(&self, k: usize) -> Option<f64> {
        let top = self.pieces[k].top_m;
        (top > f64::NEG_INFINITY).then_some(top)
    }

    /// Walk the cells of piece `k` through `grid` if the pre-walk did not: its top is then its
    /// cells' ([`Self::piece_top_m`]).
    pub fn walk_piece<G: TerrainGrid>(
        &mut self,
        grid: &G,
        k: usize,
    ) -> Result<std::ops::Range<usize>, ClearanceError<G::Error>> {
        if let Some(cells) = &self.pieces[k].cells {
            return Ok(cells.clone());
        }
        let (a, b) = (self.pieces[k].a, self.pieces[k].b);
        let (cells, top_m) = self.walk_cells(grid, a, b)?;
        self.pieces[k].cells = Some(cells.clone());
        self.pieces[k].top_m = top_m;
        Ok(cells)
    }

    /// Where piece `k`, flown from `alt_a_m` to `alt_b_m` (linear along it), first comes lowest
    /// above its cells (walked through `grid` now if they were not, [`Self::walk_piece`]):
    /// within a cell the path is lowest at the end where it leaves (or enters, if it climbs), so
    /// a cell's clearance is that end's altitude minus its top.
    pub fn piece_critical<G: TerrainGrid>(
        &mut self,
        grid: &G,
        k: usize,
        alt_a_m: f64,
        alt_b_m: f64,
    ) -> Result<Option<CriticalPoint>, ClearanceError<G::Error>> {
        let cells = self.walk_piece(grid, k)?;
        let (a, b) = (self.pieces[k].a, self.pieces[k].b);
        let mut critical: Option<CriticalPoint> = None;
        for c in &self.cells[cells] {
            let t = if alt_b_m < alt_a_m { c.t1 } else { c.t0 };
            let here = CriticalPoint {
                position: lerp(a, b, t),
                terrain_m: c.top_m,
                path_alt_m: alt_a_m + t * (alt_b_m - alt_a_m),
            };
            if critical.is_none_or(|c| here.clearance_m() < c.clearance_m()) {
                critical = Some(here);
            }
        }
        Ok(critical)
    }

    /// The check's statement with `critical` as its lowest point.
    pub fn clearance(&self, critical: Option<CriticalPoint>) -> PathClearance {
        PathClearance {
            critical,
            first_unknown: self.first_unknown,
            cell_m: self.cell_m,
            coarse: self.cell_m > self.quality.coarse_cell_m,
            allowance_m: self.allowance_m,
            cells: self.visited,
        }
    }
}

/// Refuse a path with a non-finite vertex or more than [`MAX_CELLS`] cells to cross.
fn validate<G: TerrainGrid>(grid: &G, path: &[PathPoint]) -> Result<(), ClearanceError<G::Error>> {
    let positions: Vec<Vec2> = path.iter().map(|p| p.position).collect();
    validate_positions(grid, &positions)?;
    match path.iter().find(|p| !p.alt_m.is_finite()) {
        Some(p) => Err(OutOfRange {
            field: "path.alt_m",
            value: p.alt_m,
            allowed: "finite",
        }
        .into()),
        None => Ok(()),
    }
}

/// Refuse a polyline with a non-finite position or that may cross more than [`MAX_CELLS`]
/// cells; a bound on the cells it crosses. A piece crosses one cell more than the lattice lines
/// it crosses, at most |Δu| + 1 column lines and |Δv| + 1 row lines for its extents Δu, Δv in
/// lattice units, so at most |Δu| + |Δv| + 3 cells.
fn validate_positions<G: TerrainGrid>(
    grid: &G,
    positions: &[Vec2],
) -> Result<u64, ClearanceError<G::Error>> {
    for p in positions {
        OutOfRange::all_finite([("path.x", p.x), ("path.y", p.y)])?;
    }
    let geometry = grid.geometry();
    let (dx, dy) = positions.windows(2).fold((0.0, 0.0), |(dx, dy), w| {
        (dx + (w[1].x - w[0].x).abs(), dy + (w[1].y - w[0].y).abs())
    });
    let pieces = positions.len().saturating_sub(1) as f64;
    let bound = dx / geometry.col_step_m().abs() + dy / geometry.row_step_m().abs() + 3.0 * pieces;
    // A lone vertex is the one cell under it; the float-to-int cast saturates.
    let cells = (bound.ceil() as u64).max(u64::from(!positions.is_empty()));
    if cells > MAX_CELLS {
        return Err(ClearanceError::TooManyCells { cells });
    }
    Ok(cells)
}

/// The first point of `path` closer than `clearance_m` to the terrain it crosses (each cell held
/// at its highest corner, plus the coarse allowance on a coarse cell), in path order, or `None` if
/// it keeps the clearance over all the known terrain (unknown cells are passed over). Where a
/// glide meets terrain plus clearance: the footprint's edge.
pub fn first_below<G: TerrainGrid>(
    grid: &G,
    path: &[PathPoint],
    clearance_m: f64,
    quality: &QualitySettings,
) -> Result<Option<CriticalPoint>, ClearanceError<G::Error>> {
    validate(grid, path)?;
    let mut found: Option<CriticalPoint> = None;
    for (a, b) in pieces(path) {
        let mut visit = |cell: Cell, t0: f64, t1: f64| -> Result<(), G::Error> {
            if found.is_some() {
                return Ok(());
            }
            let Some(top_m) = grid.cell_top_m(cell)? else {
                return Ok(());
            };
            let allowance = if grid.source_cell_m(cell) > quality.coarse_cell_m {
                quality.coarse_allowance_m
            } else {
                0.0
            };
            let floor = top_m + allowance + clearance_m;
            let alt = |t: f64| a.alt_m + t * (b.alt_m - a.alt_m);
            let t = if alt(t0) < floor {
                Some(t0)
            } else if alt(t1) < floor {
                // Linear in t, above the floor at t0 and below it at t1: one crossing.
                Some((floor - a.alt_m) / (b.alt_m - a.alt_m))
            } else {
                None
            };
            if let Some(t) = t.map(|t| t.clamp(t0, t1)) {
                found = Some(CriticalPoint {
                    position: lerp(a.position, b.position, t),
                    terrain_m: top_m + allowance,
                    path_alt_m: alt(t),
                });
            }
            Ok(())
        };
        traverse(grid, a.position, b.position, &mut visit).map_err(ClearanceError::Grid)?;
        if found.is_some() {
            break;
        }
    }
    Ok(found)
}

/// The pieces of a polyline as vertex pairs; a lone vertex is one piece from itself to itself.
fn pieces<T: Copy>(path: &[T]) -> impl Iterator<Item = (T, T)> + '_ {
    let lone = (path.len() == 1).then(|| (path[0], path[0]));
    path.windows(2).map(|w| (w[0], w[1])).chain(lone)
}

fn lerp(a: Vec2, b: Vec2, t: f64) -> Vec2 {
    a + (b - a) * t
}

/// One axis of the traversal: the step direction, the parameter of the next cell boundary and
/// the parameter length of one cell (Amanatides & Woo's stepX, tMaxX, tDeltaX).
fn axis(p0: f64, d: f64, cell: f64) -> (i64, f64, f64) {
    if d > 0.0 {
        (1, (cell + 1.0 - p0) / d, 1.0 / d)
    } else if d < 0.0 {
        (-1, (cell - p0) / d, -1.0 / d)
    } else {
        (0, f64::INFINITY, f64::INFINITY)
    }
}

/// Visit, in order along the segment `a → b`, every cell it passes through, with the parameter
/// interval `[t0, t1] ⊂ [0, 1]` it spends there (Amanatides & Woo 1987). Each axis steps exactly
/// as often as the end cell is away from the start cell on it, so rounding can neither skip the
/// end cell nor run past it.
pub(crate) fn traverse<G: TerrainGrid>(
    grid: &G,
    a: Vec2,
    b: Vec2,
    visit: &mut impl FnMut(Cell, f64, f64) -> Result<(), G::Error>,
) -> Result<(), G::Error> {
    traverse_lattice(&grid.geometry(), a, b, visit)
}

/// [`traverse`] through the cells of the lattice `g`.
fn traverse_lattice<E>(
    g: &GridGeometry,
    a: Vec2,
    b: Vec2,
    visit: &mut impl FnMut(Cell, f64, f64) -> Result<(), E>,
) -> Result<(), E> {
    traverse_lattice_while(g, a, b, &mut |cell, t0, t1| {
        visit(cell, t0, t1).map(|()| true)
    })
}

/// [`traverse_lattice`] until `visit` says `false` (go on: `true`).
fn traverse_lattice_while<E>(
    g: &GridGeometry,
    a: Vec2,
    b: Vec2,
    visit: &mut impl FnMut(Cell, f64, f64) -> Result<bool, E>,
) -> Result<(), E> {
    let ((u0, v0), (u1, v1)) = (g.lattice(a), g.lattice(b));
    let (start, end) = (g.cell_of(a), g.cell_of(b));
    let (step_u, mut next_u, delta_u) = axis(u0, u1 - u0, start.col as f64);
    let (step_v, mut next_v, delta_v) = axis(v0, v1 - v0, start.row as f64);
    let mut cell = start;
    let mut t = 0.0;
    loop {
        let (u_left, v_left) = (cell.col != end.col, cell.row != end.row);
        if !u_left && !v_left {
            return visit(cell, t, 1.0).map(|_| ());
        }
        let step_col = u_left && (!v_left || next_u <= next_v);
        let t_next = if step_col { next_u } else { next_v }.clamp(t, 1.0);
        if !visit(cell, t, t_next)? {
            return Ok(());
        }
        t = t_next;
        if step_col {
            cell.col += step_u;
            next_u += delta_u;
        } else {
            cell.row += step_v;
            next_v += delta_v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::grid::GridGeometry;
    use proptest::prelude::*;
    use std::convert::Infallible;

    /// A synthetic DEM: posts in row-major order, `None` for nodata.
    struct Posts {
        geometry: GridGeometry,
        cols: usize,
        rows: usize,
        z: Vec<Option<f64>>,
        source_cell_m: Option<f64>,
    }

    impl Posts {
        fn from_fn(
            geometry: GridGeometry,
            cols: usize,
            rows: usize,
            f: impl Fn(Vec2) -> Option<f64>,
        ) -> Self {
            let mut z = Vec::with_capacity(cols * rows);
            for r in 0..rows {
                for c in 0..cols {
                    z.push(f(geometry.position(c as f64, r as f64)));
                }
            }
            Posts {
                geometry,
                cols,
                rows,
                z,
                source_cell_m: None,
            }
        }

        fn post(&self, col: i64, row: i64) -> Option<f64> {
            if col < 0 || row < 0 || col as usize >= self.cols || row as usize >= self.rows {
                return None;
            }
            self.z[row as usize * self.cols + col as usize]
        }

        fn corners(&self, c: Cell) -> Option<[f64; 4]> {
            Some([
                self.post(c.col, c.row)?,
                self.post(c.col + 1, c.row)?,
                self.post(c.col, c.row + 1)?,
                self.post(c.col + 1, c.row + 1)?,
            ])
        }

        /// The reference terrain: the bilinear surface through the posts, `None` where a corner
        /// of the cell is unknown.
        fn bilinear(&self, p: Vec2) -> Option<f64> {
            let (u, v) = self.geometry.lattice(p);
            let (c, r) = (u.floor(), v.floor());
            let [z00, z10, z01, z11] = self.corners(Cell {
                col: c as i64,
                row: r as i64,
            })?;
            let (fx, fy) = (u - c, v - r);
            Some(
                z00 * (1.0 - fx) * (1.0 - fy)
                    + z10 * fx * (1.0 - fy)
                    + z01 * (1.0 - fx) * fy
                    + z11 * fx * fy,
            )
        }
    }

    impl TerrainGrid for Posts {
        type Error = Infallible;
        fn geometry(&self) -> GridGeometry {
            self.geometry
        }
        fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, Infallible> {
            Ok(self
                .corners(cell)
                .map(|z| z.into_iter().fold(f64::NEG_INFINITY, f64::max)))
        }
        fn source_cell_m(&self, _: Cell) -> f64 {
            self.source_cell_m.unwrap_or(self.geometry.cell_m())
        }
    }

    /// What the brute-force reference found: the lowest clearance over known samples, the
    /// distance along the path of the first unknown sample, the largest relief of a sampled cell.
    struct Reference {
        min_clearance_m: Option<f64>,
        first_unknown_m: Option<f64>,
        max_relief_m: f64,
    }

    /// The brute-force reference: the path sampled every `1/per_cell` of a cell on the bilinear
    /// surface through the posts.
    fn reference(grid: &Posts, path: &[PathPoint], per_cell: f64) -> Reference {
        let step = grid.geometry.col_step_m().min(grid.geometry.row_step_m()) / per_cell;
        let mut out = Reference {
            min_clearance_m: None,
            first_unknown_m: None,
            max_relief_m: 0.0,
        };
        let mut walked = 0.0;
        for w in path.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = (b.position - a.position).norm();
            let n = (len / step).ceil().max(1.0) as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                let p = lerp(a.position, b.position, t);
                let alt = a.alt_m + t * (b.alt_m - a.alt_m);
                match grid.bilinear(p) {
                    Some(z) => {
                        let c = alt - z;
                        out.min_clearance_m = Some(out.min_clearance_m.map_or(c, |m| m.min(c)));
                        if let Some(zs) = grid.corners(grid.geometry.cell_of(p)) {
                            let hi = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                            let lo = zs.iter().copied().fold(f64::INFINITY, f64::min);
                            out.max_relief_m = out.max_relief_m.max(hi - lo);
                        }
                    }
                    None => {
                        if out.first_unknown_m.is_none() {
                            out.first_unknown_m = Some(walked + t * len);
                        }
                    }
                }
            }
            walked += len;
        }
        out
    }

    /// Distance along `path` of the point `q` that lies on it.
    fn distance_along(path: &[PathPoint], q: Vec2) -> f64 {
        let mut walked = 0.0;
        let mut best = (f64::INFINITY, 0.0);
        for w in path.windows(2) {
            let (a, b) = (w[0].position, w[1].position);
            let d = b - a;
            let len = d.norm();
            let t = if len > 0.0 {
                ((q - a).dot(d) / (len * len)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let off = (lerp(a, b, t) - q).norm();
            if off < best.0 {
                best = (off, walked + t * len);
            }
            walked += len;
        }
        best.1
    }

    /// Safety and tightness against the reference: never above it; below it by at most one
    /// cell's relief plus the height lost across one cell diagonal, plus the reference's own
    /// sampling error (the surface's steepest slope times its step).
    fn assert_safe_and_tight(grid: &Posts, path: &[PathPoint], label: &str) -> PathClearance {
        let got = path_clearance(grid, path, &QualitySettings::default()).unwrap();
        let per_cell = 64.0;
        let r = reference(grid, path, per_cell);
        let g = grid.geometry;
        let diagonal = g.col_step_m().hypot(g.row_step_m());
        let steepest_descent = path
            .windows(2)
            .map(|w| {
                let len = (w[1].position - w[0].position).norm();
                if len > 0.0 {
                    (w[0].alt_m - w[1].alt_m).abs() / len
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        let sampling = (r.max_relief_m / g.col_step_m().min(g.row_step_m()) + steepest_descent)
            * diagonal
            / per_cell;
        let bound = r.max_relief_m + steepest_descent * diagonal + sampling;
        match (got.min_clearance_m(), r.min_clearance_m) {
            (Some(p), Some(want)) => {
                assert!(p <= want + 1e-9, "{label}: {p} above the reference {want}");
                assert!(
                    p >= want - bound - 1e-9,
                    "{label}: {p} more than {bound} below the reference {want}"
                );
            }
            (None, Some(want)) => panic!("{label}: reference saw terrain ({want}), check none"),
            (_, None) => {}
        }
        if let Some(ref_unknown) = r.first_unknown_m {
            let first = got
                .first_unknown
                .unwrap_or_else(|| panic!("{label}: unknown terrain not reported"));
            let at = distance_along(path, first);
            assert!(
                at <= ref_unknown + 1e-6,
                "{label}: unknown reported at {at} m, reference at {ref_unknown} m"
            );
        }
        got
    }

    fn straight(from: Vec2, to: Vec2, alt_from: f64, alt_to: f64) -> Vec<PathPoint> {
        vec![
            PathPoint {
                position: from,
                alt_m: alt_from,
            },
            PathPoint {
                position: to,
                alt_m: alt_to,
            },
        ]
    }

    /// 90 m × 75 m cells, north-up (rows run south), 200 × 200 posts around the origin.
    fn lattice() -> GridGeometry {
        GridGeometry::new(Vec2::new(-9000.0, 7500.0), 75.0, -90.0).unwrap()
    }

    /// A runaway path is refused by its bound, which is never below the cells it crosses: a
    /// 10 000 km leg crosses 10¹⁰/75 ≈ 1.3 × 10⁸ columns of 75 m, more than one check visits.
    #[test]
    fn a_path_past_the_cell_limit_is_refused_and_its_bound_holds() {
        let grid = Posts::from_fn(lattice(), 4, 4, |_| Some(0.0));
        let q = QualitySettings::default();
        let point = |x: f64, y: f64| PathPoint {
            position: Vec2::new(x, y),
            alt_m: 1000.0,
        };
        match path_clearance(&grid, &[point(0.0, 0.0), point(1e10, 0.0)], &q) {
            Err(ClearanceError::TooManyCells { cells }) => {
                assert!(cells > MAX_CELLS && cells as f64 >= 1e10 / 75.0, "{cells}");
            }
            other => panic!("{other:?}"),
        }
        let path = [
            point(-8000.0, 6000.0),
            point(5000.0, -9000.0),
            point(5010.0, -9000.0),
        ];
        let walked = path_clearance(&grid, &path, &q).unwrap().cells;
        let positions: Vec<Vec2> = path.iter().map(|p| p.position).collect();
        let bound = validate_positions(&grid, &positions).unwrap();
        // Each piece's bound is at most 4 above its count (|Δcol| ≥ |Δu| − 1), one more for the
        // ceiling.
        assert!(
            walked <= bound && bound <= walked + 4 * 2 + 1,
            "{walked} cells, bound {bound}"
        );
    }

    #[test]
    fn a_ridge_across_the_track_is_seen_at_its_top() {
        // A ridge 700 m above a 300 m plain, crest along the line x = 0.3 y + 1000, 300 m wide.
        let ridge = |p: Vec2| {
            let d = (p.x - 0.3 * p.y - 1000.0) / 1.044;
            Some(300.0 + 700.0 * (-(d / 300.0).powi(2)).exp())
        };
        let grid = Posts::from_fn(lattice(), 200, 200, ridge);
        let path = straight(
            Vec2::new(-5000.0, -2000.0),
            Vec2::new(5000.0, 1000.0),
            1400.0,
            500.0,
        );
        let got = assert_safe_and_tight(&grid, &path, "ridge");
        let c = got.critical.unwrap();
        // The crest is crossed where x = 0.3 y + 1000 on the track y = −2000 + 0.3 (x + 5000).
        let crest_x = (1000.0 + 0.3 * (-2000.0 + 1500.0)) / (1.0 - 0.09);
        assert!(
            (c.position.x - crest_x).abs() < 200.0,
            "{c:?} vs x {crest_x}"
        );
        // The highest corner near the crest: within 50 m of it, so within 2 % of its 700 m relief.
        assert!(c.terrain_m >= 980.0 && c.terrain_m <= 1000.0, "{c:?}");
        assert!(got.is_known() && !got.coarse && got.cell_m == 90.0);
    }

    #[test]
    fn a_valley_between_two_ridges_takes_the_higher_crossing() {
        let ridges = |p: Vec2| {
            let a = 800.0 * (-((p.x + 2000.0) / 250.0).powi(2)).exp();
            let b = 650.0 * (-((p.x - 2500.0) / 400.0).powi(2)).exp();
            Some(200.0 + a + b)
        };
        let grid = Posts::from_fn(lattice(), 200, 200, ridges);
        // Level flight at 1100 m: the first ridge (1000 m) is the closer one.
        let level = straight(
            Vec2::new(-6000.0, 0.0),
            Vec2::new(6000.0, 500.0),
            1100.0,
            1100.0,
        );
        let got = assert_safe_and_tight(&grid, &level, "valley, level");
        // Level: the first cell holding the crest post (x = −2025) is entered at x = −2100.
        assert!((got.critical.unwrap().position.x + 2000.0).abs() <= 100.0 + 1e-6);
        // Descending steeply: the second, lower ridge is met lower down and becomes critical.
        let descending = straight(
            Vec2::new(-6000.0, 0.0),
            Vec2::new(6000.0, 500.0),
            1800.0,
            600.0,
        );
        let got = assert_safe_and_tight(&grid, &descending, "valley, descending");
        assert!((got.critical.unwrap().position.x - 2500.0).abs() < 300.0);
    }

    #[test]
    fn a_cliff_at_the_dem_edge_counts_and_beyond_it_is_unknown() {
        // A plateau at 900 m on the last ten columns, the raster ending at its top.
        let cliff = |p: Vec2| Some(if p.x > 5200.0 { 900.0 } else { 250.0 });
        let grid = Posts::from_fn(lattice(), 193, 200, cliff);
        let path = straight(Vec2::new(0.0, 0.0), Vec2::new(9000.0, 300.0), 1000.0, 700.0);
        let got = assert_safe_and_tight(&grid, &path, "cliff");
        assert_eq!(got.critical.unwrap().terrain_m, 900.0);
        // The last post is at x = −9000 + 192·75 = 5400: terrain beyond it is unknown.
        let u = got.first_unknown.unwrap();
        assert!(u.x <= 5400.0 + 1e-6 && u.x > 5300.0, "{u:?}");
    }

    #[test]
    fn nodata_holes_are_unknown_not_sea_level() {
        // A deep valley (0 m) whose floor is partly nodata, between 400 m shoulders.
        let holed = |p: Vec2| {
            if (p.x - 1000.0).abs() < 300.0 && p.y.abs() < 2000.0 {
                None
            } else if (p.x - 1000.0).abs() < 800.0 {
                Some(0.0)
            } else {
                Some(400.0)
            }
        };
        let grid = Posts::from_fn(lattice(), 200, 200, holed);
        let path = straight(
            Vec2::new(-3000.0, 100.0),
            Vec2::new(4000.0, -200.0),
            900.0,
            200.0,
        );
        let got = assert_safe_and_tight(&grid, &path, "nodata");
        let u = got.first_unknown.unwrap();
        assert!(u.x < 700.0 + 1e-6 && u.x > 500.0, "{u:?}");
        // The known terrain still counts: the shoulder after the hole is the critical point.
        assert_eq!(got.critical.unwrap().terrain_m, 400.0);
        // A path entirely inside the hole knows nothing.
        let inside = straight(Vec2::new(900.0, 0.0), Vec2::new(1100.0, 50.0), 500.0, 450.0);
        let none = path_clearance(&grid, &inside, &QualitySettings::default()).unwrap();
        assert!(none.critical.is_none() && none.first_unknown.is_some());
    }

    #[test]
    fn a_coarse_source_is_flagged_and_padded_by_its_allowance() {
        let mut grid = Posts::from_fn(lattice(), 200, 200, |_| Some(100.0));
        grid.source_cell_m = Some(9260.0);
        let path = straight(Vec2::new(0.0, 0.0), Vec2::new(1000.0, 0.0), 600.0, 500.0);
        let flagged = path_clearance(&grid, &path, &QualitySettings::default()).unwrap();
        assert!(flagged.coarse && flagged.cell_m == 9260.0 && flagged.allowance_m == 0.0);
        assert_eq!(flagged.min_clearance_m(), Some(400.0));
        let padded =
            path_clearance(&grid, &path, &QualitySettings::new(1000.0, 150.0).unwrap()).unwrap();
        assert_eq!(padded.min_clearance_m(), Some(250.0));
        assert_eq!(padded.allowance_m, 150.0);
        assert_eq!(padded.critical.unwrap().terrain_m, 250.0);
    }

    #[test]
    fn traversal_visits_each_crossed_cell_once_in_order_with_contiguous_intervals() {
        let g = GridGeometry::new(Vec2::ZERO, 1.0, 1.0).unwrap();
        let grid = Posts::from_fn(g, 2, 2, |_| Some(0.0));
        let mut seen = Vec::new();
        traverse(
            &grid,
            Vec2::new(0.5, 0.2),
            Vec2::new(3.5, 1.4),
            &mut |c: Cell, t0: f64, t1: f64| {
                seen.push((c.col, c.row, t0, t1));
                Ok::<(), Infallible>(())
            },
        )
        .unwrap();
        let cells: Vec<_> = seen.iter().map(|s| (s.0, s.1)).collect();
        // The line y = 0.2 + 0.4 (x − 0.5) crosses x = 1 and 2 below y = 1, y = 1 at x = 2.5, then x = 3.
        assert_eq!(cells, vec![(0, 0), (1, 0), (2, 0), (2, 1), (3, 1)]);
        assert_eq!(seen[0].2, 0.0);
        assert_eq!(seen.last().unwrap().3, 1.0);
        for w in seen.windows(2) {
            assert_eq!(w[0].3, w[1].2);
        }
        // Through a post exactly: a side cell is visited too, so no corner is skipped.
        let mut diag = Vec::new();
        traverse(
            &grid,
            Vec2::new(0.5, 0.5),
            Vec2::new(1.5, 1.5),
            &mut |c: Cell, _, _| {
                diag.push((c.col, c.row));
                Ok::<(), Infallible>(())
            },
        )
        .unwrap();
        assert_eq!(diag.len(), 3);
        assert_eq!((diag[0], diag[2]), ((0, 0), (1, 1)));
    }

    #[test]
    fn a_lone_vertex_checks_its_cell_and_bad_vertices_are_refused() {
        let grid = Posts::from_fn(lattice(), 200, 200, |p| Some(p.x.max(0.0)));
        let one = [PathPoint {
            position: Vec2::new(100.0, 0.0),
            alt_m: 500.0,
        }];
        let got = path_clearance(&grid, &one, &QualitySettings::default()).unwrap();
        assert_eq!(got.cells, 1);
        // The cell spans x ∈ [75, 150]: its highest corner is 150.
        assert_eq!(got.min_clearance_m(), Some(350.0));
        let bad = [PathPoint {
            position: Vec2::new(f64::NAN, 0.0),
            alt_m: 500.0,
        }];
        let e = path_clearance(&grid, &bad, &QualitySettings::default()).unwrap_err();
        assert!(e.to_string().contains("path.x"), "{e}");
        assert_eq!(
            QualitySettings::new(0.0, 0.0).unwrap_err().field,
            "coarse_cell_m"
        );
        assert_eq!(
            QualitySettings::new(1000.0, -1.0).unwrap_err().field,
            "coarse_allowance_m"
        );
    }

    /// `Posts` with a max-pooled cover of `n` × `n` cells (the trait's own, from the cells) and a
    /// coarse source east of column `coarse_from`.
    struct Covered<'a> {
        posts: &'a Posts,
        n: i64,
        coarse_from: i64,
    }

    impl TerrainGrid for Covered<'_> {
        type Error = Infallible;
        fn geometry(&self) -> GridGeometry {
            self.posts.geometry
        }
        fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, Infallible> {
            self.posts.cell_top_m(cell)
        }
        fn source_cell_m(&self, cell: Cell) -> f64 {
            if cell.col >= self.coarse_from {
                5000.0
            } else {
                self.posts.geometry.cell_m()
            }
        }
        fn pool_cells(&self) -> Option<i64> {
            Some(self.n)
        }
    }

    /// `posts` with a cover of 4 × 4-cell blocks, all of one source cell size.
    fn covered(posts: &Posts) -> Covered<'_> {
        Covered {
            posts,
            n: 4,
            coarse_from: i64::MAX,
        }
    }

    /// `posts` saying where its known cells end and that every cell past them is of the
    /// lattice's size, so walks pass over those cells instead of visiting them.
    struct Boxed<'a>(&'a Posts);

    impl TerrainGrid for Boxed<'_> {
        type Error = Infallible;
        fn geometry(&self) -> GridGeometry {
            self.0.geometry
        }
        fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, Infallible> {
            self.0.cell_top_m(cell)
        }
        fn known_cells(&self) -> Option<(Cell, Cell)> {
            let (cols, rows) = (self.0.cols as i64, self.0.rows as i64);
            Some((
                Cell { col: 0, row: 0 },
                Cell {
                    col: cols - 2,
                    row: rows - 2,
                },
            ))
        }
        fn unknown_cell_m(&self) -> Option<f64> {
            Some(self.0.geometry.cell_m())
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Polylines in and far out of a grid with nodata holes: passing over the cells past the
        /// known ones gives the check of visiting each, to the bit (cells counted included).
        #[test]
        fn passing_over_the_cells_past_the_grid_is_visiting_them(
            seed in any::<u64>(),
            pts in proptest::collection::vec((-30_000.0f64..30_000.0, -30_000.0f64..30_000.0), 1..6),
            alts in proptest::collection::vec(0.0f64..1500.0, 6),
        ) {
            let posts = rough(seed, true);
            let path: Vec<PathPoint> = pts
                .iter()
                .zip(&alts)
                .map(|(&(x, y), &alt_m)| PathPoint { position: Vec2::new(x, y), alt_m })
                .collect();
            let q = QualitySettings::default();
            prop_assert_eq!(
                path_clearance(&Boxed(&posts), &path, &q).unwrap(),
                path_clearance(&posts, &path, &q).unwrap()
            );
        }
    }

    /// Cases of rough terrain for the pre-walk tests: the posts' seed, the cover's block size
    /// from `n`, nodata holes with probability `holes`, and the column a coarse source starts at.
    fn rough_cases(
        n: std::ops::Range<i64>,
        holes: f64,
    ) -> impl Strategy<Value = (u64, i64, bool, i64)> {
        (
            any::<u64>(),
            n,
            proptest::bool::weighted(holes),
            prop_oneof![Just(i64::MAX), 60i64..180],
        )
    }

    /// Rough posts on `lattice()`, 3 % of them nodata when `holes`.
    fn rough(seed: u64, holes: bool) -> Posts {
        let mut grid = Posts::from_fn(lattice(), 200, 200, |_| Some(0.0));
        for (i, z) in grid.z.iter_mut().enumerate() {
            let mut h = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            h ^= h >> 31;
            h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
            let v = (h >> 11) as f64 / (1u64 << 53) as f64;
            *z = if holes && v < 0.03 {
                None
            } else {
                Some(700.0 * v)
            };
        }
        grid
    }

    /// A long path over known terrain is bounded from the cover's blocks, far fewer reads than
    /// its cells, and its critical point, once asked for, is the full walk's.
    #[test]
    fn the_pre_walk_reads_blocks_and_walks_cells_only_when_asked() {
        let posts = rough(7, false);
        let grid = covered(&posts);
        let positions = [Vec2::new(-8000.0, 6000.0), Vec2::new(5000.0, -9000.0)];
        let q = QualitySettings::default();
        let mut pre =
            CellWalk::new(&grid, &positions, &q, WalkCells::WhenAsked { head: 0 }).unwrap();
        let mut full = CellWalk::new(&grid, &positions, &q, WalkCells::AtOnce).unwrap();
        let (before, all) = (pre.clearance(None).cells, full.clearance(None).cells);
        assert!(before * 3 < all, "{before} blocks against {all} cells");
        let top = full.piece_top_m(0).unwrap();
        assert!(pre.piece_top_m(0).unwrap() >= top);
        let want = full.piece_critical(&grid, 0, 1500.0, 900.0).unwrap();
        assert_eq!(pre.piece_critical(&grid, 0, 1500.0, 900.0).unwrap(), want);
        assert_eq!(pre.piece_top_m(0), Some(top));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// The pre-walk (method §14.11, eq 98) against the full walk on rough terrain with
        /// nodata holes, a coarse source and an allowance, random polylines that may leave the
        /// grid: the same statement (first unknown point, cell size, allowance), a top never
        /// below the cells', and each piece's critical point to the bit once asked for.
        #[test]
        fn the_pre_walk_states_and_checks_what_the_full_walk_does(
            (seed, n, holes, coarse_from) in rough_cases(2..9, 0.5),
            pts in proptest::collection::vec((-9500.0f64..6500.0, -7000.0f64..8000.0), 1..6),
            alts in proptest::collection::vec(0.0f64..1500.0, 6),
        ) {
            let posts = rough(seed, holes);
            let grid = Covered { posts: &posts, n, coarse_from };
            let positions: Vec<Vec2> = pts.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
            let q = QualitySettings::new(1000.0, 40.0).unwrap();
            let mut pre = CellWalk::new(&grid, &positions, &q, WalkCells::WhenAsked { head: 0 }).unwrap();
            let mut full = CellWalk::new(&grid, &positions, &q, WalkCells::AtOnce).unwrap();
            let (p, f) = (pre.clearance(None), full.clearance(None));
            prop_assert_eq!(
                (p.first_unknown, p.cell_m, p.coarse, p.allowance_m),
                (f.first_unknown, f.cell_m, f.coarse, f.allowance_m)
            );
            prop_assert_eq!(pre.piece_count(), full.piece_count());
            for k in (0..full.piece_count()).rev() {
                match (pre.piece_top_m(k), full.piece_top_m(k)) {
                    (Some(a), Some(b)) => prop_assert!(a >= b, "{} < {}", a, b),
                    (a, b) => prop_assert_eq!(a, b),
                }
                let (a, b) = (alts[k % 6], alts[(k + 1) % 6]);
                prop_assert_eq!(
                    pre.piece_critical(&grid, k, a, b).unwrap(),
                    full.piece_critical(&grid, k, a, b).unwrap()
                );
            }
        }
    }

    /// The chords of a turn of `radius_m` about `centre` through `sweep_rad` from `from_rad`,
    /// `chords` of them: the short pieces a head bounds together.
    fn turn(
        centre: Vec2,
        radius_m: f64,
        from_rad: f64,
        sweep_rad: f64,
        chords: usize,
    ) -> Vec<Vec2> {
        (0..=chords)
            .map(|i| {
                let a = from_rad + sweep_rad * i as f64 / chords as f64;
                centre + Vec2::new(a.cos(), a.sin()) * radius_m
            })
            .collect()
    }

    /// A turn's chords and the glide after it: the head is bounded as one, never below its
    /// pieces' own covers, and opened gives each piece the cover's bound of the walk without a
    /// head.
    #[test]
    fn a_turn_is_bounded_as_one_head_until_opened() {
        let posts = rough(11, false);
        let grid = covered(&posts);
        let mut positions = turn(Vec2::new(-2000.0, 1000.0), 150.0, 0.3, 2.5, 72);
        positions.push(Vec2::new(3000.0, -6000.0));
        let q = QualitySettings::default();
        let mut pre =
            CellWalk::new(&grid, &positions, &q, WalkCells::WhenAsked { head: 72 }).unwrap();
        let plain = CellWalk::new(&grid, &positions, &q, WalkCells::WhenAsked { head: 0 }).unwrap();
        let (pieces, top) = pre.head().unwrap();
        assert_eq!(pieces, 0..72);
        let own = pieces
            .clone()
            .filter_map(|k| plain.piece_top_m(k))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(top >= own, "head {top} against its pieces' {own}");
        assert_eq!(pre.open_head(&grid).unwrap(), pieces);
        assert_eq!(pre.head(), None);
        for k in 0..plain.piece_count() {
            assert_eq!(pre.piece_top_m(k), plain.piece_top_m(k), "piece {k}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// A head over random turns in and out of rough terrain with nodata holes and a coarse
        /// source: the same statement as the walk without a head and the full walk, a bound never
        /// below its pieces' own, and once opened each piece's top and critical point theirs.
        #[test]
        fn a_head_states_and_checks_what_its_pieces_do(
            (seed, n, holes, coarse_from) in rough_cases(3..9, 0.25),
            (cx, cy) in (-9500.0f64..6500.0, -11000.0f64..8000.0),
            radius_m in prop_oneof![20.0f64..200.0, 200.0f64..600.0],
            (from_rad, sweep_rad) in (0.0f64..6.3, -6.3f64..6.3),
            chords in 1usize..60,
            head in 0usize..70,
            alts in proptest::collection::vec(0.0f64..1500.0, 6),
        ) {
            let posts = rough(seed, holes);
            let grid = Covered { posts: &posts, n, coarse_from };
            let mut positions = turn(Vec2::new(cx, cy), radius_m, from_rad, sweep_rad, chords);
            positions.push(positions[chords] + Vec2::new(2000.0, -1500.0));
            let q = QualitySettings::new(1000.0, 40.0).unwrap();
            let mut pre = CellWalk::new(&grid, &positions, &q, WalkCells::WhenAsked { head }).unwrap();
            let mut plain = CellWalk::new(&grid, &positions, &q, WalkCells::WhenAsked { head: 0 }).unwrap();
            let mut full = CellWalk::new(&grid, &positions, &q, WalkCells::AtOnce).unwrap();
            let statement = |w: &CellWalk| {
                let c = w.clearance(None);
                (c.first_unknown, c.cell_m, c.coarse, c.allowance_m)
            };
            prop_assert_eq!(statement(&pre), statement(&plain));
            prop_assert_eq!(statement(&pre), statement(&full));
            prop_assert_eq!(pre.piece_count(), plain.piece_count());
            if let Some((pieces, top)) = pre.head() {
                prop_assert!(pieces.end >= 2 && pieces.end <= head.min(chords + 1));
                for k in pieces.clone() {
                    let own = plain.piece_top_m(k);
                    prop_assert!(own.is_some_and(|own| top >= own), "{:?} above the head's {}", own, top);
                }
                prop_assert_eq!(pre.open_head(&grid).unwrap(), pieces);
            }
            for k in (0..full.piece_count()).rev() {
                prop_assert_eq!(pre.piece_top_m(k), plain.piece_top_m(k));
                let (a, b) = (alts[k % 6], alts[(k + 1) % 6]);
                let want = full.piece_critical(&grid, k, a, b).unwrap();
                prop_assert_eq!(pre.piece_critical(&grid, k, a, b).unwrap(), want);
                prop_assert_eq!(plain.piece_critical(&grid, k, a, b).unwrap(), want);
            }
            prop_assert_eq!(statement(&pre), statement(&full));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Random rough terrain, random cell shapes and orientation, random polylines that may
        /// leave the grid: always safe and within one cell's relief of the dense reference.
        #[test]
        fn random_terrain_and_paths_are_safe_and_tight(
            seed in any::<u64>(),
            col_step in 20.0f64..200.0,
            row_step in prop_oneof![-200.0f64..-20.0, 20.0f64..200.0],
            holes in any::<bool>(),
            pts in proptest::collection::vec((-2500.0f64..2500.0, -2500.0f64..2500.0), 2..5),
            alt0 in 200.0f64..1500.0,
            drop in -100.0f64..800.0,
        ) {
            let g = GridGeometry::new(Vec2::new(-2000.0, -2000.0 * row_step.signum()), col_step, row_step).unwrap();
            let (cols, rows) = ((4000.0 / col_step) as usize + 1, (4000.0 / row_step.abs()) as usize + 1);
            let hash = |c: i64, r: i64| {
                let mut h = seed ^ (c as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (r as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
                h ^= h >> 31;
                h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
                (h >> 11) as f64 / (1u64 << 53) as f64
            };
            let mut grid = Posts::from_fn(g, cols, rows, |_| Some(0.0));
            for r in 0..rows {
                for c in 0..cols {
                    let v = hash(c as i64, r as i64);
                    grid.z[r * cols + c] = if holes && v < 0.03 { None } else { Some(600.0 * v) };
                }
            }
            let n = pts.len();
            let path: Vec<PathPoint> = pts
                .iter()
                .enumerate()
                .map(|(i, &(x, y))| PathPoint {
                    position: Vec2::new(x, y),
                    alt_m: alt0 - drop * i as f64 / (n - 1) as f64,
                })
                .collect();
            assert_safe_and_tight(&grid, &path, "random");
        }
    }
}
