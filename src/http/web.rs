//! `GET /` and `GET /web/{file}`: the fleet dashboard, its script and style, and the vendored
//! MapLibre GL JS and Natural Earth countries (`web/`, made by `scripts/make_web.py`), embedded
//! in the binary so the page needs nothing but this server (no CDN, works offline).

use super::error::ApiError;
use super::state::AppState;
use axum::extract::Path;
use axum::http::header;
use axum::response::{Html, IntoResponse};
use axum::routing::get;
use axum::Router;
use std::sync::Arc;

/// How long a browser may reuse a dashboard file before asking again (s): a new binary's files
/// are picked up within a minute.
const MAX_AGE_S: u32 = 60;

/// Every file under `/web/`: name, media type, bytes.
const FILES: &[(&str, &str, &[u8])] = &[
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../../web/app.js"),
    ),
    (
        "app.css",
        "text/css; charset=utf-8",
        include_bytes!("../../web/app.css"),
    ),
    (
        "maplibre-gl.mjs",
        "text/javascript; charset=utf-8",
        include_bytes!("../../web/vendor/maplibre-gl/maplibre-gl.mjs"),
    ),
    (
        "maplibre-gl-worker.mjs",
        "text/javascript; charset=utf-8",
        include_bytes!("../../web/vendor/maplibre-gl/maplibre-gl-worker.mjs"),
    ),
    (
        "maplibre-gl.css",
        "text/css; charset=utf-8",
        include_bytes!("../../web/vendor/maplibre-gl/maplibre-gl.css"),
    ),
    (
        "maplibre-gl-LICENSE.txt",
        "text/plain; charset=utf-8",
        include_bytes!("../../web/vendor/maplibre-gl/LICENSE.txt"),
    ),
    (
        "countries-50m.geojson",
        "application/geo+json",
        include_bytes!("../../web/vendor/world-atlas/countries-50m.geojson"),
    ),
    (
        "world-atlas-LICENSE.txt",
        "text/plain; charset=utf-8",
        include_bytes!("../../web/vendor/world-atlas/LICENSE"),
    ),
];

/// The dashboard page.
#[utoipa::path(get, path = "/", tag = "dashboard", operation_id = "getDashboard",
    responses((status = 200, description = "the fleet dashboard (HTML)", content_type = "text/html", body = String)))]
pub async fn index() -> impl IntoResponse {
    (
        [(
            header::CACHE_CONTROL,
            format!("public, max-age={MAX_AGE_S}"),
        )],
        Html(include_str!("../../web/index.html")),
    )
}

/// One of the dashboard's files.
#[utoipa::path(get, path = "/web/{file}", tag = "dashboard", operation_id = "getDashboardFile",
    params(("file" = String, Path, description = "file name: app.js, app.css, maplibre-gl.mjs, maplibre-gl-worker.mjs, maplibre-gl.css, countries-50m.geojson, and the two licences")),
    responses((status = 200, description = "the file", content_type = "application/octet-stream", body = String),
              super::error::NotFoundRefusal))]
pub async fn file(Path(name): Path<String>) -> Result<impl IntoResponse, ApiError> {
    let (_, media_type, bytes) = FILES
        .iter()
        .find(|(n, _, _)| *n == name)
        .ok_or_else(|| ApiError::NotFound(format!("no dashboard file `{name}`")))?;
    Ok((
        [
            (header::CONTENT_TYPE, media_type.to_string()),
            (
                header::CACHE_CONTROL,
                format!("public, max-age={MAX_AGE_S}"),
            ),
        ],
        *bytes,
    ))
}

/// The dashboard routes.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/", get(index))
        .route("/web/{file}", get(file))
}
