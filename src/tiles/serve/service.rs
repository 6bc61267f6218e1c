//! The tile service's shared caches: one [`ReachMap`] per (aircraft, wind case) built on first use
//! from the current catalogue snapshot, and the byte-bounded cache of encoded tiles. A catalogue
//! swap (a different snapshot) drops both, so no tile outlives the sites it was drawn from.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use super::cache::ByteLru;
use crate::tiles::field::reach_map::ReachMap;
use crate::tiles::grid::tilejson::Layer;

/// What a cached tile is.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct TileKey {
    /// Aircraft id.
    pub aircraft: String,
    /// Wind case id.
    pub wind_case: String,
    /// `z`, `x`, `y`.
    pub zxy: (u8, u32, u32),
    /// Pixels per side.
    pub size: u32,
    /// Colour, Terrarium or terrain-RGB.
    pub layer: Layer,
}

/// Maps by (aircraft, wind case), tagged with the catalogue snapshot they were built from.
type Maps = (usize, HashMap<(String, String), Arc<ReachMap>>);

/// The caches; see the module docs.
#[derive(Debug)]
pub struct TileService {
    /// (aircraft, wind case) → map, plus the catalogue snapshot they were built from.
    maps: Mutex<Maps>,
    tiles: Mutex<ByteLru<TileKey>>,
}

impl TileService {
    /// Empty caches; at most `cache_bytes` of encoded tiles are kept.
    pub fn new(cache_bytes: usize) -> Self {
        TileService {
            maps: Mutex::new((0, HashMap::new())),
            tiles: Mutex::new(ByteLru::new(cache_bytes)),
        }
    }

    /// The map of (`aircraft`, `wind_case`) for catalogue snapshot `catalogue_id` (any value that
    /// changes when the catalogue does, e.g. the snapshot's address), built by `build` if absent.
    /// Building runs outside the lock; two racing builders both build and the first one stored wins.
    pub fn map<E>(
        &self,
        catalogue_id: usize,
        aircraft: &str,
        wind_case: &str,
        build: impl FnOnce() -> Result<ReachMap, E>,
    ) -> Result<Arc<ReachMap>, E> {
        let key = (aircraft.to_string(), wind_case.to_string());
        {
            let mut g = self.maps.lock().unwrap_or_else(|p| p.into_inner());
            if g.0 != catalogue_id {
                g.0 = catalogue_id;
                g.1.clear();
                self.clear_tiles();
            }
            if let Some(m) = g.1.get(&key) {
                return Ok(m.clone());
            }
        }
        let built = Arc::new(build()?);
        let mut g = self.maps.lock().unwrap_or_else(|p| p.into_inner());
        if g.0 != catalogue_id {
            return Ok(built);
        }
        Ok(g.1.entry(key).or_insert(built).clone())
    }

    fn clear_tiles(&self) {
        let mut t = self.tiles.lock().unwrap_or_else(|p| p.into_inner());
        let capacity = t.capacity_bytes();
        *t = ByteLru::new(capacity);
    }

    /// A cached tile.
    pub fn cached_tile(&self, key: &TileKey) -> Option<Arc<[u8]>> {
        self.tiles
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(key)
    }

    /// Cache a tile.
    pub fn store_tile(&self, key: TileKey, bytes: Arc<[u8]>) {
        self.tiles
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(key, bytes);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_are_built_once_per_snapshot_and_tiles_dropped_on_a_swap() {
        let svc = TileService::new(1000);
        let key = TileKey {
            aircraft: "a".into(),
            wind_case: "calm".into(),
            zxy: (1, 0, 0),
            size: 256,
            layer: Layer::Colour,
        };
        svc.store_tile(key.clone(), vec![1u8; 10].into());
        let mut builds = 0;
        let mut build = || -> Result<ReachMap, ()> {
            builds += 1;
            Err(())
        };
        assert!(svc.map(1, "a", "calm", &mut build).is_err());
        assert_eq!(builds, 1);
        assert!(
            svc.cached_tile(&key).is_none(),
            "a new snapshot id drops the tile cache"
        );
    }
}
