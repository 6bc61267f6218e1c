//! `reachmap serve`: run the HTTP service (see [`crate::http`] and [`crate::config`] for the
//! settings and their precedence: config file < environment < these flags).
//!
//! It refuses to start (exit code 2, one line on stderr) on an invalid setting, a database that
//! cannot be opened or reached (SQLite: fails `PRAGMA quick_check`, or is read-only while writes
//! are enabled; PostgreSQL: unreachable, login refused), a schema newer than the binary, and a
//! data directory without a loadable aircraft profile.

use super::CliError;
use crate::catalogue::{Database, SqliteStore};
use crate::config::{Config, ConfigLayer, LogFormat};
use crate::http::{self, state::AppState};
use crate::terrain::DemCache;
use clap::Args;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Flags of `reachmap serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// TOML configuration file (keys: the README's HTTP section and `reachmap::config`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Listen address, e.g. 127.0.0.1:8080 (port 0 picks a free port).
    #[arg(long)]
    pub bind: Option<SocketAddr>,
    /// The settings `serve` shares with `mavlink`.
    #[command(flatten)]
    pub service: ServiceFlags,
}

/// The flags of the settings `serve` and `mavlink` both read: they win over the environment
/// (and, for `serve`, the config file), [`Config::load`].
#[derive(Debug, Args)]
pub struct ServiceFlags {
    /// Catalogue database: a SQLite file, or a `postgres://user:password@host:port/db` URL
    /// (several replicas can share one PostgreSQL database).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Directory with `aircraft/` and the shipped data.
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Log line format: plain or json.
    #[arg(long)]
    pub log_format: Option<LogFormat>,
    /// DEM to check paths against: any GDAL raster or VRT in EPSG:4326, e.g.
    /// data/dem/reachmap.vrt. Missing or in another CRS: the command refuses to start.
    #[arg(long)]
    pub dem: Option<PathBuf>,
}

impl ServiceFlags {
    /// The configuration layer these flags set.
    pub fn layer(self) -> ConfigLayer {
        ConfigLayer {
            db_path: self.db,
            data_dir: self.data_dir,
            log_format: self.log_format,
            dem: self.dem,
            ..ConfigLayer::default()
        }
    }
}

/// Load the configuration, start the runtime and serve until SIGINT/SIGTERM.
pub fn run(args: ServeArgs) -> Result<(), CliError> {
    let flags = ConfigLayer {
        bind: args.bind,
        ..args.service.layer()
    };
    let config = Config::load(args.config.as_deref(), |k| std::env::var(k).ok(), flags)
        .map_err(|e| CliError::usage(e.to_string()))?;
    let terrain = open_dem(&config)?;
    init_logging(&config);
    if let Some(dem) = &terrain {
        let (cols, rows) = dem.size();
        tracing::info!(
            dem = dem.path(),
            cols,
            rows,
            cache_bytes = dem.budget_bytes(),
            "terrain DEM opened"
        );
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| CliError::Other(e.into()))?;
    runtime.block_on(serve(config, terrain.map(Arc::new)))
}

/// The configured DEM, opened with the configured cache budget (`serve` and `mavlink`); one
/// that is missing or not in EPSG:4326 is a usage error naming the `dem` setting.
pub(crate) fn open_dem(config: &Config) -> Result<Option<DemCache>, CliError> {
    config
        .dem
        .as_deref()
        .map(|path| DemCache::open(path, config.dem_cache_bytes))
        .transpose()
        .map_err(|e| CliError::usage(format!("dem: {e}")))
}

/// Log to stderr with the configured filter and format (`serve` and `mavlink`).
pub(crate) fn init_logging(config: &Config) {
    let filter = tracing_subscriber::EnvFilter::try_new(&config.log_filter)
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    // A second initialisation (tests) keeps the first subscriber.
    let _ = match config.log_format {
        LogFormat::Plain => builder.try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
}

/// Refuse to serve from a database that cannot be opened or migrated (a PostgreSQL server that
/// cannot be reached or refuses the login, a schema newer than this binary), a SQLite file that
/// fails `PRAGMA quick_check` or is read-only while writes are enabled (an API key is set): one
/// line naming the database (password hidden) and why.
pub(crate) fn check_database(config: &Config) -> Result<(), CliError> {
    let database = config.database();
    let unusable = |why: String| CliError::usage(format!("--db {database}: {why}"));
    let Database::Sqlite(path) = &database else {
        database.open().map_err(|e| unusable(e.to_string()))?;
        return Ok(());
    };
    let store = SqliteStore::open(path).map_err(|e| unusable(e.to_string()))?;
    let problems = store.quick_check().map_err(|e| unusable(e.to_string()))?;
    if !problems.is_empty() {
        return Err(unusable(format!(
            "PRAGMA quick_check found {} problem(s), the first: {}",
            problems.len(),
            problems[0]
        )));
    }
    if config.api_key.is_some() && store.is_read_only().map_err(|e| unusable(e.to_string()))? {
        return Err(unusable(
            "the database is read-only, but writes are enabled (an api_key is set)".to_string(),
        ));
    }
    Ok(())
}

async fn serve(config: Config, terrain: Option<Arc<DemCache>>) -> Result<(), CliError> {
    let listener = tokio::net::TcpListener::bind(config.bind)
        .await
        .map_err(|e| CliError::usage(format!("--bind {}: {e}", config.bind)))?;
    let addr = listener
        .local_addr()
        .map_err(|e| CliError::Other(e.into()))?;
    // Blocking (the PostgreSQL client runs its own runtime): off this async thread.
    let started = Instant::now();
    let checking = config.clone();
    tokio::task::spawn_blocking(move || check_database(&checking))
        .await
        .map_err(|e| CliError::Other(e.into()))??;
    let checked = started.elapsed();
    let limits = http::ConnectionLimits::from_config(&config);
    let mut state = AppState::new(config);
    let profiles = started.elapsed() - checked;
    if state.all_aircraft().is_empty() {
        return Err(CliError::usage(format!(
            "--data-dir {}: no aircraft profile loads from its aircraft/ directory",
            state.config.data_dir.display()
        )));
    }
    if let Some(dem) = terrain {
        state = state.with_terrain(dem);
    }
    let state = Arc::new(state);
    // The listener is up at once (healthz answers, readyz says 503) while the follower loads
    // the catalogue; it then keeps this replica up with the database (`http::replica`).
    http::replica::spawn_follower(state.clone()).map_err(|e| CliError::Other(e.into()))?;
    println!("reachmap: listening on http://{addr}");
    tracing::info!(
        %addr,
        database_check_s = checked.as_secs_f64(),
        aircraft = state.all_aircraft().len(),
        profiles_s = profiles.as_secs_f64(),
        "listening"
    );
    let stopping = state.clone();
    // Event streams never end by themselves: they are closed so in-flight requests can finish.
    let shutdown = async move {
        http::shutdown_signal().await;
        stopping.fleet.close();
    };
    http::serve(listener, http::app(state), limits, shutdown)
        .await
        .map_err(|e| CliError::Other(e.into()))?;
    tracing::info!("shut down cleanly");
    Ok(())
}
