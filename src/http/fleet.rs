//! `PUT|GET|DELETE /v1/fleet/{vehicle_id}`, `GET /v1/fleet`, `GET /v1/fleet/stream`: the live
//! fleet. A vehicle reports its position (write key); the report is checked exactly as a
//! `GET /v1/reach` query (the same 4xx, the aircraft above the terrain on a server with a DEM),
//! held in the bounded registry of [`crate::fleet`], and its reach is computed on the solver
//! threads — at once, or once `fleet_min_interval_ms` has passed since the vehicle's last
//! computation began (reports meanwhile fold into one more). Each change is pushed to every
//! `stream` client as a Server-Sent Event; the broadcast is bounded
//! ([`STREAM_BUFFER`](super::fleet_hub::STREAM_BUFFER) events), so a client that reads too slowly
//! misses events and is told how many (`lagged`), and the server never waits for it. A vehicle silent for `fleet_stale_s` is stale, for `fleet_drop_s`
//! dropped.

use super::compute::INLINE_COST_US;
use super::error::ApiError;
use super::fleet_hub::{
    now_s, Computed, FleetHub, FleetList, Removed, Report, Vehicle, VehicleView,
};
use super::input::json_body::JsonBody;
use super::middleware::auth::WriteAccess;
use super::reach;
use super::state::AppState;
use crate::fleet::{check_id, Refused};
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use std::convert::Infallible;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Weak};
use std::time::Duration;
use tokio::sync::broadcast;

/// How often stale vehicles are looked for.
const SWEEP_EVERY: Duration = Duration::from_secs(1);
/// Comment lines sent on an idle stream, so proxies and the idle timeout keep it open.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

/// Look for stale and silent vehicles of `state`'s fleet every [`SWEEP_EVERY`] while the state
/// lives (started by the first report).
fn start_sweeping(state: &Arc<AppState>) {
    if state.fleet.sweeping.swap(true, Ordering::AcqRel) {
        return;
    }
    let state: Weak<AppState> = Arc::downgrade(state);
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(SWEEP_EVERY);
        loop {
            tick.tick().await;
            let Some(state) = state.upgrade() else {
                return;
            };
            let hub = &state.fleet;
            let swept = hub.lock().sweep(now_s());
            for id in &swept.stale {
                hub.announce(id);
            }
            for id in swept.dropped {
                tracing::info!(vehicle = %id, "fleet vehicle dropped: silent too long");
                hub.send(
                    "removed",
                    &Removed {
                        id,
                        reason: "dropped",
                    },
                );
            }
        }
    });
}

/// Compute the reach of vehicle `id` after `wait_s`, then again as long as reports arrived
/// while it computed (each run on a solver thread, at most once per `fleet_min_interval_ms`).
fn compute_later(state: Arc<AppState>, id: String, wait_s: f64) {
    tokio::spawn(async move {
        let mut wait_s = wait_s;
        loop {
            if wait_s > 0.0 {
                tokio::time::sleep(Duration::from_secs_f64(wait_s)).await;
            }
            let snapshot = state
                .fleet
                .lock()
                .start(&id, now_s())
                .map(|v| (v.report.pairs(), v.report.clone()));
            let Some((pairs, report)) = snapshot else {
                return;
            };
            let Ok(for_time_s) = report.time_s() else {
                return;
            };
            let st = state.clone();
            let answer = state
                .compute
                .run(u64::MAX, move |deadline| {
                    reach::answer(pairs, &st, deadline)
                })
                .await
                .map(Arc::new)
                .map_err(|e| e.to_problem());
            let computed = Computed {
                for_time_s,
                at_s: now_s(),
                answer,
            };
            let again = state.fleet.lock().finish(&id, now_s(), |v| {
                // A later report's answer is never replaced by an earlier one's.
                if v.computed
                    .as_ref()
                    .is_none_or(|c| c.for_time_s <= for_time_s)
                {
                    v.computed = Some(computed);
                }
            });
            state.fleet.announce(&id);
            match again {
                Some(w) => wait_s = w,
                None => return,
            }
        }
    });
}

/// The 4xx of a report the registry refused.
fn refused(e: Refused) -> ApiError {
    match e {
        Refused::OutOfWindow { .. } => ApiError::out_of_range("time", e.to_string()),
        Refused::Full { .. } | Refused::OutOfOrder { .. } => ApiError::Conflict(e.to_string()),
    }
}

/// The vehicle id of a path, checked (422 naming `vehicle_id`).
fn vehicle_id(id: String) -> Result<String, ApiError> {
    check_id(&id).map_err(|reason| ApiError::out_of_range("vehicle_id", reason))?;
    Ok(id)
}

/// Report a vehicle's position (bearer API key): 201 for a new vehicle, 200 otherwise, with the
/// vehicle as held (its reach is computed after the answer and pushed to the stream).
#[utoipa::path(put, path = "/v1/fleet/{vehicle_id}", tag = "fleet", operation_id = "putFleetVehicle",
    params(("vehicle_id" = String, Path, description = "1 ..= 64 characters of A-Z a-z 0-9 . _ -")),
    request_body = Report,
    security(("api_key" = [])),
    responses((status = 200, description = "updated", body = VehicleView),
              (status = 201, description = "a new vehicle", body = VehicleView),
              super::error::ParamRefusals,
              super::error::KeyRefusals,
              (status = 409, description = "the fleet is full, or the report is older than the vehicle's latest", body = super::error::Problem, content_type = "application/problem+json"),
              super::error::UnavailableRefusal))]
pub async fn put_vehicle(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    Path(id): Path<String>,
    JsonBody(report): JsonBody<Report>,
) -> Result<(StatusCode, Json<VehicleView>), ApiError> {
    let id = vehicle_id(id)?;
    let time_s = report.time_s()?;
    if !state.is_ready() {
        return Err(ApiError::NotReady);
    }
    // The reach query's own checks; the DEM read (when there is one) on a solver thread.
    let cost_us = if state.terrain.is_some() {
        INLINE_COST_US + 1
    } else {
        0
    };
    let (st, pairs) = (state.clone(), report.pairs());
    state
        .compute
        .run(cost_us, move |_| reach::check(pairs, &st))
        .await?;
    let now = now_s();
    let (taken, view) = {
        let mut registry = state.fleet.lock();
        let (taken, vehicle) = registry
            .report(&id, time_s, now, || Vehicle {
                report: report.clone(),
                received_s: now,
                computed: None,
            })
            .map_err(refused)?;
        vehicle.report = report;
        vehicle.received_s = now;
        (taken, FleetHub::view(&registry, &id, now, true))
    };
    let view = view.ok_or_else(|| ApiError::internal("a vehicle just reported is missing"))?;
    state.fleet.send("vehicle", &view);
    start_sweeping(&state);
    if let Some(wait_s) = taken.compute_in_s {
        compute_later(state.clone(), id, wait_s);
    }
    let status = if taken.created {
        StatusCode::CREATED
    } else {
        StatusCode::OK
    };
    Ok((status, Json(view)))
}

/// Every vehicle with its latest reach summary (no option lists).
#[utoipa::path(get, path = "/v1/fleet", tag = "fleet", operation_id = "listFleet",
    responses((status = 200, body = FleetList)))]
pub async fn list(State(state): State<Arc<AppState>>) -> Json<FleetList> {
    Json(state.fleet.list(false))
}

/// One vehicle with its latest reach and every option of it.
#[utoipa::path(get, path = "/v1/fleet/{vehicle_id}", tag = "fleet", operation_id = "getFleetVehicle",
    params(("vehicle_id" = String, Path, description = "the vehicle id")),
    responses((status = 200, body = VehicleView),
              super::error::NotFoundRefusal,
              super::error::RangeRefusal))]
pub async fn show(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<VehicleView>, ApiError> {
    let id = vehicle_id(id)?;
    let view = FleetHub::view(&state.fleet.lock(), &id, now_s(), true);
    view.map(Json)
        .ok_or_else(|| ApiError::NotFound(format!("no vehicle `{id}`")))
}

/// Remove a vehicle (bearer API key): 204, 404 if there is none.
#[utoipa::path(delete, path = "/v1/fleet/{vehicle_id}", tag = "fleet", operation_id = "deleteFleetVehicle",
    params(("vehicle_id" = String, Path, description = "the vehicle id")),
    security(("api_key" = [])),
    responses((status = 204, description = "deleted"),
              super::error::KeyRefusals,
              super::error::NotFoundRefusal,
              super::error::RangeRefusal))]
pub async fn remove(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    let id = vehicle_id(id)?;
    if state.fleet.lock().remove(&id).is_none() {
        return Err(ApiError::NotFound(format!("no vehicle `{id}`")));
    }
    state.fleet.send(
        "removed",
        &Removed {
            id,
            reason: "deleted",
        },
    );
    Ok(StatusCode::NO_CONTENT)
}

/// What a stream client missed (event `lagged`): it should `GET /v1/fleet` again.
#[derive(Debug, Serialize)]
struct Lagged {
    missed: u64,
}

/// The fleet as Server-Sent Events: first `snapshot` (the whole fleet, as `GET /v1/fleet` with
/// every option), then `vehicle` (one vehicle's new state or reach), `removed`, and `lagged`
/// (this client fell more than the buffer behind and missed `missed` events).
#[utoipa::path(get, path = "/v1/fleet/stream", tag = "fleet", operation_id = "streamFleet",
    responses((status = 200, description = "events `snapshot` (FleetList), `vehicle` (VehicleView), `removed` (Removed), `lagged` ({missed})",
               content_type = "text/event-stream", body = String)))]
pub async fn stream(
    State(state): State<Arc<AppState>>,
) -> Sse<impl futures_util::Stream<Item = Result<Event, Infallible>>> {
    // Subscribed before the snapshot is taken: nothing falls between the two.
    let events = state.fleet.events.subscribe();
    let closing = state.fleet.closing.subscribe();
    let first = json_event("snapshot", &state.fleet.list(true));
    let stream = futures_util::stream::unfold(
        (Some(first), events, closing),
        |(first, mut events, mut closing)| async move {
            if let Some(first) = first {
                return Some((Ok(first), (None, events, closing)));
            }
            let received = tokio::select! {
                r = events.recv() => r,
                _ = closing.wait_for(|&c| c) => return None,
            };
            let event = match received {
                Ok(b) => Event::default().event(b.name).data(&*b.data),
                Err(broadcast::error::RecvError::Lagged(missed)) => {
                    json_event("lagged", &Lagged { missed })
                }
                Err(broadcast::error::RecvError::Closed) => return None,
            };
            Some((Ok(event), (None, events, closing)))
        },
    );
    Sse::new(stream).keep_alive(KeepAlive::new().interval(KEEP_ALIVE))
}

/// An event named `name` whose data is `data` as JSON.
fn json_event(name: &'static str, data: &impl Serialize) -> Event {
    Event::default()
        .event(name)
        .data(serde_json::to_string(data).unwrap_or_else(|_| "null".to_string()))
}

/// The fleet routes.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/v1/fleet", get(list))
        .route("/v1/fleet/stream", get(stream))
        .route(
            "/v1/fleet/{vehicle_id}",
            get(show).put(put_vehicle).delete(remove),
        )
}
