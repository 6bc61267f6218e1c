//! `GET /v1/wind-cases`, `GET /v1/wind-cases/{id}`, `POST /v1/wind-cases`,
//! `DELETE /v1/wind-cases/{id}`: named wind profiles
//! (method §8 knots: altitude AMSL, meteorological from-direction, speed) that reach and
//! footprint queries refer to with `wind_case=<id>`. `calm` always exists.
//!
//! Wind cases are stored in the catalogue database (written there first, then made visible) and
//! loaded at start-up; creating or deleting one needs the API key. At most `MAX_WIND_CASES` are
//! stored. Each case's glide tables are built in the background when it is created or loaded;
//! deleting a case drops its tables, maps and tiles.

use super::error::ApiError;
use super::input::json_body::JsonBody;
use super::input::wind_case::{WindCase, CALM, MAX_WIND_CASES};
use super::middleware::auth::WriteAccess;
use super::state::AppState;
use crate::catalogue::wind_case_store::{WindCaseInsert, WindCaseRecord};
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::IntoResponse;
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use std::sync::Arc;
use utoipa::ToSchema;

/// The list of wind cases.
#[derive(Debug, Serialize, ToSchema)]
pub struct WindCaseList {
    /// Every wind case, by id.
    pub wind_cases: Vec<WindCase>,
}

/// List the wind cases.
#[utoipa::path(get, path = "/v1/wind-cases", tag = "wind", operation_id = "listWindCases",
    responses((status = 200, description = "all wind cases", body = WindCaseList)))]
pub async fn list(State(state): State<Arc<AppState>>) -> Json<WindCaseList> {
    Json(WindCaseList {
        wind_cases: state.wind_cases().values().cloned().collect(),
    })
}

/// One wind case.
#[utoipa::path(get, path = "/v1/wind-cases/{id}", tag = "wind", operation_id = "getWindCase",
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
#[utoipa::path(post, path = "/v1/wind-cases", tag = "wind", operation_id = "createWindCase",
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
    let database = state.config.database();
    let record = WindCaseRecord::from(&case);
    let stored = tokio::task::spawn_blocking(move || {
        database.open()?.insert_wind_case(&record, MAX_WIND_CASES)
    })
    .await??;
    match stored {
        WindCaseInsert::Created => {}
        WindCaseInsert::Exists => return Err(conflict()),
        WindCaseInsert::Full => {
            return Err(ApiError::Conflict(format!(
                "{MAX_WIND_CASES} wind cases are stored, the most allowed: DELETE /v1/wind-cases/{{id}} one first"
            )))
        }
    }
    // The replica's follower may have shown it already: it reads every committed write back.
    if !state.insert_wind_case(case.clone()) && state.wind_cases().get(&case.id) != Some(&case) {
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

/// Delete a wind case (bearer API key): 204, 404 if there is none, 409 for the built-in `calm`.
#[utoipa::path(delete, path = "/v1/wind-cases/{id}", tag = "wind", operation_id = "deleteWindCase",
    params(("id" = String, Path, description = "wind case id")),
    security(("api_key" = [])),
    responses((status = 204, description = "deleted"),
              (status = 401, body = super::error::Problem, content_type = "application/problem+json"),
              (status = 403, body = super::error::Problem, content_type = "application/problem+json"),
              (status = 404, body = super::error::Problem, content_type = "application/problem+json"),
              (status = 409, description = "`calm` is built in", body = super::error::Problem, content_type = "application/problem+json")))]
pub async fn remove(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    if id == CALM {
        return Err(ApiError::Conflict(
            "`calm` is built in and cannot be deleted".to_string(),
        ));
    }
    // The database first: a case the service answered 204 for stays deleted after a restart.
    let database = state.config.database();
    let key = id.clone();
    let deleted =
        tokio::task::spawn_blocking(move || database.open()?.delete_wind_case(&key)).await??;
    if !state.remove_wind_case(&id) && !deleted {
        return Err(ApiError::NotFound(format!("no wind case `{id}`")));
    }
    Ok(StatusCode::NO_CONTENT)
}

/// The wind-case routes.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/v1/wind-cases", get(list).post(create))
        .route("/v1/wind-cases/{id}", get(show).delete(remove))
}
