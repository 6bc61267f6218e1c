//! `reachmap mavlink`: the MAVLink bridge ([`crate::mavlink`]) on one link, answering from the
//! catalogue database (`--db`), the aircraft profiles of the data directory and, with `--dem`,
//! the terrain, exactly as `reachmap serve` would.
//!
//! `--config FILE` maps system ids to aircraft profiles (TOML):
//!
//! ```toml
//! aircraft = "c182"      # every vehicle not listed below (as --aircraft)
//! [vehicles]
//! 1 = "c182"
//! 7 = "pa28"
//! ```

use std::collections::BTreeMap;
use std::net::{SocketAddr, TcpListener};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use clap::Args;
use serde::Deserialize;

use super::serve::{check_database, init_logging, open_dem, ServiceFlags};
use super::CliError;
use crate::config::Config;
use crate::http::state::AppState;
use crate::mavlink::link::{Endpoint, ENDPOINT_FORMS};
use crate::mavlink::metrics::{self, Metrics};

/// Most rally points uploaded (ArduPilot keeps up to RALLY_TOTAL, at most 10 on most boards).
pub const MAX_RALLY: usize = 10;
/// Fastest answer rate, per second per vehicle.
pub const MAX_RATE_HZ: f64 = 10.0;
/// Longest stale age, s.
pub const MAX_STALE_S: f64 = 600.0;

/// Flags of `reachmap mavlink`.
#[derive(Debug, Args)]
pub struct MavlinkArgs {
    /// The link: udpin:ADDR:PORT (listen), udpout:HOST:PORT, tcp:HOST:PORT or
    /// serial:DEVICE:BAUD.
    #[arg(long)]
    pub connect: String,
    /// Aircraft profile of every vehicle the config file does not map (e.g. c182).
    #[arg(long)]
    pub aircraft: Option<String>,
    /// TOML file: `aircraft = "ID"` and a `[vehicles]` table of system id = aircraft id.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The settings `mavlink` shares with `serve`.
    #[command(flatten)]
    pub service: ServiceFlags,
    /// Rally points uploaded: the best reachable options ([1, 10], default 5).
    #[arg(long, default_value_t = 5)]
    pub rally: usize,
    /// Answers per second per vehicle ((0, 10], default 1).
    #[arg(long, default_value_t = 1.0)]
    pub rate_hz: f64,
    /// Telemetry older than this gives no answer (s, (0, 600], default 5).
    #[arg(long, default_value_t = 5.0)]
    pub stale_s: f64,
    /// The bridge's MAVLink system id ([1, 255], default 255).
    #[arg(long, default_value_t = 255)]
    pub system_id: u8,
    /// Serve the bridge's counters on GET /metrics here (Prometheus text), e.g. 127.0.0.1:9108.
    #[arg(long)]
    pub metrics_bind: Option<SocketAddr>,
    /// Push each vehicle's state to this reachmap server's fleet view
    /// (PUT /v1/fleet/mavlink-<system id>, write key from REACHMAP_API_KEY), e.g.
    /// http://127.0.0.1:8080.
    #[arg(long)]
    pub server: Option<String>,
}

/// The `--config` file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    aircraft: Option<String>,
    #[serde(default)]
    vehicles: BTreeMap<String, String>,
}

/// Check the flags, load the catalogue and run the bridge (it runs until killed).
pub fn run(args: MavlinkArgs) -> Result<(), CliError> {
    let endpoint: Endpoint = args
        .connect
        .parse()
        .map_err(|e| CliError::usage(format!("--connect: {e}")))?;
    if !(1..=MAX_RALLY).contains(&args.rally) {
        return Err(CliError::usage(format!(
            "--rally {} is outside the allowed range [1, {MAX_RALLY}]",
            args.rally
        )));
    }
    if !(args.rate_hz.is_finite() && args.rate_hz > 0.0 && args.rate_hz <= MAX_RATE_HZ) {
        return Err(CliError::usage(format!(
            "--rate-hz {} is outside the allowed range (0, {MAX_RATE_HZ}]",
            args.rate_hz
        )));
    }
    if !(args.stale_s.is_finite() && args.stale_s > 0.0 && args.stale_s <= MAX_STALE_S) {
        return Err(CliError::usage(format!(
            "--stale-s {} is outside the allowed range (0, {MAX_STALE_S}]",
            args.stale_s
        )));
    }
    if let Some(url) = &args.server {
        if !(url.starts_with("http://") && url.len() > "http://".len()) {
            return Err(CliError::usage(format!(
                "--server {url} is not an http://HOST[:PORT] URL"
            )));
        }
    }
    if args.system_id == 0 {
        return Err(CliError::usage(
            "--system-id 0 is outside the allowed range [1, 255] (0 is the broadcast id)",
        ));
    }
    let file = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| CliError::usage(format!("--config {}: {e}", path.display())))?;
            toml::from_str::<VehicleFile>(&text)
                .map_err(|e| CliError::usage(format!("--config {}: {e}", path.display())))?
        }
        None => VehicleFile::default(),
    };
    let mut vehicles = BTreeMap::new();
    for (system, aircraft) in file.vehicles {
        let id = system
            .parse::<u8>()
            .ok()
            .filter(|&s| s != 0)
            .ok_or_else(|| {
                CliError::usage(format!(
                    "--config [vehicles]: `{system}` is not a system id in [1, 255]"
                ))
            })?;
        vehicles.insert(id, aircraft);
    }
    let default_aircraft = args.aircraft.or(file.aircraft);
    if default_aircraft.is_none() && vehicles.is_empty() {
        return Err(CliError::usage(
            "--aircraft: required unless --config maps system ids under [vehicles]",
        ));
    }
    let config = Config::load(None, |k| std::env::var(k).ok(), args.service.layer())
        .map_err(|e| CliError::usage(e.to_string()))?;
    check_database(&config)?;
    let terrain = open_dem(&config)?;
    init_logging(&config);
    let mut state = AppState::new(config);
    for (flag, id) in default_aircraft
        .iter()
        .map(|a| ("--aircraft".to_string(), a))
        .chain(
            vehicles
                .iter()
                .map(|(s, a)| (format!("--config [vehicles] {s}"), a)),
        )
    {
        if state.aircraft(id).is_none() {
            return Err(CliError::usage(format!(
                "{flag}: unknown aircraft `{id}`; available: {}",
                state.aircraft_ids().join(", ")
            )));
        }
    }
    if let Some(dem) = terrain {
        state = state.with_terrain(Arc::new(dem));
    }
    let sites = state
        .load_catalogue()
        .map_err(|e| CliError::Other(anyhow::anyhow!("catalogue: {e}")))?;
    tracing::info!(sites, db = %state.config.db_path.display(), "catalogue loaded");
    let metrics = Arc::new(Metrics::default());
    if let Some(addr) = args.metrics_bind {
        let listener = TcpListener::bind(addr)
            .map_err(|e| CliError::usage(format!("--metrics-bind {addr}: {e}")))?;
        tracing::info!(addr = %listener.local_addr().unwrap_or(addr), "metrics on GET /metrics");
        metrics::serve(listener, metrics.clone());
    }
    let bridge = crate::mavlink::Config {
        endpoint,
        default_aircraft,
        vehicles,
        rally: args.rally,
        rate_hz: args.rate_hz,
        stale: Duration::from_secs_f64(args.stale_s),
        system_id: args.system_id,
        server: args.server,
    };
    crate::mavlink::run(bridge, Arc::new(state), metrics).map_err(|e| {
        CliError::usage(format!(
            "--connect {}: {e} (forms: {ENDPOINT_FORMS})",
            args.connect
        ))
    })
}
