//! Middleware that makes every error response an RFC 9457 problem: handler errors get their
//! `instance` (the request path) and request id filled in; bare error statuses produced by the
//! framework or other middleware (405, 413, 415, extractor rejections) get a problem body.

use crate::http::error::Problem;
use axum::extract::{Request, State};
use axum::http::{header, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

/// Limits quoted in the generated problem details.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// The configured body-size limit, bytes.
    pub body_limit_bytes: usize,
}

/// Turn every 4xx/5xx response into `application/problem+json`.
pub async fn problem_bodies(State(limits): State<Limits>, req: Request, next: Next) -> Response {
    let path = req.uri().path().to_owned();
    let request_id = req
        .headers()
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .map(str::to_owned);
    let mut res = next.run(req).await;
    let status = res.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return res;
    }
    let mut problem = match res.extensions_mut().remove::<Problem>() {
        Some(p) => p,
        None => {
            let (parts, body) = res.into_parts();
            // A framework rejection explains itself in a short text body (4xx only: server
            // errors keep their details in the logs).
            let text = if status.is_client_error() {
                axum::body::to_bytes(body, 4096)
                    .await
                    .ok()
                    .and_then(|b| String::from_utf8(b.to_vec()).ok())
                    .filter(|t| !t.trim().is_empty())
            } else {
                None
            };
            res = Response::from_parts(parts, axum::body::Body::empty());
            Problem {
                detail: default_detail(status, limits).or(text),
                ..Problem::from_status(status)
            }
        }
    };
    problem.instance = Some(path);
    problem.request_id = request_id;
    let mut out = problem.into_response();
    for (name, value) in res.headers() {
        if name != header::CONTENT_TYPE && name != header::CONTENT_LENGTH {
            out.headers_mut().append(name.clone(), value.clone());
        }
    }
    out
}

fn default_detail(status: StatusCode, limits: Limits) -> Option<String> {
    match status {
        StatusCode::METHOD_NOT_ALLOWED => {
            Some("this resource does not support the method; see the Allow header".to_string())
        }
        StatusCode::PAYLOAD_TOO_LARGE => Some(format!(
            "the request body exceeds the limit of {} bytes",
            limits.body_limit_bytes
        )),
        _ => None,
    }
}
