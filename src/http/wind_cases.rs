//! `GET /v1/wind-cases`, `GET /v1/wind-cases/{id}`, `POST /v1/wind-cases`,
//! `PUT /v1/wind-cases/{id}`, `DELETE /v1/wind-cases/{id}`: named wind profiles
//! (method §8 knots: altitude AMSL, meteorological from-direction, speed) that reach and
//! footprint queries refer to with `wind_case=<id>`. `calm` always exists.
//!
//! Wind cases are stored in the catalogue database (written there first, then made visible) and
//! loaded at start-up; creating, replacing or deleting one needs the API key. At most
//! `MAX_WIND_CASES` are stored. A created or replaced case's glide tables are built before it
//! becomes visible and before the answer, so no query pays a table build (stored cases loaded at
//! start-up are built in the background); replacing or deleting a case drops the tables, maps
//! and tiles of its old wind.

use super::error::{ApiError, InvalidParam};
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
              super::error::NotFoundRefusal))]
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
              super::error::KeyRefusals,
              (status = 409, description = "the id exists", body = super::error::Problem, content_type = "application/problem+json"),
              super::error::RangeRefusal))]
pub async fn create(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    JsonBody(case): JsonBody<WindCase>,
) -> Result<impl IntoResponse, ApiError> {
    case.validate()?;
    let location = format!("/v1/wind-cases/{}", case.id);
    let conflict = || ApiError::Conflict(format!("wind case `{}` already exists", case.id));
    let _writer = state.wind_case_writer.lock().await;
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
        WindCaseInsert::Full => return Err(full()),
    }
    build_tables(&state, &case).await?;
    // The replica's follower may have shown it already: it reads every committed write back.
    if !state.insert_wind_case(case.clone()) && state.wind_cases().get(&case.id) != Some(&case) {
        return Err(conflict());
    }
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(case),
    ))
}

/// The 409 of a store that holds [`MAX_WIND_CASES`].
fn full() -> ApiError {
    ApiError::Conflict(format!(
        "{MAX_WIND_CASES} wind cases are stored, the most allowed: DELETE /v1/wind-cases/{{id}} one first"
    ))
}

/// Build the glide tables of `case` (every aircraft, default model) before it becomes visible,
/// so that no query pays a table build. Call with the wind-case writer lock held. A build that
/// takes more than half the request timeout (a debug build on a loaded machine; a release build
/// takes about 0.1 s) goes on in the background and the write is answered: its request must not
/// time out after the case was stored.
async fn build_tables(state: &Arc<AppState>, case: &WindCase) -> Result<(), ApiError> {
    let (building, case) = (state.clone(), case.clone());
    let build = tokio::task::spawn_blocking(move || building.prebuild_tables(&case));
    let patience = std::time::Duration::from_millis(state.config.request_timeout_ms / 2);
    match tokio::time::timeout(patience, build).await {
        Ok(done) => {
            done.map_err(|e| ApiError::internal_from("wind-case tables", e))?;
        }
        Err(_) => tracing::warn!("wind-case tables still building after {patience:?}"),
    }
    Ok(())
}

/// The 422 of a write to the built-in `calm`, naming the id.
fn built_in(id: &str, what: &str) -> ApiError {
    ApiError::out_of_range(
        "id",
        format!("`{id}` is built in (still air) and cannot be {what}; choose another id"),
    )
}

/// Create or replace a wind case (bearer API key): 201 when new, 200 when it replaced one. The
/// new wind's glide tables are built before the answer and before any query sees it; the old
/// wind's tables, maps and tiles are dropped. The body's `id` must be the path's; `calm` is
/// built in (422 naming `id`).
#[utoipa::path(put, path = "/v1/wind-cases/{id}", tag = "wind", operation_id = "replaceWindCase",
    params(("id" = String, Path, description = "wind case id")),
    request_body = WindCase,
    security(("api_key" = [])),
    responses((status = 200, description = "replaced", body = WindCase),
              (status = 201, description = "created", body = WindCase),
              super::error::KeyRefusals,
              (status = 409, description = "the store is full", body = super::error::Problem, content_type = "application/problem+json"),
              (status = 422, description = "invalid case, `calm`, or an id other than the path's", body = super::error::Problem, content_type = "application/problem+json")))]
pub async fn replace(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    Path(id): Path<String>,
    JsonBody(case): JsonBody<WindCase>,
) -> Result<impl IntoResponse, ApiError> {
    if id == CALM {
        return Err(built_in(&id, "replaced"));
    }
    if case.id != id {
        return Err(ApiError::Unprocessable(vec![InvalidParam::new(
            "id",
            format!("`{}` is not the path's id `{id}`", case.id),
        )]));
    }
    case.validate()?;
    let _writer = state.wind_case_writer.lock().await;
    let database = state.config.database();
    let record = WindCaseRecord::from(&case);
    let stored = tokio::task::spawn_blocking(move || {
        database.open()?.replace_wind_case(&record, MAX_WIND_CASES)
    })
    .await??;
    let status = match stored {
        WindCaseInsert::Created => StatusCode::CREATED,
        WindCaseInsert::Exists => StatusCode::OK,
        WindCaseInsert::Full => return Err(full()),
    };
    build_tables(&state, &case).await?;
    state.replace_wind_case(case.clone());
    Ok((
        status,
        [(header::LOCATION, format!("/v1/wind-cases/{id}"))],
        Json(case),
    ))
}

/// Delete a wind case (bearer API key): 204, 404 if there is none, 409 for the built-in `calm`.
#[utoipa::path(delete, path = "/v1/wind-cases/{id}", tag = "wind", operation_id = "deleteWindCase",
    params(("id" = String, Path, description = "wind case id")),
    security(("api_key" = [])),
    responses((status = 204, description = "deleted"),
              super::error::KeyRefusals,
              super::error::NotFoundRefusal,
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
    let _writer = state.wind_case_writer.lock().await;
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
        .route("/v1/wind-cases/{id}", get(show).put(replace).delete(remove))
}
