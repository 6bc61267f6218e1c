//! Service configuration for `reachmap serve`: a TOML file, then environment variables, then
//! command-line flags, each layer overriding the one before (file < env < flags).
//!
//! Every setting has a default, so `reachmap serve` with no configuration serves the shipped data
//! (catalogue database, DEMs and aircraft under `data/`) on `127.0.0.1:8080`.
//!
//! | TOML key | environment variable | flag | default |
//! |---|---|---|---|
//! | `bind` | `REACHMAP_BIND` | `--bind` | `127.0.0.1:8080` |
//! | `data_dir` | `REACHMAP_DATA_DIR` | `--data-dir` | the shipped `data/` (found as `reachmap::aircraft::data_dir`) |
//! | `db_path` | `REACHMAP_DB` | `--db` | `state/reachmap.db` (the catalogue CLI's default); a `postgres://user:password@host:port/db` URL selects PostgreSQL, which several replicas can share |
//! | `db_poll_ms` | `REACHMAP_DB_POLL_MS` | – | 2 000 (how often a replica reads the catalogue generation, besides PostgreSQL's notifications; 50 ..= 60 000) |
//! | `api_key` | `REACHMAP_API_KEY` | – (never on a command line) | unset: writes are refused (403) |
//! | `cors_read_origins` | `REACHMAP_CORS_READ_ORIGINS` (comma-separated) | – | `*`: any page may read (GET) |
//! | `cors_allow_origins` | `REACHMAP_CORS_ORIGINS` (comma-separated) | – | empty: no page may write (POST/PUT/DELETE) |
//! | `public_url` | `REACHMAP_PUBLIC_URL` | – | unset: `http://` + the address the connection arrived on |
//! | `trusted_proxies` | `REACHMAP_TRUSTED_PROXIES` (comma-separated IPs) | – | empty: `X-Forwarded-*` ignored |
//! | `request_timeout_ms` | `REACHMAP_REQUEST_TIMEOUT_MS` | – | 10 000 |
//! | `body_limit_bytes` | `REACHMAP_BODY_LIMIT_BYTES` | – | 1 MiB |
//! | `max_concurrency` | `REACHMAP_MAX_CONCURRENCY` | – | 1 024 |
//! | `max_connections` | `REACHMAP_MAX_CONNECTIONS` | – | 512 (open connections; more wait to be accepted) |
//! | `header_read_timeout_ms` | `REACHMAP_HEADER_READ_TIMEOUT_MS` | – | 10 000 (a request head, or the wait for the next one on a kept-alive connection) |
//! | `idle_timeout_ms` | `REACHMAP_IDLE_TIMEOUT_MS` | – | 60 000 (no byte moved either way; at least `request_timeout_ms`) |
//! | `batch_max` | `REACHMAP_BATCH_MAX` | – | 256 |
//! | `compute_threads` | `REACHMAP_COMPUTE_THREADS` | – | the cores available (solver threads: reach, footprint, tiles, raster) |
//! | `compute_queue` | `REACHMAP_COMPUTE_QUEUE` | – | 256 (computations waiting for a solver thread; more are refused with 503) |
//! | `fleet_max_vehicles` | `REACHMAP_FLEET_MAX_VEHICLES` | – | 1 000 (vehicles in `/v1/fleet`; a new one beyond is refused with 409) |
//! | `fleet_stale_s` | `REACHMAP_FLEET_STALE_S` | – | 30 (a vehicle whose latest report is older is stale) |
//! | `fleet_drop_s` | `REACHMAP_FLEET_DROP_S` | – | 300 (then it is dropped; at least `fleet_stale_s`) |
//! | `fleet_min_interval_ms` | `REACHMAP_FLEET_MIN_INTERVAL_MS` | – | 1 000 (least time between two reach computations of one vehicle) |
//! | `dem` | `REACHMAP_DEM` | `--dem` | unset: no terrain (`./scripts/run.sh` passes `data/dem/reachmap.vrt`) |
//! | `dem_cache_bytes` | `REACHMAP_DEM_CACHE_BYTES` | – | 64 MiB (DEM blocks kept in memory; at least one), plus up to an eighth of it for their max-pooled cover |
//! | `terrain_clearance_m` | `REACHMAP_TERRAIN_CLEARANCE_M` | – | 150 (height kept above terrain en route; ≥ 0) |
//! | `circuit_clearance_m` | `REACHMAP_CIRCUIT_CLEARANCE_M` | – | 50 (inside the circuit area; ≤ `terrain_clearance_m`) |
//! | `tile_cache_bytes` | `REACHMAP_TILE_CACHE_BYTES` | – | 64 MiB (rendered tiles kept in memory) |
//! | `sweep_cache_bytes` | `REACHMAP_SWEEP_CACHE_BYTES` | – | 256 MiB (terrain sweeps of join points kept for later terrain-aware tiles, least recently used out) |
//! | `map_cache_bytes` | `REACHMAP_MAP_CACHE_BYTES` | – | 256 MiB (reachable-height maps kept in memory, least recently used out; a world map is about 18 MB) |
//! | `table_cache_bytes` | `REACHMAP_TABLE_CACHE_BYTES` | – | 64 MiB (glide tables kept in memory, least recently used out; a standard table is about 0.6 MB) |
//! | `tile_cache_control` | `REACHMAP_TILE_CACHE_CONTROL` | – | `public, max-age=60, must-revalidate` (with the ETag: a catalogue change reaches clients within a minute) |
//! | `log_format` | `REACHMAP_LOG_FORMAT` | `--log-format` | `plain` (or `json`) |
//! | `log_filter` | `RUST_LOG` | – | `info` |
//!
//! Absolute URLs the service prints (TileJSON, WMTS, OpenAPI `servers`) start with `public_url`;
//! without it, with `X-Forwarded-Proto`/`X-Forwarded-Host` when the peer is a trusted proxy;
//! else with the local address the connection arrived on. The `Host` header is never used.
//!
//! Every value is checked when the service starts: a number out of range, a CORS origin that is
//! not `*` or `scheme://host[:port]`, a public URL that is not `http(s)://host[:port][/path]`, a `Cache-Control` that is not a valid header value, or a
//! log filter `tracing` cannot parse is a start-up error naming the key.

use serde::Deserialize;

/// Default bytes of glide tables kept (`table_cache_bytes`): 64 MiB, about a hundred standard
/// tables (a few aircraft times a few dozen wind cases).
pub const DEFAULT_TABLE_CACHE_BYTES: usize = 64 << 20;

/// Default bytes of DEM blocks kept in memory (`dem_cache_bytes`; the CLI's cache too).
pub const DEFAULT_DEM_CACHE_BYTES: usize = 64 << 20;
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};

/// How trace logs are written to stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LogFormat {
    /// Human-readable single lines.
    Plain,
    /// One JSON object per line, for log shippers.
    Json,
}

impl std::str::FromStr for LogFormat {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "plain" => Ok(LogFormat::Plain),
            "json" => Ok(LogFormat::Json),
            other => Err(format!("`{other}` is not one of plain, json")),
        }
    }
}

/// One layer of settings (file, environment or flags): every field optional, so layers merge.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigLayer {
    /// Listen address.
    pub bind: Option<SocketAddr>,
    /// Directory holding `aircraft/`, the catalogue sources and DEMs.
    pub data_dir: Option<PathBuf>,
    /// Catalogue database: a SQLite file or a `postgres://` URL.
    pub db_path: Option<PathBuf>,
    /// Milliseconds between reads of the catalogue generation.
    pub db_poll_ms: Option<u64>,
    /// Bearer key that authorises site writes.
    pub api_key: Option<String>,
    /// Origins allowed by CORS to write (`*` for any).
    pub cors_allow_origins: Option<Vec<String>>,
    /// Origins allowed by CORS to read (`*` for any).
    pub cors_read_origins: Option<Vec<String>>,
    /// The URL clients reach the service at.
    pub public_url: Option<String>,
    /// Peers whose `X-Forwarded-Proto`/`X-Forwarded-Host` are believed.
    pub trusted_proxies: Option<Vec<IpAddr>>,
    /// Per-request time budget, milliseconds.
    pub request_timeout_ms: Option<u64>,
    /// Largest accepted request body, bytes.
    pub body_limit_bytes: Option<usize>,
    /// Requests processed at once; more are shed with 503.
    pub max_concurrency: Option<usize>,
    /// Connections open at once; more wait in the listen queue.
    pub max_connections: Option<usize>,
    /// Time for a request head to arrive, milliseconds.
    pub header_read_timeout_ms: Option<u64>,
    /// Time a connection may move no byte, milliseconds.
    pub idle_timeout_ms: Option<u64>,
    /// Largest number of aircraft states in one batch request.
    pub batch_max: Option<usize>,
    /// Threads the solvers run on.
    pub compute_threads: Option<usize>,
    /// Computations that may wait for a solver thread.
    pub compute_queue: Option<usize>,
    /// Most vehicles in the fleet registry.
    pub fleet_max_vehicles: Option<usize>,
    /// Age of a vehicle's latest report after which it is stale, seconds.
    pub fleet_stale_s: Option<u64>,
    /// Age of a vehicle's latest report after which it is dropped, seconds.
    pub fleet_drop_s: Option<u64>,
    /// Least time between two reach computations of one vehicle, milliseconds.
    pub fleet_min_interval_ms: Option<u64>,
    /// DEM (any GDAL raster or VRT in EPSG:4326) that paths are checked against.
    pub dem: Option<PathBuf>,
    /// Bytes of DEM blocks kept in memory.
    pub dem_cache_bytes: Option<usize>,
    /// Default height kept above the terrain en route, m.
    pub terrain_clearance_m: Option<f64>,
    /// Default height kept above the terrain inside the circuit area, m.
    pub circuit_clearance_m: Option<f64>,
    /// Bytes of rendered tiles kept in memory.
    pub tile_cache_bytes: Option<usize>,
    /// Bytes of join points' terrain sweeps kept in memory.
    pub sweep_cache_bytes: Option<usize>,
    /// Bytes of reachable-height maps kept in memory.
    pub map_cache_bytes: Option<usize>,
    /// Bytes of glide tables kept in memory.
    pub table_cache_bytes: Option<usize>,
    /// `Cache-Control` header of tile and raster responses.
    pub tile_cache_control: Option<String>,
    /// Log line format.
    pub log_format: Option<LogFormat>,
    /// `tracing` filter directive, e.g. `info,tower_http=debug`.
    pub log_filter: Option<String>,
}

/// A configuration failure: names the source (file, variable) and the allowed values.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The config file could not be read.
    #[error("config file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The config file is not valid TOML for this schema.
    #[error("config file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (names the key).
        message: String,
    },
    /// An environment variable holds a value outside its allowed set.
    #[error("environment variable {var}={value:?}: expected {allowed}")]
    Env {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A merged setting is not a value of its kind.
    #[error("setting `{key}` = {value:?}: {reason}")]
    Invalid {
        /// The setting (and its environment variable).
        key: &'static str,
        /// Its value.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A merged setting is outside its allowed range.
    #[error("setting `{field}` = {value}: allowed {allowed}")]
    Range {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: String,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// The resolved service configuration (all layers merged, defaults applied, ranges checked).
#[derive(Debug, Clone)]
pub struct Config {
    /// Listen address.
    pub bind: SocketAddr,
    /// Directory holding `aircraft/`, the catalogue sources and DEMs.
    pub data_dir: PathBuf,
    /// Catalogue database: a SQLite file, or a `postgres://` URL ([`Config::database`]).
    pub db_path: PathBuf,
    /// Milliseconds between reads of the catalogue generation (50 ..= 60 000): how late a
    /// replica can be when a notification is lost.
    pub db_poll_ms: u64,
    /// Bearer key that authorises site writes; `None` refuses every write.
    pub api_key: Option<String>,
    /// Origins whose pages may write (preflight for POST/PUT/DELETE); empty: none, `*`: any.
    pub cors_allow_origins: Vec<String>,
    /// Origins whose pages may read (GET/HEAD); empty: none, `*`: any (answered `*`).
    pub cors_read_origins: Vec<String>,
    /// The URL clients reach the service at (no trailing `/`), the start of every absolute URL
    /// the service prints.
    pub public_url: Option<String>,
    /// Peers whose `X-Forwarded-Proto`/`X-Forwarded-Host` are used when `public_url` is unset.
    pub trusted_proxies: Vec<IpAddr>,
    /// Per-request time budget, milliseconds (1 ..= 600 000).
    pub request_timeout_ms: u64,
    /// Largest accepted request body, bytes (1 KiB ..= 64 MiB).
    pub body_limit_bytes: usize,
    /// Requests processed at once (1 ..= 65 536); more are shed with 503.
    pub max_concurrency: usize,
    /// Connections open at once (1 ..= 65 536); more wait in the listen queue until one closes.
    pub max_connections: usize,
    /// Time for a request head to arrive, from the connection's start or the previous response,
    /// milliseconds (100 ..= 600 000): closes slow-trickling and idle kept-alive connections.
    pub header_read_timeout_ms: u64,
    /// Time a connection may move no byte either way, milliseconds (request_timeout_ms ..=
    /// 3 600 000): closes connections whose client stopped reading or sending.
    pub idle_timeout_ms: u64,
    /// Largest number of aircraft states in one batch request (1 ..= 10 000).
    pub batch_max: usize,
    /// Threads the solvers run on, off the async runtime (1 ..= 1 024).
    pub compute_threads: usize,
    /// Computations that may wait for a solver thread (0 ..= 65 536); more are refused with 503.
    pub compute_queue: usize,
    /// Most vehicles in the fleet registry (1 ..= 100 000); a report from a new one beyond is
    /// refused (409).
    pub fleet_max_vehicles: usize,
    /// Age of a vehicle's latest report after which it is stale, seconds (1 ..= 86 400).
    pub fleet_stale_s: u64,
    /// Age after which it is dropped, seconds (fleet_stale_s ..= 604 800).
    pub fleet_drop_s: u64,
    /// Least time between two reach computations of one vehicle, milliseconds (0 ..= 600 000).
    pub fleet_min_interval_ms: u64,
    /// DEM that paths are checked against; `None`: no terrain. Opened (and refused when missing
    /// or not in EPSG:4326) by `reachmap serve` before it listens.
    pub dem: Option<PathBuf>,
    /// Bytes of DEM blocks kept in memory (0 ..= 4 GiB; at least one block is always kept).
    pub dem_cache_bytes: usize,
    /// Default clearances of the terrain checks (a query's `terrain_clearance_m` and
    /// `circuit_clearance_m` override them).
    pub clearances: crate::flight::reach::terrain::Clearances,
    /// Bytes of rendered tiles kept in memory (0 ..= 4 GiB; 0 disables the cache).
    pub tile_cache_bytes: usize,
    /// Bytes of join points' terrain sweeps kept between terrain-aware tiles (0 ..= 16 GiB; 0
    /// keeps none: every tile sweeps its own).
    pub sweep_cache_bytes: usize,
    /// Bytes of reachable-height maps kept in memory (0 ..= 16 GiB; 0 builds every map per
    /// request).
    pub map_cache_bytes: usize,
    /// Bytes of glide tables kept in memory (1 MiB ..= 16 GiB; a table evicted is rebuilt on its
    /// next use).
    pub table_cache_bytes: usize,
    /// `Cache-Control` header of tile and raster responses.
    pub tile_cache_control: String,
    /// Log line format.
    pub log_format: LogFormat,
    /// `tracing` filter directive.
    pub log_filter: String,
}

impl Config {
    /// The catalogue database `db_path` names (a SQLite file or a PostgreSQL URL).
    pub fn database(&self) -> crate::catalogue::Database {
        crate::catalogue::Database::from_setting(&self.db_path)
    }
}

impl Default for Config {
    fn default() -> Self {
        Config {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            data_dir: crate::aircraft::data_dir(),
            db_path: PathBuf::from("state/reachmap.db"),
            db_poll_ms: 2_000,
            api_key: None,
            cors_allow_origins: Vec::new(),
            cors_read_origins: vec!["*".to_string()],
            public_url: None,
            trusted_proxies: Vec::new(),
            request_timeout_ms: 10_000,
            body_limit_bytes: 1 << 20,
            max_concurrency: 1024,
            max_connections: 512,
            header_read_timeout_ms: 10_000,
            idle_timeout_ms: 60_000,
            batch_max: 256,
            compute_threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            compute_queue: 256,
            fleet_max_vehicles: 1000,
            fleet_stale_s: 30,
            fleet_drop_s: 300,
            fleet_min_interval_ms: 1000,
            dem: None,
            dem_cache_bytes: DEFAULT_DEM_CACHE_BYTES,
            clearances: Default::default(),
            tile_cache_bytes: 64 << 20,
            sweep_cache_bytes: crate::tiles::field::sweep_cache::DEFAULT_SWEEP_CACHE_BYTES,
            map_cache_bytes: 256 << 20,
            table_cache_bytes: DEFAULT_TABLE_CACHE_BYTES,
            tile_cache_control: "public, max-age=60, must-revalidate".to_string(),
            log_format: LogFormat::Plain,
            log_filter: "info".to_string(),
        }
    }
}

impl ConfigLayer {
    /// Read a TOML config file; unknown keys are an error (a typo must not be silently ignored).
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        toml::from_str(&text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.message().to_string(),
        })
    }

    /// The layer given by `REACHMAP_*` variables (and `RUST_LOG`), read through `get` so tests
    /// need not touch the process environment.
    pub fn from_env(get: impl Fn(&str) -> Option<String>) -> Result<Self, ConfigError> {
        fn parsed<T: std::str::FromStr>(
            get: &impl Fn(&str) -> Option<String>,
            var: &'static str,
            allowed: &'static str,
        ) -> Result<Option<T>, ConfigError> {
            match get(var) {
                None => Ok(None),
                Some(value) => value
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| ConfigError::Env {
                        var,
                        value,
                        allowed,
                    }),
            }
        }
        Ok(ConfigLayer {
            bind: parsed(
                &get,
                "REACHMAP_BIND",
                "a socket address such as 127.0.0.1:8080",
            )?,
            data_dir: get("REACHMAP_DATA_DIR").map(PathBuf::from),
            db_path: get("REACHMAP_DB").map(PathBuf::from),
            db_poll_ms: parsed(&get, "REACHMAP_DB_POLL_MS", "an integer")?,
            api_key: get("REACHMAP_API_KEY").filter(|k| !k.is_empty()),
            cors_allow_origins: get("REACHMAP_CORS_ORIGINS").map(|v| comma_list(&v)),
            cors_read_origins: get("REACHMAP_CORS_READ_ORIGINS").map(|v| comma_list(&v)),
            public_url: get("REACHMAP_PUBLIC_URL").filter(|u| !u.is_empty()),
            trusted_proxies: get("REACHMAP_TRUSTED_PROXIES")
                .map(|v| {
                    comma_list(&v)
                        .into_iter()
                        .map(|ip| {
                            ip.parse().map_err(|_| ConfigError::Env {
                                var: "REACHMAP_TRUSTED_PROXIES",
                                value: ip,
                                allowed: "comma-separated IP addresses",
                            })
                        })
                        .collect::<Result<Vec<IpAddr>, _>>()
                })
                .transpose()?,
            request_timeout_ms: parsed(&get, "REACHMAP_REQUEST_TIMEOUT_MS", "an integer")?,
            body_limit_bytes: parsed(&get, "REACHMAP_BODY_LIMIT_BYTES", "an integer")?,
            max_concurrency: parsed(&get, "REACHMAP_MAX_CONCURRENCY", "an integer")?,
            max_connections: parsed(&get, "REACHMAP_MAX_CONNECTIONS", "an integer")?,
            header_read_timeout_ms: parsed(&get, "REACHMAP_HEADER_READ_TIMEOUT_MS", "an integer")?,
            idle_timeout_ms: parsed(&get, "REACHMAP_IDLE_TIMEOUT_MS", "an integer")?,
            batch_max: parsed(&get, "REACHMAP_BATCH_MAX", "an integer")?,
            compute_threads: parsed(&get, "REACHMAP_COMPUTE_THREADS", "an integer")?,
            compute_queue: parsed(&get, "REACHMAP_COMPUTE_QUEUE", "an integer")?,
            fleet_max_vehicles: parsed(&get, "REACHMAP_FLEET_MAX_VEHICLES", "an integer")?,
            fleet_stale_s: parsed(&get, "REACHMAP_FLEET_STALE_S", "an integer")?,
            fleet_drop_s: parsed(&get, "REACHMAP_FLEET_DROP_S", "an integer")?,
            fleet_min_interval_ms: parsed(&get, "REACHMAP_FLEET_MIN_INTERVAL_MS", "an integer")?,
            dem: get("REACHMAP_DEM")
                .filter(|p| !p.is_empty())
                .map(PathBuf::from),
            dem_cache_bytes: parsed(&get, "REACHMAP_DEM_CACHE_BYTES", "an integer")?,
            terrain_clearance_m: parsed(&get, "REACHMAP_TERRAIN_CLEARANCE_M", "a number")?,
            circuit_clearance_m: parsed(&get, "REACHMAP_CIRCUIT_CLEARANCE_M", "a number")?,
            tile_cache_bytes: parsed(&get, "REACHMAP_TILE_CACHE_BYTES", "an integer")?,
            sweep_cache_bytes: parsed(&get, "REACHMAP_SWEEP_CACHE_BYTES", "an integer")?,
            map_cache_bytes: parsed(&get, "REACHMAP_MAP_CACHE_BYTES", "an integer")?,
            table_cache_bytes: parsed(&get, "REACHMAP_TABLE_CACHE_BYTES", "an integer")?,
            tile_cache_control: get("REACHMAP_TILE_CACHE_CONTROL"),
            log_format: parsed(&get, "REACHMAP_LOG_FORMAT", "plain or json")?,
            log_filter: get("RUST_LOG"),
        })
    }

    /// `self` with every field that `over` sets replaced by `over`'s value.
    pub fn overridden_by(self, over: ConfigLayer) -> ConfigLayer {
        ConfigLayer {
            bind: over.bind.or(self.bind),
            data_dir: over.data_dir.or(self.data_dir),
            db_path: over.db_path.or(self.db_path),
            db_poll_ms: over.db_poll_ms.or(self.db_poll_ms),
            api_key: over.api_key.or(self.api_key),
            cors_allow_origins: over.cors_allow_origins.or(self.cors_allow_origins),
            cors_read_origins: over.cors_read_origins.or(self.cors_read_origins),
            public_url: over.public_url.or(self.public_url),
            trusted_proxies: over.trusted_proxies.or(self.trusted_proxies),
            request_timeout_ms: over.request_timeout_ms.or(self.request_timeout_ms),
            body_limit_bytes: over.body_limit_bytes.or(self.body_limit_bytes),
            max_concurrency: over.max_concurrency.or(self.max_concurrency),
            max_connections: over.max_connections.or(self.max_connections),
            header_read_timeout_ms: over.header_read_timeout_ms.or(self.header_read_timeout_ms),
            idle_timeout_ms: over.idle_timeout_ms.or(self.idle_timeout_ms),
            batch_max: over.batch_max.or(self.batch_max),
            compute_threads: over.compute_threads.or(self.compute_threads),
            compute_queue: over.compute_queue.or(self.compute_queue),
            fleet_max_vehicles: over.fleet_max_vehicles.or(self.fleet_max_vehicles),
            fleet_stale_s: over.fleet_stale_s.or(self.fleet_stale_s),
            fleet_drop_s: over.fleet_drop_s.or(self.fleet_drop_s),
            fleet_min_interval_ms: over.fleet_min_interval_ms.or(self.fleet_min_interval_ms),
            dem: over.dem.or(self.dem),
            dem_cache_bytes: over.dem_cache_bytes.or(self.dem_cache_bytes),
            terrain_clearance_m: over.terrain_clearance_m.or(self.terrain_clearance_m),
            circuit_clearance_m: over.circuit_clearance_m.or(self.circuit_clearance_m),
            tile_cache_bytes: over.tile_cache_bytes.or(self.tile_cache_bytes),
            sweep_cache_bytes: over.sweep_cache_bytes.or(self.sweep_cache_bytes),
            map_cache_bytes: over.map_cache_bytes.or(self.map_cache_bytes),
            table_cache_bytes: over.table_cache_bytes.or(self.table_cache_bytes),
            tile_cache_control: over.tile_cache_control.or(self.tile_cache_control),
            log_format: over.log_format.or(self.log_format),
            log_filter: over.log_filter.or(self.log_filter),
        }
    }

    /// Apply defaults and check every range.
    pub fn resolve(self) -> Result<Config, ConfigError> {
        let d = Config::default();
        let cfg = Config {
            bind: self.bind.unwrap_or(d.bind),
            data_dir: self.data_dir.unwrap_or(d.data_dir),
            db_path: self.db_path.unwrap_or(d.db_path),
            db_poll_ms: self.db_poll_ms.unwrap_or(d.db_poll_ms),
            api_key: self.api_key.filter(|k| !k.is_empty()),
            cors_allow_origins: self.cors_allow_origins.unwrap_or(d.cors_allow_origins),
            cors_read_origins: self.cors_read_origins.unwrap_or(d.cors_read_origins),
            public_url: self.public_url.map(|u| u.trim_end_matches('/').to_string()),
            trusted_proxies: self.trusted_proxies.unwrap_or(d.trusted_proxies),
            request_timeout_ms: self.request_timeout_ms.unwrap_or(d.request_timeout_ms),
            body_limit_bytes: self.body_limit_bytes.unwrap_or(d.body_limit_bytes),
            max_concurrency: self.max_concurrency.unwrap_or(d.max_concurrency),
            max_connections: self.max_connections.unwrap_or(d.max_connections),
            header_read_timeout_ms: self
                .header_read_timeout_ms
                .unwrap_or(d.header_read_timeout_ms),
            idle_timeout_ms: self.idle_timeout_ms.unwrap_or(d.idle_timeout_ms),
            batch_max: self.batch_max.unwrap_or(d.batch_max),
            compute_threads: self.compute_threads.unwrap_or(d.compute_threads),
            compute_queue: self.compute_queue.unwrap_or(d.compute_queue),
            fleet_max_vehicles: self.fleet_max_vehicles.unwrap_or(d.fleet_max_vehicles),
            fleet_stale_s: self.fleet_stale_s.unwrap_or(d.fleet_stale_s),
            fleet_drop_s: self.fleet_drop_s.unwrap_or(d.fleet_drop_s),
            fleet_min_interval_ms: self
                .fleet_min_interval_ms
                .unwrap_or(d.fleet_min_interval_ms),
            dem: self.dem.or(d.dem),
            dem_cache_bytes: self.dem_cache_bytes.unwrap_or(d.dem_cache_bytes),
            clearances: crate::flight::reach::terrain::Clearances::new(
                self.terrain_clearance_m
                    .unwrap_or(d.clearances.en_route_m()),
                self.circuit_clearance_m.unwrap_or(d.clearances.circuit_m()),
            )
            .map_err(|e| ConfigError::Invalid {
                key: if e.field == "terrain_clearance_m" {
                    "terrain_clearance_m (REACHMAP_TERRAIN_CLEARANCE_M)"
                } else {
                    "circuit_clearance_m (REACHMAP_CIRCUIT_CLEARANCE_M)"
                },
                value: e.value.to_string(),
                reason: e.allowed.to_string(),
            })?,
            tile_cache_bytes: self.tile_cache_bytes.unwrap_or(d.tile_cache_bytes),
            sweep_cache_bytes: self.sweep_cache_bytes.unwrap_or(d.sweep_cache_bytes),
            map_cache_bytes: self.map_cache_bytes.unwrap_or(d.map_cache_bytes),
            table_cache_bytes: self.table_cache_bytes.unwrap_or(d.table_cache_bytes),
            tile_cache_control: self.tile_cache_control.unwrap_or(d.tile_cache_control),
            log_format: self.log_format.unwrap_or(d.log_format),
            log_filter: self.log_filter.unwrap_or(d.log_filter),
        };
        check(
            "request_timeout_ms",
            cfg.request_timeout_ms,
            1,
            600_000,
            "1 ..= 600000",
        )?;
        check(
            "body_limit_bytes",
            cfg.body_limit_bytes as u64,
            1024,
            64 << 20,
            "1024 ..= 67108864",
        )?;
        check(
            "max_concurrency",
            cfg.max_concurrency as u64,
            1,
            65_536,
            "1 ..= 65536",
        )?;
        check(
            "max_connections",
            cfg.max_connections as u64,
            1,
            65_536,
            "1 ..= 65536",
        )?;
        check(
            "header_read_timeout_ms",
            cfg.header_read_timeout_ms,
            100,
            600_000,
            "100 ..= 600000",
        )?;
        check(
            "idle_timeout_ms",
            cfg.idle_timeout_ms,
            cfg.request_timeout_ms,
            3_600_000,
            "request_timeout_ms ..= 3600000 (a computing request moves no byte)",
        )?;
        check("batch_max", cfg.batch_max as u64, 1, 10_000, "1 ..= 10000")?;
        check("db_poll_ms", cfg.db_poll_ms, 50, 60_000, "50 ..= 60000")?;
        check(
            "compute_threads",
            cfg.compute_threads as u64,
            1,
            1024,
            "1 ..= 1024",
        )?;
        check(
            "compute_queue",
            cfg.compute_queue as u64,
            0,
            65_536,
            "0 ..= 65536",
        )?;
        check(
            "fleet_max_vehicles",
            cfg.fleet_max_vehicles as u64,
            1,
            100_000,
            "1 ..= 100000",
        )?;
        check("fleet_stale_s", cfg.fleet_stale_s, 1, 86_400, "1 ..= 86400")?;
        check(
            "fleet_drop_s",
            cfg.fleet_drop_s,
            cfg.fleet_stale_s,
            604_800,
            "fleet_stale_s ..= 604800",
        )?;
        check(
            "fleet_min_interval_ms",
            cfg.fleet_min_interval_ms,
            0,
            600_000,
            "0 ..= 600000",
        )?;
        check(
            "dem_cache_bytes",
            cfg.dem_cache_bytes as u64,
            0,
            4 << 30,
            "0 ..= 4294967296",
        )?;
        check(
            "tile_cache_bytes",
            cfg.tile_cache_bytes as u64,
            0,
            4 << 30,
            "0 ..= 4294967296",
        )?;
        check(
            "sweep_cache_bytes",
            cfg.sweep_cache_bytes as u64,
            0,
            16 << 30,
            "0 ..= 17179869184",
        )?;
        check(
            "map_cache_bytes",
            cfg.map_cache_bytes as u64,
            0,
            16 << 30,
            "0 ..= 17179869184",
        )?;
        check(
            "table_cache_bytes",
            cfg.table_cache_bytes as u64,
            1 << 20,
            16 << 30,
            "1048576 ..= 17179869184",
        )?;
        let origin_lists = [
            (
                "cors_allow_origins (REACHMAP_CORS_ORIGINS)",
                &cfg.cors_allow_origins,
            ),
            (
                "cors_read_origins (REACHMAP_CORS_READ_ORIGINS)",
                &cfg.cors_read_origins,
            ),
        ];
        for (key, origins) in origin_lists {
            if let Some(origin) = origins.iter().find(|o| !(*o == "*" || is_origin(o))) {
                return Err(ConfigError::Invalid {
                    key,
                    value: origin.clone(),
                    reason: "not `*` or an origin `scheme://host[:port]` (no path, no trailing /)"
                        .to_string(),
                });
            }
        }
        if let Some(url) = cfg.public_url.as_ref().filter(|u| !is_public_url(u)) {
            return Err(ConfigError::Invalid {
                key: "public_url (REACHMAP_PUBLIC_URL)",
                value: url.clone(),
                reason: "not an absolute URL `http(s)://host[:port][/path]` (no query, no user)"
                    .to_string(),
            });
        }
        if axum::http::HeaderValue::from_str(&cfg.tile_cache_control).is_err() {
            return Err(ConfigError::Invalid {
                key: "tile_cache_control (REACHMAP_TILE_CACHE_CONTROL)",
                value: cfg.tile_cache_control.clone(),
                reason: "not a valid header value (visible ASCII, no line breaks)".to_string(),
            });
        }
        if let Err(e) = tracing_subscriber::EnvFilter::try_new(&cfg.log_filter) {
            return Err(ConfigError::Invalid {
                key: "log_filter (RUST_LOG)",
                value: cfg.log_filter.clone(),
                reason: format!("not a tracing filter: {e}"),
            });
        }
        Ok(cfg)
    }
}

/// Whether `s` is a serialised web origin (RFC 6454 §6.2): `http` or `https`, `://`, a host and
/// an optional port, nothing after; what browsers send in `Origin` and CORS matches exactly.
/// The non-empty trimmed items of a comma-separated list.
fn comma_list(v: &str) -> Vec<String> {
    v.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

/// `http(s)://host[:port][/path]`: no user info, query or fragment.
fn is_public_url(s: &str) -> bool {
    let Ok(uri) = s.parse::<axum::http::Uri>() else {
        return false;
    };
    matches!(uri.scheme_str(), Some("http" | "https"))
        && uri
            .authority()
            .is_some_and(|a| !a.host().is_empty() && !a.as_str().contains('@'))
        && uri.query().is_none()
        && !s.contains('#')
}

fn is_origin(s: &str) -> bool {
    let Ok(uri) = s.parse::<axum::http::Uri>() else {
        return false;
    };
    let scheme_ok = matches!(uri.scheme_str(), Some("http" | "https"));
    let authority_ok = uri
        .authority()
        .is_some_and(|a| !a.host().is_empty() && !a.as_str().contains('@'));
    let bare = uri.path_and_query().is_none_or(|p| p.as_str() == "/") && !s.ends_with('/');
    scheme_ok && authority_ok && bare && axum::http::HeaderValue::from_str(s).is_ok()
}

fn check(
    field: &'static str,
    value: u64,
    lo: u64,
    hi: u64,
    allowed: &'static str,
) -> Result<(), ConfigError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::Range {
            field,
            value: value.to_string(),
            allowed,
        })
    }
}

impl Config {
    /// Merge the optional config file, the environment (through `get`) and the flag layer, in
    /// that order of precedence, into a checked configuration.
    pub fn load(
        file: Option<&Path>,
        get_env: impl Fn(&str) -> Option<String>,
        flags: ConfigLayer,
    ) -> Result<Config, ConfigError> {
        let file_layer = match file {
            Some(p) => ConfigLayer::from_file(p)?,
            None => ConfigLayer::default(),
        };
        file_layer
            .overridden_by(ConfigLayer::from_env(get_env)?)
            .overridden_by(flags)
            .resolve()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| m.get(k).cloned()
    }

    /// The error loading a configuration from these environment variables alone.
    fn env_error(pairs: &[(&str, &str)]) -> String {
        Config::load(None, env(pairs), ConfigLayer::default())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn no_configuration_gives_the_documented_defaults() {
        let c = Config::load(None, env(&[]), ConfigLayer::default()).unwrap();
        assert_eq!(c.bind, "127.0.0.1:8080".parse().unwrap());
        assert_eq!(c.db_path, PathBuf::from("state/reachmap.db"));
        assert_eq!(c.api_key, None);
        assert_eq!(c.log_format, LogFormat::Plain);
        assert_eq!(c.cors_read_origins, ["*"]);
        assert!(c.cors_allow_origins.is_empty() && c.trusted_proxies.is_empty());
        assert_eq!(c.public_url, None);
        assert!(c.tile_cache_control.contains("max-age=60"));
        let c = Config::load(
            None,
            env(&[
                ("REACHMAP_PUBLIC_URL", "https://maps.example/reach/"),
                ("REACHMAP_TRUSTED_PROXIES", "10.0.0.1, ::1"),
                ("REACHMAP_CORS_READ_ORIGINS", ""),
            ]),
            ConfigLayer::default(),
        )
        .unwrap();
        assert_eq!(c.public_url.as_deref(), Some("https://maps.example/reach"));
        assert_eq!(c.trusted_proxies.len(), 2);
        assert!(c.cors_read_origins.is_empty());
    }

    #[test]
    fn file_then_env_then_flags() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("reachmap.toml");
        std::fs::write(
            &path,
            "bind = \"0.0.0.0:1000\"\nbatch_max = 10\nmax_concurrency = 7\napi_key = \"file\"\n",
        )
        .unwrap();
        let e = env(&[
            ("REACHMAP_BIND", "0.0.0.0:2000"),
            ("REACHMAP_BATCH_MAX", "20"),
            (
                "REACHMAP_CORS_ORIGINS",
                "https://a.example, https://b.example",
            ),
        ]);
        let flags = ConfigLayer {
            bind: Some("0.0.0.0:3000".parse().unwrap()),
            ..ConfigLayer::default()
        };
        let c = Config::load(Some(&path), e, flags).unwrap();
        assert_eq!(c.bind.port(), 3000, "flag beats env and file");
        assert_eq!(c.batch_max, 20, "env beats file");
        assert_eq!(c.max_concurrency, 7, "file beats default");
        assert_eq!(c.api_key.as_deref(), Some("file"));
        assert_eq!(
            c.cors_allow_origins,
            vec!["https://a.example", "https://b.example"]
        );
    }

    #[test]
    fn bad_values_name_the_source_and_range() {
        let e = env_error(&[("REACHMAP_LOG_FORMAT", "xml")]);
        assert!(
            e.contains("REACHMAP_LOG_FORMAT") && e.contains("plain or json"),
            "{e}"
        );
        let e = env_error(&[("REACHMAP_BATCH_MAX", "0")]);
        assert!(e.contains("batch_max") && e.contains("1 ..= 10000"), "{e}");
    }

    #[test]
    fn the_dem_comes_from_file_env_or_flag() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(&path, "dem = \"file.tif\"\ndem_cache_bytes = 1024\n").unwrap();
        let c = Config::load(Some(&path), env(&[]), ConfigLayer::default()).unwrap();
        assert_eq!(c.dem, Some(PathBuf::from("file.tif")));
        assert_eq!(c.dem_cache_bytes, 1024);
        let c = Config::load(
            Some(&path),
            env(&[("REACHMAP_DEM", "env.vrt")]),
            ConfigLayer::default(),
        )
        .unwrap();
        assert_eq!(c.dem, Some(PathBuf::from("env.vrt")));
        let flags = ConfigLayer {
            dem: Some(PathBuf::from("flag.vrt")),
            ..ConfigLayer::default()
        };
        let c = Config::load(Some(&path), env(&[("REACHMAP_DEM", "env.vrt")]), flags).unwrap();
        assert_eq!(c.dem, Some(PathBuf::from("flag.vrt")));
        let none = Config::load(None, env(&[]), ConfigLayer::default()).unwrap();
        assert_eq!((none.dem, none.dem_cache_bytes), (None, 64 << 20));
    }

    #[test]
    fn header_values_origins_and_log_filters_are_checked_at_start() {
        for (var, value, key) in [
            (
                "REACHMAP_CORS_ORIGINS",
                "not an origin",
                "cors_allow_origins",
            ),
            (
                "REACHMAP_CORS_ORIGINS",
                "https://a.example/",
                "cors_allow_origins",
            ),
            (
                "REACHMAP_CORS_ORIGINS",
                "ftp://a.example",
                "cors_allow_origins",
            ),
            (
                "REACHMAP_TILE_CACHE_CONTROL",
                "public\nx-evil: 1",
                "tile_cache_control",
            ),
            ("RUST_LOG", "reachmap=loud", "log_filter (RUST_LOG)"),
            ("REACHMAP_IDLE_TIMEOUT_MS", "5000", "idle_timeout_ms"),
            (
                "REACHMAP_CORS_READ_ORIGINS",
                "https://a.example/x",
                "cors_read_origins",
            ),
            ("REACHMAP_PUBLIC_URL", "maps.example", "public_url"),
            (
                "REACHMAP_PUBLIC_URL",
                "https://u@maps.example",
                "public_url",
            ),
            (
                "REACHMAP_PUBLIC_URL",
                "https://maps.example/?a=1",
                "public_url",
            ),
            (
                "REACHMAP_TRUSTED_PROXIES",
                "10.0.0.1,proxy",
                "REACHMAP_TRUSTED_PROXIES",
            ),
        ] {
            let e = env_error(&[(var, value)]);
            assert!(e.contains(key), "{var}={value:?}: {e}");
        }
        let ok = env(&[
            (
                "REACHMAP_CORS_ORIGINS",
                "*,https://a.example,http://localhost:3000",
            ),
            ("RUST_LOG", "info,tower_http=debug"),
        ]);
        let c = Config::load(None, ok, ConfigLayer::default()).unwrap();
        assert_eq!(c.cors_allow_origins.len(), 3);
    }

    #[test]
    fn unknown_file_keys_are_rejected() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(&path, "bnid = \"x\"\n").unwrap();
        let e = Config::load(Some(&path), env(&[]), ConfigLayer::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("bnid"), "{e}");
    }
}
