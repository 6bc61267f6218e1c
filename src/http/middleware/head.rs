//! The outermost layer: the request head is bounded before anything logs or parses it.
//!
//! - A request target longer than [`MAX_URI_BYTES`] is 414, more than [`MAX_HEADERS`] header
//!   fields or more than [`MAX_HEADER_BYTES`] of them is 431, each an RFC 9457 problem naming the
//!   limit. (Beyond hyper's own limits, a 64 KiB target or a head over its read buffer, hyper
//!   answers with a bare status before any layer runs.)
//! - A client's `x-request-id` is echoed and written to every log line, so only its printable
//!   ASCII characters are kept (no spaces or control characters to forge log lines with), at most
//!   [`MAX_REQUEST_ID_LEN`]; an id with none left is dropped and a fresh one generated.

use crate::http::error::Problem;
use axum::extract::Request;
use axum::http::{HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

/// Longest request target (path and query), bytes.
pub const MAX_URI_BYTES: usize = 8 * 1024;
/// Most header fields in one request.
pub const MAX_HEADERS: usize = 100;
/// Largest total of header names and values, bytes.
pub const MAX_HEADER_BYTES: usize = 32 * 1024;
/// Longest `x-request-id` kept, characters.
pub const MAX_REQUEST_ID_LEN: usize = 128;

const X_REQUEST_ID: &str = "x-request-id";

fn too_large(status: StatusCode, detail: String) -> Response {
    Problem {
        type_uri: "urn:reachmap:problem:request-too-large".to_string(),
        detail: Some(detail),
        ..Problem::from_status(status)
    }
    .into_response()
}

/// Refuse an oversized head (414/431 problem), sanitise `x-request-id`, then run the rest.
pub async fn bounded_head(mut req: Request, next: Next) -> Response {
    let uri_len = req.uri().path_and_query().map_or(0, |p| p.as_str().len());
    if uri_len > MAX_URI_BYTES {
        return too_large(
            StatusCode::URI_TOO_LONG,
            format!("the request target is {uri_len} bytes: allowed at most {MAX_URI_BYTES}"),
        );
    }
    let headers = req.headers();
    let bytes: usize = headers
        .iter()
        .map(|(n, v)| n.as_str().len() + v.len())
        .sum();
    if headers.len() > MAX_HEADERS || bytes > MAX_HEADER_BYTES {
        return too_large(
            StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
            format!(
                "{} header fields of {bytes} bytes: allowed at most {MAX_HEADERS} fields and \
                 {MAX_HEADER_BYTES} bytes",
                headers.len()
            ),
        );
    }
    if let Some(id) = headers.get(X_REQUEST_ID) {
        let kept: String = id
            .as_bytes()
            .iter()
            .filter(|b| b.is_ascii_graphic())
            .take(MAX_REQUEST_ID_LEN)
            .map(|&b| char::from(b))
            .collect();
        let kept = HeaderValue::from_str(&kept)
            .ok()
            .filter(|_| !kept.is_empty());
        req.headers_mut().remove(X_REQUEST_ID);
        if let Some(v) = kept {
            req.headers_mut().insert(X_REQUEST_ID, v);
        }
    }
    next.run(req).await
}
