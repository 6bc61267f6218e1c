//! Replicas on one PostgreSQL database (`http::replica`): two service states, each with its
//! follower thread, see each other's writes (the catalogue, and the tiles drawn from it); a
//! replica whose database goes away is not ready, keeps answering from memory, and catches up
//! when it comes back, without a restart.

#[path = "support/postgres.rs"]
mod pg;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::Request;
use axum::Router;
use reachmap::catalogue::site::{ends_from_centre, Directions};
use reachmap::catalogue::wind_case_store::{KnotRecord, WindCaseRecord};
use reachmap::catalogue::{Database, Elevation, Site, SiteKind, SurfaceClass};
use reachmap::config::ConfigLayer;
use reachmap::geodesy::LatLon;
use reachmap::http::replica::spawn_follower;
use reachmap::http::state::AppState;
use reachmap::tiles::grid::xyz::TileId;
use serde_json::json;
use tower::ServiceExt;

/// The write key of every replica here.
const KEY: &str = "replica-test-key";

fn strip(source_id: &str, lat: f64) -> Site {
    Site {
        id: Site::make_id("test", source_id),
        name: format!("strip {source_id}"),
        source: "test".into(),
        source_id: source_id.into(),
        kind: SiteKind::Field,
        ends: ends_from_centre(
            LatLon::new(lat, -1.1),
            0.5,
            600.0,
            ["A".into(), "B".into()],
            Elevation::catalogue(Some(40.0)),
        ),
        length_m: Some(600.0),
        width_m: None,
        surface: SurfaceClass::Grass,
        surface_raw: None,
        lighted: false,
        closed: false,
        directions: Directions::Both,
        approximate: true,
        polygon: None,
    }
}

/// A replica's state on `url`, polling every 200 ms, writes allowed with [`KEY`], its follower
/// started.
fn replica(url: &str) -> Arc<AppState> {
    let cfg = ConfigLayer {
        db_path: Some(PathBuf::from(url)),
        db_poll_ms: Some(200),
        api_key: Some(KEY.into()),
        ..ConfigLayer::default()
    }
    .resolve()
    .unwrap();
    let state = Arc::new(AppState::new(cfg));
    spawn_follower(state.clone()).unwrap();
    state
}

/// Wait up to `limit` for `done`; how long it took, or `None`.
fn within(limit: Duration, done: impl Fn() -> bool) -> Option<Duration> {
    let started = Instant::now();
    while started.elapsed() < limit {
        if done() {
            return Some(started.elapsed());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

#[test]
fn a_write_through_one_replica_reaches_the_other_within_a_second_with_the_same_generation() {
    let url = pg::fresh_database();
    let db = Database::Postgres(url.clone());
    let mut store = db.open().unwrap();
    assert!(store.create(&strip("0", 52.0)).unwrap());
    let (a, b) = (replica(&url), replica(&url));
    let second = Duration::from_secs(1);
    let minute = Duration::from_secs(60);
    within(minute, || {
        a.replica.ready() && b.replica.ready() && a.is_ready() && b.is_ready()
    })
    .expect("both load");
    assert_eq!(b.catalogue().index.len(), 1);
    for i in 1..=10 {
        // The write another replica makes: the database write, then its own catch-up.
        let site = strip(&i.to_string(), 52.0 + f64::from(i) * 0.01);
        assert!(store.create(&site).unwrap());
        reachmap::http::replica::catch_up(&a, &mut *store).unwrap();
        assert!(
            a.catalogue().get(&site.id).is_some(),
            "A answers with its own write"
        );
        within(second, || b.catalogue().get(&site.id).is_some())
            .unwrap_or_else(|| panic!("write {i} not on B within 1 s"));
        assert_eq!(b.catalogue().generation(), a.catalogue().generation());
        assert_eq!(b.catalogue().generation(), store.generation().unwrap());
    }
    assert!(store.delete("test:3").unwrap());
    within(second, || b.catalogue().get("test:3").is_none()).expect("a delete reaches B");
    let case = WindCaseRecord {
        id: "w".into(),
        description: "shared".into(),
        knots: vec![KnotRecord {
            alt_m: 0.0,
            from_deg: 270.0,
            speed_mps: 5.0,
        }],
    };
    store.insert_wind_case(&case, 10).unwrap();
    within(second, || b.wind_cases().contains_key("w")).expect("a wind case reaches B");
    assert!(store.delete_wind_case("w").unwrap());
    within(second, || !b.wind_cases().contains_key("w")).expect("its delete too");
    assert_eq!(b.replica.seen(), store.generation().unwrap());
}

/// One request to `app` (with the write key when it has a body): its status and body bytes.
fn call(
    rt: &tokio::runtime::Runtime,
    app: &Router,
    method: &str,
    uri: &str,
    body: Option<serde_json::Value>,
) -> (u16, Vec<u8>) {
    let request = Request::builder().method(method).uri(uri);
    let request = match body {
        Some(v) => request
            .header("content-type", "application/json")
            .header("authorization", format!("Bearer {KEY}"))
            .body(Body::from(v.to_string())),
        None => request.body(Body::empty()),
    }
    .unwrap();
    rt.block_on(async {
        let response = app.clone().oneshot(request).await.unwrap();
        let status = response.status().as_u16();
        let bytes = axum::body::to_bytes(response.into_body(), usize::MAX)
            .await
            .unwrap();
        (status, bytes.to_vec())
    })
}

/// The status and ETag of `GET uri`: a tile's ETag is of its pixels (its bytes change once when
/// it is re-encoded smaller in the background, its pixels and ETag do not).
fn etag(rt: &tokio::runtime::Runtime, app: &Router, uri: &str) -> (u16, String) {
    let request = Request::builder().uri(uri).body(Body::empty()).unwrap();
    rt.block_on(async {
        let response = app.clone().oneshot(request).await.unwrap();
        let tag = response.headers().get("etag").and_then(|v| v.to_str().ok());
        (response.status().as_u16(), tag.unwrap_or("").to_string())
    })
}

#[test]
fn a_tile_over_a_site_put_through_one_replica_changes_on_the_other_within_a_second() {
    let url = pg::fresh_database();
    let db = Database::Postgres(url.clone());
    assert!(db.open().unwrap().create(&strip("0", 52.0)).unwrap());
    let (a, b) = (replica(&url), replica(&url));
    within(Duration::from_secs(60), || {
        a.replica.ready() && b.replica.ready() && a.is_ready() && b.is_ready()
    })
    .expect("both load");
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let (app_a, app_b) = (
        reachmap::http::app(a.clone()),
        reachmap::http::app(b.clone()),
    );
    // A new runway 2.2 km north of the only site: the z11 tile over it holds its reach cone.
    let (lat, lon) = (52.02, -1.1);
    let id = TileId::containing(LatLon::new(lat, lon), 11).unwrap();
    let tile = format!("/v1/tiles/c182/calm/{}/{}/{}.png", id.z, id.x, id.y);
    let before = etag(&rt, &app_b, &tile);
    assert_eq!(before.0, 200, "the tile has data before the write");
    let d = 0.0045;
    let put = call(
        &rt,
        &app_a,
        "PUT",
        "/v1/sites/api:north",
        Some(
            json!({"source_id": "north", "name": "north strip", "kind": "runway",
            "surface": "paved",
            "ends": [{"ident": "09", "lat_deg": lat, "lon_deg": lon - d, "elevation_m": 40.0},
                     {"ident": "27", "lat_deg": lat, "lon_deg": lon + d, "elevation_m": 40.0}]}),
        ),
    );
    assert_eq!(put.0, 201, "{}", String::from_utf8_lossy(&put.1));
    let changed = || {
        let now = etag(&rt, &app_b, &tile);
        now.0 == 200 && now.1 != before.1
    };
    within(Duration::from_secs(1), changed).expect("B's tile over the new site within 1 s");
    assert_eq!(
        etag(&rt, &app_b, &tile),
        etag(&rt, &app_a, &tile),
        "both replicas draw the tile of one generation alike"
    );
}

#[test]
fn a_replica_whose_database_goes_away_is_not_ready_keeps_its_catalogue_and_catches_up_when_it_is_back(
) {
    // A server of its own, to stop and start.
    let dir = tempfile::Builder::new()
        .prefix("reachmap-pg-away")
        .tempdir()
        .unwrap();
    let data = dir.path().join("data");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/pg.sh");
    let pg = |args: &[&str]| {
        let out = std::process::Command::new(script)
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap().trim().to_string()
    };
    let data_s = data.to_str().unwrap();
    let url = pg(&["start", data_s, &port.to_string()]);
    struct Stop<'a>(&'a dyn Fn());
    impl Drop for Stop<'_> {
        fn drop(&mut self) {
            (self.0)()
        }
    }
    let stop = || {
        let _ = std::process::Command::new(script)
            .args(["stop", data_s])
            .output();
    };
    let _stop_at_end = Stop(&stop);

    let db = Database::Postgres(url.clone());
    assert!(db.open().unwrap().create(&strip("1", 52.0)).unwrap());
    let b = replica(&url);
    let ten = Duration::from_secs(10);
    within(Duration::from_secs(60), || {
        b.is_ready() && b.replica.ready()
    })
    .expect("loads");

    pg(&["stop", data_s]);
    within(ten, || !b.replica.ready()).expect("not ready while the database is away");
    assert!(b.is_ready(), "still answers reads");
    assert!(
        b.catalogue().get("test:1").is_some(),
        "from the catalogue it had"
    );
    let err = db.open().err().expect("no database");
    assert!(err.to_string().contains("cannot connect"), "{err}");

    pg(&["start", data_s, &port.to_string()]);
    // A write B could not be told about: its poll finds it after the reconnect.
    assert!(db.open().unwrap().create(&strip("2", 52.1)).unwrap());
    let back = within(ten, || {
        b.replica.ready() && b.catalogue().get("test:2").is_some()
    })
    .expect("ready again and caught up, without a restart");
    assert!(back < ten);
}

#[test]
fn serve_refuses_a_wrong_postgres_password_with_exit_2_naming_the_reason_not_the_password() {
    let url = pg::server_url().replacen("reachmap:reachmap@", "reachmap:wrong-pw@", 1);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args(["serve", "--bind", "127.0.0.1:0", "--db", &url])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("password authentication failed"),
        "{stderr}"
    );
    assert!(!stderr.contains("wrong-pw"), "{stderr}");
}

/// The topology of scripts/replicas.sh in its short form: PostgreSQL, two `reachmap serve`
/// processes and nginx on loopback; writes through one seen by the other (reach answers and
/// tiles) within 1 s, a replica killed under load costs no client request and no acknowledged
/// write and is ready again within 5 s of its restart (its own requirements, checked by the
/// script, which fails otherwise).
#[test]
fn the_replica_topology_short_run_meets_its_requirements() {
    let out =
        std::process::Command::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/replicas.sh"))
            .args(["--quick", "--bin", env!("CARGO_BIN_EXE_reachmap")])
            .output()
            .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.matches("RESULT ").count(), 4, "{stdout}");
}
