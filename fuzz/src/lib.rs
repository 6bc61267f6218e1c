//! What the fuzz targets share: a ready service state over the shipped aircraft and the East
//! Midlands sites, a one-thread runtime that drives the real router, and the invariants every
//! imported site and every answer must hold. A failed invariant panics, which libFuzzer reports
//! as a crash with the input that caused it.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use axum::body::Body;
use axum::http::{Request, StatusCode};
use axum::Router;
use reachmap::catalogue::import::validate::{aim_between_thresholds, MAX_LENGTH_M, MAX_WIDTH_M};
use reachmap::catalogue::import::{ImportError, SiteSink};
use reachmap::catalogue::site::Site;
use reachmap::config::{Config, ConfigLayer};
use reachmap::http::input::wind_case::{WindCase, WindKnotDto};
use reachmap::http::state::{AppState, Catalogue};
use serde_json::Value;
use tower::ServiceExt;

/// The repository's `data/` directory (aircraft profiles, sample sites).
pub fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data")
}

/// Largest batch the fuzz service accepts: big enough to mix good and bad items, small enough
/// that one input stays fast.
pub const BATCH_MAX: usize = 8;

/// The service state: every shipped aircraft, the `calm` and a `w270` wind case, the sites of
/// `data/sites/ema.csv`, ready.
pub fn state() -> &'static Arc<AppState> {
    static STATE: OnceLock<Arc<AppState>> = OnceLock::new();
    STATE.get_or_init(|| {
        let config: Config = ConfigLayer {
            data_dir: Some(data_dir()),
            batch_max: Some(BATCH_MAX),
            api_key: Some("fuzz".into()),
            ..ConfigLayer::default()
        }
        .resolve()
        .expect("fuzz config");
        let state = Arc::new(AppState::new(config));
        let sites = import(
            reachmap::catalogue::import::csv::read,
            &std::fs::read(data_dir().join("sites/ema.csv")).expect("ema.csv"),
            "csv",
        )
        .expect("ema.csv imports");
        state.replace_catalogue(Catalogue::new(sites), 1);
        state.insert_wind_case(WindCase {
            id: "w270".into(),
            description: "constant 270/10 kt".into(),
            knots: vec![WindKnotDto {
                alt_m: 0.0,
                from_deg: 270.0,
                speed_mps: 5.144,
            }],
        });
        state.set_ready(true);
        state
    })
}

/// Send one request through the complete application (routes and middleware) and return the
/// status, the content type and the body.
pub fn send(request: Request<Body>) -> (StatusCode, String, Vec<u8>) {
    static RT: OnceLock<tokio::runtime::Runtime> = OnceLock::new();
    static APP: OnceLock<Router> = OnceLock::new();
    let rt = RT.get_or_init(|| {
        tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .expect("runtime")
    });
    let app = APP
        .get_or_init(|| reachmap::http::app(state().clone()))
        .clone();
    rt.block_on(async move {
        let response = app.oneshot(request).await.expect("infallible router");
        let status = response.status();
        let content_type = response
            .headers()
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_string();
        let body = axum::body::to_bytes(response.into_body(), usize::MAX)
            .await
            .expect("body");
        (status, content_type, body.to_vec())
    })
}

/// An error answer is an RFC 9457 problem whose `status` is the response's and whose listed
/// parameters are named and explained.
pub fn assert_problem(status: StatusCode, content_type: &str, body: &[u8]) -> Value {
    assert_eq!(content_type, "application/problem+json", "{status}");
    let p: Value = serde_json::from_slice(body).expect("problem body is JSON");
    assert_eq!(p["status"], status.as_u16(), "{p}");
    assert!(p["type"].is_string() && p["title"].is_string(), "{p}");
    if let Some(list) = p.get("invalid_params").and_then(Value::as_array) {
        for item in list {
            assert!(
                item["name"].is_string() && item["reason"].is_string(),
                "{p}"
            );
        }
    }
    p
}

/// `v[key]` is a number within `lo ..= hi` (a NaN or infinity would have been written as `null`).
pub fn assert_number_in(v: &Value, key: &str, lo: f64, hi: f64) -> f64 {
    let x = v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"));
    assert!(
        (lo..=hi).contains(&x),
        "`{key}` = {x} outside {lo} ..= {hi}"
    );
    x
}

/// A site sink that keeps every site and checks it on arrival.
#[derive(Default)]
pub struct Collect {
    /// The sites read, in order.
    pub sites: Vec<Site>,
}

impl SiteSink for Collect {
    fn site(&mut self, site: Site) -> Result<(), ImportError> {
        assert_site(&site);
        self.sites.push(site);
        Ok(())
    }
    fn skip(&mut self, reason: &str) {
        assert!(!reason.is_empty());
    }
    fn progress(&mut self, done: u64, total: Option<u64>) {
        if let Some(t) = total {
            assert!(done <= t, "progress {done} of {t}");
        }
    }
}

/// Run importer `read` over `bytes` written to a scratch file named `*.{ext}`; every site it
/// produces is checked by [`assert_site`], and a refusal must name the file.
pub fn import(
    read: fn(&Path, &str, &mut dyn SiteSink) -> Result<(), ImportError>,
    bytes: &[u8],
    ext: &str,
) -> Result<Vec<Site>, ImportError> {
    let file = tempfile::Builder::new()
        .suffix(&format!(".{ext}"))
        .tempfile()
        .expect("scratch file");
    std::fs::write(file.path(), bytes).expect("write scratch file");
    let mut sink = Collect::default();
    match read(file.path(), "fuzz", &mut sink) {
        Ok(()) => Ok(sink.sites),
        Err(e) => {
            let msg = e.to_string();
            if matches!(e, ImportError::Malformed { .. } | ImportError::Io { .. }) {
                assert!(msg.contains(&*file.path().to_string_lossy()), "{msg}");
            }
            Err(e)
        }
    }
}

fn assert_position(p: reachmap::geodesy::LatLon, what: &str) {
    assert!(
        p.lat_deg.is_finite() && (-90.0..=90.0).contains(&p.lat_deg),
        "{what}: latitude {}",
        p.lat_deg
    );
    assert!(
        p.lon_deg.is_finite() && (-180.0..=180.0).contains(&p.lon_deg),
        "{what}: longitude {}",
        p.lon_deg
    );
}

/// What every imported site must satisfy before it reaches the store: positions finite and on
/// the globe (ends, aiming point, polygon), lengths and widths in the importers' ranges, the
/// aiming point between the thresholds, elevations finite, landing headings in `[0, 360)`
/// degrees, and an id made of its source and source id.
pub fn assert_site(site: &Site) {
    assert_eq!(site.id, Site::make_id(&site.source, &site.source_id));
    for (i, end) in site.ends.iter().enumerate() {
        assert_position(end.position, &format!("{} end {i}", site.id));
        for e in [end.elevation.catalogue_m, end.elevation.dem_m]
            .into_iter()
            .flatten()
        {
            assert!(e.is_finite(), "{}: elevation {e}", site.id);
        }
    }
    assert_position(site.aiming_point(), &format!("{} aiming point", site.id));
    for (what, v, max) in [
        ("length_m", site.length_m, MAX_LENGTH_M),
        ("width_m", site.width_m, MAX_WIDTH_M),
    ] {
        if let Some(v) = v {
            assert!(v > 0.0 && v <= max, "{}: {what} = {v}", site.id);
        }
    }
    let span = site.threshold_distance_m();
    assert!(
        span <= MAX_LENGTH_M,
        "{}: thresholds {span} m apart",
        site.id
    );
    assert!(
        aim_between_thresholds(site),
        "{}: aiming point off the site",
        site.id
    );
    for from in site.landing_ends() {
        if let Some(h) = site.landing_heading_rad(*from) {
            assert!(
                (0.0..std::f64::consts::TAU).contains(&h),
                "{}: heading {h}",
                site.id
            );
        }
    }
    for p in site.polygon.iter().flatten() {
        assert_position(*p, &format!("{} polygon", site.id));
    }
}

/// A `/v1/reach` answer is complete and consistent: at most `limit` sites, every number present
/// (a NaN would be `null`) and in range, `reachable` exactly when the excess after margins is
/// non-negative, and no more solved than candidates.
pub fn assert_reach_response(r: &Value) {
    let limit = r["query"]["limit"].as_u64().expect("query.limit");
    let sites = r["sites"].as_array().expect("sites");
    assert!(
        sites.len() as u64 <= limit,
        "{} sites over limit {limit}",
        sites.len()
    );
    let candidates = r["candidates"].as_u64().expect("candidates");
    let solved = r["solved"].as_u64().expect("solved");
    assert!(solved <= candidates, "solved {solved} of {candidates}");
    assert!(
        matches!(r["solver"].as_str(), Some("table" | "sigma_table" | "exact")),
        "{r}"
    );
    assert_number_in(r, "computation_ms", 0.0, f64::MAX);
    assert_number_in(&r["query"], "radius_km", 0.0, 2.1e4);
    assert_number_in(&r["query"], "lat", -90.0, 90.0);
    assert_number_in(&r["query"], "lon", -180.0, 180.0);
    assert_number_in(&r["query"], "start_eas_mps", 0.0, 200.0);
    for s in sites {
        assert_number_in(s, "landing_heading_deg", 0.0, 360.0);
        assert_number_in(s, "join_lat", -90.0, 90.0);
        assert_number_in(s, "join_lon", -180.0, 180.0);
        assert_number_in(s, "join_alt_m", -1e5, 1e5);
        assert_number_in(s, "distance_m", 0.0, 2.1e7);
        assert_number_in(s, "headwind_mps", -100.0, 100.0);
        if let Some(t) = s.get("turn_deg").filter(|t| !t.is_null()) {
            let t = t.as_f64().expect("turn_deg is a number");
            assert!(t.abs() <= 360.0 + 1e-9, "turn {t}");
        }
        let reachable = s["reachable"].as_bool().expect("reachable");
        let spare = s["excess_after_margins_m"].as_f64();
        assert_eq!(reachable, spare.is_some_and(|e| e >= 0.0), "{s}");
    }
}
