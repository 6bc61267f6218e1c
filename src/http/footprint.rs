//! `GET /v1/footprint`: the glide footprint (method §11 / method §14.8 bearing envelope, or the
//! paper's heading fan) at a floor altitude, as an RFC 7946 Feature: the polygon (`[lon, lat]`)
//! plus the samples and the echoed query in its properties.

use super::error::ApiError;
use super::input::flight_query::{FlightQuery, FLIGHT_PARAMS};
use super::input::params::QueryParams;
use super::input::spec::{closed, number, query_names, Kind, Param};
use super::state::AppState;
use crate::flight::reach::footprint::{bearing_envelope, heading_fan};
use crate::flight::Vec2;
use crate::situation::{ScheduleEcho, ALT_M};
use axum::extract::{Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use geojson::{Feature, Geometry};
use serde_json::{json, Value};
use std::sync::Arc;
use std::time::Instant;

/// The parameters of `GET /v1/footprint` besides the flight's.
pub const FOOTPRINT_PARAMS: &[Param] = &[FLOOR, STEP, FAN];

const FLOOR: Param = Param::query(
    "floor_m",
    number(ALT_M, "m AMSL", Some(0.0)),
    "altitude the footprint is drawn at (below alt_m)",
);
const STEP: Param = Param::query(
    "step_deg",
    closed(1.0, 90.0, "degrees", Some(5.0)),
    "sample spacing",
);
const FAN: Param = Param::query(
    "fan",
    Kind::OneOf {
        values: &["bearing", "heading"],
        default: Some("bearing"),
    },
    "bearing: the longest range along each ground bearing, turns up to 360°; heading: the paper's fan",
);

/// Compute the footprint polygon and its samples.
#[utoipa::path(get, path = "/v1/footprint", tag = "reach", operation_id = "getFootprint",
    responses((status = 200, description = "GeoJSON Feature (Polygon) with `samples` in its properties", content_type = "application/geo+json"),
              (status = 400, body = super::error::Problem, content_type = "application/problem+json"),
              (status = 422, body = super::error::Problem, content_type = "application/problem+json")))]
pub async fn get_footprint(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Response, ApiError> {
    let started = Instant::now();
    let mut q = QueryParams::new(pairs, &query_names(&[FLIGHT_PARAMS, FOOTPRINT_PARAMS]));
    let flight = FlightQuery::parse(&mut q, &state);
    // A value that failed its check is replaced here; `finish` refuses the request.
    let floor_m = q.number(&FLOOR).unwrap_or_default();
    let step_deg = q.number(&STEP).unwrap_or(1.0);
    let fan = q.one_of(&FAN).unwrap_or_default();
    if let Some(f) = &flight {
        if floor_m >= f.start.alt_m {
            q.reject_range(
                "floor_m",
                format!("{floor_m} must be below alt_m {}", f.start.alt_m),
            );
        }
    }
    q.finish()?;
    let f = flight.ok_or_else(|| ApiError::internal("flight parse without error"))?;
    let step_rad = step_deg.to_radians();
    let fail = |e: crate::flight::reach::footprint::FootprintError| {
        ApiError::out_of_range("flight", e.to_string())
    };
    let (ring, samples): (Vec<Vec2>, Vec<Value>) = if fan == "heading" {
        let fan = heading_fan(&f.descent, f.start, f.delay_s, floor_m, step_rad).map_err(fail)?;
        let samples = fan
            .iter()
            .map(|s| {
                let ll = f.frame.to_latlon(s.end);
                json!({"turn_deg": s.turn_rad.to_degrees(), "final_heading_deg": s.final_heading_rad.to_degrees(),
                       "end_lat": ll.lat_deg, "end_lon": ll.lon_deg, "ground_range_m": s.end.norm(),
                       "time_s": s.time_s, "turn_height_loss_m": s.turn_height_loss_m,
                       "schedule": ScheduleEcho::from(s.schedule)})
            })
            .collect();
        (fan.iter().map(|s| s.end).collect(), samples)
    } else {
        let env =
            bearing_envelope(&f.descent, f.start, f.delay_s, floor_m, step_rad).map_err(fail)?;
        let samples = env
            .iter()
            .map(|s| {
                let ll = f.frame.to_latlon(s.end);
                json!({"bearing_deg": s.bearing_rad.to_degrees(), "max_range_m": s.max_range_m,
                       "end_lat": ll.lat_deg, "end_lon": ll.lon_deg, "turn_deg": s.turn_rad.to_degrees(),
                       "time_s": s.time_s, "schedule": ScheduleEcho::from(s.schedule)})
            })
            .collect();
        (env.iter().map(|s| s.end).collect(), samples)
    };
    let properties = json!({
        "query": f.echo,
        "fan": fan,
        "floor_m": floor_m,
        "step_deg": step_deg,
        "samples": samples,
        "computation_ms": started.elapsed().as_secs_f64() * 1000.0,
    });
    let feature = Feature {
        geometry: Some(Geometry::from(&f.frame.polygon(&ring))),
        properties: properties.as_object().cloned(),
        ..Feature::default()
    };
    // Through a serde_json value, whose maps sort their keys: the order the service has always written.
    let doc = serde_json::to_value(&feature)?;
    Ok((
        [(header::CONTENT_TYPE, "application/geo+json")],
        doc.to_string(),
    )
        .into_response())
}

/// `GET /v1/footprint`.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/v1/footprint", get(get_footprint))
}
