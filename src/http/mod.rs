//! The HTTP service behind `reachmap serve`: one file per resource, each exposing `router()`;
//! this module merges them and wraps them in the middleware stack.
//!
//! Middleware, outermost first: bounds on the request head (414/431, `x-request-id` sanitised),
//! request id (`x-request-id`, generated when absent, echoed back),
//! trace logs, gzip, CORS, metrics by matched route, problem+json bodies for every error status,
//! load shedding (503) over a global concurrency limit, request timeout (503), body-size limit
//! (413), and a panic catcher (counted 500). Every error a client sees is
//! `application/problem+json` (RFC 9457).

pub mod aircraft;
pub mod compute;
pub mod contours;
pub mod error;
pub mod fleet;
pub mod fleet_hub;
pub mod footprint;
pub mod glide_tables;
pub mod health;
pub mod input;
pub mod middleware;
pub mod openapi;
pub mod public_url;
pub mod raster;
pub mod reach;
pub mod reach_height;
pub mod reach_response;
pub mod replica;
pub mod replica_status;
pub mod server;
pub mod sites;
pub mod state;
pub mod terrain_tiles;
pub mod tiles;
pub mod web;
pub mod wind_cases;
pub mod wmts;

use axum::error_handling::HandleErrorLayer;
use axum::extract::{DefaultBodyLimit, Request};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::{BoxError, Router};
use error::{ApiError, Problem};
pub use server::{serve, ConnectionLimits};
use state::AppState;
use std::sync::Arc;
use std::time::Duration;
use tower::ServiceBuilder;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::CompressionLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnResponse, TraceLayer};

/// The complete application: every resource's routes behind the middleware stack.
pub fn app(state: Arc<AppState>) -> Router {
    with_middleware(routes().with_state(state.clone()), &state)
}

/// Every resource's routes, before state and middleware (the OpenAPI test lists them).
pub fn routes() -> Router<Arc<AppState>> {
    Router::new()
        .merge(health::router())
        .merge(openapi::router())
        .merge(wind_cases::router())
        .merge(sites::router())
        .merge(reach::router())
        .merge(aircraft::router())
        .merge(footprint::router())
        .merge(tiles::router())
        .merge(terrain_tiles::router())
        .merge(reach_height::router())
        .merge(raster::router())
        .merge(contours::router())
        .merge(wmts::router())
        .merge(fleet::router())
        .merge(web::router())
}

/// Wrap `routes` (plus a problem+json 404 fallback) in the service's middleware stack, configured
/// from `state`. Public so tests can exercise the stack with routes of their own.
pub fn with_middleware(routes: Router, state: &AppState) -> Router {
    let cfg = &state.config;
    let panic_metrics = state.metrics.clone();
    let on_panic = move |panic: Box<dyn std::any::Any + Send + 'static>| -> Response {
        panic_metrics.record_panic();
        let msg = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("non-string panic payload");
        ApiError::internal(format!("handler panicked: {msg}")).into_response()
    };
    let shedding = ServiceBuilder::new()
        .layer(HandleErrorLayer::new(overload_to_problem))
        .layer(tower::load_shed::LoadShedLayer::new())
        .layer(tower::limit::GlobalConcurrencyLimitLayer::new(
            cfg.max_concurrency,
        ))
        .layer(tower::timeout::TimeoutLayer::new(Duration::from_millis(
            cfg.request_timeout_ms,
        )));
    let limits = middleware::problem_layer::Limits {
        body_limit_bytes: cfg.body_limit_bytes,
    };
    routes
        .fallback(not_found)
        .layer(CatchPanicLayer::custom(on_panic))
        .layer(DefaultBodyLimit::max(cfg.body_limit_bytes))
        .layer(RequestBodyLimitLayer::new(cfg.body_limit_bytes))
        .layer(shedding)
        .layer(axum::middleware::from_fn_with_state(
            limits,
            middleware::problem_layer::problem_bodies,
        ))
        .layer(axum::middleware::from_fn_with_state(
            state.metrics.clone(),
            middleware::metrics::track,
        ))
        .layer(axum::middleware::from_fn_with_state(
            Arc::new(middleware::cors::CorsPolicy {
                read: middleware::cors::Origins::from_config(&cfg.cors_read_origins),
                write: middleware::cors::Origins::from_config(&cfg.cors_allow_origins),
            }),
            middleware::cors::cors,
        ))
        .layer(CompressionLayer::new())
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &Request| {
                    let id = req
                        .headers()
                        .get("x-request-id")
                        .and_then(|v| v.to_str().ok())
                        .unwrap_or("");
                    tracing::info_span!("request", method = %req.method(), uri = %req.uri(), request_id = %id)
                })
                .on_response(DefaultOnResponse::new().level(tracing::Level::INFO)),
        )
        .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
        .layer(axum::middleware::from_fn(middleware::head::bounded_head))
}

/// Load shedding and timeouts as 503 problems.
async fn overload_to_problem(err: BoxError) -> Problem {
    let (slug, detail) = if err.is::<tower::load_shed::error::Overloaded>() {
        (
            "overloaded",
            "the server is at its concurrency limit; retry shortly",
        )
    } else if err.is::<tower::timeout::error::Elapsed>() {
        ("timeout", "the request exceeded the server's time budget")
    } else {
        tracing::error!(error = %err, "middleware error");
        ("unavailable", "the request could not be processed")
    };
    Problem {
        type_uri: format!("urn:reachmap:problem:{slug}"),
        detail: Some(detail.to_string()),
        ..Problem::from_status(StatusCode::SERVICE_UNAVAILABLE)
    }
}

/// The fallback: a 404 problem naming the path.
async fn not_found(req: Request) -> ApiError {
    ApiError::NotFound(format!("no resource at {}", req.uri().path()))
}

/// Resolves on SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal received: finishing in-flight requests");
}
