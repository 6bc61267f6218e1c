//! Integration tests of `reachmap serve`: a real server on 127.0.0.1:0 and a real HTTP client
//! (ureq), for every endpoint and every error class.

use axum::routing::get;
use axum::Router;
use reachmap::config::{Config, ConfigLayer};
use reachmap::flight::Physics;
use reachmap::flight::Vec2;
use reachmap::geodesy::{LatLon, LocalFrame};
use reachmap::http::{self, state::AppState};
use reachmap::terrain::DemCache;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// A server running on its own runtime in a background thread.
struct Server {
    base: String,
    state: Arc<AppState>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<std::io::Result<()>>>,
}

impl Server {
    fn start(config: Config) -> Server {
        Self::start_with(config, true, http::app)
    }

    fn start_with(
        config: Config,
        ready: bool,
        make_app: impl FnOnce(Arc<AppState>) -> Router + Send + 'static,
    ) -> Server {
        Self::start_state(AppState::new(config), ready, make_app)
    }

    fn start_state(
        state: AppState,
        ready: bool,
        make_app: impl FnOnce(Arc<AppState>) -> Router + Send + 'static,
    ) -> Server {
        let state = Arc::new(state);
        state.set_ready(ready);
        let (addr_tx, addr_rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let st = state.clone();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()?;
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
                let limits = http::ConnectionLimits::from_config(&st.config);
                // The app (and the catalogue it loads) is ready before the test gets the address,
                // so a test that then locks the database cannot race the initial load.
                let app = make_app(st);
                addr_tx
                    .send(listener.local_addr()?)
                    .map_err(std::io::Error::other)?;
                http::serve(listener, app, limits, async move {
                    let _ = stop_rx.await;
                })
                .await
            })
        });
        // Generous: building the app loads a catalogue (and may build tables) in a debug build.
        let addr = addr_rx.recv_timeout(Duration::from_secs(300)).unwrap();
        Server {
            base: format!("http://{addr}"),
            state,
            stop: Some(stop_tx),
            thread: Some(thread),
        }
    }

    fn url(&self, path: &str) -> String {
        format!("{}{}", self.base, path)
    }

    /// Ask for a graceful shutdown and wait for the server to return.
    fn shutdown(mut self) -> std::io::Result<()> {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
    }
}

/// Time a test request may compute: the solvers stop at the request's deadline, and a debug
/// build on a loaded machine solves exact queries tens of times slower than a release build.
const DEBUG_REQUEST_TIMEOUT_MS: u64 = 60_000;

fn config() -> Config {
    ConfigLayer {
        api_key: Some("s3cret".into()),
        request_timeout_ms: Some(DEBUG_REQUEST_TIMEOUT_MS),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap()
}

/// A response: status, content type, body.
struct Resp {
    status: u16,
    content_type: String,
    headers: Vec<(String, String)>,
    body: String,
}

impl Resp {
    fn json(&self) -> Value {
        serde_json::from_str(&self.body).unwrap_or_else(|e| panic!("{e}: {}", self.body))
    }
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
    /// Asserts an RFC 9457 problem with this status and returns it.
    fn problem(&self, status: u16) -> Value {
        assert_eq!(self.status, status, "{}", self.body);
        assert_eq!(
            self.content_type, "application/problem+json",
            "{}",
            self.body
        );
        let p = self.json();
        assert_eq!(p["status"], status);
        assert!(p["type"].is_string() && p["title"].is_string(), "{p}");
        assert!(p["instance"].is_string(), "{p}");
        p
    }
}

fn into_resp(r: Result<ureq::Response, ureq::Error>) -> Resp {
    let r = match r {
        Ok(r) => r,
        Err(ureq::Error::Status(_, r)) => r,
        Err(e) => panic!("transport error: {e}"),
    };
    let headers = r
        .headers_names()
        .into_iter()
        .filter_map(|n| r.header(&n).map(|v| (n.clone(), v.to_string())))
        .collect();
    Resp {
        status: r.status(),
        content_type: r.content_type().to_string(),
        headers,
        body: r.into_string().unwrap_or_default(),
    }
}

fn get_url(url: &str) -> Resp {
    into_resp(ureq::get(url).call())
}

fn send(method: &str, url: &str, key: Option<&str>, body: &Value) -> Resp {
    let mut req = ureq::request(method, url);
    if let Some(k) = key {
        req = req.set("Authorization", &format!("Bearer {k}"));
    }
    into_resp(req.send_json(body.clone()))
}

/// A server over a fresh, empty catalogue database in `dir`.
fn server_with_db(dir: &tempfile::TempDir) -> Server {
    server_with_db_and_dem(dir, None)
}

/// A server on a fresh catalogue in `dir`, checking paths against the DEM `dem` if given.
fn server_with_db_and_dem(dir: &tempfile::TempDir, dem: Option<&str>) -> Server {
    let cfg = ConfigLayer {
        api_key: Some("s3cret".into()),
        db_path: Some(dir.path().join("catalogue.db")),
        request_timeout_ms: Some(DEBUG_REQUEST_TIMEOUT_MS),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let mut state = AppState::new(cfg);
    if let Some(rel) = dem {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel);
        state = state.with_terrain(Arc::new(DemCache::open(&path, 8 << 20).unwrap()));
    }
    Server::start_state(state, false, |state| {
        state.load_catalogue().unwrap();
        http::app(state)
    })
}

/// A runway given by its two thresholds (EGNX 09/27, OurAirports).
fn egnx(source_id: &str) -> Value {
    json!({"source_id": source_id, "name": "East Midlands 09/27", "kind": "runway", "surface": "paved",
           "ends": [{"ident": "09", "lat_deg": 52.830601, "lon_deg": -1.349570, "elevation_m": 93.0},
                    {"ident": "27", "lat_deg": 52.831402, "lon_deg": -1.306670, "elevation_m": 93.0}]})
}

#[test]
fn sites_write_then_read_back_and_survive_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let url = s.url("/v1/sites");
    send("POST", &url, None, &egnx("egnx")).problem(401);
    send("POST", &url, Some("nope"), &egnx("egnx")).problem(403);
    let created = send("POST", &url, Some("s3cret"), &egnx("egnx"));
    assert_eq!(created.status, 201, "{}", created.body);
    assert_eq!(created.header("location"), Some("/v1/sites/api:egnx"));
    send("POST", &url, Some("s3cret"), &egnx("egnx")).problem(409);
    let f = get_url(&s.url("/v1/sites/api:egnx"));
    assert_eq!(f.status, 200);
    assert_eq!(f.content_type, "application/geo+json");
    let f = f.json();
    assert_eq!(f["type"], "Feature");
    // RFC 7946: [lon, lat].
    assert_eq!(
        f["geometry"]["coordinates"][0],
        json!([-1.34957, 52.830601])
    );
    // The length defaults to the (great-circle) distance between the thresholds.
    let len = f["properties"]["length_m"].as_f64().unwrap();
    let d = reachmap::geodesy::distance_m(
        LatLon::new(52.830601, -1.349570),
        LatLon::new(52.831402, -1.306670),
    );
    assert!((len - d).abs() < 0.05, "{len} vs {d}");
    let mut second = egnx("ignored");
    second["source_id"] = json!("egnx-2");
    second["name"] = json!("Second strip");
    assert_eq!(
        send(
            "PUT",
            &s.url("/v1/sites/api:egnx-2"),
            Some("s3cret"),
            &egnx("egnx-2")
        )
        .status,
        201
    );
    let mut renamed = egnx("egnx");
    renamed["name"] = json!("Renamed");
    let put = send(
        "PUT",
        &s.url("/v1/sites/api:egnx"),
        Some("s3cret"),
        &renamed,
    );
    assert_eq!(put.status, 200, "{}", put.body);
    send(
        "PUT",
        &s.url("/v1/sites/api:egnx"),
        Some("s3cret"),
        &egnx("other"),
    )
    .problem(422);
    send(
        "PUT",
        &s.url("/v1/sites/no-colon"),
        Some("s3cret"),
        &egnx("x"),
    )
    .problem(422);
    let near = get_url(&s.url("/v1/sites?near=52.83,-1.33&radius_km=10")).json();
    assert_eq!(near["total"], 2);
    assert_eq!(near["features"].as_array().unwrap().len(), 2);
    assert!(
        near["features"][0]["properties"]["distance_m"]
            .as_f64()
            .unwrap()
            < 2000.0
    );
    let del = into_resp(
        ureq::delete(&s.url("/v1/sites/api:egnx-2"))
            .set("Authorization", "Bearer s3cret")
            .call(),
    );
    assert_eq!(del.status, 204);
    get_url(&s.url("/v1/sites/api:egnx-2")).problem(404);
    into_resp(
        ureq::delete(&s.url("/v1/sites/api:egnx-2"))
            .set("Authorization", "Bearer s3cret")
            .call(),
    )
    .problem(404);
    drop(s);
    // The database was written first: a new process sees exactly the surviving site.
    let s = server_with_db(&dir);
    let all = get_url(&s.url("/v1/sites?bbox=-180,-90,180,90")).json();
    assert_eq!(all["total"], 1, "{all}");
    assert_eq!(all["features"][0]["properties"]["name"], "Renamed");
}

/// Collects imported sites.
#[derive(Default)]
struct VecSink(Vec<reachmap::catalogue::Site>);

impl reachmap::catalogue::import::SiteSink for VecSink {
    fn site(
        &mut self,
        site: reachmap::catalogue::Site,
    ) -> Result<(), reachmap::catalogue::import::ImportError> {
        self.0.push(site);
        Ok(())
    }
    fn skip(&mut self, _reason: &str) {}
    fn progress(&mut self, _done: u64, _total: Option<u64>) {}
}

/// A tile's status and ETag, which is of its pixels (its bytes also change when it is
/// re-encoded smaller in the background).
fn tile_etag(url: &str) -> (u16, String) {
    let r = match ureq::get(url).call() {
        Ok(r) | Err(ureq::Error::Status(_, r)) => r,
        Err(e) => panic!("transport error: {e}"),
    };
    (r.status(), r.header("etag").unwrap_or("").to_string())
}

/// The finding: maps were cached under the catalogue snapshot's address, which the allocator
/// reuses after a DELETE and another write, so the deleted site stayed reachable, its tiles kept
/// their data and the added site was missing. Several rounds, since a reuse is likely, not sure.
#[test]
fn no_stale_map_after_a_delete_and_another_write() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let put = |id: &str, body: &Value| {
        let r = send(
            "PUT",
            &s.url(&format!("/v1/sites/api:{id}")),
            Some("s3cret"),
            body,
        );
        assert!(r.status == 200 || r.status == 201, "{}", r.body);
    };
    let delete = |id: &str| {
        let r = into_resp(
            ureq::delete(&s.url(&format!("/v1/sites/api:{id}")))
                .set("Authorization", "Bearer s3cret")
                .call(),
        );
        assert_eq!(r.status, 204, "{}", r.body);
    };
    let height = |lat: f64, lon: f64| {
        get_url(&s.url(&format!(
            "/v1/reach/height?lat={lat}&lon={lon}&aircraft=c182&wind_case=calm"
        )))
        .json()
    };
    let near_x = (52.85, -1.33);
    let t = reachmap::tiles::grid::xyz::TileId::containing(LatLon::new(near_x.0, near_x.1), 10)
        .unwrap();
    let tile_url = s.url(&format!("/v1/tiles/c182/calm/10/{}/{}.png", t.x, t.y));
    for round in 0..3 {
        let (x, y) = (format!("x{round}"), format!("y{round}"));
        put(&x, &egnx(&x));
        let before = height(near_x.0, near_x.1);
        assert_eq!(
            before["site_id"],
            format!("api:{x}"),
            "round {round}: {before}"
        );
        let (status, tile_before) = tile_etag(&tile_url);
        assert_eq!(status, 200, "round {round}");
        delete(&x);
        // Y about 350 km north of X: nowhere near the height query or the tile.
        let mut far = egnx(&y);
        far["ends"][0]["lat_deg"] = json!(55.95);
        far["ends"][1]["lat_deg"] = json!(55.951);
        put(&y, &far);
        let after = height(near_x.0, near_x.1);
        assert_ne!(
            after["site_id"],
            format!("api:{x}"),
            "round {round}: {after}"
        );
        assert_eq!(after["reachable"], false, "round {round}: {after}");
        let tile_after = tile_etag(&tile_url);
        assert_ne!(
            tile_after,
            (200, tile_before),
            "round {round}: the tile changed"
        );
        let at_y = height(55.97, -1.33);
        assert_eq!(at_y["site_id"], format!("api:{y}"), "round {round}: {at_y}");
        delete(&y);
    }
}

#[test]
fn sites_paging_bbox_and_validation() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    for i in 0..5 {
        let mut site = egnx(&format!("s{i}"));
        let dlat = 0.01 * f64::from(i);
        site["ends"][0]["lat_deg"] = json!(52.83 + dlat);
        site["ends"][1]["lat_deg"] = json!(52.83 + dlat);
        assert_eq!(
            send("POST", &s.url("/v1/sites"), Some("s3cret"), &site).status,
            201
        );
    }
    let page = get_url(&s.url("/v1/sites?bbox=-2,52,-1,53&limit=2")).json();
    assert_eq!(
        (page["total"].as_u64(), page["next_offset"].as_u64()),
        (Some(5), Some(2))
    );
    let ids: Vec<_> = page["features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["id"].clone())
        .collect();
    assert_eq!(ids, [json!("api:s0"), json!("api:s1")]);
    let last = get_url(&s.url("/v1/sites?bbox=-2,52,-1,53&limit=2&offset=4")).json();
    assert_eq!(last["features"].as_array().unwrap().len(), 1);
    assert!(last["next_offset"].is_null());
    // A box that excludes them, and one across the antimeridian.
    assert_eq!(
        get_url(&s.url("/v1/sites?bbox=-1.3,52,-1,53")).json()["total"],
        0
    );
    assert_eq!(
        get_url(&s.url("/v1/sites?bbox=170,52,-1,53")).json()["total"],
        5
    );
    // Validation: neither / both selectors, malformed bbox, out-of-range radius, limit.
    get_url(&s.url("/v1/sites")).problem(400);
    get_url(&s.url("/v1/sites?bbox=1,2,3,4&near=1,2")).problem(400);
    let p = get_url(&s.url("/v1/sites?bbox=1,2,3")).problem(400);
    assert_eq!(p["invalid_params"][0]["name"], "bbox");
    let p = get_url(&s.url("/v1/sites?near=52,-1&radius_km=5000")).problem(422);
    assert!(p["invalid_params"][0]["reason"]
        .as_str()
        .unwrap()
        .contains("0 ..= 1000"));
    let p = get_url(&s.url("/v1/sites?near=52,-1&limit=0")).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "limit");
    get_url(&s.url("/v1/sites?near=NaN,-1")).problem(400);
    let bad = json!({"source_id": "x", "name": "", "kind": "boat",
        "ends": [{"lat_deg": 95.0, "lon_deg": 0.0}, {"lat_deg": 0.0, "lon_deg": 0.0}]});
    let p = send("POST", &s.url("/v1/sites"), Some("s3cret"), &bad).problem(422);
    let names: Vec<_> = p["invalid_params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(names, ["ends/0/lat_deg", "name", "kind"]);
}

/// The method §12 EMA scenario: 6000 m due north of the EGNX 09/27 aiming point, heading
/// 000, 1088 m AMSL, field 93 m, wind 270/10 kt, 45° bank; plus a far-away site the glide bound
/// must exclude.
fn ema_server(dir: &tempfile::TempDir) -> (Server, f64, f64) {
    ema_server_with_dem(dir, None)
}

fn ema_server_with_dem(dir: &tempfile::TempDir, dem: Option<&str>) -> (Server, f64, f64) {
    let s = server_with_db_and_dem(dir, dem);
    let mut rwy = egnx("egnx");
    rwy["ends"][0]["elevation_m"] = json!(93.0);
    rwy["ends"][1]["elevation_m"] = json!(93.0);
    assert_eq!(
        send("POST", &s.url("/v1/sites"), Some("s3cret"), &rwy).status,
        201
    );
    let mut far = egnx("far");
    far["ends"][0]["lat_deg"] = json!(53.83);
    far["ends"][1]["lat_deg"] = json!(53.83);
    assert_eq!(
        send("POST", &s.url("/v1/sites"), Some("s3cret"), &far).status,
        201
    );
    let f0 = LocalFrame::new(LatLon::new(52.830601, -1.349570));
    let iap = f0.to_latlon(f0.to_local(LatLon::new(52.831402, -1.306670)) * 0.5);
    let pos = LocalFrame::new(iap).to_latlon(Vec2::new(0.0, 6000.0));
    (s, pos.lat_deg, pos.lon_deg)
}

#[test]
fn reach_prefers_runway_27_with_the_papers_excess() {
    let dir = tempfile::tempdir().unwrap();
    let (s, lat, lon) = ema_server(&dir);
    let r = get_url(&s.url(&format!(
        "/v1/reach?lat={lat}&lon={lon}&alt_m=1088&heading_deg=0&aircraft=c182&wind=270/10kt&bank_deg=45&circuit_bank_deg=45"
    )));
    assert_eq!(r.status, 200, "{}", r.body);
    let v = r.json();
    let best = &v["sites"][0];
    assert_eq!(best["site_id"], "api:egnx");
    let hdg = best["landing_heading_deg"].as_f64().unwrap();
    assert!((hdg - 268.2).abs() < 1.0, "runway 27 first, got {hdg}");
    // method §12 row 9: the paper's 2.9 km, ±0.4 km.
    let excess = best["excess_m"].as_f64().unwrap();
    assert!((excess - 2900.0).abs() <= 400.0, "{excess}");
    assert_eq!(best["reachable"], true);
    assert_eq!(
        v["candidates"], 2,
        "the site 111 km away is outside the glide bound"
    );
    assert_eq!(v["query"]["wind"]["from_deg"], 270.0);
    assert!(v["computation_ms"].as_f64().unwrap() > 0.0);
    assert_eq!(v["margins"]["glide_ratio_factor"], 1.0);
    // The same through a wind case, and through the batch endpoint.
    let case = json!({"id": "w270", "knots": [{"alt_m": 0.0, "from_deg": 270.0, "speed_mps": 1852.0 / 3600.0 * 10.0}]});
    assert_eq!(
        send("POST", &s.url("/v1/wind-cases"), Some("s3cret"), &case).status,
        201
    );
    let w = get_url(&s.url(&format!(
        "/v1/reach?lat={lat}&lon={lon}&alt_m=1088&heading_deg=0&aircraft=c182&wind_case=w270&limit=1"
    )))
    .json();
    let e2 = w["sites"][0]["excess_m"].as_f64().unwrap();
    assert!((e2 - excess).abs() < 1.0, "{e2} vs {excess}");
    assert_eq!(w["sites"].as_array().unwrap().len(), 1);
    let batch = json!({"queries": [
        {"lat": lat, "lon": lon, "alt_m": 1088, "heading_deg": 0, "aircraft": "c182", "wind": "270/10kt"},
        {"lat": lat, "lon": lon, "alt_m": 150, "heading_deg": 0, "aircraft": "c182"},
        {"lat": 95, "lon": lon, "alt_m": 1088, "heading_deg": 0, "aircraft": "c182"}]});
    let b = send("POST", &s.url("/v1/reach/batch"), None, &batch);
    assert_eq!(b.status, 200, "{}", b.body);
    let b = b.json();
    let statuses: Vec<_> = b["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["status"].as_u64().unwrap())
        .collect();
    assert_eq!(statuses, [200, 200, 422]);
    let e3 = b["results"][0]["result"]["sites"][0]["excess_m"]
        .as_f64()
        .unwrap();
    assert!((e3 - excess).abs() < 1e-6);
    assert_eq!(
        b["results"][1]["result"]["sites"].as_array().unwrap().len(),
        0,
        "150 m AMSL reaches nothing"
    );
    assert_eq!(
        b["results"][2]["problem"]["invalid_params"][0]["name"],
        "lat"
    );
}

/// With the shipped DEM the East Midlands answer keeps runway 27 first and says how it was
/// checked (the 5′ world DEM there: coarse); `terrain=false` gives the flat-earth answer without
/// the terrain fields; an aircraft under the ground and bad clearances are 422s naming the field.
#[test]
fn reach_checks_the_flown_paths_against_the_dem() {
    let dir = tempfile::tempdir().unwrap();
    let (s, lat, lon) = ema_server_with_dem(&dir, Some("data/dem/reachmap.vrt"));
    let q = format!(
        "/v1/reach?lat={lat}&lon={lon}&alt_m=1088&heading_deg=0&aircraft=c182&wind=270/10kt&bank_deg=45&circuit_bank_deg=45"
    );
    let on = get_url(&s.url(&q));
    assert_eq!(on.status, 200, "{}", on.body);
    let on = on.json();
    let best = &on["sites"][0];
    assert_eq!(best["site_id"], "api:egnx");
    assert!((best["landing_heading_deg"].as_f64().unwrap() - 268.2).abs() < 1.0);
    assert_eq!(best["reachable"], true);
    assert_eq!(best["terrain"], "coarse");
    assert_eq!(best["terrain_blocked"], false);
    assert!(best["terrain_dem"]
        .as_str()
        .unwrap()
        .ends_with("reachmap.vrt"));
    assert!((best["terrain_cell_m"].as_f64().unwrap() - 9266.0).abs() < 20.0);
    assert!(best["min_clearance_m"].as_f64().unwrap() >= 50.0, "{best}");
    assert!(best["critical_lat"].is_number() && best["critical_path_alt_m"].is_number());
    assert_eq!(on["query"]["terrain"], true);
    assert_eq!(on["query"]["terrain_clearance_m"], 150.0);
    assert_eq!(on["query"]["circuit_clearance_m"], 50.0);
    let off = get_url(&s.url(&format!("{q}&terrain=false"))).json();
    assert_eq!(off["query"]["terrain"], false);
    assert!(
        off["sites"][0].get("terrain").is_none(),
        "{}",
        off["sites"][0]
    );
    assert_eq!(off["sites"][0]["excess_m"], best["excess_m"]);
    let tight = get_url(&s.url(&format!(
        "{q}&terrain_clearance_m=400&circuit_clearance_m=200"
    )))
    .json();
    assert_eq!(tight["sites"][0]["terrain_blocked"], true, "{tight}");
    assert_eq!(tight["sites"][0]["reachable"], false);
    let ground = get_url(&s.url(&format!(
        "/v1/reach?lat={lat}&lon={lon}&alt_m=60&heading_deg=0&aircraft=c182"
    )))
    .problem(422);
    assert_eq!(ground["invalid_params"][0]["name"], "alt_m");
    let reason = ground["invalid_params"][0]["reason"].as_str().unwrap();
    assert!(reason.contains("below the terrain"), "{reason}");
    for (param, name) in [
        ("terrain_clearance_m=-1", "terrain_clearance_m"),
        ("circuit_clearance_m=200", "circuit_clearance_m"),
    ] {
        let p = get_url(&s.url(&format!("{q}&{param}"))).problem(422);
        assert_eq!(p["invalid_params"][0]["name"], name, "{p}");
    }
    let dir = tempfile::tempdir().unwrap();
    let (flat, lat, lon) = ema_server(&dir);
    let p = get_url(&flat.url(&format!(
        "/v1/reach?lat={lat}&lon={lon}&alt_m=1088&heading_deg=0&aircraft=c182&terrain=true"
    )))
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "terrain");
}

/// Over the Cumberland Mountains the footprint is cut where each bearing's glide comes down to the
/// terrain plus 150 m: never beyond the flat-earth vertex, the cut no more than 150 m above the
/// terrain it names; `terrain=false` gives the flat polygon.
#[test]
fn footprint_is_cut_where_the_glide_meets_terrain_plus_clearance() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db_and_dem(&dir, Some("data/dem/reachmap.vrt"));
    let q = "/v1/footprint?lat=36.6&lon=-84.25&alt_m=1500&heading_deg=0&aircraft=c182&step_deg=15";
    let on = get_url(&s.url(q));
    assert_eq!(on.status, 200, "{}", on.body);
    let on = on.json();
    let off = get_url(&s.url(&format!("{q}&terrain=false"))).json();
    assert_eq!(on["properties"]["terrain"]["terrain"], true);
    assert_eq!(on["properties"]["terrain"]["terrain_clearance_m"], 150.0);
    assert!(
        off["properties"].get("terrain").is_none()
            || off["properties"]["terrain"]["terrain"] == false
    );
    let (a, b) = (
        on["properties"]["samples"].as_array().unwrap(),
        off["properties"]["samples"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    let frame = LocalFrame::new(LatLon::new(36.6, -84.25));
    let ring_on = on["geometry"]["coordinates"][0].as_array().unwrap();
    let ring_off = off["geometry"]["coordinates"][0].as_array().unwrap();
    let range = |v: &Value| {
        let p = LatLon::new(v[1].as_f64().unwrap(), v[0].as_f64().unwrap());
        frame.to_local(p).norm()
    };
    let mut cut = 0;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(y.get("terrain_cut").is_none(), "{y}");
        assert!(range(&ring_on[i]) <= range(&ring_off[i]) + 1e-6, "{x}");
        if x["terrain_cut"] == true {
            cut += 1;
            let clear = x["cut_alt_m"].as_f64().unwrap() - x["cut_terrain_m"].as_f64().unwrap();
            // At most the clearance: less where the glide meets the edge of higher ground.
            assert!(clear <= 150.0 + 1e-6 && clear > 0.0, "{x}");
        }
    }
    assert!(cut > 0, "the ridges cut the footprint somewhere");
    let p =
        get_url(&s.url("/v1/footprint?lat=36.6&lon=-84.25&alt_m=300&heading_deg=0&aircraft=c182"))
            .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "alt_m");
}

/// One test strip: id, west end, east end, elevation (m).
type Strip = (String, LatLon, LatLon, f64);

/// A server with 24 east-west strips on a spiral 3 km .. 26 km out of 52.9 N 1.3 W, elevations
/// 0 .. 230 m: (server, frame at the centre, (id, west end, east end, elevation) per strip).
fn strips_server(dir: &tempfile::TempDir) -> (Server, LocalFrame, Vec<Strip>) {
    let s = server_with_db(dir);
    let centre = LatLon::new(52.9, -1.3);
    let frame = LocalFrame::new(centre);
    let mut strips = Vec::new();
    for i in 0..24 {
        let b = f64::from(i) * 0.9;
        let r = 3000.0 + 1000.0 * f64::from(i);
        let c = Vec2::new(r * b.sin(), r * b.cos());
        let (a, e) = (
            frame.to_latlon(c - Vec2::new(400.0, 0.0)),
            frame.to_latlon(c + Vec2::new(400.0, 0.0)),
        );
        let z = 10.0 * f64::from(i);
        let body = json!({"source_id": format!("s{i}"), "name": format!("strip {i}"),
            "ends": [{"lat_deg": a.lat_deg, "lon_deg": a.lon_deg, "elevation_m": z},
                     {"lat_deg": e.lat_deg, "lon_deg": e.lon_deg, "elevation_m": z}]});
        assert_eq!(
            send("POST", &s.url("/v1/sites"), Some("s3cret"), &body).status,
            201
        );
        strips.push((format!("api:s{i}"), a, e, z));
    }
    (s, frame, strips)
}

#[test]
fn wind_case_queries_use_the_table_and_agree_with_the_exact_solver() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = strips_server(&dir);
    let case = json!({"id": "w250", "knots": [{"alt_m": 0.0, "from_deg": 250.0, "speed_mps": 15.0 * 1852.0 / 3600.0}]});
    assert_eq!(
        send("POST", &s.url("/v1/wind-cases"), Some("s3cret"), &case).status,
        201
    );
    let q = "lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30&aircraft=c182&limit=100";
    let table = get_url(&s.url(&format!("/v1/reach?{q}&wind_case=w250"))).json();
    let exact = get_url(&s.url(&format!("/v1/reach?{q}&wind_case=w250&exact=true"))).json();
    let adhoc = get_url(&s.url(&format!("/v1/reach?{q}&wind=250/15kt"))).json();
    assert_eq!(table["solver"], "table");
    assert_eq!(exact["solver"], "exact");
    assert_eq!(adhoc["solver"], "sigma_table");
    let calm = get_url(&s.url(&format!("/v1/reach?{q}"))).json();
    assert_eq!(calm["solver"], "table", "no wind is the calm wind case");
    let (compared, _) = agree_with_exact(&table, &exact, "w250");
    assert!(compared >= 10, "{compared} options compared");
}

/// Every option of a table answer against the exact one: the same options, required heights
/// within the table solver's accuracy, max(5 m, 0.5 %) (method §14.13), and the same verdict
/// away from the edge. Returns how many heights were compared and the worst error as a fraction
/// of the tolerance.
fn agree_with_exact(table: &Value, exact: &Value, what: &str) -> (usize, f64) {
    let by_key = |v: &Value| -> std::collections::BTreeMap<(String, i64), Value> {
        v["sites"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                (
                    (
                        r["site_id"].as_str().unwrap().to_string(),
                        r["landing_heading_deg"].as_f64().unwrap().round() as i64,
                    ),
                    r.clone(),
                )
            })
            .collect()
    };
    let (t, e) = (by_key(table), by_key(exact));
    assert_eq!(
        t.keys().collect::<Vec<_>>(),
        e.keys().collect::<Vec<_>>(),
        "{what}: the same candidate options"
    );
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for (k, ev) in &e {
        let tv = &t[k];
        let (Some(he), Some(ht)) = (
            ev["required_height_m"].as_f64(),
            tv["required_height_m"].as_f64(),
        ) else {
            assert_eq!(
                ev["required_height_m"], tv["required_height_m"],
                "{what} {k:?}"
            );
            continue;
        };
        let tol = 5f64.max(0.005 * he);
        assert!((he - ht).abs() <= tol, "{what} {k:?}: {ht} vs exact {he}");
        worst = worst.max((he - ht).abs() / tol);
        if ev["excess_m"].as_f64().unwrap().abs() > 200.0 {
            assert_eq!(ev["reachable"], tv["reachable"], "{what} {k:?}");
        }
        compared += 1;
    }
    (compared, worst)
}

/// An ad-hoc `wind_profile=` is read off its own glide table, built by its first query and kept
/// apart from the wind cases': the answers agree with `exact=true` within the table tolerance
/// and echo the knots.
#[test]
fn an_adhoc_wind_profile_is_read_off_its_own_table() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = strips_server(&dir);
    let tables = s.state.glide_tables.len();
    let q = "lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30&aircraft=c182&limit=100\
             &wind_profile=0:250/10kt,900:270/20kt,2500:290/30kt";
    let fast = get_url(&s.url(&format!("/v1/reach?{q}"))).json();
    assert_eq!(fast["solver"], "table");
    assert_eq!(s.state.profile_tables.len(), 1);
    let again = get_url(&s.url(&format!("/v1/reach?{q}"))).json();
    assert_eq!(again["sites"], fast["sites"]);
    assert_eq!(
        s.state.profile_tables.len(),
        1,
        "the second query reads the first's"
    );
    assert_eq!(
        s.state.glide_tables.len(),
        tables,
        "the wind cases' tables untouched"
    );
    let knots = &fast["query"]["wind"]["profile"];
    assert_eq!(knots.as_array().unwrap().len(), 3, "{knots}");
    assert_eq!(knots[1]["alt_m"], 900.0);
    assert_eq!(knots[1]["from_deg"], 270.0);
    assert!((knots[1]["speed_mps"].as_f64().unwrap() - 20.0 * 1852.0 / 3600.0).abs() < 1e-9);
    let exact = get_url(&s.url(&format!("/v1/reach?{q}&exact=true"))).json();
    assert_eq!(exact["solver"], "exact");
    let (compared, _) = agree_with_exact(&fast, &exact, q);
    assert!(compared >= 10, "{compared} options compared");
}

/// Held by the test that solves thousands of options exactly and by the one that times
/// `/healthz` beside two slow queries, so that the first's solver threads do not eat the
/// second's margin.
static HEAVY_OR_TIMED: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Over every shipped aircraft, the queries `winds(wind limit in kt)` gives (each a position,
/// aircraft and wind, without `aircraft=`) are answered by `solver` and agree with `exact=true`
/// within the table tolerance: (heights compared, worst error as a fraction of the tolerance).
fn adhoc_winds_agree_with_the_exact_solver(
    solver: &str,
    winds: impl Fn(f64) -> Vec<String>,
) -> (usize, f64) {
    let _alone = HEAVY_OR_TIMED.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = strips_server(&dir);
    let aircraft = get_url(&s.url("/v1/aircraft")).json()["aircraft"]
        .as_array()
        .unwrap()
        .clone();
    assert!(aircraft.len() >= 5, "every shipped profile");
    let kt = 1852.0 / 3600.0;
    let (mut compared, mut worst) = (0, 0.0_f64);
    for a in &aircraft {
        let id = a["id"].as_str().unwrap();
        // Below the aircraft's wind limit, 0.9 × best glide (method §4).
        let limit_kt = 0.85 * a["best_glide_eas_mps"].as_f64().unwrap() / kt;
        for query in winds(limit_kt) {
            let q = format!("{query}&aircraft={id}&limit=100");
            let fast = get_url(&s.url(&format!("/v1/reach?{q}"))).json();
            let exact = get_url(&s.url(&format!("/v1/reach?{q}&exact=true"))).json();
            assert_eq!(fast["solver"], solver, "{q}");
            assert_eq!(exact["solver"], "exact", "{q}");
            let (n, w) = agree_with_exact(&fast, &exact, &q);
            compared += n;
            worst = worst.max(w);
        }
    }
    eprintln!("{compared} required heights compared, worst error {worst:.3} of the tolerance");
    (compared, worst)
}

/// An ad-hoc constant `wind=` is read off the aircraft's σ-normalised table (method §14.18):
/// over a grid of winds (0–359°, 0–25 kt, below each aircraft's wind limit), positions and every
/// shipped aircraft, its answers agree with `exact=true` within the table tolerance.
#[test]
fn adhoc_constant_winds_agree_with_the_exact_solver_for_every_aircraft() {
    let winds = [
        (0.0, 0.0),
        (37.0, 7.0),
        (123.0, 13.0),
        (211.0, 19.0),
        (299.0, 25.0),
    ];
    let positions = [
        "lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30",
        "lat=52.97&lon=-1.22&alt_m=900&heading_deg=200",
        "lat=52.85&lon=-1.4&alt_m=2600&heading_deg=110",
    ];
    let (compared, _) = adhoc_winds_agree_with_the_exact_solver("sigma_table", |limit_kt| {
        winds
            .iter()
            .flat_map(|&(from, speed_kt)| {
                let speed_kt = f64::min(speed_kt, limit_kt);
                positions
                    .iter()
                    .map(move |p| format!("{p}&wind={from}/{speed_kt:.1}kt"))
            })
            .collect()
    });
    assert!(compared >= 500, "{compared} options compared");
}

/// An ad-hoc `wind_profile=` is read off a table whose nodes come from the aircraft's σ table
/// (method §14.18, eq 96): over a grid of sheared profiles (veering and backing, 0–25 kt, below
/// each aircraft's wind limit), positions and every shipped aircraft, its answers agree with
/// `exact=true` within the table tolerance.
#[test]
fn adhoc_wind_profiles_agree_with_the_exact_solver_for_every_aircraft() {
    // (alt_m, from_deg, kt) knots: veering with height, backing, and a strong low-level shear.
    let profiles: [[(f64, f64, f64); 3]; 3] = [
        [
            (0.0, 250.0, 5.0),
            (900.0, 270.0, 15.0),
            (2500.0, 290.0, 25.0),
        ],
        [
            (0.0, 40.0, 20.0),
            (1200.0, 10.0, 8.0),
            (3000.0, 300.0, 12.0),
        ],
        [
            (100.0, 160.0, 0.0),
            (600.0, 180.0, 25.0),
            (2000.0, 200.0, 10.0),
        ],
    ];
    let positions = [
        "lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30",
        "lat=52.85&lon=-1.4&alt_m=2600&heading_deg=110",
    ];
    let (compared, _) = adhoc_winds_agree_with_the_exact_solver("table", |limit_kt| {
        profiles
            .iter()
            .flat_map(|knots| {
                let profile = knots
                    .iter()
                    .map(|&(alt, from, kt)| format!("{alt}:{from}/{:.1}kt", f64::min(kt, limit_kt)))
                    .collect::<Vec<_>>()
                    .join(",");
                positions
                    .iter()
                    .map(move |p| format!("{p}&wind_profile={profile}"))
            })
            .collect()
    });
    assert!(compared >= 300, "{compared} options compared");
}

/// The number of glide tables the server holds (`/metrics`).
fn glide_tables(s: &Server) -> usize {
    let text = get_url(&s.url("/metrics")).body;
    text.lines()
        .find_map(|l| l.strip_prefix("reachmap_glide_tables "))
        .and_then(|n| n.trim().parse().ok())
        .unwrap()
}

/// The finding: a new wind case's first query paid its table build (107 ms), and a case could
/// not be changed. Creation and PUT now answer once the tables exist, and the very next query
/// flies the new wind from them.
#[test]
fn a_put_wind_case_answers_with_the_new_wind_on_the_very_next_query() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = strips_server(&dir);
    let aircraft = get_url(&s.url("/v1/aircraft")).json()["aircraft"]
        .as_array()
        .unwrap()
        .len();
    let case = |from: f64, kt: f64| {
        json!({"id": "gcs", "description": "live estimate", "knots": [
            {"alt_m": 0.0, "from_deg": from, "speed_mps": kt * 1852.0 / 3600.0}]})
    };
    let before = glide_tables(&s);
    let created = send(
        "POST",
        &s.url("/v1/wind-cases"),
        Some("s3cret"),
        &case(250.0, 15.0),
    );
    assert_eq!(created.status, 201, "{}", created.body);
    assert_eq!(
        glide_tables(&s),
        before + aircraft,
        "every aircraft's table exists when the 201 arrives"
    );
    let q = "/v1/reach?lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30&aircraft=c182&limit=100&wind_case=gcs";
    let first = get_url(&s.url(q)).json();
    let url = s.url("/v1/wind-cases/gcs");
    send("PUT", &url, None, &case(70.0, 20.0)).problem(401);
    let put = send("PUT", &url, Some("s3cret"), &case(70.0, 20.0));
    assert_eq!(put.status, 200, "{}", put.body);
    assert_eq!(put.json(), case(70.0, 20.0));
    assert_eq!(
        glide_tables(&s),
        before + aircraft,
        "the old wind's tables are dropped, the new one's built"
    );
    assert_eq!(get_url(&url).json(), case(70.0, 20.0));
    let next = get_url(&s.url(q)).json();
    assert_eq!(next["solver"], "table");
    let exact = get_url(&s.url(&format!("{q}&exact=true"))).json();
    let heights = |v: &Value| -> Vec<(String, f64, Option<f64>)> {
        v["sites"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                (
                    r["site_id"].as_str().unwrap().to_string(),
                    r["landing_heading_deg"].as_f64().unwrap(),
                    r["required_height_m"].as_f64(),
                )
            })
            .collect()
    };
    let (old, new, want) = (heights(&first), heights(&next), heights(&exact));
    assert_ne!(old, new, "the answer changed with the wind");
    let mut compared = 0;
    for (id, heading, h) in &new {
        let (_, _, he) = want
            .iter()
            .find(|(i, hd, _)| i == id && (hd - heading).abs() < 1e-9)
            .unwrap();
        if let (Some(h), Some(he)) = (h, he) {
            // The table solver's accuracy: max(5 m, 0.5 %) of the required height (method §14.13).
            assert!(
                (h - he).abs() <= 5f64.max(0.005 * he),
                "{id}: {h} vs exact {he}"
            );
            compared += 1;
        }
    }
    assert!(compared >= 10, "{compared} options compared");
    // A PUT of a new id creates it; the built-in calm and a body for another id are refused.
    let other = json!({"id": "fresh", "knots": []});
    let r = send(
        "PUT",
        &s.url("/v1/wind-cases/fresh"),
        Some("s3cret"),
        &other,
    );
    assert_eq!(r.status, 201, "{}", r.body);
    let calm = json!({"id": "calm", "knots": [{"alt_m": 0.0, "from_deg": 90.0, "speed_mps": 3.0}]});
    let p = send("PUT", &s.url("/v1/wind-cases/calm"), Some("s3cret"), &calm).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "id", "{p}");
    assert!(
        p["invalid_params"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("`calm`"),
        "{p}"
    );
    let p = send("PUT", &url, Some("s3cret"), &other).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "id", "{p}");
    // Stored: a restart serves the replaced wind.
    drop(s);
    let s = server_with_db(&dir);
    assert_eq!(
        get_url(&s.url("/v1/wind-cases/gcs")).json(),
        case(70.0, 20.0)
    );
}

/// The finding: an answer a pilot could not act on (a 17-digit heading, no runway, threshold or
/// field elevation, nothing once no site is reachable, metres only).
#[test]
fn reach_answers_name_runway_threshold_and_pattern_and_list_the_closest_misses() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let mut site = egnx("egnx");
    site["name"] = json!("East Midlands Airport (EGNX) 09/27");
    assert_eq!(
        send("POST", &s.url("/v1/sites"), Some("s3cret"), &site).status,
        201
    );
    // 6 km north of the field (method §12), 3570 ft = 1088.1 m: both directions reachable.
    let q = "/v1/reach?lat=52.8854&lon=-1.3281&heading_deg=0&aircraft=c182&wind=270/10kt";
    let r = get_url(&s.url(&format!("{q}&alt_ft=3570"))).json();
    let metres = get_url(&s.url(&format!("{q}&alt_m=1088.136"))).json();
    assert_eq!(r["sites"], metres["sites"], "alt_ft is alt_m in feet");
    assert_eq!(r["query"]["alt_m"], 1088.1, "3570 ft, echoed to 0.1 m");
    let sites = r["sites"].as_array().unwrap();
    assert_eq!(sites.len(), 2);
    for o in sites {
        assert_eq!(o["site_ident"], "EGNX");
        assert_eq!(o["site_name"], "East Midlands Airport (EGNX) 09/27");
        assert_eq!(o["field_elevation_m"], 93.0);
        assert_eq!(o["reachable"], true);
        assert!(o.get("deficit_m").is_none(), "{o}");
        let heading = o["landing_heading_deg"].as_f64().unwrap();
        let (runway, lon) = if heading > 180.0 {
            ("27", -1.30667)
        } else {
            ("09", -1.34957)
        };
        assert_eq!(o["runway"], runway, "{o}");
        assert_eq!(o["threshold_lon"], lon, "{o}");
        let hand = if o["circuit"] == "clockwise" {
            "right"
        } else {
            "left"
        };
        assert_eq!(o["pattern"], hand, "{o}");
    }
    assert!(r.get("unreachable").is_none());
    // From 400 m nothing is reachable: the closest misses, with what they lack.
    let low = get_url(&s.url(&format!("{q}&alt_m=400&include_unreachable=3"))).json();
    let misses = low["unreachable"].as_array().unwrap();
    assert_eq!(misses.len(), 2, "{low}");
    for m in misses {
        assert_eq!(m["reachable"], false);
        let deficit = m["deficit_m"].as_f64().unwrap();
        assert_eq!(deficit, -m["excess_after_margins_m"].as_f64().unwrap());
        assert!(deficit > 0.0);
    }
    assert!(misses[0]["deficit_m"].as_f64() <= misses[1]["deficit_m"].as_f64());
    // Knots for speeds: 100 kt is 51.44 m/s.
    let kt = get_url(&s.url(&format!("{q}&alt_m=1088&glide_eas_kt=100"))).json();
    let mps = get_url(&s.url(&format!(
        "{q}&alt_m=1088&glide_eas_mps={}",
        100.0 * 1852.0 / 3600.0
    )))
    .json();
    let heights = |v: &Value| -> Vec<f64> {
        v["sites"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| o["required_height_m"].as_f64().unwrap())
            .collect()
    };
    assert_eq!(heights(&kt).len(), 2);
    for (a, b) in heights(&kt).iter().zip(heights(&mps)) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
    assert_eq!(kt["query"]["glide_policy"], "fixed");
    // Both units of one quantity, or neither altitude: 400 naming them.
    let p = get_url(&s.url(&format!("{q}&alt_m=1088&alt_ft=3570"))).problem(400);
    let names: Vec<&str> = p["invalid_params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["alt_m", "alt_ft"], "{p}");
    let p = get_url(&s.url(q)).problem(400);
    assert_eq!(p["invalid_params"][0]["name"], "alt_m", "{p}");
    let p =
        get_url(&s.url(&format!("{q}&alt_m=1088&turn_eas_mps=60&turn_eas_kt=120"))).problem(400);
    assert_eq!(p["invalid_params"][1]["name"], "turn_eas_kt", "{p}");
    // A knot value out of range is named as given.
    let p = get_url(&s.url(&format!("{q}&alt_m=1088&glide_eas_kt=500"))).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "glide_eas_kt", "{p}");
    // The batch answers carry the same fields.
    let batch = send(
        "POST",
        &s.url("/v1/reach/batch"),
        None,
        &json!({"queries": [{"lat": 52.8854, "lon": -1.3281, "alt_ft": 3570, "heading_deg": 0,
                             "aircraft": "c182", "wind": "270/10kt"}]}),
    )
    .json();
    assert_eq!(batch["results"][0]["result"]["sites"], r["sites"]);
}

/// QGroundControl's Plan File Format (docs.qgroundcontrol.com, "Plan File Format"): the
/// top-level keys and their types, the mission and geofence objects, rally points version 2 as
/// `[lat, lon, alt]` triples. Returns the rally points.
fn qgc_rally_points(plan: &Value) -> Vec<[f64; 3]> {
    assert_eq!(plan["fileType"], "Plan");
    assert_eq!(plan["version"], 1);
    assert!(plan["groundStation"].is_string());
    let mission = &plan["mission"];
    assert_eq!(mission["version"], 2);
    for key in ["firmwareType", "vehicleType", "cruiseSpeed", "hoverSpeed"] {
        assert!(mission[key].is_number(), "mission.{key}: {mission}");
    }
    assert_eq!(mission["items"], json!([]), "no mission items");
    assert_eq!(mission["plannedHomePosition"].as_array().unwrap().len(), 3);
    let fence = &plan["geoFence"];
    assert_eq!(fence["version"], 2);
    assert_eq!(
        (fence["circles"].clone(), fence["polygons"].clone()),
        (json!([]), json!([]))
    );
    assert_eq!(plan["rallyPoints"]["version"], 2);
    assert_eq!(plan["reachmap"]["rally_altitude_frame"], "AMSL");
    plan["rallyPoints"]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let p = p.as_array().unwrap();
            assert_eq!(p.len(), 3);
            [
                p[0].as_f64().unwrap(),
                p[1].as_f64().unwrap(),
                p[2].as_f64().unwrap(),
            ]
        })
        .collect()
}

#[test]
fn the_reach_plan_is_a_qgc_plan_whose_rally_points_are_the_top_reachable_joins() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = strips_server(&dir);
    let q = "lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30&aircraft=c182&limit=6&wind=250/15kt";
    let answer = get_url(&s.url(&format!("/v1/reach?{q}"))).json();
    let r = get_url(&s.url(&format!("/v1/reach.plan?{q}")));
    assert_eq!(r.status, 200, "{}", r.body);
    assert!(
        r.content_type.starts_with("application/json"),
        "{}",
        r.content_type
    );
    assert!(r
        .header("content-disposition")
        .unwrap()
        .contains("reach.plan"));
    let plan = r.json();
    let points = qgc_rally_points(&plan);
    let want: Vec<[f64; 3]> = answer["sites"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["reachable"] == true)
        .map(|o| {
            [
                o["join_lat"].as_f64().unwrap(),
                o["join_lon"].as_f64().unwrap(),
                o["join_alt_m"].as_f64().unwrap(),
            ]
        })
        .collect();
    assert!(want.len() >= 3, "{answer}");
    assert_eq!(points, want);
    assert_eq!(
        plan["mission"]["plannedHomePosition"],
        json!([52.9, -1.3, 1400.0])
    );
    assert_eq!(
        plan["reachmap"]["options"][0]["site_id"],
        answer["sites"][0]["site_id"]
    );
    // The same parameters are checked the same way.
    let p = get_url(&s.url("/v1/reach.plan?lat=91&lon=0&alt_m=1000&heading_deg=0&aircraft=c182"))
        .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "lat");
}

#[test]
fn sites_are_found_by_aerodrome_code_and_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let mut site = egnx("egnx");
    site["name"] = json!("East Midlands Airport (EGNX) 09/27");
    assert_eq!(
        send("POST", &s.url("/v1/sites"), Some("s3cret"), &site).status,
        201
    );
    let mut other = egnx("other");
    other["name"] = json!("Nottingham City Airport (EGBN) 09/27");
    assert_eq!(
        send("POST", &s.url("/v1/sites"), Some("s3cret"), &other).status,
        201
    );
    let ids = |v: &Value| -> Vec<String> {
        v["features"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["id"].as_str().unwrap().to_string())
            .collect()
    };
    let by_code = get_url(&s.url("/v1/sites?ident=egnx")).json();
    assert_eq!(ids(&by_code), ["api:egnx"], "{by_code}");
    assert_eq!(by_code["total"], 1);
    let by_name = get_url(&s.url("/v1/sites?q=AIRPORT")).json();
    assert_eq!(ids(&by_name), ["api:egnx", "api:other"]);
    let p = get_url(&s.url("/v1/sites?ident=ZZZZ")).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "ident", "{p}");
    assert!(p["invalid_params"][0]["reason"]
        .as_str()
        .unwrap()
        .contains("ZZZZ"));
    let none = get_url(&s.url("/v1/sites?q=heathrow")).json();
    assert_eq!(none["total"], 0, "a name search may find nothing");
    let p = get_url(&s.url("/v1/sites?ident=EGNX&q=x")).problem(400);
    assert_eq!(p["invalid_params"].as_array().unwrap().len(), 2, "{p}");
}

#[test]
fn a_configured_glide_speed_has_its_own_table_and_schedule() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = strips_server(&dir);
    let q = "lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30&aircraft=c182&limit=100";
    let default = get_url(&s.url(&format!("/v1/reach?{q}"))).json();
    // At 52 m/s the constant-lift circuit at 45° still has a base leg; at 55 m/s it has not
    // (method §14.16, eq 92), which is a 422 naming the circuit bank and the speeds.
    let p = get_url(&s.url(&format!("/v1/reach?{q}&glide_eas_mps=55"))).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "circuit_bank_deg", "{p}");
    let reason = p["invalid_params"][0]["reason"].as_str().unwrap();
    assert!(
        reason.contains("no circuit bank") && reason.contains("with legs at 55.0 m/s EAS"),
        "{reason}"
    );
    let fixed_q = format!("{q}&glide_eas_mps=52");
    let table = get_url(&s.url(&format!("/v1/reach?{fixed_q}"))).json();
    let exact = get_url(&s.url(&format!("/v1/reach?{fixed_q}&exact=true"))).json();
    assert_eq!(
        (table["solver"].clone(), exact["solver"].clone()),
        ("table".into(), "exact".into())
    );
    assert_eq!(table["query"]["glide_policy"], "fixed");
    assert_eq!(table["query"]["glide_eas_mps"], 52.0);
    assert_eq!(default["query"]["glide_policy"], "speed_to_fly");
    let sites = |v: &Value| v["sites"].as_array().unwrap().clone();
    let mut compared = 0;
    for (t, e) in sites(&table).iter().zip(sites(&exact).iter()) {
        assert_eq!(t["site_id"], e["site_id"]);
        let (Some(ht), Some(he)) = (
            t["required_height_m"].as_f64(),
            e["required_height_m"].as_f64(),
        ) else {
            continue;
        };
        // The table solver's accuracy: max(5 m, 0.5 %) of the required height (method §14.13).
        assert!(
            (he - ht).abs() <= 5f64.max(0.005 * he),
            "{ht} vs exact {he}"
        );
        for v in [t, e] {
            assert_eq!(v["schedule"]["leg_start_eas_mps"], 52.0, "{v}");
            assert_eq!(v["schedule"]["leg_end_eas_mps"], 52.0, "{v}");
            assert_eq!(v["schedule"]["leg_holds"], "track");
        }
        // 52 m/s is faster than best glide (46.1 m/s): every site needs more height. (At 52 m/s
        // no 45° circuit fits in the air 300 m above the aircraft, so the join-offset bound is
        // the 10 km fallback and the answer also lists farther, unreachable options.)
        let Some(d) = sites(&default).into_iter().find(|d| {
            d["site_id"] == e["site_id"] && d["landing_heading_deg"] == e["landing_heading_deg"]
        }) else {
            assert_eq!(e["reachable"], false, "{e}");
            continue;
        };
        assert!(he > d["required_height_m"].as_f64().unwrap(), "{e} vs {d}");
        compared += 1;
    }
    assert!(compared >= 10, "{compared} options compared");
}

/// Reach from 52.9 N 1.3 W at 1400 m, heading 030, over the strips: the HTTP answer for `q`
/// (`limit=100`) against every landing option solved exactly with `descent`, no bound. Returns
/// the HTTP answer.
fn assert_pruning_keeps_every_reachable_option(
    s: &Server,
    frame: &LocalFrame,
    strips: &[Strip],
    q: &str,
    descent: &reachmap::flight::manoeuvre::descent::Descent,
    excess_tol_m: f64,
) -> Value {
    use reachmap::flight::manoeuvre::descent::State;
    use reachmap::flight::reach::{reach, LandingOption, Margins, ReachQuery};
    let all = get_url(&s.url(&format!("/v1/reach?{q}&limit=100"))).json();
    let key = |v: &Value| {
        (
            v["site_id"].as_str().unwrap().to_string(),
            v["landing_heading_deg"].as_f64().unwrap().round() as i64,
        )
    };
    let all_sites = all["sites"].as_array().unwrap();
    let aircraft = reachmap::aircraft::resolve_in("c182", &reachmap::aircraft::data_dir()).unwrap();
    let mut options = Vec::new();
    for (i, (_, a, e, z)) in strips.iter().enumerate() {
        let (pa, pe) = (frame.to_local(*a), frame.to_local(*e));
        for h in [(pe - pa).bearing(), (pa - pe).bearing()] {
            options.push(LandingOption {
                site_index: i,
                iap: (pa + pe) * 0.5,
                landing_heading_rad: h,
                elevation_m: *z,
            });
        }
    }
    let query = ReachQuery {
        start: State::at_origin(1400.0, 30f64.to_radians()),
        delay_s: 0.0,
        circuit_bank_rad: aircraft.default_bank_rad,
        circuit_speeds: Default::default(),
        margins: Margins::default(),
    };
    let reference = reach(descent, &query, &options).unwrap();
    let reachable_ref: Vec<_> = reference
        .iter()
        .filter(|r| r.reachable)
        .map(|r| {
            (
                strips[r.option.site_index].0.clone(),
                r.option.landing_heading_rad.to_degrees().round() as i64,
            )
        })
        .collect();
    let reachable_http: Vec<_> = all_sites
        .iter()
        .filter(|v| v["reachable"] == true)
        .map(key)
        .collect();
    assert!(
        reachable_ref.len() >= 3 && reachable_ref.len() < options.len(),
        "{} of {}",
        reachable_ref.len(),
        options.len()
    );
    assert_eq!(
        reachable_http, reachable_ref,
        "the bound dropped a reachable option or the order differs"
    );
    let e_ref = reference[0].excess_m.unwrap();
    let e_http = all_sites[0]["excess_m"].as_f64().unwrap();
    // The answer prints the excess rounded down to 0.1 m: within that, plus the tolerance.
    assert!(
        (e_http - e_ref).abs() <= 0.1 + excess_tol_m,
        "{e_http} vs {e_ref}"
    );
    all
}

/// The C182 of the shipped profile flying `wind` with the corrected model's physics.
fn c182_descent(
    wind: reachmap::flight::aero::wind::Wind,
    physics: Physics,
) -> reachmap::flight::manoeuvre::descent::Descent {
    use reachmap::flight::aero::atmosphere::Atmosphere;
    use reachmap::flight::aero::speed_to_fly::SpeedPolicy;
    use reachmap::flight::manoeuvre::turn::TurnModel;
    let aircraft = reachmap::aircraft::resolve_in("c182", &reachmap::aircraft::data_dir()).unwrap();
    reachmap::flight::manoeuvre::descent::Descent {
        polar: aircraft.polar.clone(),
        wind,
        turn_model: TurnModel {
            bank_rad: aircraft.default_bank_rad,
            roll_rate_rad_s: aircraft.roll_rate_rad_s,
            v_eas_mps: None,
        },
        atmosphere: Atmosphere::Isa,
        policy: SpeedPolicy::Optimal,
        physics,
    }
}

#[test]
fn pruning_and_top_k_never_change_the_answer() {
    use reachmap::flight::aero::wind::{from_met, Wind};
    let dir = tempfile::tempdir().unwrap();
    let (s, frame, strips) = strips_server(&dir);
    // Solved exactly, so that the answer is the reference's to rounding: the bound is tested,
    // not the table.
    let q = "lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30&aircraft=c182&wind=250/15kt&exact=true";
    let wind = Wind::Constant(from_met(250f64.to_radians(), 15.0 * 1852.0 / 3600.0));
    let all = assert_pruning_keeps_every_reachable_option(
        &s,
        &frame,
        &strips,
        q,
        &c182_descent(wind, Physics::ENERGY),
        1e-6,
    );
    let top3 = get_url(&s.url(&format!("/v1/reach?{q}&limit=3"))).json();
    let key = |v: &Value| {
        (
            v["site_id"].as_str().unwrap().to_string(),
            v["landing_heading_deg"].as_f64().unwrap().round() as i64,
        )
    };
    assert_eq!(
        top3["sites"]
            .as_array()
            .unwrap()
            .iter()
            .map(key)
            .collect::<Vec<_>>(),
        all["sites"].as_array().unwrap()[..3]
            .iter()
            .map(key)
            .collect::<Vec<_>>()
    );
    assert!(top3["solved"].as_u64() <= all["solved"].as_u64());
    let candidates = all["candidates"].as_u64().unwrap();
    assert!(
        candidates < 48,
        "the bound prunes the far strips ({candidates} of 48 kept)"
    );
}

#[test]
fn pruning_is_sound_with_a_favourable_shear_and_a_fast_start() {
    use reachmap::flight::aero::wind::{Wind, WindKnot, WindProfile};
    let dir = tempfile::tempdir().unwrap();
    let (s, frame, strips) = strips_server(&dir);
    // A headwind on the way out dying away toward the ground: the glide gains from the shear,
    // and 70 m/s of start airspeed buys height back.
    let knots = [(0.0, 0.0), (300.0, 8.0), (3000.0, 8.0)];
    let case = json!({"id": "shear", "knots": knots.iter().map(|(h, w)| json!({"alt_m": h, "from_deg": 30.0, "speed_mps": w})).collect::<Vec<_>>()});
    assert_eq!(
        send("POST", &s.url("/v1/wind-cases"), Some("s3cret"), &case).status,
        201
    );
    let wind = Wind::Profile(
        WindProfile::new(&knots.map(|(alt_m, speed_mps)| WindKnot {
            alt_m,
            from_rad: 30f64.to_radians(),
            speed_mps,
        }))
        .unwrap(),
    );
    let q = "lat=52.9&lon=-1.3&alt_m=1400&heading_deg=30&aircraft=c182&wind_case=shear&eas_mps=88&exact=true";
    let physics = Physics::Energy {
        start_eas_mps: Some(88.0),
    };
    let all = assert_pruning_keeps_every_reachable_option(
        &s,
        &frame,
        &strips,
        q,
        &c182_descent(wind, physics),
        // The same computation; in this profile the server's answer differs from the direct
        // call by 4.1e-6 m of a 16.9 km excess, 2.5e-10 of it (rounding through the geodesy and
        // the shear's speed-to-fly slope).
        1e-5,
    );
    assert_eq!(all["query"]["start_eas_mps"], 88.0);
}

#[test]
fn reach_validation_names_each_parameter_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = ema_server(&dir);
    let base = "heading_deg=0&aircraft=c182";
    let p = get_url(&s.url(&format!("/v1/reach?lat=NaN&lon=-1.3&alt_m=1000&{base}"))).problem(400);
    assert_eq!(p["invalid_params"][0]["name"], "lat");
    let p = get_url(&s.url(&format!("/v1/reach?lat=91&lon=-1.3&alt_m=1000&{base}"))).problem(422);
    assert!(p["invalid_params"][0]["reason"]
        .as_str()
        .unwrap()
        .contains("-90 ..= 90"));
    let p = get_url(&s.url(&format!("/v1/reach?lat=52&lon=-1.3&alt_m=inf&{base}"))).problem(400);
    assert_eq!(p["invalid_params"][0]["name"], "alt_m");
    let p = get_url(&s.url("/v1/reach?lat=52&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=b747"))
        .problem(422);
    assert!(p["invalid_params"][0]["reason"]
        .as_str()
        .unwrap()
        .contains("c182"));
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&wind=270/90kt"
    )))
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "wind");
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&wind=west"
    )))
    .problem(400);
    assert!(p["invalid_params"][0]["reason"]
        .as_str()
        .unwrap()
        .contains("270/10kt"));
    get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&wind=270/5kt&wind_case=calm"
    )))
    .problem(400);
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&wind_case=nope"
    )))
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "wind_case");
    // A profile written out: malformed (400) or too strong (422), naming wind_profile; with
    // another wind, naming the first.
    for bad in ["0:270", "0:270/10kt,0:280/5kt", "270/10kt", "a:270/10kt"] {
        let p = get_url(&s.url(&format!(
            "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&wind_profile={bad}"
        )))
        .problem(400);
        assert_eq!(p["invalid_params"][0]["name"], "wind_profile", "{bad}: {p}");
        assert!(p["invalid_params"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("e.g. 0:270/10kt,1500:290/25kt"));
    }
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&wind_profile=0:270/10kt,3000:280/90kt"
    )))
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "wind_profile", "{p}");
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&wind=270/5kt&wind_profile=0:270/5kt"
    )))
    .problem(400);
    assert_eq!(p["invalid_params"][0]["name"], "wind", "{p}");
    // The present airspeed: inside the aircraft's speed range, and only in the corrected model.
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&eas_mps=12"
    )))
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "eas_mps");
    assert!(
        p["invalid_params"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("m/s EAS for c182"),
        "{p}"
    );
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&eas_mps=50&model=paper"
    )))
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "eas_mps");
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&bank_deg=80"
    )))
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "bank_deg");
    // Configured speeds: the glide speed in 1.05 × stall ..= V_NE, the turn speed above the
    // stall speed grown by √(sec φ) at the bank flown (45°: 35.97 m/s).
    for (q, name, range) in [
        (
            "glide_eas_mps=25",
            "glide_eas_mps",
            "30.3 ..= 90.0 m/s EAS for c182",
        ),
        (
            "glide_eas_mps=95",
            "glide_eas_mps",
            "30.3 ..= 90.0 m/s EAS for c182",
        ),
        (
            "turn_eas_mps=35",
            "turn_eas_mps",
            "36.0 ..= 90.0 m/s EAS for c182 at 45.0° bank",
        ),
    ] {
        let p = get_url(&s.url(&format!("/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&{q}")))
            .problem(422);
        assert_eq!(p["invalid_params"][0]["name"], name, "{q}");
        let reason = p["invalid_params"][0]["reason"].as_str().unwrap();
        assert!(reason.contains(range), "{q}: {reason}");
    }
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&glide_eas_mps=fast"
    )))
    .problem(400);
    assert_eq!(p["invalid_params"][0]["name"], "glide_eas_mps");
    let p = get_url(&s.url(&format!(
        "/v1/reach?lat=52&lon=-1.3&alt_m=1000&{base}&limit=1000"
    )))
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "limit");
    let p = get_url(&s.url(&format!("/v1/reach?lat=52&lon=-1.3&alt=1000&{base}"))).problem(400);
    let names: Vec<_> = p["invalid_params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["name"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"alt") && names.contains(&"alt_m"),
        "{names:?}"
    );
    let big: Vec<Value> = (0..300).map(|_| json!({"lat": 52})).collect();
    send(
        "POST",
        &s.url("/v1/reach/batch"),
        None,
        &json!({"queries": big}),
    )
    .problem(422);
    send(
        "POST",
        &s.url("/v1/reach/batch"),
        None,
        &json!({"queries": []}),
    )
    .problem(422);
}

#[test]
fn aircraft_profiles_and_the_c182_glide_ratio() {
    let s = Server::start(config());
    let list = get_url(&s.url("/v1/aircraft")).json();
    assert!(list["aircraft"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a["id"] == "c182"));
    let c182 = get_url(&s.url("/v1/aircraft/c182")).json();
    // method §12 row 2: L/D 13.3731, V_io 46.1150 m/s (1e-4 relative).
    let g = c182["glide_ratio"].as_f64().unwrap();
    assert!((g / 13.3731 - 1.0).abs() < 1e-4, "{g}");
    let v = c182["best_glide_eas_mps"].as_f64().unwrap();
    assert!((v / 46.1150 - 1.0).abs() < 1e-4, "{v}");
    let p = get_url(&s.url("/v1/aircraft/b747")).problem(404);
    assert!(p["detail"].as_str().unwrap().contains("c182"));
}

#[test]
fn footprint_reproduces_fig14_in_the_paper_model() {
    let s = Server::start(config());
    // method §12 row 4: h_av 647.6 m (800 → 152.4), bank 10°, still air, paper model.
    let r = get_url(&s.url(
        "/v1/footprint?lat=52&lon=-1&alt_m=800&floor_m=152.4&heading_deg=0&aircraft=c182&bank_deg=10&model=paper&fan=heading&step_deg=90",
    ));
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.content_type, "application/geo+json");
    let f = r.json();
    assert_eq!(f["geometry"]["type"], "Polygon");
    let ring = f["geometry"]["coordinates"][0].as_array().unwrap();
    assert_eq!(ring.first(), ring.last(), "closed ring");
    let samples = f["properties"]["samples"].as_array().unwrap();
    let range_at = |turn: f64| {
        samples
            .iter()
            .find(|x| (x["turn_deg"].as_f64().unwrap() - turn).abs() < 1e-6)
            .map(|x| x["ground_range_m"].as_f64().unwrap())
            .unwrap()
    };
    assert!((range_at(0.0) - 8660.4).abs() < 0.5, "{}", range_at(0.0));
    assert!((range_at(90.0) - 8015.2).abs() < 0.5, "{}", range_at(90.0));
    assert!(
        (range_at(-90.0) - 8015.2).abs() < 0.5,
        "{}",
        range_at(-90.0)
    );
    // The default bearing envelope covers every bearing.
    let b = get_url(&s.url("/v1/footprint?lat=52&lon=-1&alt_m=800&floor_m=152.4&heading_deg=0&aircraft=c182&step_deg=10")).json();
    assert_eq!(b["properties"]["samples"].as_array().unwrap().len(), 36);
    let p = get_url(
        &s.url("/v1/footprint?lat=52&lon=-1&alt_m=800&floor_m=900&heading_deg=0&aircraft=c182"),
    )
    .problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "floor_m");
}

#[test]
fn catalogue_endpoints_are_503_until_loaded() {
    let s = Server::start_with(config(), false, http::app);
    get_url(&s.url("/v1/sites?near=52,-1")).problem(503);
    get_url(&s.url("/v1/sites/api:x")).problem(503);
    get_url(&s.url("/v1/reach?lat=52&lon=-1&alt_m=1000&heading_deg=0&aircraft=c182")).problem(503);
}

#[test]
fn healthz_and_readyz() {
    let s = Server::start(config());
    let h = get_url(&s.url("/healthz"));
    assert_eq!(h.status, 200);
    assert_eq!(h.json()["status"], "ok");
    let r = get_url(&s.url("/readyz"));
    assert_eq!(r.status, 200);
    assert_eq!(r.json()["status"], "ready");
}

#[test]
fn readyz_is_503_problem_while_loading() {
    let s = Server::start_with(config(), false, http::app);
    assert_eq!(get_url(&s.url("/healthz")).status, 200);
    let p = get_url(&s.url("/readyz")).problem(503);
    assert_eq!(p["type"], "urn:reachmap:problem:not-ready");
    s.state.set_ready(true);
    assert_eq!(get_url(&s.url("/readyz")).status, 200);
}

#[test]
fn unknown_path_is_404_problem() {
    let s = Server::start(config());
    let p = get_url(&s.url("/v1/nothing-here")).problem(404);
    assert_eq!(p["instance"], "/v1/nothing-here");
    assert!(p["request_id"].is_string());
}

#[test]
fn wrong_method_is_405_problem_with_allow() {
    let s = Server::start(config());
    let r = into_resp(ureq::delete(&s.url("/healthz")).call());
    r.problem(405);
    assert!(
        r.header("allow").is_some_and(|a| a.contains("GET")),
        "{:?}",
        r.headers
    );
}

#[test]
fn request_id_is_generated_or_echoed() {
    let s = Server::start(config());
    let r = get_url(&s.url("/healthz"));
    assert_eq!(r.header("x-request-id").map(str::len), Some(36));
    let r = into_resp(
        ureq::get(&s.url("/healthz"))
            .set("x-request-id", "abc-123")
            .call(),
    );
    assert_eq!(r.header("x-request-id"), Some("abc-123"));
}

#[test]
fn wind_cases_crud_auth_and_survive_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let list = get_url(&s.url("/v1/wind-cases")).json();
    assert_eq!(list["wind_cases"][0]["id"], "calm");
    let case = json!({"id": "west-10", "description": "270/10 kt", "knots": [
        {"alt_m": 0.0, "from_deg": 240.0, "speed_mps": 3.4},
        {"alt_m": 609.6, "from_deg": 270.0, "speed_mps": 5.14}]});
    let url = s.url("/v1/wind-cases");
    send("POST", &url, None, &case).problem(401);
    send("POST", &url, Some("wrong"), &case).problem(403);
    let created = send("POST", &url, Some("s3cret"), &case);
    assert_eq!(created.status, 201, "{}", created.body);
    assert_eq!(created.header("location"), Some("/v1/wind-cases/west-10"));
    send("POST", &url, Some("s3cret"), &case).problem(409);
    let got = get_url(&s.url("/v1/wind-cases/west-10")).json();
    assert_eq!(got, case);
    get_url(&s.url("/v1/wind-cases/nope")).problem(404);
    let bad = json!({"id": "x", "knots": [{"alt_m": 0.0, "from_deg": 999.0, "speed_mps": 1.0}]});
    let p = send("POST", &url, Some("s3cret"), &bad).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "knots/0/from_deg");
    assert!(p["invalid_params"][0]["reason"]
        .as_str()
        .unwrap()
        .contains("0 ..= 360"));
    // Wrong shape (missing field): 422 naming it; bad syntax: 400.
    let p = send("POST", &url, Some("s3cret"), &json!({"knots": []})).problem(422);
    assert!(p["detail"].as_str().unwrap().contains("id"), "{p}");
    let r = into_resp(
        ureq::post(&url)
            .set("Authorization", "Bearer s3cret")
            .set("Content-Type", "application/json")
            .send_string("{not json"),
    );
    r.problem(400);
    // Stored in the database: a new server on the same file has it, and its tables.
    drop(s);
    let s = server_with_db(&dir);
    let got = get_url(&s.url("/v1/wind-cases/west-10")).json();
    assert_eq!(got, case);
    let list = get_url(&s.url("/v1/wind-cases")).json();
    let ids: Vec<_> = list["wind_cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        ids,
        ["calm", "west-10"],
        "the rejected cases were not stored"
    );
    let r = get_url(&s.url(
        "/v1/reach?lat=52.9&lon=-1.3&alt_m=1000&heading_deg=0&aircraft=c182&wind_case=west-10",
    ));
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["solver"], "table");
}

/// The finding: wind cases had no size cap and could not be deleted. A description is at most
/// 1024 bytes; a deleted case is gone after a restart, its id free, and a new case of that id
/// is flown with its own wind (nothing of the old one is kept).
#[test]
fn wind_cases_are_capped_in_size_and_can_be_deleted() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let url = s.url("/v1/wind-cases");
    let long = json!({"id": "long", "description": "x".repeat(1025), "knots": []});
    let p = send("POST", &url, Some("s3cret"), &long).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "description", "{p}");
    let case = |from: f64| {
        json!({"id": "gusty", "description": "test", "knots": [
            {"alt_m": 0.0, "from_deg": from, "speed_mps": 15.0}]})
    };
    assert_eq!(send("POST", &url, Some("s3cret"), &case(0.0)).status, 201);
    let q = "/v1/reach/height?lat=52.95&lon=-1.2&aircraft=c182&wind_case=gusty";
    let site = egnx("h");
    assert_eq!(
        send("PUT", &s.url("/v1/sites/api:h"), Some("s3cret"), &site).status,
        201
    );
    let north = get_url(&s.url(q)).json();
    let delete = |id: &str, key: Option<&str>| {
        let mut req = ureq::delete(&s.url(&format!("/v1/wind-cases/{id}")));
        if let Some(k) = key {
            req = req.set("Authorization", &format!("Bearer {k}"));
        }
        into_resp(req.call())
    };
    delete("gusty", None).problem(401);
    delete("calm", Some("s3cret")).problem(409);
    assert_eq!(delete("gusty", Some("s3cret")).status, 204);
    delete("gusty", Some("s3cret")).problem(404);
    get_url(&s.url("/v1/wind-cases/gusty")).problem(404);
    get_url(&s.url(q)).problem(404);
    // The id again, the wind from the south now: a different map, not the cached one.
    assert_eq!(send("POST", &url, Some("s3cret"), &case(180.0)).status, 201);
    let south = get_url(&s.url(q)).json();
    assert_ne!(
        north["required_alt_m"], south["required_alt_m"],
        "{north} {south}"
    );
    assert_eq!(delete("gusty", Some("s3cret")).status, 204);
    drop(s);
    let s = server_with_db(&dir);
    get_url(&s.url("/v1/wind-cases/gusty")).problem(404);
}

#[test]
fn writes_are_forbidden_without_a_configured_key() {
    let s = Server::start(Config::default());
    let r = send(
        "POST",
        &s.url("/v1/wind-cases"),
        Some("anything"),
        &json!({"id": "a"}),
    );
    let p = r.problem(403);
    assert!(p["detail"].as_str().unwrap().contains("disabled"));
}

#[test]
fn oversized_body_is_413_problem() {
    // A small limit, so the whole body fits the socket buffers and the client reads the answer.
    let cfg = ConfigLayer {
        api_key: Some("s3cret".into()),
        body_limit_bytes: Some(1024),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let s = Server::start(cfg);
    let big = "x".repeat(4096);
    let r = into_resp(
        ureq::post(&s.url("/v1/wind-cases"))
            .set("Authorization", "Bearer s3cret")
            .set("Content-Type", "application/json")
            .send_string(&format!("{{\"id\":\"{big}\"}}")),
    );
    let p = r.problem(413);
    assert!(p["detail"].as_str().unwrap().contains("1024 bytes"), "{p}");
}

#[test]
fn gzip_when_asked() {
    let s = Server::start(config());
    let r = ureq::get(&s.url("/openapi.json"))
        .set("Accept-Encoding", "gzip")
        .call()
        .unwrap();
    assert_eq!(r.header("content-encoding"), Some("gzip"));
    let mut raw = Vec::new();
    r.into_reader().read_to_end(&mut raw).unwrap();
    assert_eq!(&raw[..2], &[0x1f, 0x8b], "gzip magic");
}

#[test]
fn cors_lets_any_page_read_and_only_configured_pages_write() {
    let s = Server::start(config());
    let page = "https://map.example";
    let r = into_resp(ureq::get(&s.url("/healthz")).set("Origin", page).call());
    assert_eq!(r.header("access-control-allow-origin"), Some("*"));
    assert_eq!(
        r.header("access-control-expose-headers"),
        Some("ETag, X-Request-Id")
    );
    assert_eq!(
        get_url(&s.url("/healthz")).header("access-control-allow-origin"),
        None,
        "no Origin, no CORS headers"
    );
    let preflight = |s: &Server, origin: &str, method: &str| {
        into_resp(
            ureq::request("OPTIONS", &s.url("/v1/sites"))
                .set("Origin", origin)
                .set("Access-Control-Request-Method", method)
                .set(
                    "Access-Control-Request-Headers",
                    "authorization, content-type",
                )
                .call(),
        )
    };
    let refused = preflight(&s, page, "POST");
    refused.problem(403);
    assert_eq!(refused.header("access-control-allow-origin"), None);
    let read = preflight(&s, page, "GET");
    assert_eq!(read.status, 204);
    assert_eq!(read.header("access-control-allow-origin"), Some("*"));
    let cfg = ConfigLayer {
        cors_allow_origins: Some(vec!["https://gcs.example".into()]),
        cors_read_origins: Some(vec!["https://gcs.example".into()]),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let s = Server::start(cfg);
    let gcs = "https://gcs.example";
    let ok = preflight(&s, gcs, "DELETE");
    assert_eq!(ok.status, 204);
    assert_eq!(ok.header("access-control-allow-origin"), Some(gcs));
    assert!(ok
        .header("access-control-allow-methods")
        .is_some_and(|m| m.contains("DELETE")));
    let r = into_resp(ureq::get(&s.url("/healthz")).set("Origin", gcs).call());
    assert_eq!(r.header("access-control-allow-origin"), Some(gcs));
    assert!(r.header("vary").is_some_and(|v| v.contains("origin")));
    let r = into_resp(ureq::get(&s.url("/healthz")).set("Origin", page).call());
    assert_eq!(r.header("access-control-allow-origin"), None);
}

#[test]
fn tilejson_urls_never_come_from_the_host_header() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = ema_server(&dir);
    let path = "/v1/tiles/c182/calm/tilejson.json";
    let r = into_resp(
        ureq::get(&s.url(path))
            .set("Host", "evil.example")
            .set("X-Forwarded-Host", "evil.example")
            .call(),
    );
    assert_eq!(r.status, 200, "{}", r.body);
    let doc = r.json();
    let tiles = doc["tiles"][0].as_str().unwrap();
    assert!(
        tiles.starts_with(&format!("{}/v1/tiles/c182/calm/", s.base)),
        "{tiles}"
    );
    // Revalidating caching: a short max-age and the ETag.
    let cc = r.header("cache-control").unwrap();
    assert!(cc.contains("max-age=60"), "{cc}");
    let etag = r.header("etag").unwrap().to_string();
    let again = into_resp(ureq::get(&s.url(path)).set("If-None-Match", &etag).call());
    assert_eq!(again.status, 304);
    // The view is on the data (one of the two runways, 52.83° and 53.83° N), not between them.
    let c = &doc["center"];
    let lat = c[1].as_f64().unwrap();
    assert!(
        (lat - 52.83).abs() < 0.01 || (lat - 53.83).abs() < 0.01,
        "{c}"
    );
    assert!(doc["attribution"].as_str().unwrap().contains("OurAirports"));
    // A configured public URL is used as given (here by the OpenAPI document's `servers`).
    let cfg = ConfigLayer {
        public_url: Some("https://glide.example/maps/".into()),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let p = Server::start(cfg);
    let doc = get_url(&p.url("/openapi.json")).json();
    assert_eq!(doc["servers"][0]["url"], "https://glide.example/maps");
    let doc = get_url(&s.url("/openapi.json")).json();
    assert_eq!(doc["servers"][0]["url"], s.base.as_str());
}

#[test]
fn gdal_reads_the_wmts_layers_and_agrees_with_the_point_height() {
    let dir = tempfile::tempdir().unwrap();
    let (s, _, _) = ema_server(&dir);
    let caps = s.url("/v1/wmts/WMTSCapabilities.xml");
    let r = get_url(&caps);
    assert_eq!(
        (r.status, r.content_type.as_str()),
        (200, "application/xml")
    );
    assert!(
        r.body.contains("<LegendURL format=\"image/png\""),
        "{}",
        r.body
    );
    // GDAL's WMTS driver lists one subdataset per layer.
    // GDAL's WMS/WMTS driver caches tiles in ./gdalwmscache by default: not in a test.
    let gdal = |tool: &str| {
        let mut c = std::process::Command::new(tool);
        c.args(["--config", "GDAL_ENABLE_WMS_CACHE", "NO"]);
        c
    };
    let info = gdal("gdalinfo")
        .arg(format!("WMTS:{caps}"))
        .output()
        .expect("gdalinfo (gdal-bin, scripts/setup.sh)");
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        info.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&info.stderr)
    );
    for layer in ["c182.calm.colour", "c182.calm.terrarium"] {
        assert!(text.contains(&format!("layer={layer}")), "{layer}: {text}");
    }
    // A window around EGNX at the deepest zoom, through GDAL, decoded from Terrarium.
    let out = dir.path().join("window.tif");
    let tr = gdal("gdal_translate")
        .args(["-q", "-projwin_srs", "EPSG:4326", "-projwin"])
        .args(["-1.36", "52.86", "-1.34", "52.85"])
        .arg(format!("WMTS:{caps},layer=c182.calm.terrarium"))
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        tr.status.success(),
        "{}",
        String::from_utf8_lossy(&tr.stderr)
    );
    let ds = gdal::Dataset::open(&out).unwrap();
    let gt = ds.geo_transform().unwrap();
    let (w, h) = ds.raster_size();
    let bands: Vec<Vec<u8>> = (1..=4)
        .map(|b| {
            ds.rasterband(b)
                .unwrap()
                .read_band_as::<u8>()
                .unwrap()
                .data()
                .to_vec()
        })
        .collect();
    // The source pixel of the deepest zoom under an output pixel, and its centre's lon/lat.
    let r_earth = 6_378_137.0;
    let half = std::f64::consts::PI * r_earth;
    let px_m = 2.0 * half / (256.0 * f64::from(1u32 << 14));
    let mut checked = 0;
    for (col, row) in [(w / 4, h / 4), (w / 2, h / 2), (3 * w / 4, 3 * h / 4)] {
        let x = gt[0] + (col as f64 + 0.5) * gt[1];
        let y = gt[3] + (row as f64 + 0.5) * gt[5];
        let (cx, cy) = (
            ((x + half) / px_m).floor() * px_m + px_m / 2.0 - half,
            half - (((half - y) / px_m).floor() * px_m + px_m / 2.0),
        );
        let lon = (cx / r_earth).to_degrees();
        let lat = (cy / r_earth).sinh().atan().to_degrees();
        let i = row * w + col;
        assert_eq!(bands[3][i], 255, "({col}, {row}) is reachable");
        let got = f64::from(bands[0][i]) * 256.0
            + f64::from(bands[1][i])
            + f64::from(bands[2][i]) / 256.0
            - 32768.0;
        let point = get_url(&s.url(&format!(
            "/v1/reach/height?lat={lat}&lon={lon}&aircraft=c182&wind_case=calm"
        )))
        .json();
        let want = point["required_alt_m"].as_f64().unwrap();
        // The tiles' own tolerance against the point query (tests/tiles.rs): 1 m.
        assert!(
            (got - want).abs() < 1.0,
            "({lat}, {lon}): WMTS {got} vs point {want}"
        );
        checked += 1;
    }
    assert_eq!(checked, 3);
    // The terrain-RGB tile of the same address holds the same heights (0.1 m steps against
    // Terrarium's 1/256 m: within half of each).
    let rgba = |suffix: &str| {
        let url = s.url(&format!("/v1/tiles/c182/calm/10/508/334.{suffix}"));
        let mut bytes = Vec::new();
        ureq::get(&url)
            .call()
            .unwrap()
            .into_reader()
            .read_to_end(&mut bytes)
            .unwrap();
        // RGBA as a map client sees it (the transparent colour expanded to alpha 0).
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buf).unwrap();
        buf
    };
    let (terrarium, terrain_rgb) = (rgba("terrarium.png"), rgba("terrainrgb.png"));
    let mut compared = 0;
    for (a, b) in terrarium.chunks(4).zip(terrain_rgb.chunks(4)) {
        assert_eq!(a[3], b[3], "the same pixels are reachable");
        if a[3] == 255 {
            let ha = f64::from(a[0]) * 256.0 + f64::from(a[1]) + f64::from(a[2]) / 256.0 - 32768.0;
            let hb = f64::from(u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]))
                * 0.1
                - 10_000.0;
            assert!((ha - hb).abs() <= 0.05 + 0.5 / 256.0 + 1e-9, "{ha} vs {hb}");
            compared += 1;
        }
    }
    assert!(compared > 10_000, "{compared}");
    // A layer that does not exist: GDAL refuses it, and its tile URL is a 404 problem.
    let bad = gdal("gdalinfo")
        .arg(format!("WMTS:{caps},layer=nosuch.calm.colour"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    get_url(&s.url("/v1/tiles/nosuch/calm/14/8130/5378.png")).problem(404);
}

#[test]
fn a_page_on_another_origin_loads_tilejson_and_a_tile_in_headless_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let (api, _, _) = ema_server(&dir);
    // The page is served from a second loopback port: another origin for the browser.
    let html = include_str!("browser/page.html").replace("__API__", &api.base);
    let site = Server::start_with(config(), true, move |_| {
        Router::new().route("/", get(move || async move { axum::response::Html(html) }))
    });
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/browser/cross_origin.mjs"
    );
    let out = std::process::Command::new("node")
        .arg(script)
        .arg(site.url("/"))
        .output()
        .unwrap_or_else(|e| panic!("node: {e} (run scripts/setup.sh)"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: Value = serde_json::from_str(stdout.lines().last().unwrap_or("")).unwrap();
    assert_eq!(r["ok"], true, "{r}");
    assert_eq!(
        (r["tilejson_status"].as_u64(), r["tile_status"].as_u64()),
        (Some(200), Some(200))
    );
    assert!(
        r["tiles"][0].as_str().unwrap().starts_with(&api.base),
        "{r}"
    );
    assert_eq!(r["width"], 256);
    // ETag and X-Request-Id are exposed to the page's script; the canvas is not tainted.
    assert!(
        r["etag"].as_str().is_some_and(|e| e.starts_with("W/\"")),
        "a tile's ETag, weak (of its pixels): {r}"
    );
    assert!(r["request_id"].is_string(), "{r}");
    assert_eq!(r["pixel"].as_array().map(Vec::len), Some(4), "{r}");
}

#[test]
fn metrics_count_requests_by_route() {
    let s = Server::start(config());
    for _ in 0..3 {
        get_url(&s.url("/healthz"));
    }
    get_url(&s.url("/no/such/path"));
    let m = get_url(&s.url("/metrics"));
    assert_eq!(m.status, 200);
    assert!(m.content_type.starts_with("text/plain"));
    assert!(
        m.body.contains(
            "reachmap_http_requests_total{method=\"GET\",route=\"/healthz\",status=\"200\"} 3"
        ),
        "{}",
        m.body
    );
    assert!(m.body.contains("route=\"unmatched\",status=\"404\"} 1"));
    assert!(m.body.contains(
        "reachmap_http_request_duration_seconds_count{method=\"GET\",route=\"/healthz\"} 3"
    ));
    assert!(m.body.contains("reachmap_catalogue_sites "));
}

/// Routes that misbehave on purpose, behind the real middleware stack.
fn misbehaving(state: Arc<AppState>) -> Router {
    let routes = Router::new()
        .route(
            "/panic",
            get(|| async {
                if std::hint::black_box(true) {
                    panic!("boom at /very/secret/path");
                }
                "unreachable"
            }),
        )
        .route(
            "/slow",
            get(|| async {
                tokio::time::sleep(Duration::from_millis(700)).await;
                "done"
            }),
        );
    http::with_middleware(routes, &state)
}

#[test]
fn panics_become_counted_500_problems_without_details() {
    let s = Server::start_with(config(), true, misbehaving);
    let r = get_url(&s.url("/panic"));
    let p = r.problem(500);
    assert!(!r.body.contains("secret"), "{}", r.body);
    assert!(p["request_id"].is_string());
    assert_eq!(s.state.metrics.panics(), 1);
    // The server keeps serving.
    assert_eq!(get_url(&s.url("/slow")).status, 200);
}

#[test]
fn slow_requests_time_out_with_503() {
    let cfg = ConfigLayer {
        request_timeout_ms: Some(200),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let s = Server::start_with(cfg, true, misbehaving);
    let p = get_url(&s.url("/slow")).problem(503);
    assert_eq!(p["type"], "urn:reachmap:problem:timeout");
}

/// A connection is not idle while its request computes: with the idle timeout equal to the
/// request timeout (the smallest the configuration allows), the 503 still reaches the client
/// instead of the connection closing under it.
#[test]
fn a_request_timing_out_at_the_idle_timeout_still_gets_its_503() {
    let cfg = ConfigLayer {
        request_timeout_ms: Some(200),
        idle_timeout_ms: Some(200),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let s = Server::start_with(cfg, true, misbehaving);
    for _ in 0..5 {
        let p = get_url(&s.url("/slow")).problem(503);
        assert_eq!(p["type"], "urn:reachmap:problem:timeout");
    }
}

/// The finding: `/v1/reach` and `/v1/footprint` computed on the async threads, so two slow
/// queries stalled `/healthz` for 10.9 s, and a timed-out computation kept using CPU. Now the
/// issue's two queries are refused for their cost, and two slow ones within the budget run on
/// the solver threads, stop at their deadline, and `/healthz` stays fast meanwhile.
#[test]
fn two_slow_queries_do_not_stall_healthz_and_stop_at_their_deadline() {
    let _alone = HEAVY_OR_TIMED.lock().unwrap_or_else(|p| p.into_inner());
    let cfg = ConfigLayer {
        request_timeout_ms: Some(3_000),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let s = Server::start(cfg);
    // 400 strips within 60 km of the aircraft: 800 landing options.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("many.csv");
    let rows: String = (0..400)
        .map(|i| {
            let (lat, lon) = (
                39.5 + f64::from(i % 20) * 0.05,
                -86.5 + f64::from(i / 20) * 0.05,
            );
            format!("s{i},strip {i},{lat},{lon},{lat},{},200\n", lon + 0.01)
        })
        .collect();
    std::fs::write(
        &csv,
        format!("id,name,lat1,lon1,lat2,lon2,elevation_m\n{rows}"),
    )
    .unwrap();
    let mut sink = VecSink::default();
    reachmap::catalogue::import::csv::read(&csv, "many", &mut sink).unwrap();
    let next = s.state.catalogue().generation() + 1;
    s.state
        .replace_catalogue(reachmap::http::state::Catalogue::new(sink.0), next);
    // The issue's adversarial queries: refused at once, naming what to narrow.
    let started = std::time::Instant::now();
    let reach = "/v1/reach?lat=40&lon=-86&alt_m=11000&heading_deg=0&aircraft=ask21&radius_km=500&delay_s=600&roll_rate_deg_s=0.5";
    let p = get_url(&s.url(&format!("{reach}&limit=100&wind=90/40kt&exact=true"))).problem(422);
    let names: Vec<&str> = p["invalid_params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["radius_km", "exact", "limit"], "{p}");
    let p = get_url(
        &s.url("/v1/footprint?lat=40&lon=-86&alt_m=11000&heading_deg=0&aircraft=ask21&step_deg=1"),
    )
    .problem(422);
    let names: Vec<&str> = p["invalid_params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["step_deg", "floor_m"], "{p}");
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "refused, not computed"
    );
    // Narrowed as the answer says (a 5 km radius: a few strips; from 3000 m), it is solved.
    let r = get_url(&s.url(
        "/v1/reach?lat=40&lon=-86&alt_m=3000&heading_deg=0&aircraft=ask21&radius_km=5&wind=90/40kt&exact=true",
    ));
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["solver"], "exact");
    // Two slow footprints within the budget, at once.
    let slow: Vec<_> = ["", "&wind=90/40kt"]
        .iter()
        .map(|wind| {
            let url = s.url(&format!(
                "/v1/footprint?lat=40&lon=-86&alt_m=11000&heading_deg=0&aircraft=ask21&step_deg=5{wind}"
            ));
            std::thread::spawn(move || {
                let t = std::time::Instant::now();
                (get_url(&url).status, t.elapsed())
            })
        })
        .collect();
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(s.state.compute.in_flight(), 2, "both on the solver threads");
    let agent = ureq::agent();
    let mut latencies: Vec<Duration> = (0..100)
        .map(|_| {
            let t = std::time::Instant::now();
            let r = agent.get(&s.url("/healthz")).call().unwrap();
            assert_eq!(r.status(), 200);
            let elapsed = t.elapsed();
            std::thread::sleep(Duration::from_millis(10));
            elapsed
        })
        .collect();
    latencies.sort();
    let p99 = latencies[98];
    assert!(p99 < Duration::from_millis(50), "healthz p99 {p99:?}");
    for h in slow {
        let (status, took) = h.join().unwrap();
        assert!(status == 200 || status == 503, "{status}");
        assert!(
            took < Duration::from_secs(5),
            "answered by its deadline: {took:?}"
        );
    }
    // The computations stopped with their requests: nothing left on the solver threads.
    let t = std::time::Instant::now();
    while s.state.compute.in_flight() > 0 {
        assert!(t.elapsed() < Duration::from_secs(2), "still computing");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The finding: 30 000 unknown parameters (60 kB) gave a 14 MB error body. The query is now
/// capped at 8 KiB (414), so the 30 000 come in a batch body; either way a problem lists ten
/// parameters and counts the rest.
#[test]
fn the_30000_parameter_body_is_under_64_kb() {
    let s = Server::start(config());
    let query: serde_json::Map<String, Value> =
        (0..30_000).map(|i| (format!("p{i}"), json!(1))).collect();
    let t = std::time::Instant::now();
    let r = send(
        "POST",
        &s.url("/v1/reach/batch"),
        None,
        &json!({"queries": [query]}),
    );
    assert_eq!(r.status, 200, "{}", r.body);
    assert!(r.body.len() < 64 * 1024, "{} bytes", r.body.len());
    let p = &r.json()["results"][0]["problem"];
    assert_eq!(p["status"], 400, "{p}");
    assert_eq!(p["invalid_params"].as_array().unwrap().len(), 10, "{p}");
    assert!(
        // 30 000 unknown and the 5 required parameters missing.
        p["detail"]
            .as_str()
            .unwrap()
            .contains("; and 29995 more (only the first 10"),
        "{p}"
    );
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    // As many unknown parameters as fit in the query's 8 KiB.
    let many: String = (0..1000).map(|i| format!("&q{i}=1")).collect();
    let url = s.url(&format!("/v1/reach?lat=52{many}"));
    assert!(url.len() < 8192);
    let r = get_url(&url);
    assert!(r.body.len() < 64 * 1024, "{} bytes", r.body.len());
    let p = r.problem(400);
    assert_eq!(p["invalid_params"].as_array().unwrap().len(), 10, "{p}");
}

#[test]
fn excess_concurrency_is_shed_with_503() {
    let cfg = ConfigLayer {
        max_concurrency: Some(1),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let s = Server::start_with(cfg, true, misbehaving);
    let url = s.url("/slow");
    let first = std::thread::spawn(move || get_url(&url).status);
    std::thread::sleep(Duration::from_millis(200));
    let p = get_url(&s.url("/slow")).problem(503);
    assert_eq!(p["type"], "urn:reachmap:problem:overloaded");
    assert_eq!(first.join().unwrap(), 200);
}

#[test]
fn graceful_shutdown_lets_in_flight_requests_finish() {
    let s = Server::start_with(config(), true, misbehaving);
    let url = s.url("/slow");
    let in_flight = std::thread::spawn(move || get_url(&url));
    std::thread::sleep(Duration::from_millis(200));
    s.shutdown().unwrap();
    let r = in_flight.join().unwrap();
    assert_eq!((r.status, r.body.as_str()), (200, "done"));
}

#[test]
fn sigterm_stops_the_binary_with_exit_0() {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args(["serve", "--bind", "127.0.0.1:0"])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let base = line
        .trim()
        .strip_prefix("reachmap: listening on ")
        .unwrap_or_else(|| panic!("{line}"))
        .to_string();
    assert_eq!(get_url(&format!("{base}/healthz")).status, 200);
    let killed = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
}

/// Every (path, methods) of the service's router, read from its `Debug` form (axum lists each
/// route id's allowed methods and each route id's path); HEAD, which GET implies, is left out.
fn router_routes() -> Vec<(String, Vec<String>)> {
    let debug = format!("{:?}", http::routes());
    let id_of = |s: &str| s.split(')').next().unwrap_or("").to_string();
    let mut methods = std::collections::HashMap::new();
    for part in debug.split("RouteId(").skip(1) {
        let id = id_of(part);
        if let Some(allow) = part.split("allow_header: Bytes(b\"").nth(1) {
            let allow = &allow[..allow.find('"').unwrap()];
            let ms: Vec<String> = allow
                .split(',')
                .filter(|m| *m != "HEAD")
                .map(str::to_lowercase)
                .collect();
            methods.insert(id, ms);
        }
    }
    let node = debug
        .split("node: Node { paths: {")
        .nth(1)
        .expect("router Debug has its paths");
    let mut routes = Vec::new();
    for part in node.split("RouteId(").skip(1) {
        let id = id_of(part);
        // The paths map ends where an entry is no longer `N): "path"`.
        let Some(quoted) = part.strip_prefix(&format!("{id}): \"")) else {
            break;
        };
        let path = quoted[..quoted.find('"').unwrap()].to_string();
        let ms = methods
            .get(&id)
            .cloned()
            .unwrap_or_else(|| panic!("{path}: no methods"));
        routes.push((path, ms));
    }
    routes.sort();
    routes
}

#[test]
fn openapi_is_valid_and_lists_every_route() {
    let s = Server::start(config());
    let doc = get_url(&s.url("/openapi.json")).json();
    let paths = doc["paths"].as_object().unwrap();
    let routes = router_routes();
    assert!(routes.len() >= 18, "{routes:?}");
    for (path, methods) in &routes {
        let item = paths
            .get(path)
            .unwrap_or_else(|| panic!("{path} missing from openapi"));
        let documented: Vec<&String> = item.as_object().unwrap().keys().collect();
        let mut served: Vec<&String> = methods.iter().collect();
        served.sort();
        let mut documented = documented;
        documented.sort();
        assert_eq!(served, documented, "{path}: served vs documented methods");
    }
    assert_eq!(
        paths.len(),
        routes.len(),
        "documented paths the router lacks"
    );
    // Every operation: a unique operationId, responses with a content type, every path
    // parameter of its template declared, every parameter typed.
    let mut ids = std::collections::HashSet::new();
    for (path, item) in paths {
        for (m, op) in item.as_object().unwrap() {
            let id = op["operationId"]
                .as_str()
                .unwrap_or_else(|| panic!("{m} {path}: no operationId"));
            assert!(ids.insert(id.to_string()), "operationId {id} used twice");
            for (status, r) in op["responses"].as_object().unwrap() {
                if !["204", "304"].contains(&status.as_str()) {
                    assert!(
                        r["content"].is_object(),
                        "{m} {path} {status}: no content type"
                    );
                }
            }
            for seg in path.split('/').filter(|s| s.starts_with('{')) {
                let name = seg.trim_matches(|c| c == '{' || c == '}');
                let declared = op["parameters"]
                    .as_array()
                    .is_some_and(|ps| ps.iter().any(|p| p["name"] == name && p["in"] == "path"));
                assert!(declared, "{path}: path parameter {name} not declared");
            }
            for p in op["parameters"].as_array().into_iter().flatten() {
                assert!(p["schema"]["type"].is_string(), "{m} {path}: {p}");
            }
        }
    }
    let content = |path: &str, status: &str| {
        doc["paths"][path]["get"]["responses"][status]["content"]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect::<Vec<_>>()
    };
    assert_eq!(
        content("/v1/tiles/{aircraft}/{wind_case}/{z}/{x}/{y}", "200"),
        ["image/png"]
    );
    assert_eq!(content("/v1/raster", "200"), ["image/tiff"]);
    assert_eq!(content("/v1/sites", "200"), ["application/geo+json"]);
    assert_eq!(
        doc["paths"]["/v1/sites"]["get"]["responses"]["200"]["content"]["application/geo+json"]
            ["schema"]["$ref"],
        "#/components/schemas/SiteFeatureCollection"
    );
    // The documented ranges are the ones enforced.
    let res_m = doc["paths"]["/v1/raster"]["get"]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "res_m")
        .unwrap()["schema"]
        .clone();
    let max = res_m["maximum"].as_f64().unwrap();
    let r = get_url(&s.url(&format!(
        "/v1/raster?bbox=-1.4,52.8,-1.3,52.9&res_m={}",
        max * 1.01
    )));
    r.problem(422);
    assert!(doc["servers"][0]["url"].is_string(), "{}", doc["servers"]);
    assert!(doc["components"]["securitySchemes"]["api_key"].is_object());
    // An independent validator of the whole document (installed into .venv by scripts/setup.sh).
    let validator = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/.venv/bin/openapi-spec-validator"
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("openapi.json");
    std::fs::write(&file, get_url(&s.url("/openapi.json")).body).unwrap();
    let out = std::process::Command::new(validator)
        .arg(&file)
        .output()
        .unwrap_or_else(|e| panic!("{validator}: {e} (run scripts/setup.sh)"));
    assert!(
        out.status.success(),
        "openapi-spec-validator: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Run `n` copies of `request` at once (released together by a barrier); their statuses, sorted.
fn at_once(n: usize, request: impl Fn(usize) -> Resp + Send + Sync + 'static) -> Vec<u16> {
    let barrier = Arc::new(std::sync::Barrier::new(n));
    let request = Arc::new(request);
    let threads: Vec<_> = (0..n)
        .map(|i| {
            let (barrier, request) = (barrier.clone(), request.clone());
            std::thread::spawn(move || {
                barrier.wait();
                let r = request(i);
                assert!(matches!(r.status, 201 | 204 | 404 | 409), "{}", r.body);
                r.status
            })
        })
        .collect();
    let mut statuses: Vec<u16> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    statuses.sort_unstable();
    statuses
}

fn count(statuses: &[u16], status: u16) -> usize {
    statuses.iter().filter(|&&s| s == status).count()
}

#[test]
fn parallel_site_creations_with_one_source_id_give_one_201_and_the_rest_409() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let url = s.url("/v1/sites");
    let statuses = at_once(20, move |_| {
        send("POST", &url, Some("s3cret"), &egnx("egnx"))
    });
    assert_eq!((count(&statuses, 201), count(&statuses, 409)), (1, 19));
    let all = get_url(&s.url("/v1/sites?bbox=-180,-90,180,90")).json();
    assert_eq!(all["total"], 1, "{all}");
}

#[test]
fn parallel_wind_case_creations_are_all_201_or_409() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let case = |id: String| json!({"id": id, "knots": [{"alt_m": 0.0, "from_deg": 270.0, "speed_mps": 5.0}]});
    let url = s.url("/v1/wind-cases");
    // Twenty different ids: every one is created (no "database is locked").
    let (u, c) = (url.clone(), case);
    let distinct = at_once(20, move |i| {
        send("POST", &u, Some("s3cret"), &c(format!("w{i}")))
    });
    assert_eq!(count(&distinct, 201), 20, "{distinct:?}");
    // Twenty creations of one id: exactly one wins.
    let same = at_once(20, move |_| {
        send("POST", &url, Some("s3cret"), &case("same".into()))
    });
    assert_eq!((count(&same, 201), count(&same, 409)), (1, 19));
    drop(s);
    let mut store =
        reachmap::catalogue::SqliteStore::open(&dir.path().join("catalogue.db")).unwrap();
    assert_eq!(
        reachmap::catalogue::Store::wind_cases(&mut store)
            .unwrap()
            .len(),
        21
    );
}

#[test]
fn deletes_after_the_first_are_404() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let created = send("POST", &s.url("/v1/sites"), Some("s3cret"), &egnx("egnx"));
    assert_eq!(created.status, 201, "{}", created.body);
    let url = s.url("/v1/sites/api:egnx");
    let statuses = at_once(10, move |_| {
        into_resp(
            ureq::delete(&url)
                .set("Authorization", "Bearer s3cret")
                .call(),
        )
    });
    assert_eq!((count(&statuses, 204), count(&statuses, 404)), (1, 9));
}

#[test]
fn a_write_waits_for_another_writer_of_the_database_file() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    // Another process (an import, say) holds the write lock for half a second.
    let other = rusqlite::Connection::open(dir.path().join("catalogue.db")).unwrap();
    other.execute_batch("BEGIN IMMEDIATE").unwrap();
    let url = s.url("/v1/wind-cases");
    let writer = std::thread::spawn(move || {
        send(
            "POST",
            &url,
            Some("s3cret"),
            &json!({"id": "after-the-import"}),
        )
    });
    std::thread::sleep(Duration::from_millis(500));
    other.execute_batch("COMMIT").unwrap();
    let r = writer.join().unwrap();
    assert_eq!(r.status, 201, "{}", r.body);
}

#[test]
fn unauthorized_writes_get_a_bearer_challenge_and_the_scheme_is_case_insensitive() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_db(&dir);
    let url = s.url("/v1/wind-cases");
    let r = send("POST", &url, None, &json!({"id": "a"}));
    r.problem(401);
    assert!(
        r.header("www-authenticate")
            .is_some_and(|c| c.starts_with("Bearer")),
        "{:?}",
        r.headers
    );
    for (scheme, id) in [("bearer", "lower"), ("BEARER", "upper")] {
        let r = into_resp(
            ureq::post(&url)
                .set("Authorization", &format!("{scheme} s3cret"))
                .send_json(json!({"id": id})),
        );
        assert_eq!(r.status, 201, "{scheme}: {}", r.body);
    }
    let r = into_resp(
        ureq::post(&url)
            .set("Authorization", "Basic s3cret")
            .send_json(json!({"id": "basic"})),
    );
    r.problem(401);
}

/// Send `head` (a raw request head, without the closing blank line) and return the raw answer.
fn raw_exchange(base: &str, head: &[u8]) -> String {
    let mut stream = std::net::TcpStream::connect(base.trim_start_matches("http://")).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    std::io::Write::write_all(&mut stream, head).unwrap();
    std::io::Write::write_all(&mut stream, b"Connection: close\r\n\r\n").unwrap();
    let mut out = Vec::new();
    let _ = stream.read_to_end(&mut out);
    String::from_utf8_lossy(&out).into_owned()
}

#[test]
fn request_ids_are_capped_and_sanitised() {
    let s = Server::start(config());
    let long = "a".repeat(1000);
    let r = into_resp(
        ureq::get(&s.url("/healthz"))
            .set("x-request-id", &long)
            .call(),
    );
    assert_eq!(r.header("x-request-id"), Some(&long[..128]));
    // Spaces, tabs and bytes beyond ASCII are dropped (they could forge or garble log lines).
    let answer = raw_exchange(
        &s.base,
        b"GET /healthz HTTP/1.1\r\nHost: x\r\nx-request-id: a b\tc\xffd\r\n",
    );
    assert!(
        answer
            .to_ascii_lowercase()
            .contains("x-request-id: abcd\r\n"),
        "{answer}"
    );
    // Nothing printable left: a fresh id.
    let answer = raw_exchange(
        &s.base,
        b"GET /healthz HTTP/1.1\r\nHost: x\r\nx-request-id: \xff\xfe\r\n",
    );
    let id = answer
        .lines()
        .find_map(|l| {
            l.to_ascii_lowercase()
                .strip_prefix("x-request-id: ")
                .map(str::to_owned)
        })
        .unwrap_or_default();
    assert_eq!(id.len(), 36, "{answer}");
}

#[test]
fn oversized_uri_and_headers_are_414_and_431_problems() {
    let s = Server::start(config());
    let check = |answer: String, status: &str, limit: &str| {
        assert!(
            answer.starts_with(&format!("HTTP/1.1 {status}")),
            "{answer}"
        );
        assert!(answer.contains("application/problem+json"), "{answer}");
        let body = &answer[answer.find("\r\n\r\n").unwrap() + 4..];
        let p: Value = serde_json::from_str(body).unwrap_or_else(|e| panic!("{e}: {body}"));
        assert!(p["detail"].as_str().unwrap().contains(limit), "{p}");
    };
    let long_query = format!(
        "GET /healthz?q={} HTTP/1.1\r\nHost: x\r\n",
        "x".repeat(10_000)
    );
    check(raw_exchange(&s.base, long_query.as_bytes()), "414", "8192");
    let many: String = (0..150).map(|i| format!("x-h{i}: v\r\n")).collect();
    let many = format!("GET /healthz HTTP/1.1\r\nHost: x\r\n{many}");
    check(raw_exchange(&s.base, many.as_bytes()), "431", "100 fields");
    let big = format!(
        "GET /healthz HTTP/1.1\r\nHost: x\r\nx-big: {}\r\n",
        "v".repeat(40_000)
    );
    check(raw_exchange(&s.base, big.as_bytes()), "431", "32768 bytes");
}

fn hygiene_config(max_connections: usize, header_read_timeout_ms: u64) -> Config {
    ConfigLayer {
        max_connections: Some(max_connections),
        header_read_timeout_ms: Some(header_read_timeout_ms),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap()
}

/// Whether the server closes `stream` within `within` (end of file or an error on reading).
fn closed_within(stream: &mut std::net::TcpStream, within: Duration) -> bool {
    let deadline = std::time::Instant::now() + within;
    let mut buf = [0u8; 1024];
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        if left.is_zero() {
            return false;
        }
        stream.set_read_timeout(Some(left)).unwrap();
        match stream.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => {}
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                return false
            }
            Err(_) => return true,
        }
    }
}

#[test]
fn trickling_and_idle_connections_are_closed() {
    let s = Server::start(hygiene_config(64, 500));
    let addr = s.base.trim_start_matches("http://").to_string();
    // Connected, never a byte: closed after the header-read timeout.
    let mut idle = std::net::TcpStream::connect(&addr).unwrap();
    let started = std::time::Instant::now();
    assert!(closed_within(&mut idle, Duration::from_secs(5)));
    assert!(
        started.elapsed() >= Duration::from_millis(400),
        "{:?}",
        started.elapsed()
    );
    // A head trickled a header every 100 ms (it would take 5 s): closed long before it ends.
    let mut trickle = std::net::TcpStream::connect(&addr).unwrap();
    let started = std::time::Instant::now();
    let mut closed = false;
    for i in 0..50 {
        let line = if i == 0 {
            "GET /healthz HTTP/1.1\r\nHost: x\r\n".to_string()
        } else {
            format!("x-{i}: v\r\n")
        };
        if std::io::Write::write_all(&mut trickle, line.as_bytes()).is_err()
            || closed_within(&mut trickle, Duration::from_millis(100))
        {
            closed = true;
            break;
        }
    }
    assert!(closed, "the trickling connection stayed open");
    assert!(
        started.elapsed() < Duration::from_secs(3),
        "{:?}",
        started.elapsed()
    );
    // A kept-alive connection that goes quiet after its answer is closed too.
    let mut kept = std::net::TcpStream::connect(&addr).unwrap();
    std::io::Write::write_all(&mut kept, b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n").unwrap();
    let mut answer = [0u8; 512];
    assert!(kept.read(&mut answer).unwrap() > 0);
    assert!(closed_within(&mut kept, Duration::from_secs(5)));
}

#[test]
fn the_server_keeps_serving_at_the_connection_cap() {
    let s = Server::start(hygiene_config(4, 1000));
    let addr = s.base.trim_start_matches("http://").to_string();
    // Four silent clients take every slot...
    let hogs: Vec<_> = (0..4)
        .map(|_| std::net::TcpStream::connect(&addr).unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(100));
    // ...a fifth is answered once the header-read timeout frees a slot.
    let started = std::time::Instant::now();
    let r = get_url(&s.url("/healthz"));
    assert_eq!(r.status, 200);
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "{:?}",
        started.elapsed()
    );
    // And requests keep being served while the cap is reached again and again.
    for _ in 0..20 {
        assert_eq!(get_url(&s.url("/healthz")).status, 200);
    }
    drop(hogs);
}

/// Run `reachmap serve` with `args` and `env` until it exits (at most 30 s); (code, stderr).
fn serve_exits(args: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String) {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_reachmap"));
    cmd.arg("serve")
        .args(["--bind", "127.0.0.1:0"])
        .args(args)
        .env("RUST_LOG", "warn")
        .env_remove("REACHMAP_API_KEY")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap();
    let started = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("serve {args:?} kept running");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_corrupt_database_exits_non_zero_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.db");
    std::fs::write(&garbage, vec![0x5a; 64 * 1024]).unwrap();
    let (code, err) = serve_exits(&["--db", garbage.to_str().unwrap()], &[]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("garbage.db") && err.contains("not a database"),
        "{err}"
    );
    // A real catalogue with a page of its sites table overwritten: quick_check finds it.
    let db = dir.path().join("damaged.db");
    {
        let mut store = reachmap::catalogue::SqliteStore::open(&db).unwrap();
        let sites = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/ourairports");
        let files = [sites.join("airports.csv.gz"), sites.join("runways.csv.gz")];
        let options = reachmap::catalogue::import::ImportOptions {
            source: None,
            terrain: None,
            progress: None,
        };
        reachmap::catalogue::import::run_import(
            &mut store,
            reachmap::catalogue::import::Format::OurAirports,
            &files,
            &options,
        )
        .unwrap();
        let conn = rusqlite::Connection::open(&db).unwrap();
        conn.execute_batch("PRAGMA wal_checkpoint(TRUNCATE)")
            .unwrap();
    }
    let mut bytes = std::fs::read(&db).unwrap();
    let page = 4096;
    let middle = bytes.len() / page / 2 * page;
    bytes[middle..middle + page].fill(0xa5);
    std::fs::write(&db, bytes).unwrap();
    let (code, err) = serve_exits(&["--db", db.to_str().unwrap()], &[]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("damaged.db"), "{err}");
}

#[test]
fn a_data_directory_without_aircraft_and_invalid_settings_stop_the_start() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("c.db");
    let db = db.to_str().unwrap();
    let empty = dir.path().join("data");
    std::fs::create_dir_all(empty.join("aircraft")).unwrap();
    let (code, err) = serve_exits(&["--db", db, "--data-dir", empty.to_str().unwrap()], &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--data-dir") && err.contains("aircraft"),
        "{err}"
    );
    for (var, value, key) in [
        (
            "REACHMAP_CORS_ORIGINS",
            "https://gcs.example/",
            "cors_allow_origins",
        ),
        (
            "REACHMAP_TILE_CACHE_CONTROL",
            "public\nx-injected: 1",
            "tile_cache_control",
        ),
        ("RUST_LOG", "reachmap=loud", "log_filter"),
    ] {
        let (code, err) = serve_exits(&["--db", db], &[(var, value)]);
        assert_eq!(code, Some(2), "{var}: {err}");
        assert!(err.contains(key), "{var}: {err}");
    }
}

/// A server on a fresh catalogue in `dir` holding EGNX 09/27, whose aircraft are the shipped
/// c182 and `c182-52`, the same profile configured to glide at 52 m/s EAS (`[speeds]`).
fn server_with_a_glide_speed_profile(dir: &tempfile::TempDir) -> Server {
    let aircraft = dir.path().join("data/aircraft");
    std::fs::create_dir_all(&aircraft).unwrap();
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/aircraft/c182.toml");
    let c182 = std::fs::read_to_string(shipped).unwrap();
    std::fs::write(aircraft.join("c182.toml"), &c182).unwrap();
    let fast = c182.replacen("id = \"c182\"", "id = \"c182-52\"", 1)
        + "\n[speeds]\nglide_eas_mps = 52.0\n";
    std::fs::write(aircraft.join("c182-52.toml"), fast).unwrap();
    let cfg = ConfigLayer {
        api_key: Some("s3cret".into()),
        data_dir: Some(dir.path().join("data")),
        db_path: Some(dir.path().join("catalogue.db")),
        request_timeout_ms: Some(DEBUG_REQUEST_TIMEOUT_MS),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let s = Server::start_state(AppState::new(cfg), false, |state| {
        state.load_catalogue().unwrap();
        http::app(state)
    });
    let r = send("POST", &s.url("/v1/sites"), Some("s3cret"), &egnx("egnx"));
    assert_eq!(r.status, 201, "{}", r.body);
    s
}

/// A tile's decoded RGBA and its ETag.
fn tile_pixels(url: &str) -> (Vec<u8>, String) {
    let r = ureq::get(url).call().unwrap();
    let etag = r.header("etag").unwrap().to_string();
    let mut bytes = Vec::new();
    r.into_reader().read_to_end(&mut bytes).unwrap();
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    reader.next_frame(&mut buf).unwrap();
    (buf, etag)
}

/// Terrarium heights of the reachable pixels of an RGBA tile (m; `None` where transparent).
fn terrarium_heights(rgba: &[u8]) -> Vec<Option<f64>> {
    rgba.chunks(4)
        .map(|p| {
            (p[3] == 255).then(|| {
                f64::from(p[0]) * 256.0 + f64::from(p[1]) + f64::from(p[2]) / 256.0 - 32768.0
            })
        })
        .collect()
}

#[test]
fn tiles_fly_the_glide_speed_asked_for_as_a_profile_configured_to_it_does() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_a_glide_speed_profile(&dir);
    let tile = |aircraft: &str, query: &str| {
        tile_pixels(&s.url(&format!(
            "/v1/tiles/{aircraft}/calm/10/508/334.terrarium.png{query}"
        )))
    };
    let (default, default_tag) = tile("c182", "");
    let (fast, fast_tag) = tile("c182", "?glide_eas_mps=52");
    let (profile, profile_tag) = tile("c182-52", "");
    assert_ne!(fast, default, "52 m/s is not the speed to fly");
    assert_ne!(fast_tag, default_tag);
    assert_eq!(fast, profile, "the query's 52 m/s is the profile's");
    assert_eq!(fast_tag, profile_tag);
    // The profile's own speed asked for again is the same map; knots are converted.
    assert_eq!(tile("c182-52", "?glide_eas_mps=52").0, profile);
    assert_eq!(
        tile(
            "c182",
            &format!("?glide_eas_kt={}", 52.0 / (1852.0 / 3600.0))
        )
        .0,
        fast
    );
    // Faster than best glide (46.1 m/s) glides less far: L/D 13.0 against 13.37, so a pixel
    // over 500 m above the circuits (some 7 km out) needs more height at 52 m/s, whatever the
    // circuits' own differences near the runway (a few metres).
    let (h_default, h_fast) = (terrarium_heights(&default), terrarium_heights(&fast));
    let mut compared = 0;
    for (d, f) in h_default.iter().zip(&h_fast) {
        if let (Some(d), Some(f)) = (d, f) {
            if *d > 93.0 + 152.4 + 500.0 {
                assert!(f > d, "52 m/s {f} m vs speed to fly {d} m");
                compared += 1;
            }
        }
    }
    assert!(compared > 1000, "{compared}");
    // A turn speed is part of the map too (its circuits turn at it).
    let (turn, turn_tag) = tile("c182", "?glide_eas_mps=52&turn_eas_mps=58");
    assert_ne!(turn, fast);
    assert_ne!(turn_tag, fast_tag);
    // The point query answers off the same map and echoes the speeds.
    let t = reachmap::tiles::grid::xyz::TileId::new(10, 508, 334).unwrap();
    let at = t.pixel_centre(128, 128, 256);
    let height = |query: &str| {
        get_url(&s.url(&format!(
            "/v1/reach/height?lat={}&lon={}&aircraft=c182{query}",
            at.lat_deg, at.lon_deg
        )))
        .json()
    };
    let point = height("&glide_eas_mps=52");
    assert_eq!(point["glide_policy"], "fixed", "{point}");
    assert_eq!(point["glide_eas_mps"], 52.0);
    // 52·2^{1/4} m/s at the profile's 45° bank (method §5, eq 25).
    assert!(
        (point["turn_eas_mps"].as_f64().unwrap() - 61.84).abs() < 0.01,
        "{point}"
    );
    let px = h_fast[128 * 256 + 128].unwrap();
    let want = point["required_alt_m"].as_f64().unwrap();
    assert!((px - want).abs() < 1.0, "tile {px} vs point {want}");
    assert!(
        height("").get("glide_policy").is_none(),
        "the default answer is as it was"
    );
}

#[test]
fn tilejson_wmts_and_rasters_carry_the_speeds_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_a_glide_speed_profile(&dir);
    let doc = get_url(&s.url("/v1/tiles/c182/calm/tilejson.json?glide_eas_mps=52&turn_eas_mps=58"))
        .json();
    assert_eq!(doc["glide_policy"], "fixed", "{doc}");
    assert_eq!(doc["glide_eas_mps"], 52.0);
    assert_eq!(doc["turn_eas_mps"], 58.0);
    let url = doc["tiles"][0].as_str().unwrap();
    assert!(
        url.ends_with("/v1/tiles/c182/calm/{z}/{x}/{y}.png?glide_eas_mps=52&turn_eas_mps=58"),
        "{url}"
    );
    let plain = get_url(&s.url("/v1/tiles/c182/calm/tilejson.json")).json();
    assert!(plain.get("glide_policy").is_none(), "{plain}");
    assert!(plain["tiles"][0].as_str().unwrap().ends_with("{y}.png"));
    // The profile configured to 52 m/s states it; its URLs need no query.
    let profile = get_url(&s.url("/v1/tiles/c182-52/calm/tilejson.json")).json();
    assert_eq!(profile["glide_eas_mps"], 52.0, "{profile}");
    assert!(profile["tiles"][0].as_str().unwrap().ends_with("{y}.png"));
    // WMTS: every layer's template carries the speeds.
    let caps = get_url(&s.url("/v1/wmts/WMTSCapabilities.xml?glide_eas_mps=52&SERVICE=WMTS")).body;
    assert!(
        caps.contains(
            "/v1/tiles/c182/calm/{TileMatrix}/{TileCol}/{TileRow}.png?glide_eas_mps=52\""
        ),
        "{caps}"
    );
    // Speeds no aircraft can fly are a 422 naming them, not an empty document.
    let p = get_url(&s.url("/v1/wmts/WMTSCapabilities.xml?glide_eas_kt=200")).problem(422);
    assert_eq!(p["invalid_params"][0]["name"], "glide_eas_kt", "{p}");
    assert!(
        p["invalid_params"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("30.3 ..= 90.0 m/s EAS for c182-52"),
        "{p}"
    );
    // Rasters and contours are drawn from the same map.
    let raster = |query: &str| {
        let r = ureq::get(&s.url(&format!(
            "/v1/raster?aircraft=c182&bbox=-1.6,52.7,-1.1,53.0&res_m=2000{query}"
        )))
        .call()
        .unwrap();
        let etag = r.header("etag").unwrap().to_string();
        let mut bytes = Vec::new();
        r.into_reader().read_to_end(&mut bytes).unwrap();
        (bytes, etag)
    };
    assert_ne!(raster("").1, raster("&glide_eas_mps=52").1);
    let lines = get_url(&s.url(
        "/v1/contours/c182/calm.geojson?bbox=-1.6,52.7,-1.1,53.0&res_m=2000&glide_eas_mps=52",
    ))
    .json();
    assert_eq!(
        lines["speeds"]["glide_eas_mps"], 52.0,
        "{}",
        lines["speeds"]
    );
}

#[test]
fn map_speeds_outside_the_polar_are_422_naming_the_parameter_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let s = server_with_a_glide_speed_profile(&dir);
    let routes = [
        "/v1/tiles/c182/calm/10/508/334.png?",
        "/v1/tiles/c182/calm/tilejson.json?",
        "/v1/reach/height?lat=52.9&lon=-1.3&aircraft=c182&",
        "/v1/raster?aircraft=c182&bbox=-1.6,52.7,-1.1,53.0&res_m=2000&",
        "/v1/contours/c182/calm.geojson?bbox=-1.6,52.7,-1.1,53.0&",
    ];
    // C182: 1.05 × stall 28.81 = 30.25 m/s to V_NE 90.03; at 45° the turn floor grows by
    // √(√2) to 35.97 m/s.
    let cases = [
        (
            "glide_eas_mps=25",
            "glide_eas_mps",
            "30.3 ..= 90.0 m/s EAS for c182",
        ),
        (
            "glide_eas_mps=95",
            "glide_eas_mps",
            "30.3 ..= 90.0 m/s EAS for c182",
        ),
        (
            "glide_eas_kt=40",
            "glide_eas_kt",
            "30.3 ..= 90.0 m/s EAS for c182",
        ),
        ("turn_eas_mps=35", "turn_eas_mps", "45.0° bank"),
        // At 55 m/s no circuit fits at 45° (a 90° turn loses more than a base leg leaves).
        (
            "glide_eas_mps=55",
            "glide_eas_mps",
            "no site has a landing circuit",
        ),
    ];
    for route in routes {
        for (query, name, says) in cases {
            let p = get_url(&s.url(&format!("{route}{query}"))).problem(422);
            let bad = &p["invalid_params"][0];
            assert_eq!(bad["name"], name, "{route}{query}: {p}");
            assert!(
                bad["reason"].as_str().unwrap().contains(says),
                "{route}{query}: {p}"
            );
        }
        let p = get_url(&s.url(&format!("{route}glide_eas_mps=52&glide_eas_kt=100"))).problem(400);
        assert_eq!(
            p["invalid_params"][0]["name"], "glide_eas_mps",
            "{route}: {p}"
        );
        let p = get_url(&s.url(&format!("{route}turn_eas_mps=fast"))).problem(400);
        assert_eq!(
            p["invalid_params"][0]["name"], "turn_eas_mps",
            "{route}: {p}"
        );
    }
}

/// A circuit flown at another bank than the flight's turns states its own speeds with every
/// option (its turns at that bank, its legs), so a simulator can fly it as it was computed.
#[test]
fn reach_options_state_the_circuits_speeds_when_its_bank_is_not_the_flights() {
    let dir = tempfile::tempdir().unwrap();
    let (s, lat, lon) = ema_server(&dir);
    let reach = |extra: &str| {
        get_url(&s.url(&format!(
            "/v1/reach?lat={lat}&lon={lon}&alt_m=1088&heading_deg=0&aircraft=c182&bank_deg=45{extra}"
        )))
        .json()
    };
    let sites = |r: &Value| r["sites"].as_array().unwrap().clone();
    for site in sites(&reach("&circuit_bank_deg=45")) {
        assert!(site.get("circuit_schedule").is_none(), "{site}");
    }
    // Best glide V_io = 46.115 m/s on the legs, the constant-lift V_io·√(sec 30°) = 49.55 m/s
    // in the turns (method §5, eq 25).
    let at_30 = reach("&circuit_bank_deg=30");
    assert!(!sites(&at_30).is_empty());
    for site in sites(&at_30) {
        assert_eq!(
            site["circuit_schedule"],
            json!({"bank_deg": 30.0, "turn_eas_mps": 49.55, "leg_eas_mps": 46.12}),
            "{site}"
        );
    }
    // At a configured 52 m/s (circuits from 32.7° bank): 52·√(sec 35°) = 57.45 m/s in the turns.
    let fast = reach("&circuit_bank_deg=35&glide_eas_mps=52");
    assert!(!sites(&fast).is_empty(), "{fast}");
    for site in sites(&fast) {
        assert_eq!(
            site["circuit_schedule"],
            json!({"bank_deg": 35.0, "turn_eas_mps": 57.45, "leg_eas_mps": 52.0}),
            "{site}"
        );
    }
}
