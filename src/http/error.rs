//! The one error type of the HTTP API, rendered as RFC 9457 `application/problem+json`.
//!
//! Client errors say exactly what was wrong: `invalid_params` names each offending parameter and
//! its allowed range. Server errors (5xx other than the deliberate 503s) are logged with their
//! detail and reach the client only as a generic message carrying the request id, so internals
//! (paths, SQL, panics) never leak.

use crate::catalogue::sql::error_chain;
use crate::catalogue::StoreError;
use crate::flight::numeric::stop::Stopped;
use crate::flight::reach::ReachError;
use crate::flight::table::fingerprint::TableMismatch;
use crate::flight::table::glide_table::EnvelopeError;
use crate::tiles::encode::geotiff::GeoTiffError;
use crate::tiles::encode::png_encode::PngError;
use crate::tiles::grid::tilejson::TileJsonError;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use std::collections::BTreeMap;
use utoipa::openapi::{Content, Ref, RefOr, ResponseBuilder};
use utoipa::{IntoResponses, ToSchema};

/// The media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";
/// Most parameters one problem lists; its detail counts the rest, so a request with thousands
/// of bad parameters gets a small answer.
pub const MAX_LISTED_PARAMS: usize = 10;

/// One parameter that failed validation: its name and what is allowed.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct InvalidParam {
    /// Query parameter or JSON field (JSON Pointer-like for nested fields, e.g. `states/3/alt_m`).
    pub name: String,
    /// Why it was rejected, including the allowed range or values.
    pub reason: String,
}

impl InvalidParam {
    /// A rejected parameter with its reason.
    pub fn new(name: impl Into<String>, reason: impl Into<String>) -> Self {
        InvalidParam {
            name: name.into(),
            reason: reason.into(),
        }
    }
}

/// An RFC 9457 problem details object.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Problem {
    /// URI reference identifying the problem type (`about:blank` for plain HTTP statuses).
    #[serde(rename = "type")]
    pub type_uri: String,
    /// Short, human-readable summary of the problem type.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// Explanation specific to this occurrence.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// The request path this occurrence happened on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
    /// Id of the request (the `x-request-id` header), to find it in the logs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
    /// The parameters that failed validation (400 / 422 only).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub invalid_params: Vec<InvalidParam>,
}

impl Problem {
    /// A problem for a plain HTTP status (`type` = `about:blank`, title = the reason phrase).
    pub fn from_status(status: StatusCode) -> Self {
        Problem {
            type_uri: "about:blank".to_string(),
            title: status.canonical_reason().unwrap_or("Error").to_string(),
            status: status.as_u16(),
            detail: None,
            instance: None,
            request_id: None,
            invalid_params: Vec::new(),
        }
    }

    /// A plain-status problem with its `detail`.
    fn with_detail(status: StatusCode, detail: &str) -> Self {
        Problem {
            detail: Some(detail.to_string()),
            ..Problem::from_status(status)
        }
    }

    /// A typed problem listing the parameters that failed (400 / 422), summed up in its detail.
    fn invalid(status: StatusCode, slug: &str, title: &str, params: &[InvalidParam]) -> Self {
        Problem {
            invalid_params: listed(params),
            ..Problem::typed(status, slug, title, summary(params))
        }
    }

    fn typed(status: StatusCode, slug: &str, title: &str, detail: String) -> Self {
        Problem {
            type_uri: format!("urn:reachmap:problem:{slug}"),
            title: title.to_string(),
            detail: Some(detail),
            ..Problem::from_status(status)
        }
    }

    /// The HTTP status.
    pub fn status_code(&self) -> StatusCode {
        StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR)
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = self.status_code();
        let body = serde_json::to_vec(&self).unwrap_or_default();
        let mut res = (status, body).into_response();
        res.headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        // The problem-normalising middleware re-renders the body with `instance` and the request id.
        res.extensions_mut().insert(self);
        res
    }
}

/// The [`Problem`] answers of `statuses`, as `#[utoipa::path(responses(...))]` lists them
/// (no description of their own).
fn problem_responses(statuses: &[u16]) -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
    statuses
        .iter()
        .map(|status| {
            let content = Content::new(Some(Ref::from_schema_name(Problem::name())));
            let response = ResponseBuilder::new()
                .description("")
                .content(PROBLEM_JSON, content)
                .build();
            (status.to_string(), response.into())
        })
        .collect()
}

/// Declare unit types whose [`IntoResponses`] are the [`Problem`] answers of the statuses given,
/// for a route's `#[utoipa::path(responses(...))]`.
macro_rules! problem_answers {
    ($($(#[$doc:meta])* $name:ident = [$($status:literal),+];)+) => {$(
        $(#[$doc])*
        pub struct $name;

        impl IntoResponses for $name {
            fn responses() -> BTreeMap<String, RefOr<utoipa::openapi::Response>> {
                problem_responses(&[$($status),+])
            }
        }
    )+};
}

problem_answers! {
    /// A write without the API key (401) or with a key that may not write (403).
    KeyRefusals = [401, 403];
    /// A request with malformed (400) or out-of-range (422) parameters.
    ParamRefusals = [400, 422];
    /// No resource of the id in the path (404).
    NotFoundRefusal = [404];
    /// A body or parameter that is well-formed but out of range or inconsistent (422).
    RangeRefusal = [422];
    /// The service cannot answer now: the catalogue is still loading, or every solver thread is
    /// busy (503).
    UnavailableRefusal = [503];
}

/// Everything a handler can fail with; each variant maps to one status.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// Syntactically bad input: missing, unparseable or non-finite parameters (400).
    #[error("invalid request parameters")]
    BadRequest(Vec<InvalidParam>),
    /// Well-formed input outside the allowed ranges or referring to unknown things (422).
    #[error("request parameters out of range")]
    Unprocessable(Vec<InvalidParam>),
    /// The body was rejected before the handler ran (400 syntax, 413 too large, 415 media type,
    /// 422 wrong shape), with the parser's message naming the field.
    #[error("request body rejected: {1}")]
    Body(StatusCode, String),
    /// No such resource (404).
    #[error("{0}")]
    NotFound(String),
    /// A write without credentials (401).
    #[error("missing or malformed bearer token")]
    Unauthorized,
    /// A write with the wrong key, or writes are disabled (403).
    #[error("{0}")]
    Forbidden(String),
    /// The resource already exists (409).
    #[error("{0}")]
    Conflict(String),
    /// The catalogue is still loading (503).
    #[error("the service is starting: the catalogue is still loading")]
    NotReady,
    /// A shared resource is briefly unavailable, e.g. the database is locked by another writer
    /// past the busy timeout (503 with `Retry-After`); the detail says what to retry.
    #[error("{0}")]
    Unavailable(String),
    /// A server-side failure; the context and the source chain are logged, never sent (500).
    #[error("internal error: {context}")]
    Internal {
        /// What the server was doing.
        context: String,
        /// The error that caused it, kept for the log.
        #[source]
        source: Option<BoxError>,
    },
}

/// A source error kept for the log.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

impl ApiError {
    /// A single bad parameter (400).
    pub fn bad_param(name: impl Into<String>, reason: impl Into<String>) -> Self {
        ApiError::BadRequest(vec![InvalidParam::new(name, reason)])
    }

    /// A single out-of-range parameter (422).
    pub fn out_of_range(name: impl Into<String>, reason: impl Into<String>) -> Self {
        ApiError::Unprocessable(vec![InvalidParam::new(name, reason)])
    }

    /// A server-side failure without an underlying error (500).
    pub fn internal(context: impl Into<String>) -> Self {
        ApiError::Internal {
            context: context.into(),
            source: None,
        }
    }

    /// A server-side failure caused by `source` while doing `context` (500).
    pub fn internal_from(
        context: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        ApiError::Internal {
            context: context.into(),
            source: Some(Box::new(source)),
        }
    }

    /// The problem object for this error (5xx details replaced by a generic message).
    pub fn to_problem(&self) -> Problem {
        match self {
            ApiError::BadRequest(params) => Problem::invalid(
                StatusCode::BAD_REQUEST,
                "invalid-params",
                "Invalid request parameters",
                params,
            ),
            ApiError::Unprocessable(params) => Problem::invalid(
                StatusCode::UNPROCESSABLE_ENTITY,
                "out-of-range",
                "Request parameters out of range",
                params,
            ),
            ApiError::Body(status, m) => Problem::with_detail(*status, m),
            ApiError::NotFound(m) => Problem::with_detail(StatusCode::NOT_FOUND, m),
            ApiError::Unauthorized => Problem::typed(
                StatusCode::UNAUTHORIZED,
                "unauthorized",
                "Authentication required",
                "send `Authorization: Bearer <api key>`".to_string(),
            ),
            ApiError::Forbidden(m) => {
                Problem::typed(StatusCode::FORBIDDEN, "forbidden", "Not allowed", m.clone())
            }
            ApiError::Conflict(m) => Problem::with_detail(StatusCode::CONFLICT, m),
            ApiError::NotReady => Problem::typed(
                StatusCode::SERVICE_UNAVAILABLE,
                "not-ready",
                "Service not ready",
                self.to_string(),
            ),
            ApiError::Unavailable(m) => Problem::typed(
                StatusCode::SERVICE_UNAVAILABLE,
                "unavailable",
                "Service temporarily unavailable",
                m.clone(),
            ),
            ApiError::Internal { .. } => Problem::typed(
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "Internal server error",
                "the server failed to handle this request; quote the request id when reporting it"
                    .to_string(),
            ),
        }
    }
}

/// The parameters a problem lists: the first [`MAX_LISTED_PARAMS`].
fn listed(params: &[InvalidParam]) -> Vec<InvalidParam> {
    params.iter().take(MAX_LISTED_PARAMS).cloned().collect()
}

/// `name: reason; …` of the listed parameters, and how many more there are.
fn summary(params: &[InvalidParam]) -> String {
    let mut s = params
        .iter()
        .take(MAX_LISTED_PARAMS)
        .map(|p| format!("{}: {}", p.name, p.reason))
        .collect::<Vec<_>>()
        .join("; ");
    if params.len() > MAX_LISTED_PARAMS {
        s.push_str(&format!(
            "; and {} more (only the first {MAX_LISTED_PARAMS} are listed)",
            params.len() - MAX_LISTED_PARAMS
        ));
    }
    s
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if let ApiError::Internal { .. } = &self {
            tracing::error!(detail = %error_chain(&self), "internal error");
        }
        let retry = matches!(self, ApiError::Unavailable(_));
        let mut res = self.to_problem().into_response();
        if retry {
            res.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        res
    }
}

impl From<StoreError> for ApiError {
    /// A database locked past the busy timeout, or a database server that cannot be reached, is
    /// worth a retry (503); anything else is a server fault (500).
    fn from(e: StoreError) -> Self {
        if let StoreError::Connect { .. } = &e {
            tracing::warn!(error = %e, "catalogue database unreachable");
            return ApiError::Unavailable(
                "the catalogue database cannot be reached; retry shortly".to_string(),
            );
        }
        let busy = matches!(
            &e,
            StoreError::Sql(rusqlite::Error::SqliteFailure(f, _))
                if matches!(f.code, rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked)
        );
        if busy {
            ApiError::Unavailable(
                "the catalogue database is busy with another writer; retry shortly".to_string(),
            )
        } else {
            ApiError::internal_from("catalogue store", e)
        }
    }
}

impl From<ReachError> for ApiError {
    /// A table that does not match its descent is a server fault (500); every other solver
    /// failure comes from this query's flight inputs (422 on `flight`).
    fn from(e: ReachError) -> Self {
        match e {
            ReachError::Table(t) => ApiError::internal_from("glide table", t),
            ReachError::Stopped(s) => s.into(),
            other => ApiError::out_of_range("flight", other.to_string()),
        }
    }
}

impl From<Stopped> for ApiError {
    /// A computation stopped at its request's deadline (503 with `Retry-After`).
    fn from(_: Stopped) -> Self {
        ApiError::Unavailable(
            "the computation did not finish within the request's time budget; retry later or \
             narrow the query"
                .to_string(),
        )
    }
}

/// Errors that can only be server faults (500), each with what the server was doing.
macro_rules! internal_errors {
    ($($ty:ty => $context:literal),* $(,)?) => {$(
        impl From<$ty> for ApiError {
            fn from(e: $ty) -> Self {
                ApiError::internal_from($context, e)
            }
        }
    )*};
}

internal_errors! {
    tokio::task::JoinError => "background task",
    TableMismatch => "glide table does not match its descent",
    EnvelopeError => "glide table build",
    PngError => "PNG encoding",
    GeoTiffError => "GeoTIFF encoding",
    TileJsonError => "TileJSON",
    serde_json::Error => "JSON encoding",
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn internal_detail_never_reaches_the_body() {
        let p = ApiError::internal("disk /var/secret full").to_problem();
        let json = serde_json::to_string(&p).unwrap();
        assert_eq!(p.status, 500);
        assert!(!json.contains("secret"), "{json}");
    }

    #[test]
    fn invalid_params_list_every_parameter() {
        let p = ApiError::BadRequest(vec![
            InvalidParam::new("lat", "must be a finite number in -90 ..= 90"),
            InvalidParam::new("alt_m", "required"),
        ])
        .to_problem();
        let v = serde_json::to_value(&p).unwrap();
        assert_eq!(v["status"], 400);
        assert_eq!(v["type"], "urn:reachmap:problem:invalid-params");
        assert_eq!(v["invalid_params"][0]["name"], "lat");
        assert_eq!(v["invalid_params"][1]["name"], "alt_m");
    }

    #[test]
    fn plain_status_problems_use_about_blank() {
        let v = serde_json::to_value(Problem::from_status(StatusCode::METHOD_NOT_ALLOWED)).unwrap();
        assert_eq!(v["type"], "about:blank");
        assert_eq!(v["title"], "Method Not Allowed");
        assert!(v.get("invalid_params").is_none());
    }

    /// A real SQLite lock: another connection holds the write lock and this one does not wait.
    fn busy_error() -> StoreError {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("busy.db");
        let holder = rusqlite::Connection::open(&path).unwrap();
        holder
            .execute_batch("CREATE TABLE t (x); BEGIN IMMEDIATE; INSERT INTO t VALUES (1);")
            .unwrap();
        let writer = rusqlite::Connection::open(&path).unwrap();
        writer.busy_timeout(std::time::Duration::ZERO).unwrap();
        StoreError::Sql(writer.execute_batch("BEGIN IMMEDIATE").unwrap_err())
    }

    #[test]
    fn a_locked_database_is_a_503_with_retry_after() {
        let res = ApiError::from(busy_error()).into_response();
        assert_eq!(res.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(res.headers()[header::RETRY_AFTER], "1");
    }

    #[test]
    fn a_corrupt_row_is_a_500_whose_detail_stays_in_the_log() {
        let e = ApiError::from(StoreError::Corrupt {
            entity: "site",
            id: "EGNX".into(),
            column: "kind",
            value: "zeppelin".into(),
        });
        assert!(error_chain(&e).contains("zeppelin"), "{}", error_chain(&e));
        let json = serde_json::to_string(&e.to_problem()).unwrap();
        assert!(json.contains("\"status\":500"), "{json}");
        assert!(!json.contains("zeppelin"), "{json}");
    }

    #[test]
    fn a_table_mismatch_is_a_server_fault_and_a_solver_failure_a_flight_422() {
        let mismatch = crate::flight::reach::ReachError::Table(TableMismatch { differs: "wind" });
        assert_eq!(ApiError::from(mismatch).to_problem().status, 500);
        let bad = crate::flight::reach::ReachError::OutOfRange(
            crate::flight::numeric::out_of_range::OutOfRange {
                field: "alt_m",
                value: -5.0,
                allowed: ">= 0",
            },
        );
        let p = ApiError::from(bad).to_problem();
        assert_eq!(p.status, 422);
        assert_eq!(p.invalid_params[0].name, "flight");
        assert!(p.invalid_params[0].reason.contains("alt_m"), "{p:?}");
    }
}
