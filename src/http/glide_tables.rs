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
//! A table is built once however many queries ask for it first: the first to miss claims the
//! build and the others wait for it (a request's future without holding a thread, a solver
//! thread blocking), instead of building it again beside it ([`TableCache::lookup`]). A
//! `GET /v1/reach` has its table built by the table-build threads, at the async threads'
//! priority ([`ensure`]), so under full load it is not starved by the cheap queries the solver
//! threads yield to.
//!
//! Each is bounded in bytes (least recently used first out; the wind cases' by the config's
//! `table_cache_bytes`): wind cases can be created and glide speeds asked for without limit, and
//! a table holds about 0.6 MB. An evicted table is rebuilt on its next use (milliseconds in still
//! air, tens of milliseconds in wind, a few hundred for a σ-normalised table).

use super::compute::ComputePool;
use super::error::ApiError;
use crate::aircraft::Aircraft;
use crate::flight::aero::speed_to_fly::MAX_WIND_FRACTION;
use crate::flight::aero::wind::Wind;
use crate::flight::manoeuvre::descent::Descent;
use crate::flight::table::glide_table::{EnvelopeError, GlideTable, TableGrid};
use crate::flight::table::sigma_table::SigmaTable;
use crate::situation::Model;
use crate::tiles::serve::cache::{ByteLru, Weigh};
use std::collections::HashMap;
use std::hash::Hash;
use std::sync::{Arc, Condvar, Mutex};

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

impl TableKey {
    /// The key of the σ-normalised table of this key's aircraft, model and glide speed.
    pub fn sigma_key(&self) -> SigmaKey {
        SigmaKey {
            aircraft: self.aircraft.clone(),
            model: self.model,
            glide_eas_bits: self.glide_eas_bits,
        }
    }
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

/// A byte-bounded cache of tables built on a miss, each by one builder at a time; see the
/// module docs.
#[derive(Debug)]
pub struct TableCache<K, V> {
    held: Mutex<Held<K, V>>,
}

/// The tables held and those being built, under one lock so that a lookup sees either.
#[derive(Debug)]
struct Held<K, V> {
    tables: ByteLru<K, V>,
    building: HashMap<K, Arc<Build>>,
}

/// One table being built: whoever else needs it waits for it instead of building it again
/// (from a solver thread, [`Build::wait`], or from a request's future, [`Build::wait_async`]).
#[derive(Debug, Default)]
pub struct Build {
    done: Mutex<bool>,
    finished: Condvar,
    notify: tokio::sync::Notify,
}

impl Build {
    fn is_done(&self) -> bool {
        *self.done.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Block until the build has ended (built, failed or abandoned).
    pub fn wait(&self) {
        let mut done = self.done.lock().unwrap_or_else(|p| p.into_inner());
        while !*done {
            done = self.finished.wait(done).unwrap_or_else(|p| p.into_inner());
        }
    }

    /// Wait, without holding a thread, until the build has ended.
    pub async fn wait_async(&self) {
        loop {
            let notified = self.notify.notified();
            tokio::pin!(notified);
            // Registered before the check, so an end between the two still wakes this waiter.
            notified.as_mut().enable();
            if self.is_done() {
                return;
            }
            notified.await;
        }
    }

    fn finish(&self) {
        *self.done.lock().unwrap_or_else(|p| p.into_inner()) = true;
        self.finished.notify_all();
        self.notify.notify_waiters();
    }
}

/// The right to build one key's table, given to one caller at a time: dropping it (after
/// [`TableCache::store`], or on failure, or with an abandoned job) lets the key's waiters go.
#[derive(Debug)]
pub struct BuildClaim(Arc<Build>);

impl Drop for BuildClaim {
    fn drop(&mut self) {
        self.0.finish();
    }
}

/// What [`TableCache::lookup`] found for a key.
#[derive(Debug)]
pub enum Lookup<V> {
    /// The table, held.
    Held(Arc<V>),
    /// Another caller is building it: wait for that build, then look again.
    Wait(Arc<Build>),
    /// Nobody is: build it, [`TableCache::store`] it, then drop the claim.
    Build(BuildClaim),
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
            held: Mutex::new(Held {
                tables: ByteLru::new(capacity_bytes),
                building: HashMap::new(),
            }),
        }
    }

    /// The table of `key` if held, else the build of it in progress, else the claim to build
    /// it (one claim per key at a time, so concurrent first queries build a table once).
    pub fn lookup(&self, key: &K) -> Lookup<V> {
        let mut held = self.lock();
        if let Some(t) = held.tables.get(key) {
            return Lookup::Held(t);
        }
        // A build that ended without storing (failed or abandoned) is claimed afresh.
        held.building.retain(|_, b| !b.is_done());
        if let Some(b) = held.building.get(key) {
            return Lookup::Wait(b.clone());
        }
        let build = Arc::new(Build::default());
        held.building.insert(key.clone(), build.clone());
        Lookup::Build(BuildClaim(build))
    }

    /// Keep the built table of `key` (its claim's holder calls this, then drops the claim).
    pub fn store(&self, key: K, table: Arc<V>) {
        let mut held = self.lock();
        held.building.remove(&key);
        held.tables.insert(key, table);
    }

    /// The table of `key`, `build()` on this thread if absent (outside the lock). A table that
    /// another caller is building is waited for, not built again.
    fn get_or_insert_with<E>(
        &self,
        key: &K,
        build: impl FnOnce() -> Result<V, E>,
    ) -> Result<Arc<V>, E> {
        loop {
            match self.lookup(key) {
                Lookup::Held(t) => return Ok(t),
                Lookup::Wait(b) => b.wait(),
                Lookup::Build(claim) => {
                    let built = Arc::new(build()?);
                    self.store(key.clone(), built.clone());
                    drop(claim);
                    return Ok(built);
                }
            }
        }
    }

    /// Whether the table of `key` is held (without touching its place in the LRU order).
    pub fn contains(&self, key: &K) -> bool {
        self.lock().tables.peek(key).is_some()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Held<K, V>> {
        self.held.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// (bytes held, capacity) of the cache, for `/metrics`.
    pub fn usage(&self) -> (usize, usize) {
        let held = self.lock();
        (held.tables.used_bytes(), held.tables.capacity_bytes())
    }

    /// How many tables are held.
    pub fn len(&self) -> usize {
        self.lock().tables.len()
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
        self.get_or_insert_with(key, || build_glide_table(&descent()))
    }

    /// The table of the ad-hoc profile `key`, read off the σ table if absent
    /// ([`build_profile_table`]).
    pub fn get_or_build_profile(
        &self,
        sigma_tables: &SigmaTables,
        key: &TableKey,
        aircraft: &Aircraft,
        model: Model,
        descent: impl FnOnce() -> Descent,
    ) -> Result<Arc<GlideTable>, EnvelopeError> {
        self.get_or_insert_with(key, || {
            build_profile_table(sigma_tables, key, aircraft, model, descent)
        })
    }

    /// Drop every table of `wind` (no wind case has it any more).
    pub fn forget_wind(&self, wind: &WindKey) {
        self.lock().tables.retain(|k| &k.wind != wind);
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
        let Ok(table) = self.get_or_insert_with(key, || {
            Ok::<_, std::convert::Infallible>(build_sigma_table(key, aircraft, model))
        });
        table
    }
}

/// The glide table of `descent` on the standard grid (tens of milliseconds in wind).
pub fn build_glide_table(descent: &Descent) -> Result<GlideTable, EnvelopeError> {
    GlideTable::for_descent(descent, TableGrid::standard())
}

/// The glide table of an ad-hoc profile `key` on the standard grid, its nodes read off the
/// aircraft's σ-normalised table (method §14.18, eq 96; a few milliseconds, the σ table built
/// first if it is not held): `descent()` is the key's descent.
pub fn build_profile_table(
    sigma_tables: &SigmaTables,
    key: &TableKey,
    aircraft: &Aircraft,
    model: Model,
    descent: impl FnOnce() -> Descent,
) -> Result<GlideTable, EnvelopeError> {
    let sigma = sigma_tables.get_or_build(&key.sigma_key(), aircraft, model);
    sigma.glide_table(&descent(), TableGrid::standard())
}

/// The σ-normalised table of `key` for `aircraft` in `model` (a few hundred milliseconds); see
/// [`SigmaTables::get_or_build`].
pub fn build_sigma_table(key: &SigmaKey, aircraft: &Aircraft, model: Model) -> SigmaTable {
    let glide_eas_mps = key.glide_eas_bits.map(f64::from_bits);
    let descent = model.table_descent(aircraft, Wind::Calm, glide_eas_mps);
    let max_wind_mps = MAX_WIND_FRACTION * aircraft.polar.best_glide().v_eas_mps;
    SigmaTable::for_descent(&descent, max_wind_mps)
}

/// Threads building the tables `GET /v1/reach` waits for ([`ensure`]): two, so a burst of new
/// winds is built on both cores, while the async threads keep at least half of the CPU.
pub const TABLE_BUILD_THREADS: usize = 2;

/// Cost of a table build counted against the table-build threads' queue, µs of one core.
pub const TABLE_BUILD_US: u64 = 30_000;

/// Make sure the table of `key` in `owner`'s cache `cache` is held, for a request about to be
/// answered from it: a build in progress is waited for without holding a thread, and a missing
/// table is built by `build` on the table-build threads `builds` (`AppState::table_builds`). So
/// the first queries of a new wind never build it twice, nor wait behind the solver threads'
/// slow queries.
pub async fn ensure<S, K, V>(
    owner: &Arc<S>,
    cache: fn(&S) -> &TableCache<K, V>,
    builds: &ComputePool,
    key: &K,
    build: impl FnOnce() -> Result<V, ApiError> + Send + 'static,
) -> Result<(), ApiError>
where
    S: Send + Sync + 'static,
    K: Clone + Eq + Hash + Send + 'static,
    V: Weigh + Send + Sync + 'static,
{
    loop {
        match cache(owner).lookup(key) {
            Lookup::Held(_) => return Ok(()),
            Lookup::Wait(b) => b.wait_async().await,
            Lookup::Build(claim) => {
                let (owner, key) = (owner.clone(), key.clone());
                return builds
                    .run(TABLE_BUILD_US, move |_| {
                        let table = Arc::new(build()?);
                        cache(&owner).store(key, table);
                        drop(claim);
                        Ok(())
                    })
                    .await;
            }
        }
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

    /// A calm table that takes `ms` to build and counts its builds.
    fn slow_build(builds: &std::sync::atomic::AtomicUsize, ms: u64) -> Descent {
        builds.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        std::thread::sleep(std::time::Duration::from_millis(ms));
        calm_descent()
    }

    #[test]
    fn concurrent_first_uses_build_a_table_once() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let cache = GlideTables::default();
        let builds = AtomicUsize::new(0);
        let tables: Vec<Arc<GlideTable>> = std::thread::scope(|s| {
            let workers: Vec<_> = (0..4)
                .map(|_| s.spawn(|| cache.get_or_build(&key("w"), || slow_build(&builds, 100))))
                .collect();
            workers
                .into_iter()
                .map(|w| w.join().unwrap().unwrap())
                .collect()
        });
        assert_eq!(
            builds.load(Ordering::SeqCst),
            1,
            "the waiters did not build"
        );
        assert!(tables.iter().all(|t| Arc::ptr_eq(t, &tables[0])));
    }

    #[test]
    fn a_failed_or_abandoned_build_lets_the_next_caller_build() {
        let cache = GlideTables::default();
        let Lookup::Build(claim) = cache.lookup(&key("w")) else {
            panic!("nothing was held or building")
        };
        assert!(matches!(cache.lookup(&key("w")), Lookup::Wait(_)));
        drop(claim);
        assert!(matches!(cache.lookup(&key("w")), Lookup::Build(_)));
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn first_queries_wait_for_one_build_on_the_table_build_thread() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        use std::time::Duration;
        let tables = Arc::new(GlideTables::default());
        let builds_pool = Arc::new(ComputePool::with_priority(
            "table-build",
            TABLE_BUILD_THREADS,
            256,
            Duration::from_secs(10),
            0,
        ));
        let builds = Arc::new(AtomicUsize::new(0));
        let waiters: Vec<_> = (0..8)
            .map(|_| {
                let (tables, pool, builds) = (tables.clone(), builds_pool.clone(), builds.clone());
                tokio::spawn(async move {
                    let build = move || {
                        build_glide_table(&slow_build(&builds, 100))
                            .map_err(|e| ApiError::internal_from("glide table", e))
                    };
                    ensure(&tables, |t| t, &pool, &key("p"), build).await
                })
            })
            .collect();
        for w in waiters {
            w.await.unwrap().unwrap();
        }
        assert_eq!(builds.load(Ordering::SeqCst), 1);
        assert!(tables.contains(&key("p")));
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
