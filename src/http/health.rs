//! `GET /healthz` (the process is up), `GET /readyz` (the catalogue is loaded: 503 until then)
//! and `GET /metrics` (Prometheus), for load balancers, orchestrators and monitoring.

use super::error::ApiError;
use super::state::AppState;
use axum::extract::State;
use axum::http::{header, HeaderValue};
use axum::response::IntoResponse;
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use std::sync::Arc;
use utoipa::ToSchema;

/// Health or readiness status.
#[derive(Debug, Serialize, ToSchema)]
pub struct HealthStatus {
    /// `ok` (healthz) or `ready` (readyz).
    pub status: &'static str,
    /// Landing sites in the in-memory index.
    pub catalogue_sites: usize,
}

/// Liveness: 200 as long as the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations", operation_id = "healthz",
    responses((status = 200, description = "the process is up", body = HealthStatus)))]
pub async fn healthz(State(state): State<Arc<AppState>>) -> Json<HealthStatus> {
    Json(HealthStatus {
        status: "ok",
        catalogue_sites: state.catalogue_size(),
    })
}

/// Readiness: 200 once the catalogue is loaded and while the catalogue database can be read
/// (caught up after every reconnect); 503 problem before and while it cannot.
#[utoipa::path(get, path = "/readyz", tag = "operations", operation_id = "readyz",
    responses((status = 200, description = "ready to answer every endpoint", body = HealthStatus),
              (status = 503, description = "the catalogue is still loading, or its database cannot be read", body = super::error::Problem, content_type = "application/problem+json")))]
pub async fn readyz(State(state): State<Arc<AppState>>) -> Result<Json<HealthStatus>, ApiError> {
    if !state.is_ready() {
        return Err(ApiError::NotReady);
    }
    if !state.replica.ready() {
        return Err(ApiError::Unavailable(format!(
            "the catalogue database cannot be read: answering reads from generation {}, \
             not ready until it is back and caught up",
            state.replica.applied()
        )));
    }
    Ok(Json(HealthStatus {
        status: "ready",
        catalogue_sites: state.catalogue_size(),
    }))
}

/// The Prometheus scrape endpoint.
#[utoipa::path(get, path = "/metrics", tag = "operations", operation_id = "getMetrics",
    responses((status = 200, description = "Prometheus text exposition format 0.0.4", body = String, content_type = "text/plain")))]
pub async fn get_metrics(State(state): State<Arc<AppState>>) -> impl IntoResponse {
    let mut body = state.metrics.render(
        state.is_ready(),
        state.catalogue_size(),
        state.glide_tables.len(),
    );
    let [(map_bytes, map_capacity), (tile_bytes, tile_capacity)] = state.tiles.usage();
    let (table_bytes, table_capacity) = state.glide_tables.usage();
    for (name, help, value) in [
        (
            "reachmap_map_cache_bytes",
            "Bytes of reachable-height maps held.",
            map_bytes,
        ),
        (
            "reachmap_map_cache_capacity_bytes",
            "Bytes of maps the cache may hold (map_cache_bytes).",
            map_capacity,
        ),
        (
            "reachmap_tile_cache_bytes",
            "Bytes of rendered tiles held.",
            tile_bytes,
        ),
        (
            "reachmap_tile_cache_capacity_bytes",
            "Bytes of tiles the cache may hold (tile_cache_bytes).",
            tile_capacity,
        ),
        (
            "reachmap_table_cache_bytes",
            "Bytes of glide tables held.",
            table_bytes,
        ),
        (
            "reachmap_table_cache_capacity_bytes",
            "Bytes of glide tables the cache may hold (table_cache_bytes).",
            table_capacity,
        ),
        (
            "reachmap_sweep_cache_bytes",
            "Bytes of join points' terrain sweeps held.",
            state.sweeps.stats().bytes,
        ),
        (
            "reachmap_sweep_cache_capacity_bytes",
            "Bytes of terrain sweeps the cache may hold (sweep_cache_bytes).",
            state.sweeps.budget_bytes(),
        ),
        (
            "reachmap_solver_computations",
            "Computations queued or running on the solver threads.",
            state.compute.in_flight(),
        ),
    ] {
        body.push_str(&format!(
            "# HELP {name} {help}\n# TYPE {name} gauge\n{name} {value}\n"
        ));
    }
    let replica = &state.replica;
    for (name, help, value) in [
        (
            "reachmap_catalogue_generation",
            "Catalogue database generation this replica has applied (its caches are keyed by it).",
            replica.applied() as f64,
        ),
        (
            "reachmap_database_generation",
            "Newest catalogue generation read from the database.",
            replica.seen() as f64,
        ),
        (
            "reachmap_catalogue_lag_generations",
            "Generations read from the database but not applied yet.",
            replica.seen().saturating_sub(replica.applied()) as f64,
        ),
        (
            "reachmap_database_up",
            "1 while the catalogue database could be read at the last try.",
            f64::from(u8::from(replica.connected())),
        ),
        (
            "reachmap_database_read_age_seconds",
            "Seconds since the catalogue database was last read (a bound on how stale this replica can be; -1 before the first read).",
            replica.read_age_s().unwrap_or(-1.0),
        ),
    ] {
        body.push_str(&format!(
            "# HELP {name} {help}\n# TYPE {name} gauge\n{name} {value}\n"
        ));
    }
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
        )],
        body,
    )
}

/// `GET /healthz`, `GET /readyz`, `GET /metrics`.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/metrics", get(get_metrics))
}
