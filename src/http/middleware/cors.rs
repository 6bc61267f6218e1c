//! CORS with two lists: pages of the read origins (any, `*`, by default) may `GET`/`HEAD`
//! every route — answered `Access-Control-Allow-Origin: *` when any origin may — and only pages
//! of the write origins (none by default) pass the preflight of a `POST`/`PUT`/`DELETE`; any
//! other origin's preflight is a 403 problem, so the browser never sends the write. Every
//! allowed response exposes `ETag` and `X-Request-Id` to scripts.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::header::{
    ACCESS_CONTROL_ALLOW_HEADERS, ACCESS_CONTROL_ALLOW_METHODS, ACCESS_CONTROL_ALLOW_ORIGIN,
    ACCESS_CONTROL_EXPOSE_HEADERS, ACCESS_CONTROL_MAX_AGE, ACCESS_CONTROL_REQUEST_METHOD, ORIGIN,
    VARY,
};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::http::error::{ApiError, Problem};

/// Response headers scripts of another origin may read.
pub const EXPOSED_HEADERS: &str = "ETag, X-Request-Id";
/// Request headers a page may send.
const ALLOWED_HEADERS: &str = "authorization, content-type, if-none-match";
/// How long a browser may keep a preflight answer, seconds.
const PREFLIGHT_MAX_AGE_S: &str = "600";

/// Which origins may do something.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origins {
    /// Every origin (`*`).
    Any,
    /// These origins only (none when empty).
    Only(Vec<HeaderValue>),
}

impl Origins {
    /// From a configured list: `*` anywhere means any origin.
    pub fn from_config(list: &[String]) -> Origins {
        if list.iter().any(|o| o == "*") {
            Origins::Any
        } else {
            Origins::Only(
                list.iter()
                    .filter_map(|o| HeaderValue::from_str(o).ok())
                    .collect(),
            )
        }
    }

    fn allows(&self, origin: &HeaderValue) -> bool {
        match self {
            Origins::Any => true,
            Origins::Only(list) => list.contains(origin),
        }
    }
}

/// The read and write origins.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CorsPolicy {
    /// May `GET`/`HEAD`.
    pub read: Origins,
    /// May also `POST`/`PUT`/`DELETE`.
    pub write: Origins,
}

impl CorsPolicy {
    /// The `Access-Control-Allow-Origin` value for `origin` doing `method`, if it may.
    fn allow_origin(&self, origin: &HeaderValue, method: &Method) -> Option<HeaderValue> {
        let read = method == Method::GET || method == Method::HEAD;
        if read && self.read == Origins::Any {
            Some(HeaderValue::from_static("*"))
        } else if (read && self.read.allows(origin)) || self.write.allows(origin) {
            Some(origin.clone())
        } else {
            None
        }
    }
}

/// The CORS layer (see the module documentation).
pub async fn cors(State(policy): State<Arc<CorsPolicy>>, req: Request, next: Next) -> Response {
    let Some(origin) = req.headers().get(ORIGIN).cloned() else {
        return next.run(req).await;
    };
    let requested = req
        .headers()
        .get(ACCESS_CONTROL_REQUEST_METHOD)
        .and_then(|m| Method::from_bytes(m.as_bytes()).ok());
    if let (true, Some(method)) = (req.method() == Method::OPTIONS, requested) {
        return match policy.allow_origin(&origin, &method) {
            Some(allow) => {
                let mut headers = HeaderMap::new();
                headers.insert(ACCESS_CONTROL_ALLOW_ORIGIN, allow);
                headers.insert(
                    ACCESS_CONTROL_ALLOW_METHODS,
                    HeaderValue::from_static(if policy.write.allows(&origin) {
                        "GET, HEAD, POST, PUT, DELETE"
                    } else {
                        "GET, HEAD"
                    }),
                );
                headers.insert(
                    ACCESS_CONTROL_ALLOW_HEADERS,
                    HeaderValue::from_static(ALLOWED_HEADERS),
                );
                headers.insert(
                    ACCESS_CONTROL_MAX_AGE,
                    HeaderValue::from_static(PREFLIGHT_MAX_AGE_S),
                );
                headers.insert(VARY, HeaderValue::from_static("origin"));
                (StatusCode::NO_CONTENT, headers).into_response()
            }
            None => Problem {
                instance: Some(req.uri().path().to_string()),
                request_id: req
                    .headers()
                    .get("x-request-id")
                    .and_then(|v| v.to_str().ok())
                    .map(str::to_owned),
                ..ApiError::Forbidden(format!(
                    "pages of origin {} may not {method} here (cors_allow_origins)",
                    origin.to_str().unwrap_or("?")
                ))
                .to_problem()
            }
            .into_response(),
        };
    }
    let allow = policy.allow_origin(&origin, req.method());
    let mut res = next.run(req).await;
    if let Some(allow) = allow {
        let echoed = allow != "*";
        let headers = res.headers_mut();
        headers.insert(ACCESS_CONTROL_ALLOW_ORIGIN, allow);
        headers.insert(
            ACCESS_CONTROL_EXPOSE_HEADERS,
            HeaderValue::from_static(EXPOSED_HEADERS),
        );
        if echoed {
            headers.append(VARY, HeaderValue::from_static("origin"));
        }
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hv(s: &'static str) -> HeaderValue {
        HeaderValue::from_static(s)
    }

    #[test]
    fn any_reader_gets_a_star_and_only_listed_origins_write() {
        let p = CorsPolicy {
            read: Origins::from_config(&["*".into()]),
            write: Origins::from_config(&["https://ops.example".into()]),
        };
        let page = hv("https://map.example");
        assert_eq!(p.allow_origin(&page, &Method::GET), Some(hv("*")));
        assert_eq!(p.allow_origin(&page, &Method::POST), None);
        let ops = hv("https://ops.example");
        assert_eq!(p.allow_origin(&ops, &Method::DELETE), Some(ops.clone()));
    }

    #[test]
    fn listed_readers_are_echoed_and_an_empty_list_allows_none() {
        let p = CorsPolicy {
            read: Origins::from_config(&["https://map.example".into()]),
            write: Origins::from_config(&[]),
        };
        let page = hv("https://map.example");
        assert_eq!(p.allow_origin(&page, &Method::GET), Some(page.clone()));
        assert_eq!(p.allow_origin(&hv("https://x.example"), &Method::GET), None);
        assert_eq!(p.allow_origin(&page, &Method::PUT), None);
    }
}
