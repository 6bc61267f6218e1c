//! The live fleet's state: each vehicle's latest report and reach in the bounded registry of
//! [`crate::fleet`], the views the API shows of them, and the broadcast of every change to the
//! stream's clients (`http::fleet` has the routes that report, read and stream it).

use super::error::{ApiError, Problem};
use super::reach_response::ReachResponse;
use crate::fleet::{Registry, Settings};
use crate::rounding;
use crate::situation::answer::{ReachSite, SpeedsFlown};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};
use tokio::sync::{broadcast, watch};
use utoipa::ToSchema;

/// Events the stream buffers for its slowest client; one further behind misses the oldest.
pub const STREAM_BUFFER: usize = 1024;
/// How far ahead of the server's clock a report's `time` may be (s).
pub const MAX_FUTURE_S: f64 = 10.0;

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
    pub(super) fn time_s(&self) -> Result<f64, ApiError> {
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
pub(super) struct Computed {
    /// Time of the report it was computed for.
    pub(super) for_time_s: f64,
    /// When it was computed (Unix s).
    pub(super) at_s: f64,
    /// The answer (or the problem that stopped it).
    pub(super) answer: Result<Arc<ReachResponse>, Problem>,
}

/// What the registry holds per vehicle.
#[derive(Debug, Clone)]
pub(super) struct Vehicle {
    pub(super) report: Report,
    pub(super) received_s: f64,
    pub(super) computed: Option<Computed>,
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
pub(super) struct Broadcast {
    pub(super) name: &'static str,
    pub(super) data: Arc<str>,
}

/// The fleet: the registry, its event broadcast, and the stream's shutdown switch.
#[derive(Debug)]
pub struct FleetHub {
    registry: Mutex<Registry<Vehicle>>,
    pub(super) events: broadcast::Sender<Broadcast>,
    pub(super) closing: watch::Sender<bool>,
    /// Whether the sweep of stale vehicles has been started (`http::fleet`).
    pub(super) sweeping: AtomicBool,
}

/// Now, Unix seconds.
pub(super) fn now_s() -> f64 {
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

    pub(super) fn lock(&self) -> std::sync::MutexGuard<'_, Registry<Vehicle>> {
        self.registry.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub(super) fn send(&self, name: &'static str, data: &impl Serialize) {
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
    pub(super) fn view(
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

    pub(super) fn list(&self, detail: bool) -> FleetList {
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
    pub(super) fn announce(&self, id: &str) {
        let view = Self::view(&self.lock(), id, now_s(), true);
        if let Some(view) = view {
            self.send("vehicle", &view);
        }
    }
}
