//! The `--db` option shared by the catalogue subcommands (and `reach --db`).
//!
//! Default: the `REACHMAP_DB` environment variable, else `state/reachmap.db` relative to the
//! working directory (gitignored; created on first use).

use std::path::{Path, PathBuf};

use super::CliError;
use crate::catalogue::landing::LandingFilter;
use crate::catalogue::{Database, Site, SiteIndex, Store};
use crate::geodesy::LatLon;

/// The catalogue database.
#[derive(Debug, Clone, clap::Args)]
pub struct DbArg {
    /// SQLite catalogue file (created and migrated on first use), or a PostgreSQL
    /// `postgres://user:password@host:port/db` URL.
    #[arg(long, env = "REACHMAP_DB", default_value = "state/reachmap.db")]
    pub db: PathBuf,
}

impl DbArg {
    /// Open the store, applying migrations.
    pub fn open(&self) -> anyhow::Result<Box<dyn Store>> {
        Ok(Database::from_setting(&self.db).open()?)
    }

    /// Open the store and build the in-memory index of every site.
    pub fn load_index(&self) -> anyhow::Result<SiteIndex> {
        Ok(SiteIndex::build(self.open()?.all_sites()?))
    }
}

/// `reach --db`: the sites of the catalogue within `radius_km` of `centre`, nearest first
/// (water and closed aerodromes excluded). `db` defaults as for `--db`.
pub fn sites_near(
    db: Option<&Path>,
    centre: LatLon,
    radius_km: f64,
) -> Result<Vec<Site>, CliError> {
    if !(radius_km > 0.0 && radius_km <= 1000.0) {
        return Err(CliError::usage(format!(
            "--radius-km {radius_km}: allowed (0, 1000]"
        )));
    }
    let db = DbArg {
        db: db.map(Path::to_path_buf).unwrap_or_else(default_db),
    };
    let index = db.load_index()?;
    let filter = LandingFilter::default();
    let sites: Vec<Site> = index
        .within_radius(centre, radius_km * 1000.0, filter.sites)
        .into_iter()
        .filter(|h| filter.accepts(h.site))
        .map(|h| h.site.clone())
        .collect();
    if sites.is_empty() {
        return Err(CliError::usage(format!(
            "--db {}: no usable site within --radius-km {radius_km} of the aircraft",
            db.db.display()
        )));
    }
    Ok(sites)
}

/// The default database: `REACHMAP_DB`, else `state/reachmap.db`.
pub fn default_db() -> PathBuf {
    std::env::var_os("REACHMAP_DB")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("state/reachmap.db"))
}
