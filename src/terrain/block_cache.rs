//! A DEM shared by every request: GDAL blocks read on demand and kept in memory, least recently
//! used first out, within a byte budget.
//!
//! Every read may do file I/O (a miss reads one block through GDAL, milliseconds on a VRT), so
//! callers on an async runtime must call it from `tokio::task::spawn_blocking`, never on the
//! runtime's worker threads. The cache is `Send + Sync`: the GDAL dataset sits behind a mutex (a
//! GDAL dataset is not thread-safe) that only misses take; hits take the map's lock for a lookup.

use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use super::gdal_dem::VrtSources;
use super::{GdalDem, TerrainError};
use crate::geodesy::LatLon;

/// One block of raw band values (row-major, `f32`: a 16-bit DEM exactly, a float one to its
/// own precision).
#[derive(Debug)]
pub struct Block {
    width: usize,
    values: Vec<f32>,
}

impl Block {
    /// Bytes this block holds in the cache.
    pub fn bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<f32>()
    }
}

/// Block index (column, row of blocks).
pub type BlockKey = (usize, usize);

/// What an [`Lru`] holds, by its size.
trait Weighed {
    /// Bytes held.
    fn bytes(&self) -> usize;
}

impl Weighed for Block {
    fn bytes(&self) -> usize {
        Block::bytes(self)
    }
}

/// The cached blocks (or covers) and their use order (a tick per use; the smallest tick is
/// evicted first).
#[derive(Debug)]
struct Lru<K, V> {
    blocks: HashMap<K, (Arc<V>, u64)>,
    order: BTreeMap<u64, K>,
    tick: u64,
    bytes: usize,
}

impl<K, V> Default for Lru<K, V> {
    fn default() -> Self {
        Lru {
            blocks: HashMap::new(),
            order: BTreeMap::new(),
            tick: 0,
            bytes: 0,
        }
    }
}

impl<K: Copy + Eq + std::hash::Hash, V: Weighed> Lru<K, V> {
    fn get(&mut self, key: K) -> Option<Arc<V>> {
        let (block, used) = self.blocks.get_mut(&key)?;
        self.order.remove(used);
        self.tick += 1;
        *used = self.tick;
        self.order.insert(self.tick, key);
        Some(block.clone())
    }

    /// Insert `block` and evict the least recently used until the budget holds (the newest block
    /// always stays, so a budget below one block still reads).
    fn insert(&mut self, key: K, block: Arc<V>, budget: usize) {
        if self.get(key).is_some() {
            return;
        }
        self.tick += 1;
        self.bytes += block.bytes();
        self.blocks.insert(key, (block, self.tick));
        self.order.insert(self.tick, key);
        while self.bytes > budget && self.blocks.len() > 1 {
            let Some((_, old)) = self.order.pop_first() else {
                break;
            };
            if let Some((b, _)) = self.blocks.remove(&old) {
                self.bytes -= b.bytes();
            }
        }
    }
}

/// What the cache holds and has done, for logs, metrics and tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CacheStats {
    /// Reads answered from memory.
    pub hits: u64,
    /// Reads that went to GDAL.
    pub misses: u64,
    /// Blocks held.
    pub blocks: usize,
    /// Bytes held.
    pub bytes: usize,
}

/// A DEM opened once and read through a bounded in-memory block cache.
#[derive(Debug)]
pub struct DemCache {
    dem: Mutex<GdalDem>,
    path: String,
    geo_transform: [f64; 6],
    size: (usize, usize),
    block: (usize, usize),
    /// Raw nodata value as the cache stores it (`f32`), if the band has one.
    nodata: Option<f32>,
    scale: f64,
    offset: f64,
    sources: VrtSources,
    budget: usize,
    lru: Mutex<Lru<BlockKey, Block>>,
    covers: Mutex<Lru<CoverKey, Cover>>,
    hits: AtomicU64,
    misses: AtomicU64,
}

fn locked<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl DemCache {
    /// Open `path` (refused unless geographic WGS84, north-up, see [`GdalDem::open`]) with a
    /// cache of at most `budget_bytes` of blocks (at least one block is kept).
    pub fn open(path: &std::path::Path, budget_bytes: usize) -> Result<Self, TerrainError> {
        let dem = GdalDem::open(path)?;
        let gt = dem.geo_transform();
        if gt[2] != 0.0 || gt[4] != 0.0 {
            return Err(TerrainError::Rotated {
                path: dem.path().to_string(),
                geo_transform: gt,
            });
        }
        // Which raw values are nodata: the band's nodata as the reads convert it to f32.
        let nodata = dem.nodata().map(|v| v as f32);
        let (scale, offset) = dem.scale_offset();
        Ok(DemCache {
            path: dem.path().to_string(),
            geo_transform: gt,
            size: dem.size(),
            block: dem.block_size(),
            nodata,
            scale,
            offset,
            sources: dem.sources().clone(),
            budget: budget_bytes,
            dem: Mutex::new(dem),
            lru: Mutex::new(Lru::default()),
            covers: Mutex::new(Lru::default()),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        })
    }

    /// The file path as given.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// GDAL's geotransform (north-up: the cross terms are zero).
    pub fn geo_transform(&self) -> [f64; 6] {
        self.geo_transform
    }

    /// Raster size in pixels (columns, rows).
    pub fn size(&self) -> (usize, usize) {
        self.size
    }

    /// The byte budget of the cache.
    pub fn budget_bytes(&self) -> usize {
        self.budget
    }

    /// Counters and occupancy.
    pub fn stats(&self) -> CacheStats {
        let lru = locked(&self.lru);
        CacheStats {
            hits: self.hits.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
            blocks: lru.blocks.len(),
            bytes: lru.bytes,
        }
    }

    /// The block size (columns, rows): pixel `(c, r)` is in block `(c / columns, r / rows)`.
    pub fn block_size(&self) -> (usize, usize) {
        self.block
    }

    /// The mosaic sources behind the pixels (see [`VrtSources::pixels_per_source_pixel`]).
    pub fn sources(&self) -> &VrtSources {
        &self.sources
    }

    /// The block holding pixel `(col, row)` of the raster and the pixel's place in it, read from
    /// GDAL on a miss. Blocking.
    pub fn block_of(&self, col: usize, row: usize) -> Result<(BlockKey, Arc<Block>), TerrainError> {
        let key = (col / self.block.0, row / self.block.1);
        if let Some(b) = locked(&self.lru).get(key) {
            self.hits.fetch_add(1, Ordering::Relaxed);
            return Ok((key, b));
        }
        let dem = locked(&self.dem);
        // Another thread may have read it while this one waited for the dataset.
        if let Some(b) = locked(&self.lru).get(key) {
            self.hits.fetch_add(1, Ordering::Relaxed);
            return Ok((key, b));
        }
        self.misses.fetch_add(1, Ordering::Relaxed);
        let (c0, r0) = (key.0 * self.block.0, key.1 * self.block.1);
        let (w, h) = (
            self.block.0.min(self.size.0 - c0),
            self.block.1.min(self.size.1 - r0),
        );
        let block = Arc::new(Block {
            width: w,
            values: dem.read_window::<f32>(c0, r0, w, h)?,
        });
        drop(dem);
        locked(&self.lru).insert(key, block.clone(), self.budget);
        Ok((key, block))
    }

    /// The cover chunk `key` (see [`Cover`]), made from the pixels on first use and kept within
    /// an eighth of the byte budget. Blocking.
    pub fn cover(&self, key: CoverKey) -> Result<Arc<Cover>, TerrainError> {
        if let Some(c) = locked(&self.covers).get(key) {
            return Ok(c);
        }
        let cover = Arc::new(Cover::of(self, key)?);
        locked(&self.covers).insert(key, cover.clone(), self.budget / 8);
        Ok(cover)
    }

    /// Elevation (m) of the raw value `raw`: `None` on nodata.
    fn value_m(&self, raw: f32) -> Option<f64> {
        let valid = raw.is_finite() && self.nodata != Some(raw);
        valid.then(|| f64::from(raw) * self.scale + self.offset)
    }

    /// The highest of `top` and the elevations of the raw values `raw`: `None` on a nodata one.
    fn top_of(&self, raw: &[f32], top: f64) -> Option<f64> {
        raw.iter()
            .try_fold(top, |top, &r| self.value_m(r).map(|z| top.max(z)))
    }

    /// Elevation (m) of pixel `(col, row)`: `Ok(None)` outside the raster or on nodata. Blocking.
    pub fn pixel_m(&self, col: i64, row: i64) -> Result<Option<f64>, TerrainError> {
        PixelReader::new(self).pixel_m(col, row)
    }

    /// The pixel `(col, row)` whose area contains `p` (the pixel `gdallocationinfo -wgs84`
    /// reports), which may lie outside the raster.
    pub fn pixel_containing(&self, p: LatLon) -> (i64, i64) {
        let g = self.geo_transform;
        (
            ((p.lon_deg - g[0]) / g[1]).floor() as i64,
            ((p.lat_deg - g[3]) / g[5]).floor() as i64,
        )
    }

    /// The raster's outer edges in degrees: west, south, east, north.
    pub fn edges_deg(&self) -> [f64; 4] {
        let g = self.geo_transform;
        let (w, h) = (self.size.0 as f64, self.size.1 as f64);
        let (x0, x1) = (g[0], g[0] + w * g[1]);
        let (y0, y1) = (g[3], g[3] + h * g[5]);
        [x0.min(x1), y0.min(y1), x0.max(x1), y0.max(y1)]
    }
}

/// Cells per side of a block of the max-pooled cover (method §14.11, eq 98): 4 cells, 370 m on
/// the shipped 3″ DEM.
pub const COVER_CELLS: i64 = 4;
/// Cover blocks per side of one [`Cover`] chunk.
const CHUNK_BLOCKS: i64 = 64;

/// A chunk of cover blocks: `(col, row)` of chunks of [`CHUNK_BLOCKS`] blocks each way.
pub type CoverKey = (i64, i64);

/// The max-pooled cover of a DEM over one chunk of blocks of [`COVER_CELLS`] × [`COVER_CELLS`]
/// cells (method §14.11, eq 98): per block, the highest pixel of its cells and of the ring of
/// cells around them, and the mosaic source those cells all share, or nothing when one of them is
/// unknown (outside the raster, nodata) or their sources differ. Cell `(c, r)` of the DEM's
/// lattice has the pixels `(c ..= c + 1, r ..= r + 1)` at its corners.
#[derive(Debug)]
pub struct Cover {
    /// Per block (row-major): the highest elevation (m), NaN when it has none.
    tops: Vec<f64>,
    /// Per block: its index in `sources`.
    source: Vec<u8>,
    /// The distinct pixels per source pixel of the chunk (see
    /// [`VrtSources::pixels_per_source_pixel`]).
    sources: Vec<(f64, f64)>,
}

impl Weighed for Cover {
    fn bytes(&self) -> usize {
        self.tops.len() * (std::mem::size_of::<f64>() + 1)
    }
}

impl Cover {
    /// The chunk `key` of `dem`'s cover, read from its pixels.
    fn of(dem: &DemCache, key: CoverKey) -> Result<Self, TerrainError> {
        let n = COVER_CELLS;
        let blocks = (CHUNK_BLOCKS * CHUNK_BLOCKS) as usize;
        let mut cover = Cover {
            tops: Vec::with_capacity(blocks),
            source: Vec::with_capacity(blocks),
            sources: Vec::new(),
        };
        let mut reader = PixelReader::new(dem);
        for j in 0..CHUNK_BLOCKS {
            for i in 0..CHUNK_BLOCKS {
                // The block's cells and the ring around them, cells col ..= col + n + 1: their
                // corners are the pixels col ..= col + n + 2, and each cell's source is its first
                // corner's (as `DemGrid::source_cell_m` reads it).
                let col = (key.0 * CHUNK_BLOCKS + i) * n - 1;
                let row = (key.1 * CHUNK_BLOCKS + j) * n - 1;
                let top = reader.window_top_m(col, row, n + 2, n + 2)?;
                let pixels = (usize::try_from(col), usize::try_from(row));
                let shared = match (top, pixels) {
                    (Some(_), (Ok(c), Ok(r))) => {
                        let last = (n + 1) as usize;
                        dem.sources.uniform_over(c, c + last, r, r + last)
                    }
                    _ => None,
                };
                match (top, shared) {
                    (Some(z), Some(pps)) if cover.sources.len() < usize::from(u8::MAX) => {
                        let k = match cover.sources.iter().position(|&s| s == pps) {
                            Some(k) => k,
                            None => {
                                cover.sources.push(pps);
                                cover.sources.len() - 1
                            }
                        };
                        cover.tops.push(z);
                        cover.source.push(k as u8);
                    }
                    _ => {
                        cover.tops.push(f64::NAN);
                        cover.source.push(0);
                    }
                }
            }
        }
        Ok(cover)
    }

    /// Cover block `(col, row)` of the whole lattice, which lies in chunk `key`: its highest
    /// elevation (m) and pixels per source pixel, `None` when it has none.
    pub fn block(&self, key: CoverKey, col: i64, row: i64) -> Option<(f64, (f64, f64))> {
        let (i, j) = (col - key.0 * CHUNK_BLOCKS, row - key.1 * CHUNK_BLOCKS);
        if !((0..CHUNK_BLOCKS).contains(&i) && (0..CHUNK_BLOCKS).contains(&j)) {
            return None;
        }
        let k = (j * CHUNK_BLOCKS + i) as usize;
        let top = self.tops[k];
        (!top.is_nan()).then(|| (top, self.sources[usize::from(self.source[k])]))
    }

    /// The chunk holding cover block `(col, row)`.
    pub fn key_of(col: i64, row: i64) -> CoverKey {
        (col.div_euclid(CHUNK_BLOCKS), row.div_euclid(CHUNK_BLOCKS))
    }
}

/// Blocks a [`PixelReader`] holds: enough for the four blocks that meet at a block corner, so
/// a path along a block edge takes no lock per post.
const HELD_BLOCKS: usize = 4;

/// A block a reader holds, with the raster pixels it covers.
#[derive(Debug)]
struct Held {
    /// Pixel of the raster at the block's first value (column, row).
    first: (usize, usize),
    /// Columns and rows of values (a block at the raster's edge is cut there).
    size: (usize, usize),
    block: Arc<Block>,
}

impl Held {
    /// Index of raster pixel `(c, r)` in the block's values, if the block holds it.
    fn index(&self, c: usize, r: usize) -> Option<usize> {
        let (dc, dr) = (c.wrapping_sub(self.first.0), r.wrapping_sub(self.first.1));
        (dc < self.size.0 && dr < self.size.1).then(|| dr * self.size.0 + dc)
    }
}

/// Pixels of a [`DemCache`] read one after another, holding the last few blocks read: a run of
/// pixels inside them takes no lock and no cache lookup. Blocking, like the cache.
#[derive(Debug)]
pub struct PixelReader<'a> {
    dem: &'a DemCache,
    /// Most recently used first.
    held: Vec<Held>,
}

impl<'a> PixelReader<'a> {
    /// A reader of `dem` that has read nothing yet.
    pub fn new(dem: &'a DemCache) -> Self {
        PixelReader {
            dem,
            held: Vec::with_capacity(HELD_BLOCKS),
        }
    }

    /// The held block of raster pixel `(c, r)` (inside the raster), read through the cache when
    /// none holds it, and the pixel's index in it.
    fn held(&mut self, c: usize, r: usize) -> Result<(&Held, usize), TerrainError> {
        let found = self
            .held
            .iter()
            .enumerate()
            .find_map(|(k, h)| h.index(c, r).map(|i| (k, i)));
        let (k, i) = match found {
            Some(hit) => hit,
            None => {
                let (key, block) = self.dem.block_of(c, r)?;
                let (bw, bh) = self.dem.block;
                let first = (key.0 * bw, key.1 * bh);
                let size = (block.width, block.values.len() / block.width.max(1));
                if self.held.len() == HELD_BLOCKS {
                    self.held.pop();
                }
                self.held.push(Held { first, size, block });
                // `block_of` returns the block that holds the pixel.
                (self.held.len() - 1, (r - first.1) * size.0 + (c - first.0))
            }
        };
        if k > 0 {
            self.held[..=k].rotate_right(1);
        }
        Ok((&self.held[0], i))
    }

    /// Raster pixel `(col, row)` if it lies inside the raster.
    fn inside(&self, col: i64, row: i64) -> Option<(usize, usize)> {
        let (c, r) = (usize::try_from(col).ok()?, usize::try_from(row).ok()?);
        (c < self.dem.size.0 && r < self.dem.size.1).then_some((c, r))
    }

    /// Elevation (m) of pixel `(col, row)`: `Ok(None)` outside the raster or on nodata.
    pub fn pixel_m(&mut self, col: i64, row: i64) -> Result<Option<f64>, TerrainError> {
        let Some((c, r)) = self.inside(col, row) else {
            return Ok(None);
        };
        let dem = self.dem;
        let (held, i) = self.held(c, r)?;
        Ok(dem.value_m(held.block.values[i]))
    }

    /// The highest elevation (m) of the pixels `(col ..= col + cols, row ..= row + rows)`, `Ok(None)`
    /// when any is outside the raster or on nodata: with `cols = rows = 1` the highest corner of
    /// a DEM cell. Each held block's part of the window is read in one run.
    pub fn window_top_m(
        &mut self,
        col: i64,
        row: i64,
        cols: i64,
        rows: i64,
    ) -> Result<Option<f64>, TerrainError> {
        let (Some((c0, r0)), Some((c1, r1))) =
            (self.inside(col, row), self.inside(col + cols, row + rows))
        else {
            return Ok(None);
        };
        let dem = self.dem;
        // A window inside the block read last (a cell of a path, mostly): no search.
        if let Some(held) = self.held.first() {
            if let (Some(i), Some(_)) = (held.index(c0, r0), held.index(c1, r1)) {
                let w = held.size.0;
                let mut top = f64::NEG_INFINITY;
                for row in 0..=r1 - r0 {
                    let start = i + row * w;
                    let Some(t) = dem.top_of(&held.block.values[start..=start + (c1 - c0)], top)
                    else {
                        return Ok(None);
                    };
                    top = t;
                }
                return Ok(Some(top));
            }
        }
        let mut top = f64::NEG_INFINITY;
        let mut r = r0;
        while r <= r1 {
            let mut c = c0;
            let mut next_r = r1 + 1;
            while c <= c1 {
                let (held, _) = self.held(c, r)?;
                let (fc, fr) = held.first;
                let (w, h) = held.size;
                let (end_c, end_r) = ((fc + w - 1).min(c1), (fr + h - 1).min(r1));
                next_r = next_r.min(end_r + 1);
                for rr in r..=end_r {
                    let start = (rr - fr) * w + (c - fc);
                    let Some(t) = dem.top_of(&held.block.values[start..=start + (end_c - c)], top)
                    else {
                        return Ok(None);
                    };
                    top = t;
                }
                c = end_c + 1;
            }
            r = next_r;
        }
        Ok(Some(top))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(n: usize) -> Arc<Block> {
        Arc::new(Block {
            width: n,
            values: vec![0.0; n],
        })
    }

    #[test]
    fn lru_evicts_the_least_recently_used_within_the_budget() {
        let mut lru = Lru::default();
        // Three 40-byte blocks in a 100-byte budget: the third evicts the oldest.
        lru.insert((0, 0), block(10), 100);
        lru.insert((1, 0), block(10), 100);
        assert!(lru.get((0, 0)).is_some(), "(0, 0) is now the most recent");
        lru.insert((2, 0), block(10), 100);
        assert_eq!(lru.bytes, 80);
        assert!(lru.get((1, 0)).is_none(), "the least recently used went");
        assert!(lru.get((0, 0)).is_some() && lru.get((2, 0)).is_some());
        // A block above the whole budget still stays, alone.
        lru.insert((3, 0), block(50), 100);
        assert_eq!((lru.blocks.len(), lru.bytes), (1, 200));
        assert_eq!(lru.order.len(), lru.blocks.len());
    }

    #[test]
    fn the_cache_is_shareable_between_threads() {
        fn shareable<T: Send + Sync>() {}
        shareable::<DemCache>();
    }
}
