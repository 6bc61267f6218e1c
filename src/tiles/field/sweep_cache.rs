//! The join points' terrain sweeps kept across map tiles (method §14.11, eqs 93, 95).
//!
//! A join's field ([`JoinField`]: its rays over the whole circle, in the join's own tangent
//! plane) does not depend on the tile that asks, so it is kept, per (DEM, map, landing target,
//! join, clearances, pooling), and its chunks of wedges are swept the first time any tile needs
//! them. A warm tile is then a lookup per pixel. Fields are dropped least recently used first
//! once their chunks pass the byte budget (`sweep_cache_bytes`); a tile in progress keeps the
//! fields it holds until it ends. Chunks are swept outside the cache's lock, on the caller's
//! (blocking) thread: two tiles that need the same chunk at once may both sweep it, and the
//! first one stored is kept (both are the same numbers).

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use crate::flight::reach::height::ReachHeightOptions;
use crate::flight::reach::terrain::TerrainSettings;
use crate::flight::reach::terrain_sweep::{JoinField, SweepShortfall, WedgeChunk};
use crate::flight::table::glide_table::GlideTable;
use crate::flight::terrain::PooledGrid;
use crate::flight::Vec2;
use crate::geodesy::{LatLon, LocalFrame};
use crate::terrain::{DemCache, DemGrid, TerrainError};

use super::inputs::GeoTarget;

/// Default bytes of swept chunks kept (`sweep_cache_bytes`).
pub const DEFAULT_SWEEP_CACHE_BYTES: usize = 256 << 20;

/// Distance scales are rounded down to this step, so that tiles near each other share fields.
const SCALE_STEP: f64 = 1e-4;

/// What a field is the field of, exactly: the DEM, the map's glides, margins and cap (their
/// values as text), and the landing target, join, clearances, pooling and distance scale (bits).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct FieldKey {
    dem: String,
    map: Arc<str>,
    bits: Vec<u64>,
}

/// One join's field, its plane and its chunks as swept so far.
#[derive(Debug)]
struct SharedField {
    field: JoinField,
    frame: LocalFrame,
    pool: (i64, i64),
    chunks: Vec<OnceLock<WedgeChunk>>,
    bytes: AtomicUsize,
}

/// The fields and their use order (a tick per use).
#[derive(Debug, Default)]
struct Fields {
    map: HashMap<FieldKey, (Arc<SharedField>, u64)>,
    tick: u64,
}

/// What the cache holds and has done, for metrics and tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepStats {
    /// Join fields held.
    pub fields: usize,
    /// Bytes of their swept chunks.
    pub bytes: usize,
    /// Chunks swept since the cache was made.
    pub chunks_swept: u64,
    /// Fields dropped to keep the budget.
    pub evicted: u64,
}

/// Join fields shared by every tile of a server, within a byte budget; see the module docs.
#[derive(Debug)]
pub struct SweepCache {
    budget: usize,
    fields: Mutex<Fields>,
    swept: AtomicU64,
    evicted: AtomicU64,
}

impl SweepCache {
    /// The fields, locked (a panic elsewhere leaves them usable: every entry is complete).
    fn lock_fields(&self) -> MutexGuard<'_, Fields> {
        self.fields.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// An empty cache keeping at most `budget_bytes` of swept chunks between tiles.
    pub fn new(budget_bytes: usize) -> Self {
        SweepCache {
            budget: budget_bytes,
            fields: Mutex::new(Fields::default()),
            swept: AtomicU64::new(0),
            evicted: AtomicU64::new(0),
        }
    }

    /// The byte budget.
    pub fn budget_bytes(&self) -> usize {
        self.budget
    }

    /// Counters and occupancy.
    pub fn stats(&self) -> SweepStats {
        let fields = self.lock_fields();
        SweepStats {
            fields: fields.map.len(),
            bytes: fields
                .map
                .values()
                .map(|(f, _)| f.bytes.load(Ordering::Relaxed))
                .sum(),
            chunks_swept: self.swept.load(Ordering::Relaxed),
            evicted: self.evicted.load(Ordering::Relaxed),
        }
    }

    /// The field under `key`, made by `make` (outside the lock) if it is not held.
    fn field(
        &self,
        key: FieldKey,
        make: impl FnOnce() -> Result<SharedField, TerrainError>,
    ) -> Result<Arc<SharedField>, TerrainError> {
        {
            let mut fields = self.lock_fields();
            fields.tick += 1;
            let tick = fields.tick;
            if let Some((f, used)) = fields.map.get_mut(&key) {
                *used = tick;
                return Ok(f.clone());
            }
        }
        let made = Arc::new(make()?);
        let mut fields = self.lock_fields();
        fields.tick += 1;
        let tick = fields.tick;
        let (f, _) = fields.map.entry(key).or_insert((made, tick));
        Ok(f.clone())
    }

    /// Drop the least recently used fields until the swept chunks fit the budget.
    pub fn trim(&self) {
        let mut fields = self.lock_fields();
        let bytes_of = |f: &SharedField| f.bytes.load(Ordering::Relaxed);
        let mut total: usize = fields.map.values().map(|(f, _)| bytes_of(f)).sum();
        while total > self.budget {
            let Some(oldest) = fields
                .map
                .iter()
                .min_by_key(|(_, (_, used))| *used)
                .map(|(k, _)| k.clone())
            else {
                break;
            };
            if let Some((f, _)) = fields.map.remove(&oldest) {
                total -= bytes_of(&f);
                self.evicted.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}

/// The least ratio of the metres per degree (east or north) of a tangent plane centred within
/// `radius_m` of `origin` to those of the plane at `origin` (method §14.11, eq 95), at most 1 and
/// rounded down to [`SCALE_STEP`]: a distance measured in such a plane is at least this times the
/// same distance in `origin`'s. East scales fall away from the equator and north scales grow, so
/// the extremes are at the ends of the latitude range (and the equator, if it is crossed).
pub fn distance_scale(origin: LatLon, radius_m: f64) -> f64 {
    let k0 = LocalFrame::new(origin).metres_per_degree();
    let dlat = radius_m / k0.y;
    let (lo, hi) = (
        (origin.lat_deg - dlat).max(-89.9),
        (origin.lat_deg + dlat).min(89.9),
    );
    let mut lats = vec![lo, hi];
    if lo < 0.0 && hi > 0.0 {
        lats.push(0.0);
    }
    let s = lats
        .into_iter()
        .map(|lat| {
            let k = LocalFrame::new(LatLon::new(lat, origin.lon_deg)).metres_per_degree();
            (k.x / k0.x).min(k.y / k0.y)
        })
        .fold(1.0f64, f64::min);
    (s / SCALE_STEP).floor() * SCALE_STEP
}

/// One join field as a tile reads it: the field, and the affine map from the tile's plane to
/// the join's (both planes are linear in latitude and longitude).
#[derive(Debug)]
struct Slot {
    shared: Arc<SharedField>,
    scale: Vec2,
    offset: Vec2,
}

/// What a tile shares with its join fields: the DEM, the cache, the map (its candidates, glides,
/// margins, cap and identity), the terrain settings, and the tile's plane, pooling and block size.
#[derive(Debug, Clone, Copy)]
pub struct TileSweepInputs<'a> {
    /// The cache the fields are kept in.
    pub cache: &'a SweepCache,
    /// The DEM.
    pub dem: &'a DemCache,
    /// The map's candidate targets for the tile, in the field's order.
    pub geo: &'a [GeoTarget],
    /// What the map's glides, margins and cap are (see [`FieldKey`]).
    pub map_id: &'a Arc<str>,
    /// The glide table.
    pub table: &'a GlideTable,
    /// Margins.
    pub opts: ReachHeightOptions,
    /// Altitude cap (m AMSL).
    pub cap_alt_m: f64,
    /// Clearances and quality.
    pub settings: TerrainSettings,
    /// The tile's plane (the field's points are in it).
    pub plane: LocalFrame,
    /// DEM cells pooled per field cell (columns, rows).
    pub pool: (i64, i64),
    /// The farthest a pixel is from the centre of the block it takes its flat value in (m).
    pub block_radius_m: f64,
}

/// The join fields of one tile, from the cache.
#[derive(Debug)]
pub struct TileSweeps<'a> {
    inputs: TileSweepInputs<'a>,
    slots: Vec<Option<Slot>>,
}

impl<'a> TileSweeps<'a> {
    /// No field fetched yet.
    pub fn new(inputs: TileSweepInputs<'a>) -> Self {
        TileSweeps {
            slots: (0..inputs.geo.len() * 5).map(|_| None).collect(),
            inputs,
        }
    }

    /// The field of join `k` of target `t`, from the cache or made (its key points read).
    fn slot(&self, t: usize, k: usize) -> Result<Slot, TerrainError> {
        let i = &self.inputs;
        let geo = &i.geo[t];
        let frame = LocalFrame::new(geo.joins[k].0);
        let local = geo.in_frame(&frame);
        // Pixels reach the field from up to its glide reach (over the scale) away, and take their
        // flat values in planes up to a block's radius from them; 2 km more covers the rays'
        // two cell diagonals on any DEM finer than 700 m.
        let glide = JoinField::glide_reach_m(&local, k, i.table, &i.opts, i.cap_alt_m);
        let radius = |s: f64| glide / s + i.block_radius_m + 2000.0;
        let scale = distance_scale(
            geo.joins[k].0,
            radius(distance_scale(geo.joins[k].0, radius(1.0))),
        );
        let c = i.settings.clearances;
        let q = i.settings.quality;
        let mut bits: Vec<u64> = [geo.iap.lat_deg, geo.iap.lon_deg, geo.landing_heading_rad]
            .into_iter()
            .chain([geo.elevation_m])
            .chain(
                geo.joins
                    .iter()
                    .flat_map(|(p, h)| [p.lat_deg, p.lon_deg, *h]),
            )
            .chain([
                c.en_route_m(),
                c.circuit_m(),
                q.coarse_cell_m,
                q.coarse_allowance_m,
                scale,
            ])
            .map(f64::to_bits)
            .collect();
        bits.extend([k as u64, i.pool.0 as u64, i.pool.1 as u64]);
        let key = FieldKey {
            dem: i.dem.path().to_string(),
            map: i.map_id.clone(),
            bits,
        };
        let shared = i.cache.field(key, || {
            let fine = DemGrid::new(i.dem, &frame)?;
            let join = local.joins()[k].0;
            let grid = field_grid(&fine, i.dem, i.pool, (join, join))?;
            let field = JoinField::new(
                &grid,
                &local,
                k,
                i.table,
                &i.opts,
                i.cap_alt_m,
                scale,
                &i.settings,
            )?;
            Ok(SharedField {
                chunks: (0..field.chunks()).map(|_| OnceLock::new()).collect(),
                field,
                frame,
                pool: i.pool,
                bytes: AtomicUsize::new(0),
            })
        })?;
        let (kt, kj) = (i.plane.metres_per_degree(), frame.metres_per_degree());
        Ok(Slot {
            scale: Vec2::new(kj.x / kt.x, kj.y / kt.y),
            offset: frame.to_local(i.plane.origin()),
            shared,
        })
    }

    /// Chunk `k` of `shared`, swept now if no tile has yet.
    fn chunk<'s>(&self, shared: &'s SharedField, k: usize) -> Result<&'s WedgeChunk, TerrainError> {
        if let Some(c) = shared.chunks[k].get() {
            return Ok(c);
        }
        let fine = DemGrid::new(self.inputs.dem, &shared.frame)?;
        let grid = field_grid(
            &fine,
            self.inputs.dem,
            shared.pool,
            shared.field.chunk_box(k),
        )?;
        let swept = shared.field.sweep_chunk(&grid, self.inputs.table, k)?;
        let bytes = swept.heap_bytes();
        let mut stored = false;
        let chunk = shared.chunks[k].get_or_init(|| {
            stored = true;
            swept
        });
        if stored {
            shared.bytes.fetch_add(bytes, Ordering::Relaxed);
            self.inputs.cache.swept.fetch_add(1, Ordering::Relaxed);
        }
        Ok(chunk)
    }
}

/// `fine` max-pooled by `pool` cells (1 × 1: the cells themselves), remembering the pooled tops
/// over the box `lo`..`hi`.
fn field_grid<'g, 'd>(
    fine: &'g DemGrid<'d>,
    dem: &DemCache,
    pool: (i64, i64),
    (lo, hi): (Vec2, Vec2),
) -> Result<PooledGrid<'g, DemGrid<'d>>, TerrainError> {
    PooledGrid::new(fine, pool.0, pool.1, lo, hi).map_err(|e| TerrainError::Gdal {
        path: dem.path().to_string(),
        message: format!("pooled lattice: {e}"),
    })
}

impl TileSweeps<'_> {
    /// The shortfall (method §14.11, eq 93) at `p`, a point of the tile's plane, for join `k`
    /// ([`GeoTarget::joins`] order) of candidate `t`: its field fetched or made on first use,
    /// the chunk swept if no tile has yet.
    pub fn shortfall(
        &mut self,
        t: usize,
        k: usize,
        p: Vec2,
    ) -> Result<SweepShortfall, TerrainError> {
        let i = t * 5 + k;
        if self.slots[i].is_none() {
            self.slots[i] = Some(self.slot(t, k)?);
        }
        let Some(slot) = &self.slots[i] else {
            return Ok(SweepShortfall::UNREACHED);
        };
        let q = slot.offset + Vec2::new(p.x * slot.scale.x, p.y * slot.scale.y);
        let Some(spot) = slot.shared.field.locate(q) else {
            return Ok(SweepShortfall::UNREACHED);
        };
        let chunk = self.chunk(&slot.shared, spot.chunk)?;
        Ok(slot.shared.field.read(chunk, spot))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the WGS84 radii of curvature computed independently (N = a/w, M = a(1 − e²)/w³,
    /// w = √(1 − e² sin²φ); east k = N cos φ, north k = M per radian) at the ends of the
    /// latitude range, and at the equator when it is crossed, rounded down to 10⁻⁴.
    #[test]
    fn the_distance_scale_is_the_least_ratio_of_plane_scales_in_range() {
        for (lat, s) in [(36.5, 0.9947), (0.1, 0.9999), (-60.0, 0.9877)] {
            let got = distance_scale(LatLon::new(lat, -84.0), 45_000.0);
            assert!((got - s).abs() < 1e-12, "{lat}: {got} against {s}");
        }
        assert_eq!(distance_scale(LatLon::new(36.5, 0.0), 0.0), 1.0);
    }
}
