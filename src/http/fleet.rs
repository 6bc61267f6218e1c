//! `PUT|GET|DELETE /v1/fleet/{vehicle_id}`, `GET /v1/fleet`, `GET /v1/fleet/stream`: the live
//! fleet. A vehicle reports its position (write key); the report is checked exactly as a
//! `GET /v1/reach` query (the same 4xx, the aircraft above the terrain on a server with a DEM),
//! held in the bounded registry of [`crate::fleet`], and its reach is computed on the solver
//! threads — at once, or once `fleet_min_interval_ms` has passed since the vehicle's last
//! computation began (reports meanwhile fold into one more). Each change is pushed to every
//! `stream` client as a Server-Sent Event; the broadcast is bounded ([`STREAM_BUFFER`] events),
//! so a client that reads too slowly misses events and is told how many (`lagged`), and the
//! server never waits for it. A vehicle silent for `fleet_stale_s` is stale, for `fleet_drop_s`
//! dropped.

use super::compute::INLINE_COST_US;
use super::error::{ApiError, Problem};
use super::input::json_body::JsonBody;
use super::middleware::auth::WriteAccess;
use super::reach;
use super::reach_response::ReachResponse;
use super::state::AppState;
use crate::fleet::{check_id, Refused, Registry, Settings};
use crate::rounding;
use crate::situation::answer::{ReachSite, SpeedsFlown};
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::routing::get;
use axum::{Json, Router};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::convert::Infallible;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, Weak};
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use tokio::sync::{broadcast, watch};
use utoipa::ToSchema;

/// Events the stream buffers for its slowest client; one further behind misses the oldest.
pub const STREAM_BUFFER: usize = 1024;
/// How far ahead of the server's clock a report's `time` may be (s).
pub const MAX_FUTURE_S: f64 = 10.0;
/// How often stale vehicles are looked for.
const SWEEP_EVERY: Duration = Duration::from_secs(1);
/// Comment lines sent on an idle stream, so proxies and the idle timeout keep it open.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

/// A vehicle's position report (`PUT /v1/fleet/{vehicle_id}`).
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Report {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Altitude, m AMSL.
    pub alt_m: f64,
    /// Heading, degrees true.
    pub heading_deg: f64,
    /// Aircraft profile id (GET /v1/aircraft).
    pub aircraft: String,
    /// Present airspeed, m/s EAS (default: the speed to fly on the heading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eas_mps: Option<f64>,
    /// The glide airspeed the vehicle's autopilot is set to, m/s EAS: every straight leg and
    /// circuit of its answers is flown at it (default: the profile's `[speeds] glide_eas_mps`,
    /// else the speed to fly), within the polar's speed range as `GET /v1/reach` checks it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub glide_eas_mps: Option<f64>,
    /// The turns' airspeed, m/s EAS (default: the glide speed × √(sec bank)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_eas_mps: Option<f64>,
    /// Constant wind `FROM/SPEED` with `kt` or `mps`, e.g. `270/10kt` (at most one of `wind`
    /// and `wind_case`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<String>,
    /// Named wind profile (GET /v1/wind-cases; default `calm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind_case: Option<String>,
    /// When the position was measured: RFC 3339 (`2026-12-17T15:04:05Z`) or Unix seconds.
    /// Echoed as RFC 3339.
    #[schema(value_type = String)]
    pub time: Value,
}

impl Report {
    /// The report's time as Unix seconds (400 naming `time` if it is neither form).
    fn time_s(&self) -> Result<f64, ApiError> {
        let bad = || {
            ApiError::bad_param(
                "time",
                "an RFC 3339 date-time such as 2026-12-17T15:04:05Z, or Unix seconds",
            )
        };
        match &self.time {
            Value::Number(n) => n.as_f64().filter(|t| t.is_finite()).ok_or_else(bad),
            Value::String(s) => chrono::DateTime::parse_from_rfc3339(s)
                .map(|t| t.timestamp() as f64 + f64::from(t.timestamp_subsec_nanos()) * 1e-9)
                .map_err(|_| bad()),
            _ => Err(bad()),
        }
    }

    /// The report as `GET /v1/reach` query parameters.
    pub fn pairs(&self) -> Vec<(String, String)> {
        let mut pairs = vec![
            ("lat".to_string(), self.lat.to_string()),
            ("lon".to_string(), self.lon.to_string()),
            ("alt_m".to_string(), self.alt_m.to_string()),
            ("heading_deg".to_string(), self.heading_deg.to_string()),
            ("aircraft".to_string(), self.aircraft.clone()),
        ];
        let optional = [
            ("eas_mps", self.eas_mps.map(|v| v.to_string())),
            ("glide_eas_mps", self.glide_eas_mps.map(|v| v.to_string())),
            ("turn_eas_mps", self.turn_eas_mps.map(|v| v.to_string())),
            ("wind", self.wind.clone()),
            ("wind_case", self.wind_case.clone()),
        ];
        pairs.extend(
            optional
                .into_iter()
                .filter_map(|(k, v)| v.map(|v| (k.to_string(), v))),
        );
        pairs
    }
}

/// A reach computed for one report.
#[derive(Debug, Clone)]
struct Computed {
    /// Time of the report it was computed for.
    for_time_s: f64,
    /// When it was computed (Unix s).
    at_s: f64,
    /// The answer (or the problem that stopped it).
    answer: Result<Arc<ReachResponse>, Problem>,
}

/// What the registry holds per vehicle.
#[derive(Debug, Clone)]
struct Vehicle {
    report: Report,
    received_s: f64,
    computed: Option<Computed>,
}

/// A vehicle's latest reach, summarised.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ReachSummary {
    /// Time of the report it was computed for (RFC 3339).
    pub report_time: String,
    /// Whether that is the vehicle's latest report (false while the latest one is computed).
    pub current: bool,
    /// When it was computed (RFC 3339).
    pub computed_at: String,
    /// The best landing option (the first of `GET /v1/reach`), if any site is in range.
    pub best: Option<ReachSite>,
    /// The best option's excess after the margins, m (negative: not reachable).
    #[serde(serialize_with = "rounding::ser::spare_metres_opt")]
    pub excess_m: Option<f64>,
    /// Reachable landing options among the `GET /v1/reach` answer's (its default `limit`).
    pub reachable: usize,
    /// How they were solved: `table` or `exact` (as `GET /v1/reach`).
    pub solver: &'static str,
    /// The airspeeds the answer is flown at: the report's, else the profile's.
    #[serde(flatten)]
    pub speeds: SpeedsFlown,
    /// Every option of the answer, ranked (`GET /v1/fleet/{id}` and the stream only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub options: Option<Vec<ReachSite>>,
}

/// One vehicle as the API shows it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct VehicleView {
    /// The vehicle id.
    pub id: String,
    /// Its latest report (`time` as RFC 3339).
    pub report: Report,
    /// When the server received it (RFC 3339).
    pub received_at: String,
    /// Age of the report at the server's clock, s.
    pub age_s: f64,
    /// Older than `fleet_stale_s`: its position and reach are no longer current.
    pub stale: bool,
    /// The latest reach computed (null until the first one is).
    pub reach: Option<ReachSummary>,
    /// The problem that stopped the latest computation (then `reach` is null).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reach_error: Option<Problem>,
}

/// `GET /v1/fleet`.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FleetList {
    /// The server's clock (RFC 3339), which every `age_s` is measured on.
    pub server_time: String,
    /// A vehicle is stale after this, s.
    pub stale_after_s: f64,
    /// And dropped after this, s.
    pub drop_after_s: f64,
    /// Every vehicle, by id.
    pub vehicles: Vec<VehicleView>,
}

/// A vehicle leaving the fleet (stream event `removed`).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Removed {
    /// The vehicle id.
    pub id: String,
    /// `deleted` or `dropped` (silent for `fleet_drop_s`).
    pub reason: &'static str,
}

/// One stream event: its name and JSON data, serialised once for every client.
#[derive(Debug, Clone)]
struct Broadcast {
    name: &'static str,
    data: Arc<str>,
}

/// The fleet: the registry, its event broadcast, and the stream's shutdown switch.
#[derive(Debug)]
pub struct FleetHub {
    registry: Mutex<Registry<Vehicle>>,
    events: broadcast::Sender<Broadcast>,
    closing: watch::Sender<bool>,
    sweeping: AtomicBool,
}

/// Now, Unix seconds.
fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Unix seconds as RFC 3339 (UTC, milliseconds).
fn rfc3339(t_s: f64) -> String {
    let ms = (t_s * 1000.0).round() as i64;
    chrono::DateTime::from_timestamp_millis(ms).map_or_else(
        || t_s.to_string(),
        |t| t.to_rfc3339_opts(chrono::SecondsFormat::Millis, true),
    )
}

impl FleetHub {
    /// An empty fleet with the configured limits.
    pub fn new(config: &crate::config::Config) -> Self {
        let settings = Settings {
            max_vehicles: config.fleet_max_vehicles,
            stale_after_s: config.fleet_stale_s as f64,
            drop_after_s: config.fleet_drop_s as f64,
            min_interval_s: config.fleet_min_interval_ms as f64 / 1000.0,
            max_future_s: MAX_FUTURE_S,
        };
        FleetHub {
            registry: Mutex::new(Registry::new(settings)),
            events: broadcast::channel(STREAM_BUFFER).0,
            closing: watch::channel(false).0,
            sweeping: AtomicBool::new(false),
        }
    }

    /// End every open stream (the server is shutting down: a stream never ends by itself).
    pub fn close(&self) {
        self.closing.send_replace(true);
    }

    /// Vehicles held.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// Whether no vehicle is held.
    pub fn is_empty(&self) -> bool {
        self.lock().is_empty()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Registry<Vehicle>> {
        self.registry.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn send(&self, name: &'static str, data: &impl Serialize) {
        match serde_json::to_string(data) {
            // No receiver is not an error: nobody is watching.
            Ok(json) => {
                let _ = self.events.send(Broadcast {
                    name,
                    data: json.into(),
                });
            }
            Err(e) => tracing::error!(error = %e, "fleet event not serialised"),
        }
    }

    /// The view of vehicle `id` at `now_s` (with every reach option if `detail`).
    fn view(
        registry: &Registry<Vehicle>,
        id: &str,
        now_s: f64,
        detail: bool,
    ) -> Option<VehicleView> {
        let e = registry.get(id)?;
        let v = &e.value;
        let mut report = v.report.clone();
        report.time = Value::String(rfc3339(e.time_s));
        let (reach, reach_error) = match &v.computed {
            None => (None, None),
            Some(c) => match &c.answer {
                Err(p) => (None, Some(p.clone())),
                Ok(r) => {
                    let best = r.sites.first().cloned();
                    (
                        Some(ReachSummary {
                            report_time: rfc3339(c.for_time_s),
                            current: c.for_time_s == e.time_s,
                            computed_at: rfc3339(c.at_s),
                            excess_m: best.as_ref().and_then(|b| b.excess_after_margins_m),
                            best,
                            reachable: r.sites.iter().filter(|s| s.reachable).count(),
                            solver: r.solver,
                            speeds: r.query.flight.speeds,
                            options: detail.then(|| r.sites.clone()),
                        }),
                        None,
                    )
                }
            },
        };
        Some(VehicleView {
            id: id.to_string(),
            report,
            received_at: rfc3339(v.received_s),
            age_s: now_s - e.time_s,
            stale: registry.is_stale(e.time_s, now_s),
            reach,
            reach_error,
        })
    }

    fn list(&self, detail: bool) -> FleetList {
        let now = now_s();
        let registry = self.lock();
        let s = *registry.settings();
        let vehicles = registry
            .iter()
            .filter_map(|(id, _)| Self::view(&registry, id, now, detail))
            .collect();
        FleetList {
            server_time: rfc3339(now),
            stale_after_s: s.stale_after_s,
            drop_after_s: s.drop_after_s,
            vehicles,
        }
    }

    /// Push the current view of `id` to the stream.
    fn announce(&self, id: &str) {
        let view = Self::view(&self.lock(), id, now_s(), true);
        if let Some(view) = view {
            self.send("vehicle", &view);
        }
    }

    /// Look for stale and silent vehicles every [`SWEEP_EVERY`] while the state lives (started
    /// by the first report).
    fn start_sweeping(&self, state: &Arc<AppState>) {
        if self.sweeping.swap(true, Ordering::AcqRel) {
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
    state.fleet.start_sweeping(&state);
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
