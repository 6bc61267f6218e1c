//! The glide-envelope lookup tables of the service, in byte-bounded caches.
//!
//! [`GlideTables`]: one [`GlideTable`] per [`TableKey`] (aircraft, wind, model, glide speed),
//! built on first use (or ahead of it: every aircraft's `calm` tables at start-up, a new or
//! replaced wind case's tables before it becomes visible), shared by wind-case reach queries
//! and the tile maps; a second such cache holds ad-hoc `wind_profile=` queries' tables, each
//! built by the first query of its profile. A table is keyed by the wind's knots, not by the
//! wind case's id, so a replaced case never reads its old wind's table and cases of one wind
//! share theirs.
//!
//! [`SigmaTables`]: one σ-normalised [`SigmaTable`] per [`SigmaKey`] (aircraft, model, glide
//! speed), which serves every constant wind at every altitude (method §14.18, eq 91): the tables
//! of ad-hoc `wind=` queries, each aircraft's built at start-up.
//!
//! Each is bounded in bytes (least recently used first out; the wind cases' by the config's
//! `table_cache_bytes`): wind cases can be created and glide speeds asked for without limit, and
//! a table holds about 0.6 MB. An evicted table is rebuilt on its next use (milliseconds in still
//! air, tens of milliseconds in wind, a few hundred for a σ-normalised table).

use crate::aircraft::Aircraft;
use crate::flight::aero::speed_to_fly::MAX_WIND_FRACTION;
use crate::flight::aero::wind::Wind;
use crate::flight::manoeuvre::descent::Descent;
use crate::flight::table::glide_table::{EnvelopeError, GlideTable, TableGrid};
use crate::flight::table::sigma_table::SigmaTable;
use crate::situation::Model;
use crate::tiles::serve::cache::{ByteLru, Weigh};
use std::hash::Hash;
use std::sync::{Arc, Mutex};

/// Bytes of glide tables of ad-hoc `wind_profile=` queries kept: 32 MiB, about fifty profiles
/// (apart from the wind cases', which they never evict).
pub const PROFILE_CACHE_BYTES: usize = 32 << 20;
/// Bytes of σ-normalised tables kept: 32 MiB, a few dozen (a few aircraft times both models
/// times a few glide speeds).
pub const SIGMA_CACHE_BYTES: usize = 32 << 20;

/// A wind case's knots, bit for bit (none: calm): what its tables are keyed by.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct WindKey(Vec<[u64; 3]>);

impl WindKey {
    /// The key of the knots `(alt_m, from_deg, speed_mps)`, in order.
    pub fn of_knots(knots: impl IntoIterator<Item = (f64, f64, f64)>) -> Self {
        WindKey(
            knots
                .into_iter()
                .map(|(a, f, s)| [a.to_bits(), f.to_bits(), s.to_bits()])
                .collect(),
        )
    }
}

/// What a table is of: the aircraft, the wind, the model it is flown in and the glide
/// speed; the key's descent is the aircraft's polar and default turn model, the wind's,
/// the model's settings and the glide speed (the caller's [`GlideTables::get_or_build`]
/// argument).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct TableKey {
    /// Aircraft id.
    pub aircraft: String,
    /// The wind case's knots.
    pub wind: WindKey,
    /// Model name (`corrected` or `paper`).
    pub model: &'static str,
    /// The fixed glide speed of the straight legs, m/s EAS as `f64::to_bits` (`None`: the
    /// model's policy); the key's descent is [`Model::table_descent`](crate::situation::Model::table_descent).
    pub glide_eas_bits: Option<u64>,
}

/// What a σ-normalised table is of: a [`TableKey`] without the wind, which it does not depend
/// on (method §14.18, eq 91).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SigmaKey {
    /// Aircraft id.
    pub aircraft: String,
    /// Model name (`corrected` or `paper`).
    pub model: &'static str,
    /// The fixed glide speed, as in [`TableKey::glide_eas_bits`].
    pub glide_eas_bits: Option<u64>,
}

impl Weigh for GlideTable {
    fn weight_bytes(&self) -> usize {
        self.heap_bytes()
    }
}

impl Weigh for SigmaTable {
    fn weight_bytes(&self) -> usize {
        self.heap_bytes()
    }
}

/// A byte-bounded cache of tables built on a miss; see the module docs.
#[derive(Debug)]
pub struct TableCache<K, V> {
    tables: Mutex<ByteLru<K, V>>,
}

/// The per-wind glide tables.
pub type GlideTables = TableCache<TableKey, GlideTable>;
/// The σ-normalised tables of constant winds.
pub type SigmaTables = TableCache<SigmaKey, SigmaTable>;

impl Default for GlideTables {
    /// An empty cache of the default `table_cache_bytes`.
    fn default() -> Self {
        TableCache::with_capacity_bytes(crate::config::DEFAULT_TABLE_CACHE_BYTES)
    }
}

impl Default for SigmaTables {
    /// An empty cache of [`SIGMA_CACHE_BYTES`].
    fn default() -> Self {
        TableCache::with_capacity_bytes(SIGMA_CACHE_BYTES)
    }
}

impl<K: Clone + Eq + Hash, V: Weigh> TableCache<K, V> {
    /// An empty cache holding at most `capacity_bytes` of tables.
    pub fn with_capacity_bytes(capacity_bytes: usize) -> Self {
        TableCache {
            tables: Mutex::new(ByteLru::new(capacity_bytes)),
        }
    }

    /// The table of `key`, `build()` if absent. Building runs outside the lock; two racing
    /// builders both build and the last one stored stays.
    fn get_or_insert_with<E>(
        &self,
        key: &K,
        build: impl FnOnce() -> Result<V, E>,
    ) -> Result<Arc<V>, E> {
        if let Some(t) = self.lock().get(key) {
            return Ok(t);
        }
        let built = Arc::new(build()?);
        self.lock().insert(key.clone(), built.clone());
        Ok(built)
    }

    /// Whether the table of `key` is held (without touching its place in the LRU order).
    pub fn contains(&self, key: &K) -> bool {
        self.lock().peek(key).is_some()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, ByteLru<K, V>> {
        self.tables.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// (bytes held, capacity) of the cache, for `/metrics`.
    pub fn usage(&self) -> (usize, usize) {
        let t = self.lock();
        (t.used_bytes(), t.capacity_bytes())
    }

    /// How many tables are held.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// True when no table is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl GlideTables {
    /// The table of `key`, built for `descent()` (the key's descent, see [`TableKey`]) if
    /// absent (tens of milliseconds in wind, outside the lock).
    pub fn get_or_build(
        &self,
        key: &TableKey,
        descent: impl FnOnce() -> Descent,
    ) -> Result<Arc<GlideTable>, EnvelopeError> {
        self.get_or_insert_with(key, || {
            GlideTable::for_descent(&descent(), TableGrid::standard())
        })
    }

    /// Drop every table of `wind` (no wind case has it any more).
    pub fn forget_wind(&self, wind: &WindKey) {
        self.lock().retain(|k| &k.wind != wind);
    }
}

impl SigmaTables {
    /// The σ-normalised table of `key` for `aircraft` (the key's), built if absent: the model's
    /// descent of the aircraft at the key's glide speed, for every wind the situation accepts
    /// (below [`MAX_WIND_FRACTION`] of the best-glide speed).
    pub fn get_or_build(
        &self,
        key: &SigmaKey,
        aircraft: &Aircraft,
        model: Model,
    ) -> Arc<SigmaTable> {
        let glide_eas_mps = key.glide_eas_bits.map(f64::from_bits);
        let Ok(table) = self.get_or_insert_with(key, || {
            let descent = model.table_descent(aircraft, Wind::Calm, glide_eas_mps);
            let max_wind_mps = MAX_WIND_FRACTION * aircraft.polar.best_glide().v_eas_mps;
            Ok::<_, std::convert::Infallible>(SigmaTable::for_descent(&descent, max_wind_mps))
        });
        table
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::aero::atmosphere::Atmosphere;
    use crate::flight::aero::speed_to_fly::SpeedPolicy;
    use crate::flight::aero::wind::Wind;
    use crate::flight::manoeuvre::turn::TurnModel;

    fn calm_descent() -> Descent {
        let aircraft = crate::aircraft::resolve("c182").unwrap();
        Descent {
            polar: aircraft.polar.clone(),
            wind: Wind::Calm,
            turn_model: TurnModel::instant(aircraft.default_bank_rad),
            atmosphere: Atmosphere::Isa,
            policy: SpeedPolicy::Optimal,
            physics: crate::flight::aero::physics::Physics::SmallAngle,
        }
    }

    fn key(wind_case: &str) -> TableKey {
        let tag = wind_case.bytes().map(f64::from);
        TableKey {
            aircraft: "c182".to_string(),
            wind: WindKey::of_knots(tag.map(|b| (b, 0.0, 0.0))),
            model: "corrected",
            glide_eas_bits: None,
        }
    }

    #[test]
    fn a_table_is_built_once_per_key() {
        let cache = GlideTables::default();
        assert!(!cache.contains(&key("calm")));
        let a = cache.get_or_build(&key("calm"), calm_descent).unwrap();
        assert!(cache.contains(&key("calm")));
        let b = cache
            .get_or_build(&key("calm"), || unreachable!("cached"))
            .unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!(cache.len(), 1);
        // C182 best glide L/D (method §12 row 2) is the still-air ground glide ratio.
        assert!((a.ground_glide_ratio(1.0, 0.0) - 13.3731).abs() < 1e-3);
        assert_eq!(a.check(&calm_descent()), Ok(()));
    }

    #[test]
    fn the_cache_keeps_its_byte_bound_least_recently_used_first_out() {
        let one = GlideTable::for_descent(&calm_descent(), TableGrid::standard())
            .unwrap()
            .heap_bytes();
        let cache = GlideTables::with_capacity_bytes(2 * one);
        cache.get_or_build(&key("a"), calm_descent).unwrap();
        cache.get_or_build(&key("b"), calm_descent).unwrap();
        cache.get_or_build(&key("a"), calm_descent).unwrap();
        cache.get_or_build(&key("c"), calm_descent).unwrap();
        assert_eq!(cache.len(), 2);
        let mut rebuilt = false;
        cache
            .get_or_build(&key("b"), || {
                rebuilt = true;
                calm_descent()
            })
            .unwrap();
        assert!(rebuilt, "b was the least recently used");
        cache
            .get_or_build(&key("c"), || unreachable!("c was kept"))
            .unwrap();
    }

    #[test]
    fn one_sigma_table_per_aircraft_is_built_once_for_every_wind() {
        let cache = SigmaTables::default();
        let a = crate::aircraft::resolve("c182").unwrap();
        let key = SigmaKey {
            aircraft: "c182".to_string(),
            model: "corrected",
            glide_eas_bits: None,
        };
        let t = cache.get_or_build(&key, &a, Model::Corrected);
        let again = cache.get_or_build(&key, &a, Model::Corrected);
        assert!(Arc::ptr_eq(&t, &again));
        assert_eq!(cache.len(), 1);
        // Still air at sea level, energy physics (method §9a, eq 76): the horizontal glide ratio
        // of L/D 13.3731 is √(13.3731² − 1) = 13.3357.
        let still = t.at(0.0, 0.0).unwrap();
        assert!(
            (still.ground_glide_ratio - 13.3357).abs() < 1e-3,
            "{still:?}"
        );
        assert!(t.heap_bytes() < 1 << 20, "{} bytes", t.heap_bytes());
    }
}
