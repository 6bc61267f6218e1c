//! `GET /v1/footprint`: the glide footprint (method §11 / method §14.8 bearing envelope, or the
//! paper's heading fan) at a floor altitude, as an RFC 7946 Feature: the polygon (`[lon, lat]`)
//! plus the samples and the echoed query in its properties.

use super::error::ApiError;
use super::input::flight_query::{FlightQuery, FLIGHT_PARAMS};
use super::input::params::QueryParams;
use super::state::AppState;
use crate::flight::reach::footprint::{bearing_envelope, heading_fan};
use crate::flight::Vec2;
use axum::extract::{Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use geojson::{Feature, Geometry};
use serde_json::{json, Value};
use std::sync::Arc;
use std::time::Instant;

/// Compute the footprint polygon and its samples.
#[utoipa::path(get, path = "/v1/footprint", tag = "reach",
    params(
        ("lat" = f64, Query, description = "aircraft latitude, degrees", minimum = -90, maximum = 90),
        ("lon" = f64, Query, description = "aircraft longitude, degrees", minimum = -180, maximum = 180),
        ("alt_m" = f64, Query, description = "altitude, m AMSL", minimum = -500, maximum = 11000),
        ("heading_deg" = f64, Query, description = "heading, degrees true", minimum = 0, maximum = 360),
        ("aircraft" = String, Query, description = "aircraft profile id"),
        ("wind" = Option<String>, Query, description = "constant wind FROM/SPEED with kt or mps"),
        ("wind_case" = Option<String>, Query, description = "named wind profile; default calm"),
        ("bank_deg" = Option<f64>, Query, description = "turn bank, degrees", minimum = 0, maximum = 90),
        ("roll_rate_deg_s" = Option<f64>, Query, description = "roll rate, deg/s", minimum = 0, maximum = 90),
        ("delay_s" = Option<f64>, Query, description = "reaction delay, s", minimum = 0, maximum = 600),
        ("eas_mps" = Option<f64>, Query, description = "present airspeed, m/s EAS (corrected model; default the speed to fly on the heading): every change from it is charged as height", minimum = 0, maximum = 200),
        ("model" = Option<String>, Query, description = "corrected (default) or paper"),
        ("floor_m" = Option<f64>, Query, description = "altitude the footprint is drawn at, m AMSL (default 0; below alt_m)"),
        ("step_deg" = Option<f64>, Query, description = "sample spacing, degrees (default 5)", minimum = 1, maximum = 90),
        ("fan" = Option<String>, Query, description = "bearing (default: longest range along each ground bearing, turns up to 360°) or heading (the paper's fan)"),
    ),
    responses((status = 200, description = "GeoJSON Feature (Polygon) with `samples` in its properties", content_type = "application/geo+json"),
              (status = 400, body = super::error::Problem, content_type = "application/problem+json"),
              (status = 422, body = super::error::Problem, content_type = "application/problem+json")))]
pub async fn get_footprint(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Response, ApiError> {
    let started = Instant::now();
    let allowed: Vec<&str> = FLIGHT_PARAMS
        .iter()
        .copied()
        .chain(["floor_m", "step_deg", "fan"])
        .collect();
    let mut q = QueryParams::new(pairs, &allowed);
    let flight = FlightQuery::parse(&mut q, &state);
    let floor_m = q.opt_f64("floor_m", -500.0..=11_000.0).unwrap_or(0.0);
    let step_deg = q.opt_f64("step_deg", 1.0..=90.0).unwrap_or(5.0);
    let fan = q.raw("fan").unwrap_or("bearing").to_owned();
    if fan != "bearing" && fan != "heading" {
        q.reject("fan", format!("`{fan}` is not one of bearing, heading"));
    }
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
                       "time_s": s.time_s, "turn_height_loss_m": s.turn_height_loss_m})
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
                       "time_s": s.time_s})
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
