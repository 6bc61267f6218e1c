//! The fleet API against a real server on 127.0.0.1:0: position reports checked as reach
//! queries, their reach computed on the solver threads (equal to `GET /v1/reach`), rate-limited,
//! stale and dropped vehicles, and the Server-Sent Events stream with a client that reads too
//! slowly.

use axum::Router;
use reachmap::config::{Config, ConfigLayer};
use reachmap::http::{self, state::AppState};
use reachmap::terrain::DemCache;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

const KEY: &str = "s3cret";

/// Held by every running [`Server`]: the tests of this file run one server at a time, so the
/// dashboard's 2 s appearance bar is measured against one server, not against the other tests'
/// solver work on the same two cores.
static ONE_SERVER: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A server on its own runtime in a background thread, stopped when dropped.
struct Server {
    base: String,
    state: Arc<AppState>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    _alone: std::sync::MutexGuard<'static, ()>,
}

impl Server {
    /// A server over a fresh catalogue in `dir` holding EGNX 09/27, with `layer`'s settings.
    fn start(dir: &tempfile::TempDir, layer: ConfigLayer, dem: Option<&str>) -> Server {
        let s = Self::start_empty(dir, layer, dem);
        let rwy = json!({"source_id": "egnx", "name": "East Midlands 09/27", "kind": "runway",
            "surface": "paved",
            "ends": [{"ident": "09", "lat_deg": 52.830601, "lon_deg": -1.349570, "elevation_m": 93.0},
                     {"ident": "27", "lat_deg": 52.831402, "lon_deg": -1.306670, "elevation_m": 93.0}]});
        assert_eq!(send("POST", &s.url("/v1/sites"), Some(KEY), &rwy).0, 201);
        s
    }

    /// A server over the catalogue in `dir` as it is.
    fn start_empty(dir: &tempfile::TempDir, layer: ConfigLayer, dem: Option<&str>) -> Server {
        let alone = ONE_SERVER.lock().unwrap_or_else(|p| p.into_inner());
        let cfg: Config = ConfigLayer {
            api_key: Some(KEY.into()),
            db_path: Some(dir.path().join("catalogue.db")),
            request_timeout_ms: Some(60_000),
            ..layer
        }
        .resolve()
        .unwrap();
        let mut state = AppState::new(cfg);
        if let Some(rel) = dem {
            let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel);
            state = state.with_terrain(Arc::new(DemCache::open(&path, 8 << 20).unwrap()));
        }
        let state = Arc::new(state);
        let (addr_tx, addr_rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let st = state.clone();
        std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
                let limits = http::ConnectionLimits::from_config(&st.config);
                let loading = st.clone();
                tokio::task::spawn_blocking(move || loading.load_catalogue().unwrap())
                    .await
                    .unwrap();
                let app: Router = http::app(st.clone());
                addr_tx.send(listener.local_addr().unwrap()).unwrap();
                let fleet = st.clone();
                http::serve(listener, app, limits, async move {
                    let _ = stop_rx.await;
                    fleet.fleet.close();
                })
                .await
                .unwrap();
            })
        });
        let addr = addr_rx.recv_timeout(Duration::from_secs(300)).unwrap();
        Server {
            base: format!("http://{addr}"),
            state,
            stop: Some(stop_tx),
            _alone: alone,
        }
    }

    fn url(&self, path: &str) -> String {
        format!("{}{}", self.base, path)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
    }
}

/// Status and JSON body (null when empty) of a request.
fn send(method: &str, url: &str, key: Option<&str>, body: &Value) -> (u16, Value) {
    let mut req = ureq::request(method, url);
    if let Some(k) = key {
        req = req.set("Authorization", &format!("Bearer {k}"));
    }
    let r = if body.is_null() {
        req.call()
    } else {
        req.send_json(body.clone())
    };
    let r = match r {
        Ok(r) => r,
        Err(ureq::Error::Status(_, r)) => r,
        Err(e) => panic!("transport error: {e}"),
    };
    let status = r.status();
    let text = r.into_string().unwrap();
    let body = if text.is_empty() {
        Value::Null
    } else {
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"))
    };
    (status, body)
}

fn get(url: &str) -> (u16, Value) {
    send("GET", url, None, &Value::Null)
}

fn put(s: &Server, id: &str, report: &Value) -> (u16, Value) {
    send("PUT", &s.url(&format!("/v1/fleet/{id}")), Some(KEY), report)
}

fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

/// 6 km north of the EGNX 09/27 aiming point at 1088 m AMSL, heading 000 (method §12).
fn report(time: Value) -> Value {
    json!({"lat": 52.884909, "lon": -1.328115, "alt_m": 1088.0, "heading_deg": 0.0,
           "aircraft": "c182", "time": time})
}

/// The names of a problem's invalid parameters.
fn invalid(p: &Value) -> Vec<String> {
    p["invalid_params"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|i| i["name"].as_str().unwrap().to_string())
        .collect()
}

/// Poll `GET /v1/fleet/{id}` until `done` holds of it (at most `within`).
fn wait_for(s: &Server, id: &str, within: Duration, done: impl Fn(&Value) -> bool) -> Value {
    let started = Instant::now();
    loop {
        let (status, v) = get(&s.url(&format!("/v1/fleet/{id}")));
        if status == 200 && done(&v) {
            return v;
        }
        assert!(started.elapsed() < within, "{id} never got there: {v}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Server-Sent Events read off a response body.
struct Events {
    lines: BufReader<Box<dyn Read + Send + Sync>>,
}

impl Events {
    fn open(s: &Server) -> Events {
        let agent = ureq::AgentBuilder::new()
            .timeout_read(Duration::from_secs(30))
            .build();
        let r = agent.get(&s.url("/v1/fleet/stream")).call().unwrap();
        assert_eq!(r.content_type(), "text/event-stream");
        Events {
            lines: BufReader::new(r.into_reader()),
        }
    }

    /// The next event: its name and JSON data (comments skipped).
    fn next(&mut self) -> (String, Value) {
        let (mut name, mut data) = (String::new(), String::new());
        loop {
            let mut line = String::new();
            assert!(self.lines.read_line(&mut line).unwrap() > 0, "stream ended");
            let line = line.trim_end_matches(['\r', '\n']);
            if line.is_empty() {
                if !data.is_empty() {
                    return (name, serde_json::from_str(&data).unwrap());
                }
            } else if let Some(v) = line.strip_prefix("event:") {
                name = v.trim().to_string();
            } else if let Some(v) = line.strip_prefix("data:") {
                data.push_str(v.trim_start());
            }
        }
    }
}

#[test]
fn a_reported_vehicle_gets_the_reach_of_the_same_get_reach_query() {
    let dir = tempfile::tempdir().unwrap();
    let s = Server::start(&dir, ConfigLayer::default(), None);
    let mut events = Events::open(&s);
    let (name, snapshot) = events.next();
    assert_eq!(
        (name.as_str(), snapshot["vehicles"].as_array().map(Vec::len)),
        ("snapshot", Some(0))
    );
    // A report a second old, in RFC 3339.
    let t = chrono_like_rfc3339(now_s() - 1.0);
    let mut r = report(json!(t));
    let (status, v) = put(&s, "G-ABCD", &r);
    assert_eq!(status, 201, "{v}");
    assert_eq!(v["id"], "G-ABCD");
    assert_eq!(v["stale"], false);
    assert!((v["age_s"].as_f64().unwrap() - 1.0).abs() < 1.0, "{v}");
    let (name, first) = events.next();
    assert_eq!((name.as_str(), &first["id"]), ("vehicle", &json!("G-ABCD")));
    // The reach arrives on the stream, computed for this report.
    let computed = loop {
        let (name, e) = events.next();
        assert_eq!(name, "vehicle");
        if !e["reach"].is_null() {
            break e;
        }
    };
    assert_eq!(computed["reach"]["current"], true, "{computed}");
    let direct =
        get(&s.url("/v1/reach?lat=52.884909&lon=-1.328115&alt_m=1088&heading_deg=0&aircraft=c182"))
            .1;
    let reach = &computed["reach"];
    assert_eq!(
        reach["best"], direct["sites"][0],
        "the best option is GET /v1/reach's"
    );
    assert_eq!(reach["options"], direct["sites"]);
    assert_eq!(
        reach["excess_m"],
        direct["sites"][0]["excess_after_margins_m"]
    );
    let reachable = direct["sites"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["reachable"] == true)
        .count();
    assert!(reachable >= 1);
    assert_eq!(reach["reachable"], reachable);
    assert_eq!(reach["solver"], "table");
    // The list has the summary without the options; one vehicle shows them.
    let (_, list) = get(&s.url("/v1/fleet"));
    assert_eq!(list["vehicles"].as_array().unwrap().len(), 1);
    assert_eq!(list["vehicles"][0]["reach"]["best"], direct["sites"][0]);
    assert!(list["vehicles"][0]["reach"]["options"].is_null());
    assert_eq!(list["stale_after_s"], 30.0);
    let (_, one) = get(&s.url("/v1/fleet/G-ABCD"));
    assert_eq!(one["reach"]["options"], direct["sites"]);
    assert_eq!(one["report"]["time"], json!(t));
    // A second report of the same vehicle is 200; a DELETE is 204 and is streamed.
    r["alt_m"] = json!(1000.0);
    assert_eq!(put(&s, "G-ABCD", &r).0, 200);
    assert_eq!(
        send(
            "DELETE",
            &s.url("/v1/fleet/G-ABCD"),
            Some(KEY),
            &Value::Null
        )
        .0,
        204
    );
    let removed = loop {
        let (name, e) = events.next();
        if name == "removed" {
            break e;
        }
    };
    assert_eq!(removed, json!({"id": "G-ABCD", "reason": "deleted"}));
    assert_eq!(get(&s.url("/v1/fleet/G-ABCD")).0, 404);
    assert_eq!(
        send(
            "DELETE",
            &s.url("/v1/fleet/G-ABCD"),
            Some(KEY),
            &Value::Null
        )
        .0,
        404
    );
}

/// `t_s` (Unix seconds) as RFC 3339 UTC with milliseconds, computed by hand (the civil-from-days
/// algorithm of H. Hinnant), independent of the server's formatting.
fn chrono_like_rfc3339(t_s: f64) -> String {
    let ms = (t_s * 1000.0).round() as i64;
    let (days, ms_of_day) = (ms.div_euclid(86_400_000), ms.rem_euclid(86_400_000));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let (h, min, sec, milli) = (
        ms_of_day / 3_600_000,
        ms_of_day / 60_000 % 60,
        ms_of_day / 1000 % 60,
        ms_of_day % 1000,
    );
    format!("{y:04}-{m:02}-{d:02}T{h:02}:{min:02}:{sec:02}.{milli:03}Z")
}

#[test]
fn the_hand_made_rfc3339_matches_known_dates() {
    assert_eq!(chrono_like_rfc3339(0.0), "1970-01-01T00:00:00.000Z");
    // `date -u -d @1797519845.25 +%FT%T.%3NZ`
    assert_eq!(
        chrono_like_rfc3339(1_797_519_845.25),
        "2026-12-17T15:04:05.250Z"
    );
}

#[test]
fn bad_reports_are_problems_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let layer = ConfigLayer {
        fleet_max_vehicles: Some(2),
        ..ConfigLayer::default()
    };
    let s = Server::start(&dir, layer, None);
    let ok = report(json!(now_s()));
    let url = s.url("/v1/fleet/v1");
    assert_eq!(send("PUT", &url, None, &ok).0, 401);
    assert_eq!(send("PUT", &url, Some("nope"), &ok).0, 403);
    let check = |id: &str, body: &Value, status: u16, field: &str| {
        let (got, p) = put(&s, id, body);
        assert_eq!(got, status, "{id} {body}: {p}");
        assert!(p["type"].is_string() && p["status"] == status, "{p}");
        assert!(
            invalid(&p).iter().any(|n| n == field)
                || p["detail"].as_str().unwrap_or("").contains(field),
            "{field} not named: {p}"
        );
    };
    check(&"x".repeat(65), &ok, 422, "vehicle_id");
    check("a%20b", &ok, 422, "vehicle_id");
    let with = |k: &str, v: Value| {
        let mut r = ok.clone();
        r[k] = v;
        r
    };
    check("v1", &with("aircraft", json!("b747")), 422, "aircraft");
    check("v1", &with("lat", json!(91.0)), 422, "lat");
    check(
        "v1",
        &with("heading_deg", json!("north")),
        422,
        "heading_deg",
    );
    check("v1", &with("wind", json!("270/99kt")), 422, "wind");
    check("v1", &with("wind_case", json!("nosuch")), 422, "wind_case");
    check(
        "v1",
        &with("glide_eas_mps", json!(25.0)),
        422,
        "glide_eas_mps",
    );
    check(
        "v1",
        &with("turn_eas_mps", json!(35.0)),
        422,
        "turn_eas_mps",
    );
    check("v1", &with("colour", json!("red")), 422, "colour");
    let mut no_lat = ok.clone();
    no_lat.as_object_mut().unwrap().remove("lat");
    check("v1", &no_lat, 422, "lat");
    check("v1", &with("time", json!("yesterday")), 400, "time");
    check("v1", &with("time", json!(now_s() - 400.0)), 422, "time");
    check("v1", &with("time", json!(now_s() + 60.0)), 422, "time");
    // Nothing refused was taken.
    assert_eq!(get(&s.url("/v1/fleet")).1["vehicles"], json!([]));
    // Reports only go forward in time; the fleet is bounded.
    let t = now_s();
    assert_eq!(put(&s, "v1", &with("time", json!(t))).0, 201);
    let (status, p) = put(&s, "v1", &with("time", json!(t - 5.0)));
    assert_eq!(status, 409, "{p}");
    assert_eq!(put(&s, "v2", &ok).0, 201);
    let (status, p) = put(&s, "v3", &ok);
    assert_eq!(status, 409, "{p}");
    assert!(p["detail"].as_str().unwrap().contains("2 vehicles"), "{p}");
    assert_eq!(get(&s.url(&format!("/v1/fleet/{}", "x".repeat(65)))).0, 422);
}

#[test]
fn a_position_below_the_terrain_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = Server::start(&dir, ConfigLayer::default(), Some("data/dem/reachmap.vrt"));
    let mut r = report(json!(now_s()));
    // The ground near EGNX is about 90 m AMSL.
    r["alt_m"] = json!(20.0);
    let (status, p) = put(&s, "low", &r);
    assert_eq!(status, 422, "{p}");
    assert_eq!(invalid(&p), ["alt_m"], "{p}");
    r["alt_m"] = json!(1088.0);
    assert_eq!(put(&s, "low", &r).0, 201);
}

#[test]
fn reports_are_rate_limited_per_vehicle_and_the_latest_is_computed() {
    let dir = tempfile::tempdir().unwrap();
    let layer = ConfigLayer {
        fleet_min_interval_ms: Some(1500),
        ..ConfigLayer::default()
    };
    let s = Server::start(&dir, layer, None);
    let mut events = Events::open(&s);
    events.next();
    let t0 = now_s();
    for i in 0..10 {
        let mut r = report(json!(t0 + f64::from(i) * 0.01));
        r["alt_m"] = json!(1088.0 - f64::from(i) * 10.0);
        assert!(put(&s, "busy", &r).0 < 300);
    }
    let last = wait_for(&s, "busy", Duration::from_secs(30), |v| {
        v["reach"]["current"] == true
    });
    assert_eq!(last["report"]["alt_m"], 998.0);
    // Ten reports, two computations: the first at once, the second for the latest report.
    let mut computed = std::collections::BTreeSet::new();
    loop {
        let (name, e) = events.next();
        assert_eq!(name, "vehicle");
        if let Some(at) = e["reach"]["computed_at"].as_str() {
            computed.insert(at.to_string());
        }
        if e["reach"]["current"] == true && e["report"]["alt_m"] == 998.0 {
            break;
        }
    }
    assert_eq!(computed.len(), 2, "{computed:?}");
    let at: Vec<f64> = computed.iter().map(|c| parse_rfc3339_s(c)).collect();
    assert!(at[1] - at[0] >= 1.5 - 0.01, "{at:?}");
}

/// Seconds of the day of an RFC 3339 UTC time (enough to compare two close ones).
fn parse_rfc3339_s(t: &str) -> f64 {
    let clock = &t[11..t.len() - 1];
    let parts: Vec<f64> = clock.split(':').map(|p| p.parse().unwrap()).collect();
    parts[0] * 3600.0 + parts[1] * 60.0 + parts[2]
}

#[test]
fn a_silent_vehicle_turns_stale_then_is_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let layer = ConfigLayer {
        fleet_stale_s: Some(1),
        fleet_drop_s: Some(3),
        ..ConfigLayer::default()
    };
    let s = Server::start(&dir, layer, None);
    let mut events = Events::open(&s);
    events.next();
    let t0 = now_s();
    assert_eq!(put(&s, "quiet", &report(json!(t0))).0, 201);
    let stale = loop {
        let (name, e) = events.next();
        assert_eq!(name, "vehicle", "{e}");
        if e["stale"] == true {
            break e;
        }
    };
    let age = stale["age_s"].as_f64().unwrap();
    assert!((1.0..2.5).contains(&age), "{stale}");
    assert_eq!(get(&s.url("/v1/fleet/quiet")).1["stale"], true);
    let removed = loop {
        let (name, e) = events.next();
        if name == "removed" {
            break e;
        }
    };
    assert_eq!(removed, json!({"id": "quiet", "reason": "dropped"}));
    assert!(now_s() - t0 >= 3.0);
    assert_eq!(get(&s.url("/v1/fleet/quiet")).0, 404);
}

#[test]
fn a_client_that_reads_too_slowly_is_told_what_it_missed_and_never_blocks_the_server() {
    let dir = tempfile::tempdir().unwrap();
    let s = Server::start(&dir, ConfigLayer::default(), None);
    // This client reads nothing while the fleet reports: its socket buffers fill, then the
    // broadcast runs past it.
    let mut slow = Events::open(&s);
    let started = Instant::now();
    let t0 = now_s();
    let reports = 3 * http::fleet_hub::STREAM_BUFFER;
    let mut slowest = Duration::ZERO;
    for i in 0..reports {
        let mut r = report(json!(t0 + i as f64 * 1e-3));
        r["heading_deg"] = json!(i % 360);
        let one = Instant::now();
        assert!(put(&s, &format!("v{}", i % 50), &r).0 < 300);
        slowest = slowest.max(one.elapsed());
    }
    // The server kept answering at its own pace (a blocked send would have stopped it).
    assert!(slowest < Duration::from_secs(5), "{slowest:?}");
    assert!(started.elapsed() < Duration::from_secs(120));
    let (name, _) = slow.next();
    assert_eq!(name, "snapshot");
    let mut missed = 0;
    let mut seen = 0;
    while seen < reports {
        let (name, e) = slow.next();
        match name.as_str() {
            "lagged" => {
                missed += e["missed"].as_u64().unwrap();
                break;
            }
            _ => seen += 1,
        }
    }
    assert!(missed > 0, "no lag reported after {seen} events");
    assert_eq!(s.state.fleet.len(), 50);
}

/// The number a displayed length or speed starts with ("12,704 ft" → 12704).
fn shown(text: &str) -> f64 {
    let number: String = text
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, ',' | '.' | '-'))
        .filter(|c| *c != ',')
        .collect();
    number
        .parse()
        .unwrap_or_else(|_| panic!("no number in {text:?}"))
}

/// Least share of the map's pixels the hillshade changes.
const HILLSHADE_MIN: f64 = 0.1;

#[test]
fn the_dashboard_shows_the_fleet_in_headless_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("catalogue.db");
    let sites = concat!(env!("CARGO_MANIFEST_DIR"), "/data/sites/ema.geojson");
    let import = std::process::Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args(["import", "geojson", sites, "--db"])
        .arg(&db)
        .output()
        .unwrap();
    assert!(
        import.status.success(),
        "{}",
        String::from_utf8_lossy(&import.stderr)
    );
    let s = Server::start_empty(&dir, ConfigLayer::default(), Some("data/dem/reachmap.vrt"));
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/browser/dashboard.mjs");
    // REACHMAP_SCREENSHOTS=DIR also writes the README's screenshots there.
    let out = std::process::Command::new("node")
        .arg(script)
        .arg(&s.base)
        .arg(KEY)
        .args(std::env::var_os("REACHMAP_SCREENSHOTS"))
        .output()
        .unwrap_or_else(|e| panic!("node: {e} (run scripts/setup.sh)"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: Value = serde_json::from_str(stdout.lines().last().unwrap_or("")).unwrap();
    assert_eq!(r["errors"], json!([]), "{r}");
    // Each layer changes the picture: the tiles most of it, the five runways some dozens of
    // pixels, the land (under everything) most of it.
    let share = |layer: &str| {
        let p = &r["pixels"][layer];
        (
            p["differing"].as_f64().unwrap(),
            p["pixels"].as_f64().unwrap(),
        )
    };
    let (tiles, n) = share("tiles");
    assert!(tiles > 0.3 * n, "{r}");
    let (sites, _) = share("sites");
    assert!(sites > 30.0, "{r}");
    let (base, n) = share("base");
    assert!(base > 0.3 * n, "{r}");
    // The server has a DEM: the page found its terrain tiles, and their hillshade shades the
    // Cumberland Mountains (about a quarter of the pixels at zoom 10).
    assert_eq!(r["terrain"], true, "{r}");
    let (hillshade, n) = share("hillshade");
    assert!(hillshade > HILLSHADE_MIN * n, "{r}");
    assert!(r["appear_ms"].as_f64().unwrap() < 2000.0, "{r}");
    // The best option after a click is GET /v1/reach's for the same state.
    let q = &r["query"];
    let direct = get(&s.url(&format!(
        "/v1/reach?lat={}&lon={}&alt_m={}&heading_deg={}&aircraft={}&eas_mps={}",
        q["lat"], q["lon"], q["alt_m"], q["heading_deg"], "c182", q["eas_mps"]
    )))
    .1;
    let best = &direct["sites"][0];
    assert_eq!(r["best"]["site_id"], best["site_id"], "{r}");
    assert_eq!(
        r["best"]["landing_heading_deg"],
        best["landing_heading_deg"]
    );
    let excess = best["excess_after_margins_m"].as_f64().unwrap();
    assert_eq!(r["best"]["excess_m"].as_f64(), Some(excess));
    // The unit toggles change the numbers shown: m to ft, m/s to kt.
    let text = |k: &str| r[k].as_str().unwrap().to_string();
    assert_eq!(
        shown(r["best"]["excess_text"].as_str().unwrap()),
        excess.round()
    );
    assert!(r["best"]["excess_text"].as_str().unwrap().ends_with(" m"));
    assert_eq!(shown(&text("excess_text_ft")), (excess / 0.3048).round());
    assert!(text("excess_text_ft").ends_with(" ft"), "{r}");
    assert_eq!(text("list_excess_ft"), text("excess_text_ft"));
    assert_eq!(r["best"]["speed_text"], "55.0 m/s");
    assert_eq!(
        shown(&text("speed_text_kt")),
        (55.0_f64 / (1852.0 / 3600.0)).round()
    );
    // A vehicle whose report is older than the stale age is greyed; a current one is not.
    assert!(
        r["stale"]["class"].as_str().unwrap().contains("stale"),
        "{r}"
    );
    assert!(
        r["stale"]["opacity"]
            .as_str()
            .unwrap()
            .parse::<f64>()
            .unwrap()
            < 1.0
    );
    assert!(!r["fresh_class"].as_str().unwrap().contains("stale"));
    // The URL keeps the view: the selected vehicle and the units.
    let hash = text("hash");
    assert!(
        hash.contains("v=G-TEST") && hash.contains("len=ft") && hash.contains("map="),
        "{hash}"
    );
}

#[test]
fn the_dashboard_and_its_files_are_served_from_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let s = Server::start_empty(&dir, ConfigLayer::default(), None);
    let page = ureq::get(&s.url("/")).call().unwrap();
    assert!(page.content_type().starts_with("text/html"));
    let html = page.into_string().unwrap();
    // Every file the page names is served; nothing comes from another origin.
    for name in ["maplibre-gl.css", "app.css", "app.js"] {
        assert!(html.contains(&format!("/web/{name}")), "{name}");
    }
    assert!(!html.contains("http://") && !html.contains("https://"));
    for (name, media) in [
        ("app.js", "text/javascript"),
        ("maplibre-gl.mjs", "text/javascript"),
        ("maplibre-gl-worker.mjs", "text/javascript"),
        ("countries-50m.geojson", "application/geo+json"),
        ("maplibre-gl-LICENSE.txt", "text/plain"),
    ] {
        let r = ureq::get(&s.url(&format!("/web/{name}"))).call().unwrap();
        assert_eq!(r.status(), 200);
        assert_eq!(r.content_type(), media, "{name}");
    }
    let countries: Value = ureq::get(&s.url("/web/countries-50m.geojson"))
        .call()
        .unwrap()
        .into_json()
        .unwrap();
    let names: Vec<&str> = countries["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["properties"]["name"].as_str())
        .collect();
    assert!(
        names.contains(&"United Kingdom") && names.len() > 200,
        "{}",
        names.len()
    );
    assert_eq!(get(&s.url("/web/nosuch.js")).0, 404);
}

/// The RGB bytes of a PNG body and its side in pixels.
fn png_rgb(bytes: &[u8]) -> (Vec<u8>, u32, png::ColorType) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (buf, info.width, info.color_type)
}

#[test]
fn the_terrain_tiles_of_the_dem_are_served_with_validators_and_only_with_a_dem() {
    let dir = tempfile::tempdir().unwrap();
    let s = Server::start(&dir, ConfigLayer::default(), Some("data/dem/reachmap.vrt"));
    let (status, doc) = get(&s.url("/v1/terrain/tilejson.json"));
    assert_eq!(status, 200, "{doc}");
    assert_eq!(doc["encoding"], "terrarium");
    assert_eq!(
        doc["tiles"][0],
        s.url("/v1/terrain/{z}/{x}/{y}.terrarium.png")
    );
    // The shipped mosaic's 3″ lattice: zooms 9 (3.3 DEM pixels per tile pixel) to 11.
    assert_eq!(
        (doc["minzoom"].as_u64(), doc["maxzoom"].as_u64()),
        (Some(9), Some(11))
    );
    // The zoom-9 tile of EGNX: opaque ground about 90 m AMSL around the airfield.
    let tile = s.url("/v1/terrain/9/254/169.terrarium.png");
    let r = ureq::get(&tile).call().unwrap();
    assert_eq!(r.content_type(), "image/png");
    let etag = r.header("etag").unwrap().to_string();
    assert!(r.header("cache-control").unwrap().contains("max-age"));
    let mut body = Vec::new();
    r.into_reader().read_to_end(&mut body).unwrap();
    let (rgb, width, colour) = png_rgb(&body);
    assert_eq!((width, colour), (256, png::ColorType::Rgb));
    let decode = |i: usize| {
        f64::from(rgb[i]) * 256.0 + f64::from(rgb[i + 1]) + f64::from(rgb[i + 2]) / 256.0 - 32768.0
    };
    let heights: Vec<f64> = (0..rgb.len()).step_by(3).map(decode).collect();
    let (lo, hi) = heights
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| {
            (a.min(h), b.max(h))
        });
    assert!(lo > -10.0 && hi < 400.0 && hi - lo > 20.0, "{lo} … {hi}");
    let again = ureq::get(&tile).set("If-None-Match", &etag).call().unwrap();
    assert_eq!(again.status(), 304);
    let big = ureq::get(&s.url("/v1/terrain/9/254/169@2x.terrarium.png"))
        .call()
        .unwrap();
    let mut body = Vec::new();
    big.into_reader().read_to_end(&mut body).unwrap();
    assert_eq!(png_rgb(&body).1, 512);
    // Mid-Atlantic (the world DEM's oceans are nodata): every pixel the transparent key.
    let r = ureq::get(&s.url("/v1/terrain/9/199/213.terrarium.png"))
        .call()
        .unwrap();
    let mut body = Vec::new();
    r.into_reader().read_to_end(&mut body).unwrap();
    assert!(png_rgb(&body).0.iter().all(|&b| b == 0));
    // Below the minimum zoom: 404 (clients do not ask); not a terrain tile: 400 naming `y`.
    let (status, p) = get(&s.url("/v1/terrain/8/127/84.terrarium.png"));
    assert_eq!(status, 404, "{p}");
    let (status, p) = get(&s.url("/v1/terrain/9/254/169.png"));
    assert_eq!((status, invalid(&p)), (400, vec!["y".to_string()]), "{p}");
    // A server without a DEM has no terrain: 404 problems (one server at a time).
    drop(s);
    let flat_dir = tempfile::tempdir().unwrap();
    let flat = Server::start(&flat_dir, ConfigLayer::default(), None);
    for path in [
        "/v1/terrain/tilejson.json",
        "/v1/terrain/9/254/169.terrarium.png",
    ] {
        let r = match ureq::get(&flat.url(path)).call() {
            Err(ureq::Error::Status(_, r)) => r,
            other => panic!("{path}: {other:?}"),
        };
        assert_eq!(r.status(), 404, "{path}");
        assert_eq!(r.content_type(), "application/problem+json");
    }
}

/// A vehicle whose autopilot glides at a set speed reports it: its reach is `GET /v1/reach`'s at
/// that speed, and the fleet's views say which glide speed each vehicle's answers use.
#[test]
fn the_fleet_states_the_glide_speed_each_vehicles_answer_is_flown_at() {
    let dir = tempfile::tempdir().unwrap();
    let s = Server::start(&dir, ConfigLayer::default(), None);
    let mut fast = report(json!(now_s()));
    fast["glide_eas_mps"] = json!(52.0);
    assert_eq!(put(&s, "FAST", &fast).0, 201);
    assert_eq!(put(&s, "PLAIN", &report(json!(now_s()))).0, 201);
    let reached = |v: &Value| v["reach"]["current"] == true;
    let fast = wait_for(&s, "FAST", Duration::from_secs(60), reached);
    let plain = wait_for(&s, "PLAIN", Duration::from_secs(60), reached);
    assert_eq!(fast["report"]["glide_eas_mps"], 52.0, "{fast}");
    let q = "/v1/reach?lat=52.884909&lon=-1.328115&alt_m=1088&heading_deg=0&aircraft=c182";
    let direct = get(&s.url(&format!("{q}&glide_eas_mps=52"))).1;
    assert_eq!(fast["reach"]["options"], direct["sites"], "{fast}");
    assert_eq!(fast["reach"]["glide_policy"], "fixed");
    assert_eq!(fast["reach"]["glide_eas_mps"], 52.0);
    assert_eq!(
        fast["reach"]["turn_eas_mps"],
        direct["query"]["turn_eas_mps"]
    );
    // Without one, the speed to fly: no fixed speed, the constant-lift turn V_io·2^{1/4}.
    assert_eq!(plain["reach"]["glide_policy"], "speed_to_fly", "{plain}");
    assert!(plain["reach"].get("glide_eas_mps").is_none(), "{plain}");
    assert_eq!(
        plain["reach"]["turn_eas_mps"],
        get(&s.url(q)).1["query"]["turn_eas_mps"]
    );
    // The list states them as well.
    let (_, list) = get(&s.url("/v1/fleet"));
    let by_id = |id: &str| {
        list["vehicles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v["id"] == id)
            .unwrap()["reach"]
            .clone()
    };
    assert_eq!(by_id("FAST")["glide_eas_mps"], 52.0);
    assert_eq!(by_id("PLAIN")["glide_policy"], "speed_to_fly");
}
