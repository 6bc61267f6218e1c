//! The request metrics behind `GET /metrics`, in Prometheus text exposition (format 0.0.4).
//!
//! Request counts by method, matched route and status; latency histograms by method and matched
//! route; panics caught; readiness, catalogue size and glide tables built. Unmatched paths share
//! the route label `unmatched` so a scan of random URLs cannot blow up the label set.

use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Upper bounds (seconds) of the latency histogram buckets; `+Inf` is implicit.
pub const LATENCY_BUCKETS_S: [f64; 14] = [
    0.000_5, 0.001, 0.002_5, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0,
];

#[derive(Debug, Default)]
struct RouteStats {
    by_status: BTreeMap<u16, u64>,
    /// Non-cumulative counts per bucket; the last slot is `+Inf`.
    buckets: [u64; LATENCY_BUCKETS_S.len() + 1],
    sum_s: f64,
    count: u64,
}

/// Process-wide request metrics, shared by the recording middleware and the `/metrics` handler.
#[derive(Debug, Default)]
pub struct Metrics {
    routes: Mutex<BTreeMap<(String, String), RouteStats>>,
    panics: AtomicU64,
}

impl Metrics {
    /// Record one finished request.
    pub fn record(&self, method: &str, route: &str, status: u16, elapsed_s: f64) {
        let slot = LATENCY_BUCKETS_S
            .iter()
            .position(|&le| elapsed_s <= le)
            .unwrap_or(LATENCY_BUCKETS_S.len());
        let mut routes = self.routes.lock().unwrap_or_else(|p| p.into_inner());
        let s = routes
            .entry((method.to_string(), route.to_string()))
            .or_default();
        *s.by_status.entry(status).or_default() += 1;
        s.buckets[slot] += 1;
        s.sum_s += elapsed_s;
        s.count += 1;
    }

    /// Count one handler panic (the client got a 500 problem).
    pub fn record_panic(&self) {
        self.panics.fetch_add(1, Ordering::Relaxed);
    }

    /// Handler panics caught so far.
    pub fn panics(&self) -> u64 {
        self.panics.load(Ordering::Relaxed)
    }

    /// The Prometheus text exposition of the request metrics plus the given gauges.
    pub fn render(&self, ready: bool, catalogue_sites: usize, glide_tables: usize) -> String {
        let mut out = String::with_capacity(4096);
        let routes = self.routes.lock().unwrap_or_else(|p| p.into_inner());
        out.push_str("# HELP reachmap_http_requests_total HTTP requests by method, matched route and status.\n");
        out.push_str("# TYPE reachmap_http_requests_total counter\n");
        for ((method, route), s) in routes.iter() {
            for (status, n) in &s.by_status {
                let _ = writeln!(
                    out,
                    "reachmap_http_requests_total{{method=\"{}\",route=\"{}\",status=\"{status}\"}} {n}",
                    escape(method),
                    escape(route)
                );
            }
        }
        out.push_str(
            "# HELP reachmap_http_request_duration_seconds Time to produce the response head.\n",
        );
        out.push_str("# TYPE reachmap_http_request_duration_seconds histogram\n");
        for ((method, route), s) in routes.iter() {
            let labels = format!("method=\"{}\",route=\"{}\"", escape(method), escape(route));
            let mut cumulative = 0;
            for (i, le) in LATENCY_BUCKETS_S.iter().enumerate() {
                cumulative += s.buckets[i];
                let _ = writeln!(
                    out,
                    "reachmap_http_request_duration_seconds_bucket{{{labels},le=\"{le}\"}} {cumulative}"
                );
            }
            let _ = writeln!(
                out,
                "reachmap_http_request_duration_seconds_bucket{{{labels},le=\"+Inf\"}} {}",
                s.count
            );
            let _ = writeln!(
                out,
                "reachmap_http_request_duration_seconds_sum{{{labels}}} {}",
                s.sum_s
            );
            let _ = writeln!(
                out,
                "reachmap_http_request_duration_seconds_count{{{labels}}} {}",
                s.count
            );
        }
        drop(routes);
        out.push_str(
            "# HELP reachmap_http_panics_total Handler panics caught and answered with 500.\n",
        );
        out.push_str("# TYPE reachmap_http_panics_total counter\n");
        let _ = writeln!(out, "reachmap_http_panics_total {}", self.panics());
        out.push_str("# HELP reachmap_ready 1 once the catalogue is loaded.\n");
        out.push_str("# TYPE reachmap_ready gauge\n");
        let _ = writeln!(out, "reachmap_ready {}", u8::from(ready));
        out.push_str("# HELP reachmap_catalogue_sites Landing sites in the in-memory index.\n");
        out.push_str("# TYPE reachmap_catalogue_sites gauge\n");
        let _ = writeln!(out, "reachmap_catalogue_sites {catalogue_sites}");
        out.push_str(
            "# HELP reachmap_glide_tables Glide-envelope tables built (aircraft x wind case x model).\n",
        );
        out.push_str("# TYPE reachmap_glide_tables gauge\n");
        let _ = writeln!(out, "reachmap_glide_tables {glide_tables}");
        out
    }
}

/// Escape a label value (backslash, double quote, newline) per the exposition format.
fn escape(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

/// Middleware: time every request and record it under its matched route.
pub async fn track(State(metrics): State<Arc<Metrics>>, req: Request, next: Next) -> Response {
    let start = Instant::now();
    let method = req.method().as_str().to_owned();
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|m| m.as_str().to_owned())
        .unwrap_or_else(|| "unmatched".to_owned());
    let res = next.run(req).await;
    metrics.record(
        &method,
        &route,
        res.status().as_u16(),
        start.elapsed().as_secs_f64(),
    );
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_is_cumulative_and_counts_match() {
        let m = Metrics::default();
        m.record("GET", "/v1/reach", 200, 0.0004);
        m.record("GET", "/v1/reach", 200, 0.003);
        m.record("GET", "/v1/reach", 400, 20.0);
        let text = m.render(true, 42, 3);
        assert!(text.contains(
            "reachmap_http_requests_total{method=\"GET\",route=\"/v1/reach\",status=\"200\"} 2"
        ));
        assert!(text.contains(
            "reachmap_http_requests_total{method=\"GET\",route=\"/v1/reach\",status=\"400\"} 1"
        ));
        assert!(text.contains("route=\"/v1/reach\",le=\"0.0005\"} 1"));
        assert!(text.contains("route=\"/v1/reach\",le=\"0.005\"} 2"));
        assert!(text.contains("route=\"/v1/reach\",le=\"10\"} 2"));
        assert!(text.contains("route=\"/v1/reach\",le=\"+Inf\"} 3"));
        assert!(text.contains(
            "reachmap_http_request_duration_seconds_count{method=\"GET\",route=\"/v1/reach\"} 3"
        ));
        assert!(text.contains("reachmap_catalogue_sites 42"));
        assert!(text.contains("reachmap_glide_tables 3"));
        assert!(text.contains("reachmap_ready 1"));
    }

    #[test]
    fn label_values_are_escaped() {
        assert_eq!(escape("a\"b\\c\n"), "a\\\"b\\\\c\\n");
    }
}
