//! `GET /v1/footprint`: the glide footprint (method §11 / method §14.8 bearing envelope, or the
//! paper's heading fan) at a floor altitude, as an RFC 7946 Feature: the polygon (`[lon, lat]`)
//! plus the samples and the echoed query in its properties.

use super::error::{ApiError, InvalidParam};
use super::input::flight_query::{FlightQuery, FLIGHT_PARAMS};
use super::input::params::QueryParams;
use super::input::spec::{closed, number, Kind, Param};
use super::input::terrain_query::{TerrainQuery, TERRAIN_PARAMS};
use super::state::AppState;
use crate::flight::reach::footprint::{heading_fan, BearingEnvelope};
use crate::flight::Vec2;
use crate::rounding;
use crate::situation::answer::{envelope_answer, fan_sample};
use crate::situation::ALT_M;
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
pub const FOOTPRINT_PARAMS: &[Param] = &[
    Param::query(
        "floor_m",
        number(ALT_M, "m AMSL", Some(0.0)),
        "altitude the footprint is drawn at (below alt_m)",
    ),
    Param::query(
        "step_deg",
        closed(1.0, 90.0, "degrees", Some(5.0)),
        "sample spacing",
    ),
    Param::query(
        "fan",
        Kind::OneOf {
            values: &["bearing", "heading"],
            default: Some("bearing"),
        },
        "bearing: the longest range along each ground bearing, turns up to 360°; heading: the paper's fan",
    ),
];

/// Compute the footprint polygon and its samples.
#[utoipa::path(get, path = "/v1/footprint", tag = "reach", operation_id = "getFootprint",
    responses((status = 200, description = "GeoJSON Feature (Polygon) with `samples` in its properties", content_type = "application/geo+json"),
              super::error::ParamRefusals))]
pub async fn get_footprint(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Response, ApiError> {
    let started = Instant::now();
    let mut q = QueryParams::of(pairs, &[FLIGHT_PARAMS, FOOTPRINT_PARAMS, TERRAIN_PARAMS]);
    let flight = FlightQuery::parse(&mut q, state.all_aircraft(), &state.wind_cases());
    // A value that failed its check is replaced here; `finish` refuses the request.
    let floor_m = q.number("floor_m").unwrap_or_default();
    let step_deg = q.number("step_deg").unwrap_or(1.0);
    let fan = q.one_of("fan").unwrap_or_default();
    let terrain = TerrainQuery::parse(&mut q, state.config.clearances, state.terrain.as_ref());
    if let Some(f) = &flight {
        if floor_m >= f.situation.start.alt_m {
            q.reject_range(
                "floor_m",
                format!("{floor_m} must be below alt_m {}", f.situation.start.alt_m),
            );
        }
    }
    q.finish()?;
    let FlightQuery {
        situation: f, echo, ..
    } = flight.ok_or_else(|| ApiError::internal("flight parse without error"))?;
    let cost_us = cost_us(fan == "heading", step_deg, f.start.alt_m - floor_m);
    if cost_us > WORK_BUDGET_US {
        return Err(over_budget(cost_us, step_deg));
    }
    state
        .compute
        .run(cost_us, move |deadline| {
            // DEM reads block: this runs on a solver thread, never on the async runtime.
            terrain.check_ground(&f.frame, f.start.alt_m)?;
            let step_rad = step_deg.to_radians();
            let (ring, samples): (Vec<Vec2>, Vec<Value>) = if fan == "heading" {
                let fan = heading_fan(&f.descent, f.start, f.delay_s, floor_m, step_rad, deadline)?;
                let samples = fan.iter().map(|s| fan_sample(&f.frame, s)).collect();
                (fan.iter().map(|s| s.end).collect(), samples)
            } else {
                let env = BearingEnvelope::new(&f.descent, f.start, f.delay_s, floor_m, deadline)?
                    .every(step_rad, deadline)?;
                let (samples, ring) = envelope_answer(
                    &f.frame,
                    &f.start,
                    &env,
                    floor_m,
                    terrain.dem.as_deref().map(|dem| (dem, &terrain.settings)),
                )
                .map_err(|e| ApiError::internal_from("footprint terrain cut", e))?;
                (ring, samples)
            };
            let mut properties = json!({
                "query": echo,
                "fan": fan,
                "floor_m": floor_m,
                "step_deg": step_deg,
                "samples": samples,
                "computation_ms": rounding::millis(started.elapsed().as_secs_f64() * 1000.0),
            });
            if let (Some(echo), Some(obj)) = (terrain.echo(), properties.as_object_mut()) {
                obj.insert("terrain".into(), serde_json::to_value(echo)?);
            }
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
        })
        .await
}

/// Solver time one footprint may ask for, µs of one core (release build): 2 s.
pub const WORK_BUDGET_US: u64 = 2_000_000;
/// Cost of one turn-and-glide end point per km of height flown, µs (one speed-to-fly solve per
/// layer of the straight glide; measured: a 1° bearing envelope from 11 000 m takes about 8 s).
const PATH_END_US_PER_KM: f64 = 12.0;
/// Turn-angle samples of the bearing envelope's four curves (every 0.5° of 2π, both sides,
/// both legs).
const ENVELOPE_CURVE_POINTS: f64 = 4.0 * 721.0;
/// End points per bearing of the envelope: up to one crossing per curve, bisected 40 times.
const ENVELOPE_POINTS_PER_BEARING: f64 = 4.0 * 41.0;

/// The worst-case solver time of a footprint, µs: its end points times the height they glide.
fn cost_us(heading_fan: bool, step_deg: f64, height_m: f64) -> u64 {
    let samples = 360.0 / step_deg;
    let points = if heading_fan {
        samples + 1.0
    } else {
        ENVELOPE_CURVE_POINTS + samples * ENVELOPE_POINTS_PER_BEARING
    };
    (points * height_m.max(0.0) / 1000.0 * PATH_END_US_PER_KM) as u64
}

/// The 422 of a footprint above [`WORK_BUDGET_US`], naming the parameters that narrow it.
fn over_budget(cost_us: u64, step_deg: f64) -> ApiError {
    let what = format!(
        "about {:.1} s of solver time: above the {:.0} s allowed",
        cost_us as f64 * 1e-6,
        WORK_BUDGET_US as f64 * 1e-6
    );
    ApiError::Unprocessable(vec![
        InvalidParam::new(
            "step_deg",
            format!("{step_deg}: {what}; a coarser step_deg needs fewer samples"),
        ),
        InvalidParam::new(
            "floor_m",
            "a floor_m closer to alt_m (a lower alt_m) shortens every glide",
        ),
    ])
}

/// `GET /v1/footprint`.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/v1/footprint", get(get_footprint))
}
