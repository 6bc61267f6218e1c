//! Persistent storage of the catalogue behind the [`Store`] trait, with the SQLite backend
//! [`SqliteStore`] (rusqlite on the system libsqlite3; schema in `/migrations`, embedded and
//! applied by refinery whenever a store is opened).
//!
//! The schema and the SQL are portable (no SQLite-only types; upsert is `INSERT … ON CONFLICT
//! (source, source_id) DO UPDATE`, which PostgreSQL shares), so a PostgreSQL backend is a second
//! implementation of [`Store`], not a redesign.
//!
//! Concurrency: a [`SqliteStore`] owns one connection (`Send`, not `Sync`). From async code, open
//! one per `tokio::task::spawn_blocking` call ([`SqliteStore::open`] is cheap once the file is
//! migrated) or keep one behind a `Mutex`. The database runs in WAL mode with a busy timeout, so
//! readers do not block on an import in another process.

use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{params, Connection, OptionalExtension, Row, TransactionBehavior};

use super::site::{Directions, Elevation, Site, SiteEnd, SiteKind, SurfaceClass};
use crate::geodesy::LatLon;

mod embedded {
    refinery::embed_migrations!("migrations");
}

/// A storage failure.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database file could not be opened or created.
    #[error("cannot open database {path}: {source}")]
    Open {
        /// The database path.
        path: PathBuf,
        /// The SQLite error.
        source: rusqlite::Error,
    },
    /// Applying the embedded migrations failed.
    #[error("database migration failed: {0}")]
    Migration(#[from] refinery::Error),
    /// A query failed.
    #[error("database error: {0}")]
    Sql(#[from] rusqlite::Error),
    /// A stored row holds a value the model does not allow (a hand-edited or foreign database).
    #[error("site {id}: column {column} holds {value:?}, not one of the allowed values")]
    Corrupt {
        /// The site id.
        id: String,
        /// The offending column.
        column: &'static str,
        /// The stored value.
        value: String,
    },
}

/// What an upsert did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Upsert {
    /// A new site was added.
    Inserted,
    /// An existing site with the same (source, source id) was replaced in place.
    Updated,
}

/// One import in progress: every upsert goes into one transaction, committed at the end.
/// Dropping it without [`ImportTx::commit`] rolls everything back. The transaction takes the
/// write lock when it begins (`BEGIN IMMEDIATE`), so a second writer waits out the busy timeout
/// instead of failing with "database is locked" when its read would have to become a write.
pub trait ImportTx {
    /// Insert the site, or update the one with the same (source, source id).
    fn upsert(&mut self, site: &Site) -> Result<Upsert, StoreError>;
    /// Commit the whole import.
    fn commit(self: Box<Self>) -> Result<(), StoreError>;
}

/// A catalogue store. Implemented for SQLite; PostgreSQL can follow with the same schema.
pub trait Store {
    /// Start an import transaction.
    fn begin_import(&mut self) -> Result<Box<dyn ImportTx + '_>, StoreError>;
    /// Every site, ordered by id (to build the in-memory index at start-up).
    fn all_sites(&self) -> Result<Vec<Site>, StoreError>;
    /// One site by catalogue id.
    fn site(&self, id: &str) -> Result<Option<Site>, StoreError>;
    /// Number of sites.
    fn count(&self) -> Result<usize, StoreError>;
    /// Add `site` unless its id or (source, source id) is taken, atomically; `false` (and nothing
    /// written) when it is.
    fn create(&mut self, site: &Site) -> Result<bool, StoreError>;
    /// Remove one site by catalogue id; `false` when there was none.
    fn delete(&mut self, id: &str) -> Result<bool, StoreError>;
}

/// The SQLite-backed [`Store`].
pub struct SqliteStore {
    pub(super) conn: Connection,
}

impl std::fmt::Debug for SqliteStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SqliteStore")
            .field("path", &self.conn.path())
            .finish()
    }
}

impl SqliteStore {
    /// Open (creating if needed) the database file and apply pending migrations. Creates the
    /// parent directory when missing (the default `state/` directory).
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            if !dir.exists() {
                std::fs::create_dir_all(dir).map_err(|e| StoreError::Open {
                    path: path.to_path_buf(),
                    source: rusqlite::Error::InvalidPath(PathBuf::from(e.to_string())),
                })?;
            }
        }
        let conn = Connection::open(path).map_err(|source| StoreError::Open {
            path: path.to_path_buf(),
            source,
        })?;
        conn.busy_timeout(Duration::from_secs(10))?;
        let _mode: String = conn.query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))?;
        Self::migrated(conn)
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
        embedded::migrations::runner().run(&mut conn)?;
        Ok(SqliteStore { conn })
    }
}

const COLUMNS: &str = "id, source, source_id, name, kind, \
    end1_ident, end1_lat_deg, end1_lon_deg, end1_elev_catalogue_m, end1_elev_dem_m, \
    end2_ident, end2_lat_deg, end2_lon_deg, end2_elev_catalogue_m, end2_elev_dem_m, \
    length_m, width_m, surface_class, surface_raw, lighted, closed, directions, approximate, \
    polygon_json, aim_lat_deg, aim_lon_deg";

/// `INSERT INTO sites (every column) VALUES (?1 ..= ?26)`, the statement [`bind_site`] fills.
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

/// Run `stmt` (an [`insert_site!`] statement) with `site`'s columns; returns the rows changed.
fn bind_site(stmt: &mut rusqlite::CachedStatement<'_>, site: &Site) -> rusqlite::Result<usize> {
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
    stmt.execute(params![
        site.id,
        site.source,
        site.source_id,
        site.name,
        site.kind.as_str(),
        a.ident,
        a.position.lat_deg,
        a.position.lon_deg,
        a.elevation.catalogue_m,
        a.elevation.dem_m,
        b.ident,
        b.position.lat_deg,
        b.position.lon_deg,
        b.elevation.catalogue_m,
        b.elevation.dem_m,
        site.length_m,
        site.width_m,
        site.surface.as_str(),
        site.surface_raw,
        site.lighted,
        site.closed,
        site.directions.as_str(),
        site.approximate,
        polygon,
        aim.lat_deg,
        aim.lon_deg,
    ])
}

struct SqliteImport<'c> {
    tx: rusqlite::Transaction<'c>,
}

impl ImportTx for SqliteImport<'_> {
    fn upsert(&mut self, site: &Site) -> Result<Upsert, StoreError> {
        let exists = self
            .tx
            .prepare_cached("SELECT 1 FROM sites WHERE source = ?1 AND source_id = ?2")?
            .exists(params![site.source, site.source_id])?;
        bind_site(&mut self.tx.prepare_cached(UPSERT)?, site)?;
        Ok(if exists {
            Upsert::Updated
        } else {
            Upsert::Inserted
        })
    }

    fn commit(self: Box<Self>) -> Result<(), StoreError> {
        self.tx.commit()?;
        Ok(())
    }
}

impl Store for SqliteStore {
    fn begin_import(&mut self) -> Result<Box<dyn ImportTx + '_>, StoreError> {
        Ok(Box::new(SqliteImport {
            tx: self
                .conn
                .transaction_with_behavior(TransactionBehavior::Immediate)?,
        }))
    }

    fn all_sites(&self) -> Result<Vec<Site>, StoreError> {
        let mut stmt = self
            .conn
            .prepare(&format!("SELECT {COLUMNS} FROM sites ORDER BY id"))?;
        let rows = stmt.query_map([], RawSite::from_row)?;
        rows.map(|r| r?.into_site()).collect()
    }

    fn site(&self, id: &str) -> Result<Option<Site>, StoreError> {
        self.conn
            .query_row(
                &format!("SELECT {COLUMNS} FROM sites WHERE id = ?1"),
                [id],
                RawSite::from_row,
            )
            .optional()?
            .map(RawSite::into_site)
            .transpose()
    }

    fn count(&self) -> Result<usize, StoreError> {
        let n: i64 = self
            .conn
            .query_row("SELECT COUNT(*) FROM sites", [], |r| r.get(0))?;
        Ok(usize::try_from(n).unwrap_or(0))
    }

    fn create(&mut self, site: &Site) -> Result<bool, StoreError> {
        Ok(bind_site(&mut self.conn.prepare_cached(INSERT_IF_ABSENT)?, site)? > 0)
    }

    fn delete(&mut self, id: &str) -> Result<bool, StoreError> {
        Ok(self.conn.execute("DELETE FROM sites WHERE id = ?1", [id])? > 0)
    }
}

/// A row as stored, before the enum columns are validated.
struct RawSite {
    site: Site,
    kind: String,
    surface: String,
    directions: String,
    polygon: Option<String>,
}

impl RawSite {
    fn from_row(r: &Row<'_>) -> rusqlite::Result<Self> {
        let end = |o: usize| -> rusqlite::Result<SiteEnd> {
            Ok(SiteEnd {
                ident: r.get(o)?,
                position: LatLon::new(r.get(o + 1)?, r.get(o + 2)?),
                elevation: Elevation {
                    catalogue_m: r.get(o + 3)?,
                    dem_m: r.get(o + 4)?,
                },
            })
        };
        Ok(RawSite {
            site: Site {
                id: r.get(0)?,
                source: r.get(1)?,
                source_id: r.get(2)?,
                name: r.get(3)?,
                kind: SiteKind::Runway,
                ends: [end(5)?, end(10)?],
                length_m: r.get(15)?,
                width_m: r.get(16)?,
                surface: SurfaceClass::Unknown,
                surface_raw: r.get(18)?,
                lighted: r.get(19)?,
                closed: r.get(20)?,
                directions: Directions::Both,
                approximate: r.get(22)?,
                polygon: None,
            },
            kind: r.get(4)?,
            surface: r.get(17)?,
            directions: r.get(21)?,
            polygon: r.get(23)?,
        })
    }

    fn into_site(self) -> Result<Site, StoreError> {
        let RawSite {
            mut site,
            kind,
            surface,
            directions,
            polygon,
        } = self;
        let corrupt = |column, value: String| StoreError::Corrupt {
            id: site.id.clone(),
            column,
            value,
        };
        site.kind = SiteKind::parse(&kind).ok_or_else(|| corrupt("kind", kind.clone()))?;
        site.surface = SurfaceClass::parse(&surface)
            .ok_or_else(|| corrupt("surface_class", surface.clone()))?;
        site.directions = Directions::parse(&directions)
            .ok_or_else(|| corrupt("directions", directions.clone()))?;
        if let Some(text) = polygon {
            let ring: Vec<[f64; 2]> =
                serde_json::from_str(&text).map_err(|_| corrupt("polygon_json", text.clone()))?;
            site.polygon = Some(ring.iter().map(|p| LatLon::new(p[1], p[0])).collect());
        }
        Ok(site)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::site::ends_from_centre;

    fn strip(source_id: &str, name: &str) -> Site {
        Site {
            id: Site::make_id("test", source_id),
            name: name.into(),
            source: "test".into(),
            source_id: source_id.into(),
            kind: SiteKind::Field,
            ends: ends_from_centre(
                LatLon::new(52.9, -1.1),
                0.5,
                600.0,
                ["A".into(), "B".into()],
                Elevation::catalogue(Some(40.0)),
            ),
            length_m: Some(600.0),
            width_m: None,
            surface: SurfaceClass::Grass,
            surface_raw: None,
            lighted: false,
            closed: false,
            directions: Directions::FirstToSecond,
            approximate: true,
            polygon: Some(vec![
                LatLon::new(52.9, -1.1),
                LatLon::new(52.91, -1.1),
                LatLon::new(52.91, -1.09),
            ]),
        }
    }

    #[test]
    fn round_trip_and_upsert_in_place() {
        let mut store = SqliteStore::open_in_memory().unwrap();
        let mut tx = store.begin_import().unwrap();
        assert_eq!(tx.upsert(&strip("1", "first")).unwrap(), Upsert::Inserted);
        tx.commit().unwrap();
        let mut tx = store.begin_import().unwrap();
        assert_eq!(tx.upsert(&strip("1", "renamed")).unwrap(), Upsert::Updated);
        tx.commit().unwrap();
        assert_eq!(store.count().unwrap(), 1);
        let got = store.site("test:1").unwrap().unwrap();
        assert_eq!(got, strip("1", "renamed"));
    }

    #[test]
    fn a_sound_file_passes_quick_check_and_a_read_only_one_says_so() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.db");
        let mut store = SqliteStore::open(&path).unwrap();
        let mut tx = store.begin_import().unwrap();
        tx.upsert(&strip("1", "x")).unwrap();
        tx.commit().unwrap();
        assert_eq!(store.quick_check().unwrap(), Vec::<String>::new());
        assert!(!store.is_read_only().unwrap());
        let ro = SqliteStore {
            conn: Connection::open_with_flags(&path, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
                .unwrap(),
        };
        assert!(ro.is_read_only().unwrap());
    }

    #[test]
    fn dropped_import_rolls_back() {
        let mut store = SqliteStore::open_in_memory().unwrap();
        {
            let mut tx = store.begin_import().unwrap();
            tx.upsert(&strip("1", "x")).unwrap();
        }
        assert_eq!(store.count().unwrap(), 0);
    }
}
