//! Following the catalogue database, so several `reachmap serve` replicas on one PostgreSQL
//! database answer from the same catalogue (a single SQLite server follows its file the same way,
//! e.g. a `reachmap import` run next to it).
//!
//! Every committed write bumps the database's catalogue generation and logs what it changed
//! ([`crate::catalogue::store`]). A follower thread per replica `LISTEN`s for the commits'
//! notifications (PostgreSQL) and also reads the generation every `db_poll_ms` (notifications are
//! not durable: one sent while the replica was disconnected is lost). When the database is ahead,
//! [`catch_up`] reads, in one snapshot, only the sites and wind cases that changed (everything
//! after an import, or when the change log, which keeps the last
//! [`CHANGE_LOG_GENERATIONS`](crate::catalogue::store::CHANGE_LOG_GENERATIONS), no longer
//! reaches back to this replica's generation),
//! rebuilds the index off the request path and swaps it in atomically, labelled with the
//! database generation, so every replica's map and tile caches use the same keys. A write through
//! this replica catches up before it answers, so its own answer already reflects it.
//!
//! Readiness (`/readyz`) is false until the first load and while the database cannot be read; it
//! turns true again only after a catch-up. Reads keep being answered from the last catalogue in
//! memory while the database is away (writes fail with 503); `/metrics` shows how far behind.

use std::collections::BTreeSet;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::input::wind_case::WindCase;
use super::state::{AppState, Catalogue};
use crate::catalogue::pg_store::PgStore;
use crate::catalogue::sql::CHANNEL;
use crate::catalogue::store::{CatchUp, CatchUpRows};
use crate::catalogue::{Database, Site, Store, StoreError};

/// Bring the in-memory catalogue and wind cases up to the database's generation: read, in one
/// snapshot, the rows the generations since [`Replica::applied`](super::replica_status::Replica::applied) changed (everything after an
/// import, or when the change log no longer reaches back that far), rebuild and swap. Blocking
/// (database reads, the index build): call it from a blocking thread. Returns the generation
/// now applied.
pub fn catch_up(state: &Arc<AppState>, store: &mut dyn Store) -> Result<u64, StoreError> {
    let replica = &state.replica;
    let _apply = replica.apply.lock().unwrap_or_else(|p| p.into_inner());
    let applied = replica.applied();
    let CatchUp { generation, rows } = store.catch_up(applied)?;
    replica.saw(generation);
    if generation <= applied {
        return Ok(applied);
    }
    match rows {
        CatchUpRows::All { sites, wind_cases } => {
            state.replace_catalogue(Catalogue::new(sites), generation);
            let stored: Vec<WindCase> = wind_cases.into_iter().map(WindCase::from).collect();
            let ids: BTreeSet<String> = stored.iter().map(|c| c.id.clone()).collect();
            for case in stored {
                show_wind_case(state, case);
            }
            for id in state.wind_cases().keys() {
                if id != super::input::wind_case::CALM && !ids.contains(id) {
                    state.remove_wind_case(id);
                }
            }
        }
        CatchUpRows::Changed { sites, wind_cases } => {
            if !sites.is_empty() {
                let mut all: Vec<Site> = state.catalogue().index.sites().to_vec();
                for (id, row) in sites {
                    all.retain(|s| s.id != id);
                    all.extend(row);
                }
                state.replace_catalogue(Catalogue::new(all), generation);
            }
            for (id, row) in wind_cases {
                match row {
                    Some(record) => show_wind_case(state, WindCase::from(record)),
                    None => {
                        state.remove_wind_case(&id);
                    }
                }
            }
        }
    }
    replica.loaded_at(generation);
    Ok(generation)
}

/// Make `case` the visible wind case of its id unless it already is (this replica's own write),
/// then build its tables on a thread of their own (a query that comes first builds its own), so
/// the follower is free for the next change.
fn show_wind_case(state: &Arc<AppState>, case: WindCase) {
    if state.wind_cases().get(&case.id) == Some(&case) {
        return;
    }
    state.replace_wind_case(case.clone());
    let building = state.clone();
    let spawned = std::thread::Builder::new()
        .name("wind-tables".into())
        .spawn(move || building.prebuild_tables(&case));
    if let Err(e) = spawned {
        tracing::warn!(error = %e, "glide tables not prebuilt");
    }
}

/// Start the follower thread: load the catalogue, then keep up with the database until the
/// process ends (see the module docs). Connection failures are logged once per outage, make the
/// replica not ready ([`Replica::ready`](super::replica_status::Replica::ready)), and are retried every `db_poll_ms` (at most every
/// second).
pub fn spawn_follower(state: Arc<AppState>) -> std::io::Result<std::thread::JoinHandle<()>> {
    std::thread::Builder::new()
        .name("catalogue-follower".into())
        .spawn(move || {
            let poll = Duration::from_millis(state.config.db_poll_ms);
            let retry = poll.min(Duration::from_secs(1));
            loop {
                let e = follow(&state, poll);
                if state.replica.connected.swap(false, Ordering::AcqRel) {
                    tracing::error!(error = %e, "catalogue database lost; not ready until it is back and caught up");
                }
                std::thread::sleep(retry);
            }
        })
}

/// Load (the first time), then catch up on every notification and poll, until the database
/// fails; the failure.
fn follow(state: &Arc<AppState>, poll: Duration) -> StoreError {
    let database = state.config.database();
    let result = (|| -> Result<std::convert::Infallible, StoreError> {
        let started = Instant::now();
        let mut store = database.open()?;
        let mut listener = match &database {
            Database::Postgres(url) => {
                let mut client = PgStore::client(url)?;
                client.batch_execute(&format!("LISTEN {CHANNEL}"))?;
                Some(client)
            }
            Database::Sqlite(_) => None,
        };
        if !state.replica.loaded.load(Ordering::Acquire) {
            let connected = started.elapsed();
            let n = state.load_catalogue_from(&mut *store)?;
            tracing::info!(
                sites = n,
                generation = state.replica.applied(),
                connect_s = connected.as_secs_f64(),
                seconds = started.elapsed().as_secs_f64(),
                "ready"
            );
        }
        loop {
            catch_up(state, &mut *store)?;
            if !state.replica.connected.swap(true, Ordering::AcqRel) {
                tracing::info!(
                    generation = state.replica.applied(),
                    "catalogue database back; caught up, ready"
                );
            }
            match listener.as_mut() {
                Some(client) => wait_for_notification(client, poll)?,
                None => std::thread::sleep(poll),
            }
        }
    })();
    match result {
        Err(e) => e,
        Ok(never) => match never {},
    }
}

/// Block until a notification arrives or `poll` passes; drain any others that came with it.
fn wait_for_notification(client: &mut postgres::Client, poll: Duration) -> Result<(), StoreError> {
    use postgres::fallible_iterator::FallibleIterator;
    {
        let mut notifications = client.notifications();
        notifications.timeout_iter(poll).next()?;
        notifications.iter().count()?;
    }
    if client.is_closed() {
        return Err(StoreError::Postgres("the LISTEN connection closed".into()));
    }
    Ok(())
}
