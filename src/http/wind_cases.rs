//! `GET /v1/wind-cases`, `GET /v1/wind-cases/{id}`, `POST /v1/wind-cases`: named wind profiles
//! (method §8 knots: altitude AMSL, meteorological from-direction, speed) that reach and
//! footprint queries refer to with `wind_case=<id>`. `calm` always exists.
//!
//! Wind cases are stored in the catalogue database (written there first, then made visible) and
//! loaded at start-up; creating one needs the API key. Each case's glide tables are built in the
//! background when it is created or loaded.

use super::error::{ApiError, InvalidParam};
use super::input::json_body::JsonBody;
use super::middleware::auth::WriteAccess;
use super::state::AppState;
use crate::catalogue::wind_case_store::{KnotRecord, WindCaseRecord};
use crate::catalogue::SqliteStore;
use crate::flight::WindKnot;
use crate::situation::wind::WindInput;
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::IntoResponse;
use axum::routing::get;
use axum::{Json, Router};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use utoipa::ToSchema;

/// Most knots one wind case may have.
pub const MAX_KNOTS: usize = 64;

/// One knot of a wind profile (method §8): the wind at one altitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WindKnotDto {
    /// Altitude AMSL, metres (−500 ..= 15 000; strictly ascending within a case).
    pub alt_m: f64,
    /// Direction the wind blows FROM, degrees clockwise from true north (0 ..= 360).
    pub from_deg: f64,
    /// Wind speed, m/s (0 ..= 100).
    pub speed_mps: f64,
}

/// A named wind profile; between knots the wind components are interpolated linearly in
/// altitude, outside them the nearest knot holds (method §8). No knots = calm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WindCase {
    /// Identifier: 1–64 of `a-z 0-9 _ -`, starting with a letter or digit.
    pub id: String,
    /// Free-text description (source of the forecast, time of validity, ...).
    #[serde(default)]
    pub description: String,
    /// Knots, ascending in altitude (at most 64).
    #[serde(default)]
    pub knots: Vec<WindKnotDto>,
}

impl From<&WindCase> for WindCaseRecord {
    fn from(c: &WindCase) -> Self {
        WindCaseRecord {
            id: c.id.clone(),
            description: c.description.clone(),
            knots: c
                .knots
                .iter()
                .map(|k| KnotRecord {
                    alt_m: k.alt_m,
                    from_deg: k.from_deg,
                    speed_mps: k.speed_mps,
                })
                .collect(),
        }
    }
}

impl From<WindCaseRecord> for WindCase {
    fn from(r: WindCaseRecord) -> Self {
        WindCase {
            id: r.id,
            description: r.description,
            knots: r
                .knots
                .into_iter()
                .map(|k| WindKnotDto {
                    alt_m: k.alt_m,
                    from_deg: k.from_deg,
                    speed_mps: k.speed_mps,
                })
                .collect(),
        }
    }
}

/// Id of the built-in still-air wind case.
pub const CALM: &str = "calm";

impl WindCase {
    /// The built-in still-air case.
    pub fn calm() -> Self {
        WindCase {
            id: CALM.to_string(),
            description: "still air at every altitude".to_string(),
            knots: Vec::new(),
        }
    }

    /// The wind of this case (calm without knots); `None` if its knots do not make a valid
    /// profile.
    pub fn wind(&self) -> Option<WindInput> {
        if self.knots.is_empty() {
            return Some(WindInput::Calm);
        }
        let knots: Vec<WindKnot> = self
            .knots
            .iter()
            .map(|k| WindKnot {
                alt_m: k.alt_m,
                from_rad: k.from_deg.to_radians(),
                speed_mps: k.speed_mps,
            })
            .collect();
        WindInput::from_knots(&knots).ok()
    }

    /// Every field checked; the list names each offending field and its allowed range.
    pub fn validate(&self) -> Result<(), ApiError> {
        let mut bad = Vec::new();
        let id_ok = !self.id.is_empty()
            && self.id.len() <= 64
            && self
                .id
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'-')
            && self
                .id
                .bytes()
                .next()
                .is_some_and(|b| b.is_ascii_alphanumeric());
        if !id_ok {
            bad.push(InvalidParam::new(
                "id",
                "1-64 characters of a-z, 0-9, _ and -, starting with a letter or digit",
            ));
        }
        if self.knots.len() > MAX_KNOTS {
            bad.push(InvalidParam::new(
                "knots",
                format!("{} knots; allowed 0 ..= {MAX_KNOTS}", self.knots.len()),
            ));
        }
        let mut prev_alt = f64::NEG_INFINITY;
        for (i, k) in self.knots.iter().enumerate() {
            let mut check = |field: &str, v: f64, lo: f64, hi: f64| {
                if !(v.is_finite() && (lo..=hi).contains(&v)) {
                    bad.push(InvalidParam::new(
                        format!("knots/{i}/{field}"),
                        format!("{v} is not a finite number in {lo} ..= {hi}"),
                    ));
                }
            };
            check("alt_m", k.alt_m, -500.0, 15_000.0);
            check("from_deg", k.from_deg, 0.0, 360.0);
            check("speed_mps", k.speed_mps, 0.0, 100.0);
            if k.alt_m <= prev_alt {
                bad.push(InvalidParam::new(
                    format!("knots/{i}/alt_m"),
                    "knot altitudes must be strictly ascending",
                ));
            }
            prev_alt = k.alt_m;
        }
        if bad.is_empty() {
            Ok(())
        } else {
            Err(ApiError::Unprocessable(bad))
        }
    }
}

/// The list of wind cases.
#[derive(Debug, Serialize, ToSchema)]
pub struct WindCaseList {
    /// Every wind case, by id.
    pub wind_cases: Vec<WindCase>,
}

/// List the wind cases.
#[utoipa::path(get, path = "/v1/wind-cases", tag = "wind",
    responses((status = 200, description = "all wind cases", body = WindCaseList)))]
pub async fn list(State(state): State<Arc<AppState>>) -> Json<WindCaseList> {
    Json(WindCaseList {
        wind_cases: state.wind_cases().values().cloned().collect(),
    })
}

/// One wind case.
#[utoipa::path(get, path = "/v1/wind-cases/{id}", tag = "wind",
    params(("id" = String, Path, description = "wind case id")),
    responses((status = 200, body = WindCase),
              (status = 404, body = super::error::Problem, content_type = "application/problem+json")))]
pub async fn show(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<WindCase>, ApiError> {
    state
        .wind_cases()
        .get(&id)
        .cloned()
        .map(Json)
        .ok_or_else(|| ApiError::NotFound(format!("no wind case `{id}`")))
}

/// Create a wind case (bearer API key).
#[utoipa::path(post, path = "/v1/wind-cases", tag = "wind",
    request_body = WindCase,
    security(("api_key" = [])),
    responses((status = 201, description = "created", body = WindCase),
              (status = 401, body = super::error::Problem, content_type = "application/problem+json"),
              (status = 403, body = super::error::Problem, content_type = "application/problem+json"),
              (status = 409, description = "the id exists", body = super::error::Problem, content_type = "application/problem+json"),
              (status = 422, body = super::error::Problem, content_type = "application/problem+json")))]
pub async fn create(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    JsonBody(case): JsonBody<WindCase>,
) -> Result<impl IntoResponse, ApiError> {
    case.validate()?;
    let location = format!("/v1/wind-cases/{}", case.id);
    let conflict = || ApiError::Conflict(format!("wind case `{}` already exists", case.id));
    if state.wind_cases().contains_key(&case.id) {
        return Err(conflict());
    }
    // The database first: a case the service answered 201 for survives a restart.
    let db_path = state.config.db_path.clone();
    let record = WindCaseRecord::from(&case);
    let stored =
        tokio::task::spawn_blocking(move || SqliteStore::open(&db_path)?.insert_wind_case(&record))
            .await??;
    if !stored || !state.insert_wind_case(case.clone()) {
        return Err(conflict());
    }
    // Its tables are built in the background so the first reach query with it is fast.
    let building = state.clone();
    let id = case.id.clone();
    tokio::task::spawn_blocking(move || building.prebuild_tables(&id));
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(case),
    ))
}

/// The wind-case routes.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/v1/wind-cases", get(list).post(create))
        .route("/v1/wind-cases/{id}", get(show))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knot(alt_m: f64, from_deg: f64, speed_mps: f64) -> WindKnotDto {
        WindKnotDto {
            alt_m,
            from_deg,
            speed_mps,
        }
    }

    #[test]
    fn validation_names_each_bad_field() {
        let c = WindCase {
            id: "Bad Id".into(),
            description: String::new(),
            knots: vec![knot(0.0, 270.0, 5.0), knot(0.0, 400.0, f64::NAN)],
        };
        let ApiError::Unprocessable(p) = c.validate().unwrap_err() else {
            panic!()
        };
        let names: Vec<_> = p.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "id",
                "knots/1/from_deg",
                "knots/1/speed_mps",
                "knots/1/alt_m"
            ]
        );
    }

    #[test]
    fn calm_is_valid() {
        WindCase::calm().validate().unwrap();
    }
}
