//! The one shared state of the HTTP service: configuration, metrics, readiness, and the data the
//! handlers read (catalogue index, aircraft profiles, wind cases).
//!
//! Readers take an `Arc` snapshot under a briefly held lock and work on it lock-free; a writer
//! builds the replacement completely and swaps the `Arc` in one assignment, so no reader ever sees
//! a half-built value.

use super::input::wind_case::WindCase;
use super::middleware::metrics::Metrics;
use crate::aircraft::Aircraft;
use crate::catalogue::{Site, SiteIndex};
use crate::config::Config;
use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, RwLock};
use std::time::Instant;

/// The in-memory catalogue: the R-tree over the sites plus an id lookup; immutable once built.
#[derive(Debug)]
pub struct Catalogue {
    /// The spatial index (owns the sites).
    pub index: SiteIndex,
    by_id: HashMap<String, usize>,
    /// Site indices by upper-case [`Site::ident`], in id order.
    by_ident: HashMap<String, Vec<usize>>,
    /// Lowest site elevation (m AMSL, at most 0): the floor of every range bound.
    pub min_elevation_m: f64,
    generation: u64,
}

impl Catalogue {
    /// Index `sites` (bulk-loaded R-tree, O(n log n)).
    pub fn new(sites: Vec<Site>) -> Self {
        let index = SiteIndex::build(sites);
        let by_id = index
            .sites()
            .iter()
            .enumerate()
            .map(|(i, s)| (s.id.clone(), i))
            .collect();
        let mut by_ident: HashMap<String, Vec<usize>> = HashMap::new();
        for (i, s) in index.sites().iter().enumerate() {
            by_ident
                .entry(s.ident().to_ascii_uppercase())
                .or_default()
                .push(i);
        }
        for hits in by_ident.values_mut() {
            hits.sort_by(|&a, &b| index.sites()[a].id.cmp(&index.sites()[b].id));
        }
        let min_elevation_m = index
            .sites()
            .iter()
            .filter_map(Site::elevation_m)
            .fold(f64::INFINITY, f64::min);
        Catalogue {
            index,
            by_id,
            by_ident,
            min_elevation_m: if min_elevation_m.is_finite() {
                min_elevation_m.min(0.0)
            } else {
                0.0
            },
            generation: 0,
        }
    }

    /// Which snapshot this is: the database's catalogue generation it reflects (0 before the
    /// first load; [`AppState::replace_catalogue`]), the same on every replica of one database.
    /// Derived caches (maps, tiles) are keyed by it, never by the snapshot's address, which the
    /// allocator reuses.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The sites of aerodrome `ident` (ICAO or local code, any case; [`Site::ident`]), by id.
    pub fn with_ident(&self, ident: &str) -> impl Iterator<Item = &Site> {
        self.by_ident
            .get(&ident.to_ascii_uppercase())
            .into_iter()
            .flatten()
            .map(|&i| &self.index.sites()[i])
    }

    /// A site by catalogue id, in O(1).
    pub fn get(&self, id: &str) -> Option<&Site> {
        self.by_id.get(id).map(|&i| &self.index.sites()[i])
    }
}

/// Everything the handlers share; held as `Arc<AppState>` by the router.
#[derive(Debug)]
pub struct AppState {
    /// The resolved configuration.
    pub config: Config,
    /// Request metrics (shared with the recording middleware).
    pub metrics: Arc<Metrics>,
    ready: AtomicBool,
    catalogue: RwLock<Arc<Catalogue>>,
    /// Serialises catalogue writers (database write, then index rebuild and swap).
    pub catalogue_writer: tokio::sync::Mutex<()>,
    /// Serialises wind-case writers (database write, table builds, then the swap), so the
    /// visible case of an id is always the one stored last.
    pub wind_case_writer: tokio::sync::Mutex<()>,
    wind_cases: RwLock<Arc<BTreeMap<String, WindCase>>>,
    aircraft: BTreeMap<String, Arc<Aircraft>>,
    /// Reachable-height maps and rendered tiles (`http::tiles`).
    pub tiles: crate::tiles::serve::service::TileService,
    /// The join points' terrain sweeps shared by terrain-aware tiles (`sweep_cache_bytes`).
    pub sweeps: Arc<crate::tiles::field::sweep_cache::SweepCache>,
    /// Glide-envelope tables per (aircraft, wind case, model), shared by wind-case reach queries
    /// and the tile maps.
    pub glide_tables: super::glide_tables::GlideTables,
    /// σ-normalised tables per (aircraft, model, glide speed), for ad-hoc constant winds
    /// (shared with the thread that builds them at start-up).
    pub sigma_tables: Arc<super::glide_tables::SigmaTables>,
    /// Glide tables of ad-hoc `wind_profile=` queries, apart from the wind cases' own.
    pub profile_tables: super::glide_tables::GlideTables,
    /// The solver threads every route's CPU work runs on (`http::compute`).
    pub compute: super::compute::ComputePool,
    /// The threads that build the glide tables a reach query waits for
    /// (`http::glide_tables::ensure`), at the async threads' priority: a first query of a new
    /// wind must not wait behind the slow queries the solver threads yield to.
    pub table_builds: super::compute::ComputePool,
    /// Where this replica stands against the catalogue database (`http::replica`).
    pub replica: super::replica_status::Replica,
    /// The DEM paths are checked against, if one is configured (`serve --dem`). Its reads are
    /// blocking: handlers use it inside `spawn_blocking`.
    pub terrain: Option<Arc<crate::terrain::DemCache>>,
    /// The live fleet: vehicles' reports, their reach, the event stream (`http::fleet_hub`).
    pub fleet: super::fleet_hub::FleetHub,
}

impl AppState {
    /// A state that is not ready yet (the catalogue loads after the listener is up), with only the
    /// built-in `calm` wind case and the aircraft profiles of `<data_dir>/aircraft/` (a profile
    /// that fails to load is logged and left out).
    pub fn new(config: Config) -> Self {
        let mut aircraft = BTreeMap::new();
        for id in crate::aircraft::available(&config.data_dir) {
            match crate::aircraft::resolve_in(&id, &config.data_dir) {
                Ok(a) => {
                    aircraft.insert(id, Arc::new(a));
                }
                Err(e) => tracing::warn!(aircraft = %id, error = %e, "aircraft profile skipped"),
            }
        }
        let mut cases = BTreeMap::new();
        let calm = WindCase::calm();
        cases.insert(calm.id.clone(), calm);
        AppState {
            glide_tables: super::glide_tables::GlideTables::with_capacity_bytes(
                config.table_cache_bytes,
            ),
            tiles: crate::tiles::serve::service::TileService::new(
                config.map_cache_bytes,
                config.tile_cache_bytes,
            ),
            sweeps: Arc::new(crate::tiles::field::sweep_cache::SweepCache::new(
                config.sweep_cache_bytes,
            )),
            compute: super::compute::ComputePool::new(
                config.compute_threads,
                config.compute_queue,
                std::time::Duration::from_millis(config.request_timeout_ms),
            ),
            table_builds: super::compute::ComputePool::with_priority(
                "table-build",
                super::glide_tables::TABLE_BUILD_THREADS,
                config.compute_queue,
                std::time::Duration::from_millis(config.request_timeout_ms),
                0,
            ),
            fleet: super::fleet_hub::FleetHub::new(&config),
            config,
            metrics: Arc::new(Metrics::default()),
            ready: AtomicBool::new(false),
            catalogue: RwLock::new(Arc::new(Catalogue::new(Vec::new()))),
            catalogue_writer: tokio::sync::Mutex::new(()),
            wind_case_writer: tokio::sync::Mutex::new(()),
            wind_cases: RwLock::new(Arc::new(cases)),
            aircraft,
            sigma_tables: Default::default(),
            profile_tables: super::glide_tables::GlideTables::with_capacity_bytes(
                super::glide_tables::PROFILE_CACHE_BYTES,
            ),
            replica: Default::default(),
            terrain: None,
        }
    }

    /// This state with `dem` as its terrain. `new` never opens `config.dem`: `reachmap serve`
    /// opens it before listening, so a bad DEM stops the start with its reason.
    pub fn with_terrain(mut self, dem: Arc<crate::terrain::DemCache>) -> Self {
        self.terrain = Some(dem);
        self
    }

    /// True once the catalogue is loaded and every endpoint can answer.
    pub fn is_ready(&self) -> bool {
        self.ready.load(Ordering::Acquire)
    }

    /// Mark the service ready (or not).
    pub fn set_ready(&self, ready: bool) {
        self.ready.store(ready, Ordering::Release);
    }

    /// Landing sites in the in-memory index.
    pub fn catalogue_size(&self) -> usize {
        self.catalogue().index.len()
    }

    /// A snapshot of the catalogue; it stays valid (and unchanged) however long it is held.
    pub fn catalogue(&self) -> Arc<Catalogue> {
        self.catalogue
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// An aircraft profile by id.
    pub fn aircraft(&self, id: &str) -> Option<Arc<Aircraft>> {
        self.aircraft.get(id).cloned()
    }

    /// Every loaded aircraft profile, by id.
    pub fn all_aircraft(&self) -> &BTreeMap<String, Arc<Aircraft>> {
        &self.aircraft
    }

    /// Ids of the loaded aircraft profiles, sorted.
    pub fn aircraft_ids(&self) -> Vec<String> {
        self.aircraft.keys().cloned().collect()
    }

    /// Load every site and stored wind case from the configured database, index the sites, swap
    /// the index in, build the `calm` tables and mark the service ready, then build the stored
    /// cases' tables. Blocking (a database connection): call it from `spawn_blocking`. Returns
    /// the site count.
    pub fn load_catalogue(&self) -> Result<usize, crate::catalogue::StoreError> {
        self.load_catalogue_from(&mut *self.config.database().open()?)
    }

    /// [`AppState::load_catalogue`] from an open `store` (a replica's follower loads through its
    /// own connection), the sites and wind cases read in one snapshot with the generation they
    /// are of. Logs how long each phase took: the database reads, the index, the tables readiness
    /// waits for.
    pub fn load_catalogue_from(
        &self,
        store: &mut dyn crate::catalogue::Store,
    ) -> Result<usize, crate::catalogue::StoreError> {
        let started = Instant::now();
        let crate::catalogue::store::Loaded {
            generation,
            sites,
            wind_cases,
        } = store.load_all()?;
        let stored: Vec<WindCase> = wind_cases.into_iter().map(WindCase::from).collect();
        let read = started.elapsed();
        let catalogue = Catalogue::new(sites);
        let n = catalogue.index.len();
        let indexed = started.elapsed();
        self.replace_catalogue(catalogue, generation);
        for case in &stored {
            self.insert_wind_case(case.clone());
        }
        let tables = self.prebuild_tables(&WindCase::calm());
        let built = started.elapsed();
        tracing::info!(
            sites = n,
            wind_cases = stored.len(),
            calm_tables = tables,
            read_s = read.as_secs_f64(),
            index_s = (indexed - read).as_secs_f64(),
            tables_s = (built - indexed).as_secs_f64(),
            "catalogue loaded"
        );
        self.replica.loaded_at(generation);
        self.set_ready(true);
        // Tables of stored cases after readiness: a query that comes first builds its own.
        for case in &stored {
            self.prebuild_tables(case);
        }
        self.prebuild_sigma_tables();
        Ok(n)
    }

    /// Start building every aircraft's σ-normalised table (default model and glide speed),
    /// which serves every ad-hoc constant `wind=`, on one background thread at nice 10 (a few
    /// hundred milliseconds in all; the loader, a replica's catch-up and the requests go on
    /// meanwhile, and an ad-hoc query that comes first builds its own). The thread, if it could
    /// be started.
    pub fn prebuild_sigma_tables(&self) -> Option<std::thread::JoinHandle<()>> {
        use super::glide_tables::SigmaKey;
        use crate::situation::Model;
        let (tables, aircraft) = (self.sigma_tables.clone(), self.aircraft.clone());
        let spawned = std::thread::Builder::new()
            .name("sigma-tables".into())
            .spawn(move || {
                // Behind the request threads: nice 10 (on Linux a thread's own).
                // SAFETY: setpriority reads no memory of ours; a failure leaves the priority.
                unsafe {
                    libc::setpriority(libc::PRIO_PROCESS, libc::gettid() as libc::id_t, 10);
                }
                let model = Model::default();
                for (id, a) in &aircraft {
                    let key = SigmaKey {
                        aircraft: id.clone(),
                        model: model.name(),
                        glide_eas_bits: a.glide_eas_mps.map(f64::to_bits),
                    };
                    tables.get_or_build(&key, a, model);
                }
            });
        spawned
            .inspect_err(|e| tracing::warn!(error = %e, "σ-normalised tables not prebuilt"))
            .ok()
    }

    /// Swap in a completely built catalogue as database generation `generation` (callers apply
    /// generations in order, `http::replica`); readers holding the old snapshot keep it.
    pub fn replace_catalogue(&self, mut next: Catalogue, generation: u64) {
        let mut guard = self.catalogue.write().unwrap_or_else(|p| p.into_inner());
        next.generation = generation;
        *guard = Arc::new(next);
    }

    /// A snapshot of the wind cases.
    pub fn wind_cases(&self) -> Arc<BTreeMap<String, WindCase>> {
        self.wind_cases
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// Build the glide tables of wind case `case` for every aircraft in the default
    /// (`corrected`) model ahead of the first query (milliseconds in still air, tens of
    /// milliseconds per table in wind; about 0.6 MB each), with the profiles' own turns, one
    /// thread per aircraft; tables of its wind that exist are kept. Blocking: call it from
    /// `spawn_blocking`. Returns how many tables were built or found.
    pub fn prebuild_tables(&self, case: &WindCase) -> usize {
        use super::glide_tables::TableKey;
        use crate::situation::Model;
        let Some(wind) = case.wind() else {
            return 0;
        };
        // One thread per aircraft: a creation waits for the slowest table, not for their sum.
        std::thread::scope(|scope| {
            let builds: Vec<_> = self
                .aircraft
                .iter()
                .map(|(id, a)| {
                    let wind = &wind;
                    scope.spawn(move || {
                        // The default model only: `model=paper` tables are built on first use.
                        let model = Model::default();
                        let descent = || model.table_descent(a, wind.wind(), a.glide_eas_mps);
                        let key = TableKey {
                            aircraft: id.clone(),
                            wind: case.wind_key(),
                            model: model.name(),
                            glide_eas_bits: a.glide_eas_mps.map(f64::to_bits),
                        };
                        let built = self.glide_tables.get_or_build(&key, descent);
                        if let Err(e) = &built {
                            tracing::warn!(aircraft = %id, wind_case = %case.id, error = %e, "glide table not built");
                        }
                        built.is_ok()
                    })
                })
                .collect();
            builds
                .into_iter()
                .map(|b| b.join().unwrap_or(false))
                .filter(|&built| built)
                .count()
        })
    }

    /// Remove wind case `id` and everything derived from it (its maps and tiles, and its wind's
    /// glide tables unless another case has that wind); `false` if there was none.
    pub fn remove_wind_case(&self, id: &str) -> bool {
        self.swap_wind_case(id, None).is_some()
    }

    /// Put `case` in place of the visible case of its id (adding it if there is none) and drop
    /// what was derived from the one it replaces: its maps and tiles, and its wind's glide tables
    /// unless another case has that wind. Build the new case's tables first
    /// ([`Self::prebuild_tables`]) so that no query pays a build.
    pub fn replace_wind_case(&self, case: WindCase) {
        let id = case.id.clone();
        self.swap_wind_case(&id, Some(case));
    }

    /// Set (or with `None` remove) the visible case `id`, then forget what the old one had
    /// alone; returns the old one.
    fn swap_wind_case(&self, id: &str, case: Option<WindCase>) -> Option<WindCase> {
        let (old, next) = {
            let mut guard = self.wind_cases.write().unwrap_or_else(|p| p.into_inner());
            let mut next = (**guard).clone();
            let old = match case {
                Some(c) => next.insert(id.to_string(), c),
                None => next.remove(id),
            };
            let next = Arc::new(next);
            *guard = next.clone();
            (old, next)
        };
        self.tiles.forget_wind_case(id);
        if let Some(old) = &old {
            let wind = old.wind_key();
            if !next.values().any(|c| c.wind_key() == wind) {
                self.glide_tables.forget_wind(&wind);
            }
        }
        old
    }

    /// Add a wind case, dropping the maps and tiles still derived from an earlier case of its
    /// id; `false` (and no change) if the id is taken.
    pub fn insert_wind_case(&self, case: WindCase) -> bool {
        let mut guard = self.wind_cases.write().unwrap_or_else(|p| p.into_inner());
        if guard.contains_key(&case.id) {
            return false;
        }
        let id = case.id.clone();
        let mut next = (**guard).clone();
        next.insert(id.clone(), case);
        *guard = Arc::new(next);
        drop(guard);
        // Nothing of an earlier case of this id (deleted, or a map that outlived it) is kept.
        self.tiles.forget_wind_case(&id);
        true
    }
}
