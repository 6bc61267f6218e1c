//! The tile service's shared caches: one [`ReachMap`] per (aircraft, wind case) built on first use
//! from the current catalogue snapshot, and the byte-bounded cache of encoded tiles (each stored
//! fast-encoded, then re-encoded small in the background: [`super::polish`]). Both are keyed by
//! the snapshot's generation (monotonic, one more per committed write): a newer generation drops
//! both, and nothing built from an older one is stored or served, so no map or tile outlives the
//! sites it was drawn from.

use std::sync::{Arc, Mutex};

use super::cache::{ByteLru, Weigh};
use super::polish::Polisher;
use super::tile::{SpeedsKey, Tile, TileKey};
use crate::tiles::encode::png_encode::Pixels;
use crate::tiles::field::reach_map::ReachMap;

/// Tiles waiting to be re-encoded small, at most (a 512 px tile's pixels are 1 MiB).
const POLISH_QUEUE: usize = 32;

/// What a cached map is: (aircraft, wind case, configured airspeeds).
type MapKey = (String, String, SpeedsKey);

/// Maps by [`MapKey`], tagged with the catalogue generation they were built from.
type Maps = (u64, ByteLru<MapKey, ReachMap>);

impl Weigh for ReachMap {
    fn weight_bytes(&self) -> usize {
        self.heap_bytes()
    }
}

/// The caches; see the module docs.
#[derive(Debug)]
pub struct TileService {
    /// (aircraft, wind case, speeds) → map, plus the catalogue generation they were built from.
    maps: Mutex<Maps>,
    tiles: Arc<Mutex<ByteLru<TileKey, Tile>>>,
    polisher: Polisher,
}

impl TileService {
    /// Empty caches; at most `map_cache_bytes` of maps and `tile_cache_bytes` of encoded tiles
    /// are kept, least recently used first out (an evicted map is rebuilt on its next use). Starts
    /// the tile re-encoding thread, which ends with the service.
    pub fn new(map_cache_bytes: usize, tile_cache_bytes: usize) -> Self {
        let tiles = Arc::new(Mutex::new(ByteLru::new(tile_cache_bytes)));
        TileService {
            maps: Mutex::new((0, ByteLru::new(map_cache_bytes))),
            polisher: Polisher::start(tiles.clone(), POLISH_QUEUE),
            tiles,
        }
    }

    /// (bytes held, capacity) of the map cache and of the tile cache, for `/metrics`.
    pub fn usage(&self) -> [(usize, usize); 2] {
        let maps = self.lock_maps();
        let tiles = self.tiles.lock().unwrap_or_else(|p| p.into_inner());
        [
            (maps.1.used_bytes(), maps.1.capacity_bytes()),
            (tiles.used_bytes(), tiles.capacity_bytes()),
        ]
    }

    /// The map of (`aircraft`, `wind_case`, `speeds`) for the catalogue snapshot of `generation`, built by
    /// `build` if absent. A newer generation than the cached one drops every map and tile; a map
    /// of an older one (a reader still holding a superseded snapshot) is built but not stored.
    /// Building runs outside the lock; two racing builders both build and the first one stored wins.
    pub fn map<E>(
        &self,
        generation: u64,
        aircraft: &str,
        wind_case: &str,
        speeds: SpeedsKey,
        build: impl FnOnce() -> Result<ReachMap, E>,
    ) -> Result<Arc<ReachMap>, E> {
        let key = (aircraft.to_string(), wind_case.to_string(), speeds);
        {
            let mut g = self.lock_maps();
            if generation > g.0 {
                g.0 = generation;
                g.1 = ByteLru::new(g.1.capacity_bytes());
                self.clear_tiles();
            }
            if generation == g.0 {
                if let Some(m) = g.1.get(&key) {
                    return Ok(m.clone());
                }
            }
        }
        let built = Arc::new(build()?);
        let mut g = self.lock_maps();
        if generation != g.0 {
            return Ok(built);
        }
        if let Some(first) = g.1.get(&key) {
            return Ok(first);
        }
        g.1.insert(key, built.clone());
        Ok(built)
    }

    /// The map of (`aircraft`, `wind_case`, `speeds`) for `generation` if it is built (no
    /// building).
    pub fn cached_map(
        &self,
        generation: u64,
        aircraft: &str,
        wind_case: &str,
        speeds: SpeedsKey,
    ) -> Option<Arc<ReachMap>> {
        let mut g = self.lock_maps();
        if g.0 != generation {
            return None;
        }
        g.1.get(&(aircraft.to_string(), wind_case.to_string(), speeds))
    }

    fn lock_maps(&self) -> std::sync::MutexGuard<'_, Maps> {
        self.maps.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn clear_tiles(&self) {
        let mut t = self.tiles.lock().unwrap_or_else(|p| p.into_inner());
        let capacity = t.capacity_bytes();
        *t = ByteLru::new(capacity);
    }

    /// Drop every map and tile of wind case `wind_case` (it was deleted; a new case may take
    /// its id).
    pub fn forget_wind_case(&self, wind_case: &str) {
        self.lock_maps().1.retain(|(_, w, _)| w != wind_case);
        self.tiles
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .retain(|t| t.wind_case != wind_case);
    }

    /// A cached tile.
    pub fn cached_tile(&self, key: &TileKey) -> Option<Arc<Tile>> {
        self.tiles
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(key)
    }

    /// Cache a tile, unless it is drawn from an older catalogue generation than the maps held
    /// (it could never be looked up again, and would only take space); with its `pixels`, it is
    /// also queued to be re-encoded small.
    pub fn store_tile(&self, key: TileKey, tile: Arc<Tile>, pixels: Option<Pixels>) {
        let maps = self.lock_maps();
        if key.generation < maps.0 {
            return;
        }
        let etag = tile.etag.clone();
        self.tiles
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(key.clone(), tile);
        drop(maps);
        if let Some(pixels) = pixels {
            self.polisher.offer(key, pixels, etag);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiles::grid::tilejson::Layer;

    #[test]
    fn maps_are_built_once_per_snapshot_and_tiles_dropped_on_a_swap() {
        let svc = TileService::new(1000, 1000);
        let key = tile_key(0);
        svc.store_tile(key.clone(), tile(1), None);
        let mut builds = 0;
        let mut build = || -> Result<ReachMap, ()> {
            builds += 1;
            Err(())
        };
        assert!(svc
            .map(1, "a", "calm", SpeedsKey::default(), &mut build)
            .is_err());
        assert_eq!(builds, 1);
        assert!(
            svc.cached_tile(&key).is_none(),
            "a new snapshot id drops the tile cache"
        );
    }

    fn tile(n: u8) -> Arc<Tile> {
        Arc::new(Tile {
            etag: format!("W/\"{n}\""),
            png: vec![n; 10],
        })
    }

    fn tile_key(generation: u64) -> TileKey {
        TileKey {
            generation,
            aircraft: "a".into(),
            wind_case: "calm".into(),
            zxy: (1, 0, 0),
            size: 256,
            layer: Layer::Colour,
            terrain: None,
            speeds: SpeedsKey::default(),
        }
    }

    #[test]
    fn an_older_generation_neither_rolls_the_cache_back_nor_stores_tiles() {
        let svc = TileService::new(1000, 1000);
        let fail = || -> Result<ReachMap, ()> { Err(()) };
        assert!(svc.map(3, "a", "calm", SpeedsKey::default(), fail).is_err());
        svc.store_tile(tile_key(3), tile(3), None);
        assert!(svc.map(2, "a", "calm", SpeedsKey::default(), fail).is_err());
        assert!(
            svc.cached_tile(&tile_key(3)).is_some(),
            "a reader of an older snapshot does not drop the newer tiles"
        );
        svc.store_tile(tile_key(2), tile(2), None);
        assert!(
            svc.cached_tile(&tile_key(2)).is_none(),
            "a tile of an older generation is not stored"
        );
    }
}
