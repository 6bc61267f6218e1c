//! Persistent storage of the catalogue behind the [`Store`] trait, on SQLite ([`SqliteStore`],
//! rusqlite on the system libsqlite3, the embedded default) or PostgreSQL
//! ([`super::pg_store::PgStore`]), chosen by [`Database`]. One migration history (`/migrations`,
//! embedded, applied by refinery whenever a store is opened) serves both.
//!
//! The SQL is written once, in SQLite's spelling, and every statement runs on both backends
//! through the small [`Sql`] trait (`sql.rs`). The dialect differences are few and explicit: placeholders
//! `?N` become `$N` on PostgreSQL, and in the migrations `REAL` (8 bytes in SQLite, 4 in
//! PostgreSQL) becomes `DOUBLE PRECISION` ([`postgres_dialect`](super::sql::postgres_dialect)); booleans are `INTEGER` 0/1 in
//! both. Every write also bumps the catalogue generation (`migrations/V3__catalogue_generation.sql`)
//! in its own transaction and logs what it changed, which is how replicas follow one database
//! ([`Store::changes_since`]); on PostgreSQL the commit also sends a `NOTIFY` on [`CHANNEL`](super::sql::CHANNEL).
//!
//! Concurrency: a store owns one connection (`Send`, not `Sync`). From async code, open one per
//! `tokio::task::spawn_blocking` call ([`Database::open`] is cheap once the schema is migrated).
//! SQLite runs in WAL mode with a busy timeout, so readers do not block on an import in another
//! process; writers take the write lock when they begin (`BEGIN IMMEDIATE`). On PostgreSQL the
//! generation row's lock serialises writers.

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{Connection, TransactionBehavior};

use super::site::{Directions, Elevation, Site, SiteEnd, SiteKind, SurfaceClass};
use super::sql::{
    backend_sql, migrate, migrations, redact_password, Backend, Columns, Dialect, Param, Sql,
    StoreError, Tx, Value, Values,
};
use super::wind_case_store::{self, WindCaseInsert, WindCaseRecord};
use crate::geodesy::LatLon;

/// How many generations the change log keeps (every write deletes the entries older than that):
/// a replica further behind reloads everything ([`CatchUpRows::All`]).
pub const CHANGE_LOG_GENERATIONS: u64 = 1000;

/// What an upsert did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Upsert {
    /// A new site was added.
    Inserted,
    /// An existing site with the same (source, source id) was replaced in place.
    Updated,
}

/// What one catalogue generation changed ([`Store::changes_since`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Changed {
    /// The site of this id was written or deleted.
    Site(String),
    /// The wind case of this id was written or deleted.
    WindCase(String),
    /// Anything may have changed (an import): reload everything.
    All,
}

/// The whole catalogue at one generation, read in one snapshot ([`Store::load_all`]).
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The generation the rows are of.
    pub generation: u64,
    /// Every site, by id.
    pub sites: Vec<Site>,
    /// Every wind case, by id.
    pub wind_cases: Vec<WindCaseRecord>,
}

/// What a replica at some generation must apply to reach [`CatchUp::generation`], read in one
/// snapshot ([`Store::catch_up`]).
#[derive(Debug, Clone)]
pub struct CatchUp {
    /// The database's generation in the snapshot (the caller's own when nothing is newer).
    pub generation: u64,
    /// The rows to apply.
    pub rows: CatchUpRows,
}

/// The rows of a [`CatchUp`].
#[derive(Debug, Clone)]
pub enum CatchUpRows {
    /// Every site and wind case: an import was among the changes, or the change log no longer
    /// reaches back to the caller's generation (it keeps [`CHANGE_LOG_GENERATIONS`]).
    All {
        /// Every site, by id.
        sites: Vec<Site>,
        /// Every wind case, by id.
        wind_cases: Vec<WindCaseRecord>,
    },
    /// The ids that changed, each with its current row (`None`: deleted); none when the caller
    /// is up to date.
    Changed {
        /// Changed sites.
        sites: Vec<(String, Option<Site>)>,
        /// Changed wind cases.
        wind_cases: Vec<(String, Option<WindCaseRecord>)>,
    },
}

/// One import in progress: every upsert goes into one transaction, committed at the end (one
/// generation for the whole import). Dropping it without [`ImportTx::commit`] rolls everything
/// back. The transaction takes the write lock when it begins, so a second writer waits instead
/// of failing with "database is locked" when its read would have to become a write.
pub trait ImportTx {
    /// Insert the site, or update the one with the same (source, source id).
    fn upsert(&mut self, site: &Site) -> Result<Upsert, StoreError>;
    /// Commit the whole import.
    fn commit(self: Box<Self>) -> Result<(), StoreError>;
}

/// A catalogue store: sites, wind cases and the generation they are at. Implemented once for
/// every [`Backend`] (SQLite and PostgreSQL).
pub trait Store: Send {
    /// Start an import transaction.
    fn begin_import(&mut self) -> Result<Box<dyn ImportTx + '_>, StoreError>;
    /// Every site, ordered by id (to build the in-memory index at start-up).
    fn all_sites(&mut self) -> Result<Vec<Site>, StoreError>;
    /// One site by catalogue id.
    fn site(&mut self, id: &str) -> Result<Option<Site>, StoreError>;
    /// Number of sites.
    fn count(&mut self) -> Result<usize, StoreError>;
    /// Add `site` unless its id or (source, source id) is taken, atomically; `false` (and nothing
    /// written) when it is.
    fn create(&mut self, site: &Site) -> Result<bool, StoreError>;
    /// Insert `site`, or replace the one with its (source, source id), in one transaction.
    fn upsert(&mut self, site: &Site) -> Result<Upsert, StoreError>;
    /// Remove one site by catalogue id; `false` when there was none.
    fn delete(&mut self, id: &str) -> Result<bool, StoreError>;
    /// Store a new wind case unless the id exists or `max_cases` are stored; of concurrent
    /// creators of one id exactly one succeeds and the count never passes `max_cases`.
    fn insert_wind_case(
        &mut self,
        case: &WindCaseRecord,
        max_cases: usize,
    ) -> Result<WindCaseInsert, StoreError>;
    /// Store `case`, replacing the stored case of its id (its knots too) or adding it unless
    /// `max_cases` are stored: [`WindCaseInsert::Exists`] means it replaced one.
    fn replace_wind_case(
        &mut self,
        case: &WindCaseRecord,
        max_cases: usize,
    ) -> Result<WindCaseInsert, StoreError>;
    /// Delete a wind case and its knots; `false` if there was none.
    fn delete_wind_case(&mut self, id: &str) -> Result<bool, StoreError>;
    /// Every stored wind case, by id, with its knots in ascending altitude.
    fn wind_cases(&mut self) -> Result<Vec<WindCaseRecord>, StoreError>;
    /// One stored wind case by id.
    fn wind_case(&mut self, id: &str) -> Result<Option<WindCaseRecord>, StoreError>;
    /// The catalogue generation: how many writes have been committed (0 for a new database).
    fn generation(&mut self) -> Result<u64, StoreError>;
    /// What every generation after `generation` changed, oldest first, with the generation it
    /// made. Read in the same snapshot as the ids' current rows only if the caller holds no
    /// transaction, so a caller applies the changes and then records the last generation seen.
    fn changes_since(&mut self, generation: u64) -> Result<Vec<(u64, Changed)>, StoreError>;
    /// Everything a replica at `generation` must apply, read in one snapshot (a read-only
    /// REPEATABLE READ transaction on PostgreSQL, one read transaction on SQLite): the rows are
    /// exactly those of the generation returned, never of a write committed meanwhile.
    fn catch_up(&mut self, generation: u64) -> Result<CatchUp, StoreError>;
    /// Every site and wind case and the generation they are of, read in one snapshot (as
    /// [`Store::catch_up`]): what a replica loads at start-up.
    fn load_all(&mut self) -> Result<Loaded, StoreError>;
}

/// Where the catalogue lives, from the `--db` setting: a `postgres://` or `postgresql://` URL is
/// a PostgreSQL server, anything else a SQLite file.
#[derive(Clone, PartialEq, Eq)]
pub enum Database {
    /// A SQLite file (created with its parent directory when missing).
    Sqlite(PathBuf),
    /// A PostgreSQL connection URL (`postgres://user:password@host:port/dbname`).
    Postgres(String),
}

impl Database {
    /// Interpret a `--db` / `REACHMAP_DB` / `db_path` value.
    pub fn from_setting(value: &Path) -> Self {
        match value.to_str() {
            Some(url) if url.starts_with("postgres://") || url.starts_with("postgresql://") => {
                Database::Postgres(url.to_string())
            }
            _ => Database::Sqlite(value.to_path_buf()),
        }
    }

    /// Open the store, applying pending migrations (a connection per call on PostgreSQL, with a
    /// 5 s connect timeout).
    pub fn open(&self) -> Result<Box<dyn Store>, StoreError> {
        Ok(match self {
            Database::Sqlite(path) => Box::new(SqliteStore::open(path)?),
            Database::Postgres(url) => Box::new(super::pg_store::PgStore::connect(url)?),
        })
    }

    /// Whether this is a PostgreSQL server (which replicas can share and be notified by).
    pub fn is_postgres(&self) -> bool {
        matches!(self, Database::Postgres(_))
    }
}

/// The file path, or the URL with its password replaced by `***` (safe to log and print).
impl fmt::Display for Database {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Database::Sqlite(path) => write!(f, "{}", path.display()),
            Database::Postgres(url) => f.write_str(&redact_password(url)),
        }
    }
}

impl fmt::Debug for Database {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Database({self})")
    }
}

/// Bump the generation inside `tx`, log `changed` under it (dropping the log's entries older than
/// [`CHANGE_LOG_GENERATIONS`]) and notify; the new generation.
fn bump(tx: &mut dyn Sql, changed: &Changed) -> Result<u64, StoreError> {
    let rows = tx.rows(
        "UPDATE catalogue_generation SET generation = generation + 1 WHERE singleton = 1 \
         RETURNING generation",
        &[],
    )?;
    let generation = rows
        .first()
        .map(|r| r.int(0))
        .transpose()?
        .and_then(|g| u64::try_from(g).ok())
        .ok_or_else(|| StoreError::Corrupt {
            entity: "generation",
            id: "1".into(),
            column: "generation",
            value: "no row".into(),
        })?;
    let (entity, id) = match changed {
        Changed::Site(id) => ("site", id.as_str()),
        Changed::WindCase(id) => ("wind_case", id.as_str()),
        Changed::All => ("all", ""),
    };
    tx.execute(
        "INSERT INTO catalogue_changes (generation, entity, id) VALUES (?1, ?2, ?3)",
        &[
            Param::Int(generation as i64),
            Param::Text(entity.into()),
            Param::Text(id.into()),
        ],
    )?;
    tx.execute(
        "DELETE FROM catalogue_changes WHERE generation <= ?1",
        &[Param::Int(
            generation.saturating_sub(CHANGE_LOG_GENERATIONS) as i64,
        )],
    )?;
    tx.notify(generation)?;
    Ok(generation)
}

/// Run `write` in a transaction that also bumps the generation with `changed`, committing only
/// when `write` says it changed something (`Ok((true, _))`).
fn write_tx<B: Backend + ?Sized, T>(
    backend: &mut B,
    changed: Changed,
    write: impl FnOnce(&mut dyn Sql) -> Result<(bool, T), StoreError>,
) -> Result<T, StoreError> {
    let mut tx = backend.begin()?;
    let (wrote, out) = write(&mut *tx)?;
    if wrote {
        bump(&mut *tx, &changed)?;
        tx.commit()?;
    }
    Ok(out)
}

const COLUMNS: &str = "id, source, source_id, name, kind, \
    end1_ident, end1_lat_deg, end1_lon_deg, end1_elev_catalogue_m, end1_elev_dem_m, \
    end2_ident, end2_lat_deg, end2_lon_deg, end2_elev_catalogue_m, end2_elev_dem_m, \
    length_m, width_m, surface_class, surface_raw, lighted, closed, directions, approximate, \
    polygon_json, aim_lat_deg, aim_lon_deg";

/// `INSERT INTO sites (every column) VALUES (?1 ..= ?26)`, the statement [`site_params`] fills.
macro_rules! insert_site {
    () => {
        "INSERT INTO sites (id, source, source_id, name, kind, \
    end1_ident, end1_lat_deg, end1_lon_deg, end1_elev_catalogue_m, end1_elev_dem_m, \
    end2_ident, end2_lat_deg, end2_lon_deg, end2_elev_catalogue_m, end2_elev_dem_m, \
    length_m, width_m, surface_class, surface_raw, lighted, closed, directions, approximate, \
    polygon_json, aim_lat_deg, aim_lon_deg) \
    VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, \
    ?20, ?21, ?22, ?23, ?24, ?25, ?26)"
    };
}

const UPSERT: &str = concat!(
    insert_site!(),
    " ON CONFLICT (source, source_id) DO UPDATE SET id = excluded.id, name = excluded.name, \
    kind = excluded.kind, end1_ident = excluded.end1_ident, end1_lat_deg = excluded.end1_lat_deg, \
    end1_lon_deg = excluded.end1_lon_deg, end1_elev_catalogue_m = excluded.end1_elev_catalogue_m, \
    end1_elev_dem_m = excluded.end1_elev_dem_m, end2_ident = excluded.end2_ident, \
    end2_lat_deg = excluded.end2_lat_deg, end2_lon_deg = excluded.end2_lon_deg, \
    end2_elev_catalogue_m = excluded.end2_elev_catalogue_m, \
    end2_elev_dem_m = excluded.end2_elev_dem_m, length_m = excluded.length_m, \
    width_m = excluded.width_m, surface_class = excluded.surface_class, \
    surface_raw = excluded.surface_raw, lighted = excluded.lighted, closed = excluded.closed, \
    directions = excluded.directions, approximate = excluded.approximate, \
    polygon_json = excluded.polygon_json, aim_lat_deg = excluded.aim_lat_deg, \
    aim_lon_deg = excluded.aim_lon_deg"
);

/// Insert only when no site has the id or the (source, source id): the existence check and the
/// write are one statement, so concurrent creators cannot both succeed.
const INSERT_IF_ABSENT: &str = concat!(insert_site!(), " ON CONFLICT DO NOTHING");

/// `site`'s columns in [`insert_site!`] order.
fn site_params(site: &Site) -> Vec<Param> {
    let aim = site.aiming_point();
    let polygon = site.polygon.as_ref().map(|ring| {
        serde_json::Value::from(
            ring.iter()
                .map(|p| vec![p.lon_deg, p.lat_deg])
                .collect::<Vec<_>>(),
        )
        .to_string()
    });
    let [a, b] = &site.ends;
    let end = |e: &SiteEnd| {
        [
            Param::Text(e.ident.clone()),
            Param::Real(e.position.lat_deg),
            Param::Real(e.position.lon_deg),
            Param::OptReal(e.elevation.catalogue_m),
            Param::OptReal(e.elevation.dem_m),
        ]
    };
    let mut params = vec![
        Param::Text(site.id.clone()),
        Param::Text(site.source.clone()),
        Param::Text(site.source_id.clone()),
        Param::Text(site.name.clone()),
        Param::Text(site.kind.as_str().into()),
    ];
    params.extend(end(a));
    params.extend(end(b));
    params.extend([
        Param::OptReal(site.length_m),
        Param::OptReal(site.width_m),
        Param::Text(site.surface.as_str().into()),
        Param::OptText(site.surface_raw.clone()),
        Param::Flag(site.lighted),
        Param::Flag(site.closed),
        Param::Text(site.directions.as_str().into()),
        Param::Flag(site.approximate),
        Param::OptText(polygon),
        Param::Real(aim.lat_deg),
        Param::Real(aim.lon_deg),
    ]);
    params
}

/// Insert or update `site` inside a transaction.
fn upsert_site(tx: &mut dyn Sql, site: &Site) -> Result<Upsert, StoreError> {
    let exists = !tx
        .rows(
            "SELECT 1 FROM sites WHERE source = ?1 AND source_id = ?2",
            &[
                Param::Text(site.source.clone()),
                Param::Text(site.source_id.clone()),
            ],
        )?
        .is_empty();
    tx.execute(UPSERT, &site_params(site))?;
    Ok(if exists {
        Upsert::Updated
    } else {
        Upsert::Inserted
    })
}

/// An import on any backend: one transaction, one generation (`all`) at commit.
struct Import<'c> {
    tx: Box<dyn Tx + 'c>,
}

impl ImportTx for Import<'_> {
    fn upsert(&mut self, site: &Site) -> Result<Upsert, StoreError> {
        upsert_site(&mut *self.tx, site)
    }

    fn commit(mut self: Box<Self>) -> Result<(), StoreError> {
        bump(&mut *self.tx, &Changed::All)?;
        self.tx.commit()
    }
}

impl<B: Backend> Store for B {
    fn begin_import(&mut self) -> Result<Box<dyn ImportTx + '_>, StoreError> {
        Ok(Box::new(Import { tx: self.begin()? }))
    }

    fn all_sites(&mut self) -> Result<Vec<Site>, StoreError> {
        read_all_sites(self.conn())
    }

    fn site(&mut self, id: &str) -> Result<Option<Site>, StoreError> {
        read_site(self.conn(), id)
    }

    fn count(&mut self) -> Result<usize, StoreError> {
        let rows = self.conn().rows("SELECT COUNT(*) FROM sites", &[])?;
        let n = rows.first().map(|r| r.int(0)).transpose()?.unwrap_or(0);
        Ok(usize::try_from(n).unwrap_or(0))
    }

    fn create(&mut self, site: &Site) -> Result<bool, StoreError> {
        write_tx(self, Changed::Site(site.id.clone()), |tx| {
            let created = tx.execute(INSERT_IF_ABSENT, &site_params(site))? > 0;
            Ok((created, created))
        })
    }

    fn upsert(&mut self, site: &Site) -> Result<Upsert, StoreError> {
        // An upsert may change the id of the (source, source id) it replaces: both ids change.
        let previous = self
            .conn()
            .rows(
                "SELECT id FROM sites WHERE source = ?1 AND source_id = ?2",
                &[
                    Param::Text(site.source.clone()),
                    Param::Text(site.source_id.clone()),
                ],
            )?
            .first()
            .map(|r| r.text(0))
            .transpose()?;
        let changed = match previous {
            Some(old) if old != site.id => Changed::All,
            _ => Changed::Site(site.id.clone()),
        };
        write_tx(self, changed, |tx| Ok((true, upsert_site(tx, site)?)))
    }

    fn delete(&mut self, id: &str) -> Result<bool, StoreError> {
        write_tx(self, Changed::Site(id.into()), |tx| {
            let deleted =
                tx.execute("DELETE FROM sites WHERE id = ?1", &[Param::Text(id.into())])? > 0;
            Ok((deleted, deleted))
        })
    }

    fn insert_wind_case(
        &mut self,
        case: &WindCaseRecord,
        max_cases: usize,
    ) -> Result<WindCaseInsert, StoreError> {
        write_tx(self, Changed::WindCase(case.id.clone()), |tx| {
            let done = wind_case_store::insert(tx, case, max_cases, false)?;
            Ok((
                done != WindCaseInsert::Full && done != WindCaseInsert::Exists,
                done,
            ))
        })
    }

    fn replace_wind_case(
        &mut self,
        case: &WindCaseRecord,
        max_cases: usize,
    ) -> Result<WindCaseInsert, StoreError> {
        write_tx(self, Changed::WindCase(case.id.clone()), |tx| {
            let done = wind_case_store::insert(tx, case, max_cases, true)?;
            Ok((done != WindCaseInsert::Full, done))
        })
    }

    fn delete_wind_case(&mut self, id: &str) -> Result<bool, StoreError> {
        write_tx(self, Changed::WindCase(id.into()), |tx| {
            let deleted = wind_case_store::delete(tx, id)?;
            Ok((deleted, deleted))
        })
    }

    fn wind_cases(&mut self) -> Result<Vec<WindCaseRecord>, StoreError> {
        wind_case_store::load(self.conn(), None)
    }

    fn wind_case(&mut self, id: &str) -> Result<Option<WindCaseRecord>, StoreError> {
        Ok(wind_case_store::load(self.conn(), Some(id))?.pop())
    }

    fn generation(&mut self) -> Result<u64, StoreError> {
        read_generation(self.conn())
    }

    fn changes_since(&mut self, generation: u64) -> Result<Vec<(u64, Changed)>, StoreError> {
        read_changes(self.conn(), generation)
    }

    fn catch_up(&mut self, generation: u64) -> Result<CatchUp, StoreError> {
        let mut tx = self.snapshot()?;
        let caught_up = catch_up_in(&mut *tx, generation)?;
        tx.commit()?;
        Ok(caught_up)
    }

    fn load_all(&mut self) -> Result<Loaded, StoreError> {
        let mut tx = self.snapshot()?;
        let loaded = Loaded {
            generation: read_generation(&mut *tx)?,
            sites: read_all_sites(&mut *tx)?,
            wind_cases: wind_case_store::load(&mut *tx, None)?,
        };
        tx.commit()?;
        Ok(loaded)
    }
}

/// [`Store::catch_up`] inside the snapshot `sql`.
fn catch_up_in(sql: &mut dyn Sql, since: u64) -> Result<CatchUp, StoreError> {
    let generation = read_generation(sql)?;
    let nothing = CatchUpRows::Changed {
        sites: Vec::new(),
        wind_cases: Vec::new(),
    };
    if generation <= since {
        return Ok(CatchUp {
            generation: since,
            rows: nothing,
        });
    }
    let log = read_changes(sql, since)?;
    // One log row per generation: fewer than the generations since means the log was pruned.
    let complete = log.len() as u64 == generation - since;
    let rows = if !complete || log.iter().any(|(_, c)| *c == Changed::All) {
        CatchUpRows::All {
            sites: read_all_sites(sql)?,
            wind_cases: wind_case_store::load(sql, None)?,
        }
    } else {
        let mut site_ids = std::collections::BTreeSet::new();
        let mut case_ids = std::collections::BTreeSet::new();
        for (_, changed) in log {
            match changed {
                Changed::Site(id) => site_ids.insert(id),
                Changed::WindCase(id) => case_ids.insert(id),
                Changed::All => false,
            };
        }
        let mut sites = Vec::new();
        for id in site_ids {
            let row = read_site(sql, &id)?;
            sites.push((id, row));
        }
        let mut wind_cases = Vec::new();
        for id in case_ids {
            let row = wind_case_store::load(sql, Some(&id))?.pop();
            wind_cases.push((id, row));
        }
        CatchUpRows::Changed { sites, wind_cases }
    };
    Ok(CatchUp { generation, rows })
}

fn read_all_sites(sql: &mut dyn Sql) -> Result<Vec<Site>, StoreError> {
    sql.rows(&format!("SELECT {COLUMNS} FROM sites ORDER BY id"), &[])?
        .iter()
        .map(|r| site_from_row(r))
        .collect()
}

fn read_site(sql: &mut dyn Sql, id: &str) -> Result<Option<Site>, StoreError> {
    sql.rows(
        &format!("SELECT {COLUMNS} FROM sites WHERE id = ?1"),
        &[Param::Text(id.into())],
    )?
    .first()
    .map(|r| site_from_row(r))
    .transpose()
}

fn read_generation(sql: &mut dyn Sql) -> Result<u64, StoreError> {
    let rows = sql.rows(
        "SELECT generation FROM catalogue_generation WHERE singleton = 1",
        &[],
    )?;
    let g = rows.first().map(|r| r.int(0)).transpose()?.unwrap_or(0);
    Ok(u64::try_from(g).unwrap_or(0))
}

fn read_changes(sql: &mut dyn Sql, since: u64) -> Result<Vec<(u64, Changed)>, StoreError> {
    let since = i64::try_from(since).unwrap_or(i64::MAX);
    sql.rows(
        "SELECT generation, entity, id FROM catalogue_changes WHERE generation > ?1 \
         ORDER BY generation",
        &[Param::Int(since)],
    )?
    .iter()
    .map(|r| {
        let g = u64::try_from(r.int(0)?).unwrap_or(0);
        let (entity, id) = (r.text(1)?, r.text(2)?);
        let changed = match entity.as_str() {
            "site" => Changed::Site(id),
            "wind_case" => Changed::WindCase(id),
            "all" => Changed::All,
            _ => {
                return Err(StoreError::Corrupt {
                    entity: "generation",
                    id: g.to_string(),
                    column: "entity",
                    value: entity,
                })
            }
        };
        Ok((g, changed))
    })
    .collect()
}

/// A stored row as a [`Site`], its enum and polygon columns validated.
fn site_from_row(r: &[Value]) -> Result<Site, StoreError> {
    let id = r.text(0)?;
    let corrupt = |column, value: String| StoreError::Corrupt {
        entity: "site",
        id: id.clone(),
        column,
        value,
    };
    let end = |o: usize| -> Result<SiteEnd, StoreError> {
        Ok(SiteEnd {
            ident: r.text(o)?,
            position: LatLon::new(r.real(o + 1)?, r.real(o + 2)?),
            elevation: Elevation {
                catalogue_m: r.opt_real(o + 3)?,
                dem_m: r.opt_real(o + 4)?,
            },
        })
    };
    let kind = r.text(4)?;
    let surface = r.text(17)?;
    let directions = r.text(21)?;
    let polygon = r
        .opt_text(23)?
        .map(|text| {
            serde_json::from_str::<Vec<[f64; 2]>>(&text)
                .map(|ring| ring.iter().map(|p| LatLon::new(p[1], p[0])).collect())
                .map_err(|_| corrupt("polygon_json", text.clone()))
        })
        .transpose()?;
    Ok(Site {
        kind: SiteKind::parse(&kind).ok_or_else(|| corrupt("kind", kind.clone()))?,
        surface: SurfaceClass::parse(&surface)
            .ok_or_else(|| corrupt("surface_class", surface.clone()))?,
        directions: Directions::parse(&directions)
            .ok_or_else(|| corrupt("directions", directions.clone()))?,
        source: r.text(1)?,
        source_id: r.text(2)?,
        name: r.text(3)?,
        ends: [end(5)?, end(10)?],
        length_m: r.opt_real(15)?,
        width_m: r.opt_real(16)?,
        surface_raw: r.opt_text(18)?,
        lighted: r.flag(19)?,
        closed: r.flag(20)?,
        approximate: r.flag(22)?,
        polygon,
        id,
    })
}

/// The SQLite-backed [`Store`].
pub struct SqliteStore {
    pub(super) conn: Connection,
}

impl fmt::Debug for SqliteStore {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SqliteStore")
            .field("path", &self.conn.path())
            .finish()
    }
}

impl SqliteStore {
    /// Open (creating if needed) the database file and apply pending migrations. Creates the
    /// parent directory when missing (the default `state/` directory).
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        let folder = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !folder.exists() {
            std::fs::create_dir_all(folder).map_err(|e| StoreError::Open {
                path: path.to_path_buf(),
                source: rusqlite::Error::InvalidPath(PathBuf::from(e.to_string())),
            })?;
        }
        // refinery reads the applied versions outside its write transaction, and switching a new
        // file to WAL needs it to itself, so two processes opening a new file at once would clash;
        // an exclusive lock on the folder (not on the file, whose POSIX locks SQLite owns) makes
        // the second wait and find the work done.
        let lock = std::fs::File::open(folder)
            .and_then(|dir| dir.lock().map(|()| dir))
            .map_err(|e| StoreError::Open {
                path: path.to_path_buf(),
                source: rusqlite::Error::InvalidPath(PathBuf::from(format!(
                    "cannot lock {} while migrating: {e}",
                    folder.display()
                ))),
            })?;
        let conn = Connection::open(path).map_err(|source| StoreError::Open {
            path: path.to_path_buf(),
            source,
        })?;
        conn.busy_timeout(Duration::from_secs(10))?;
        let _mode: String = conn.query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))?;
        let migrated = Self::migrated(conn);
        drop(lock);
        migrated
    }

    /// The problems `PRAGMA quick_check` finds (b-tree and page structure, not index contents);
    /// empty when the database is sound.
    pub fn quick_check(&self) -> Result<Vec<String>, StoreError> {
        let mut stmt = self.conn.prepare("PRAGMA quick_check")?;
        let rows = stmt.query_map([], |r| r.get::<_, String>(0))?;
        let found: Vec<String> = rows.collect::<Result<_, _>>()?;
        Ok(if found == ["ok"] { Vec::new() } else { found })
    }

    /// Whether the connection can only read (file permissions, a read-only medium).
    pub fn is_read_only(&self) -> Result<bool, StoreError> {
        Ok(self.conn.is_readonly(rusqlite::MAIN_DB)?)
    }

    /// An in-memory database (tests, throw-away runs).
    pub fn open_in_memory() -> Result<Self, StoreError> {
        Self::migrated(Connection::open_in_memory()?)
    }

    fn migrated(mut conn: Connection) -> Result<Self, StoreError> {
        migrate(&migrations(Dialect::Sqlite)?, &mut conn)?;
        Ok(SqliteStore { conn })
    }
}

impl rusqlite::ToSql for Param {
    fn to_sql(&self) -> rusqlite::Result<rusqlite::types::ToSqlOutput<'_>> {
        match self {
            Param::Text(s) => s.to_sql(),
            Param::OptText(s) => s.to_sql(),
            Param::Real(x) => x.to_sql(),
            Param::OptReal(x) => x.to_sql(),
            Param::Flag(b) => b.to_sql(),
            Param::Int(n) => n.to_sql(),
        }
    }
}

/// Run `sql` on a SQLite connection (or a transaction, which derefs to one).
fn sqlite_rows(conn: &Connection, sql: &str, params: &[Param]) -> Result<Vec<Values>, StoreError> {
    use rusqlite::types::ValueRef;
    let mut stmt = conn.prepare_cached(sql)?;
    let n = stmt.column_count();
    let mut rows = stmt.query(rusqlite::params_from_iter(params))?;
    let mut out = Vec::new();
    while let Some(row) = rows.next()? {
        let values = (0..n)
            .map(|i| {
                Ok(match row.get_ref(i)? {
                    ValueRef::Null => Value::Null,
                    ValueRef::Integer(v) => Value::Int(v),
                    ValueRef::Real(v) => Value::Real(v),
                    ValueRef::Text(t) => Value::Text(String::from_utf8_lossy(t).into_owned()),
                    ValueRef::Blob(b) => Value::Text(String::from_utf8_lossy(b).into_owned()),
                })
            })
            .collect::<rusqlite::Result<Values>>()?;
        out.push(values);
    }
    Ok(out)
}

fn sqlite_execute(conn: &Connection, sql: &str, params: &[Param]) -> Result<u64, StoreError> {
    let n = conn
        .prepare_cached(sql)?
        .execute(rusqlite::params_from_iter(params))?;
    Ok(n as u64)
}

/// SQLite has no listeners (replicas on one SQLite file poll [`Store::changes_since`]): nothing
/// to notify.
fn sqlite_notify(_conn: &Connection, _generation: u64) -> Result<(), StoreError> {
    Ok(())
}

backend_sql! {
    conn: Connection,
    tx: rusqlite::Transaction<'_>,
    execute: sqlite_execute,
    rows: sqlite_rows,
    notify: sqlite_notify,
}

impl Backend for SqliteStore {
    fn conn(&mut self) -> &mut dyn Sql {
        &mut self.conn
    }

    fn begin(&mut self) -> Result<Box<dyn Tx + '_>, StoreError> {
        Ok(Box::new(self.conn.transaction_with_behavior(
            TransactionBehavior::Immediate,
        )?))
    }

    fn snapshot(&mut self) -> Result<Box<dyn Tx + '_>, StoreError> {
        // WAL: a deferred transaction reads one snapshot from its first read to its end.
        Ok(Box::new(self.conn.transaction_with_behavior(
            TransactionBehavior::Deferred,
        )?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_postgres_url_is_a_server_and_its_password_is_never_shown() {
        let db = Database::from_setting(Path::new("postgres://app:s3cret@127.0.0.1:5433/cat"));
        assert!(db.is_postgres());
        assert_eq!(db.to_string(), "postgres://app:***@127.0.0.1:5433/cat");
        assert!(!format!("{db:?}").contains("s3cret"));
        let plain = Database::from_setting(Path::new("postgresql://app@db/cat"));
        assert_eq!(plain.to_string(), "postgresql://app@db/cat");
        let file = Database::from_setting(Path::new("state/reachmap.db"));
        assert_eq!(file, Database::Sqlite(PathBuf::from("state/reachmap.db")));
    }

    #[test]
    fn a_sound_file_passes_quick_check_and_a_read_only_one_says_so() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.db");
        let store = SqliteStore::open(&path).unwrap();
        assert_eq!(store.quick_check().unwrap(), Vec::<String>::new());
        assert!(!store.is_read_only().unwrap());
        let ro = SqliteStore {
            conn: Connection::open_with_flags(&path, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
                .unwrap(),
        };
        assert!(ro.is_read_only().unwrap());
    }
}
