//! `reachmap mavlink` against an independent MAVLink peer: `tests/mavlink/peer.py` (pymavlink,
//! installed into `.venv` by scripts/setup.sh) plays a Cessna 182 gliding toward East Midlands
//! over loopback UDP and answers the mission-upload protocol like an autopilot. The rally points
//! it receives must be `GET /v1/reach`'s top reachable options for the same state (the real
//! `reachmap serve` on the same catalogue); a wind change and a descent re-upload them, stale
//! telemetry stops uploads, the engine-failure flag of HIGH_LATENCY2 gets a STATUSTEXT within
//! one second, and malformed frames, an unknown system id, a vehicle with no aircraft mapping
//! and a dropped connection are logged and counted while the bridge keeps running; `--server`
//! puts the vehicle in that server's fleet view.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// The bridge's rally count in this test.
const RALLY: usize = 5;
/// The write key of the server whose fleet view the bridge pushes to.
const API_KEY: &str = "s3cret";
/// MAV_FRAME_GLOBAL_INT and MAV_CMD_NAV_RALLY_POINT, as the peer reports them.
const FRAME_GLOBAL_INT: i64 = 5;
const CMD_RALLY_POINT: i64 = 5100;
/// Longest wait for one upload in a debug build (the exact solver runs unoptimised).
const UPLOAD_WAIT: Duration = Duration::from_secs(90);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A child process killed when the test ends, however it ends.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Prints the bridge's log if the test fails (it is the place to look).
struct LogOnPanic(PathBuf);

impl Drop for LogOnPanic {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let log = std::fs::read_to_string(&self.0).unwrap_or_default();
            eprintln!("--- the bridge's log ---\n{log}");
        }
    }
}

fn reachmap() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_reachmap"));
    c.env("REACHMAP_DATA_DIR", root().join("data"))
        .env("RUST_LOG", "info");
    c
}

fn free_tcp_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn get(url: &str) -> Option<String> {
    ureq::get(url)
        .timeout(Duration::from_secs(30))
        .call()
        .ok()?
        .into_string()
        .ok()
}

fn wait_until<T>(what: &str, timeout: Duration, mut f: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// One vehicle state as the peer sends it (GLOBAL_POSITION_INT, VFR_HUD, WIND).
#[derive(Debug, Clone, Copy)]
struct State {
    lat_e7: i32,
    lon_e7: i32,
    alt_mm: i32,
    hdg_cdeg: u16,
    wind_from: f32,
    wind_speed: f32,
    airspeed: f32,
}

impl State {
    fn command(&self, sysid: u8, position: bool) -> Value {
        json!({
            "cmd": "state", "sysid": sysid, "lat_e7": self.lat_e7, "lon_e7": self.lon_e7,
            "alt_mm": self.alt_mm, "hdg_cdeg": self.hdg_cdeg, "wind_from": self.wind_from,
            "wind_speed": self.wind_speed, "airspeed": self.airspeed, "position": position,
        })
    }

    /// The same state as a `GET /v1/reach` query, in the units the messages carry.
    fn reach_query(&self) -> String {
        format!(
            "lat={}&lon={}&alt_m={}&heading_deg={}&aircraft=c182&wind={}/{}mps&eas_mps={}&limit={RALLY}",
            f64::from(self.lat_e7) * 1e-7,
            f64::from(self.lon_e7) * 1e-7,
            f64::from(self.alt_mm) / 1000.0,
            f64::from(self.hdg_cdeg) / 100.0,
            f64::from(self.wind_from),
            f64::from(self.wind_speed),
            f64::from(self.airspeed),
        )
    }
}

/// The rally points `/v1/reach` gives for `state`: its reachable top options' join points, as
/// MAVLink carries them (degE7, f32 metres AMSL).
fn expected(server: &str, state: &State) -> Vec<(i64, i64, f32)> {
    expected_with(server, state, "")
}

/// [`expected`] with `extra` appended to the query (e.g. `&glide_eas_mps=52`).
fn expected_with(server: &str, state: &State, extra: &str) -> Vec<(i64, i64, f32)> {
    let body =
        get(&format!("{server}/v1/reach?{}{extra}", state.reach_query())).expect("/v1/reach");
    let doc: Value = serde_json::from_str(&body).unwrap();
    doc["sites"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["reachable"] == true)
        .map(|s| {
            (
                (s["join_lat"].as_f64().unwrap() * 1e7).round() as i64,
                (s["join_lon"].as_f64().unwrap() * 1e7).round() as i64,
                s["join_alt_m"].as_f64().unwrap() as f32,
            )
        })
        .collect()
}

fn received(event: &Value) -> Vec<(i64, i64, f32)> {
    event["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            assert_eq!(p[3].as_i64(), Some(FRAME_GLOBAL_INT), "{p}");
            assert_eq!(p[4].as_i64(), Some(CMD_RALLY_POINT), "{p}");
            (
                p[0].as_i64().unwrap(),
                p[1].as_i64().unwrap(),
                p[2].as_f64().unwrap() as f32,
            )
        })
        .collect()
}

/// The pymavlink vehicle: commands in, events out.
struct Peer {
    _child: Killed,
    stdin: ChildStdin,
    events: Receiver<Value>,
}

impl Peer {
    fn start(udp_port: u16) -> Peer {
        let python = root().join(".venv/bin/python");
        let mut child = Command::new(&python)
            .arg(root().join("tests/mavlink/peer.py"))
            .arg("--udp")
            .arg(format!("127.0.0.1:{udp_port}"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{}: {e} (run scripts/setup.sh)", python.display()));
        let stdin = child.stdin.take().unwrap();
        let stdout = child.stdout.take().unwrap();
        let (tx, events) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { return };
                let v: Value = serde_json::from_str(&line).unwrap_or(json!({"bad": line}));
                if tx.send(v).is_err() {
                    return;
                }
            }
        });
        let mut peer = Peer {
            _child: Killed(child),
            stdin,
            events,
        };
        peer.next("ready", Duration::from_secs(30), |_| true);
        peer
    }

    fn send(&mut self, command: Value) {
        writeln!(self.stdin, "{command}").unwrap();
        self.stdin.flush().unwrap();
    }

    /// The next event named `name` that `pred` accepts, within `timeout`; the others are
    /// dropped.
    fn next(&mut self, name: &str, timeout: Duration, pred: impl Fn(&Value) -> bool) -> Value {
        self.until(name, timeout, pred).0
    }

    /// The next event named `name` that `pred` accepts, within `timeout`, and the events
    /// before it.
    fn until(
        &mut self,
        name: &str,
        timeout: Duration,
        pred: impl Fn(&Value) -> bool,
    ) -> (Value, Vec<Value>) {
        let deadline = Instant::now() + timeout;
        let mut before = Vec::new();
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.events.recv_timeout(left) {
                Ok(e) if e["event"] == name && pred(&e) => return (e, before),
                Ok(e) => before.push(e),
                Err(_) => panic!("no `{name}` event within {timeout:?}: {before:?}"),
            }
        }
    }

    /// Every event that arrives within `d`.
    fn during(&mut self, d: Duration) -> Vec<Value> {
        let deadline = Instant::now() + d;
        let mut out = Vec::new();
        while let Ok(e) = self
            .events
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
        {
            out.push(e);
        }
        out
    }

    /// Wait for the upload of `state`'s answer to vehicle 1, check it is `/v1/reach`'s and that
    /// a STATUSTEXT announced it.
    fn upload_of(&mut self, server: &str, state: &State) -> Vec<(i64, i64, f32)> {
        let want = expected(server, state);
        assert!(!want.is_empty(), "{state:?}: nothing reachable");
        let (event, before) = self.until("rally", UPLOAD_WAIT, |e| e["sysid"] == 1);
        assert_eq!(received(&event), want, "rally points for {state:?}");
        assert!(
            before.iter().any(|e| e["event"] == "statustext"
                && e["text"].as_str().unwrap().starts_with("Glide: ")),
            "no STATUSTEXT announced the change: {before:?}"
        );
        want
    }
}

/// The bridge's counters, `name{labels}` → value.
fn metrics(url: &str) -> BTreeMap<String, f64> {
    get(url)
        .expect("GET /metrics")
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| {
            let (k, v) = l.rsplit_once(' ')?;
            Some((k.to_string(), v.parse().ok()?))
        })
        .collect()
}

fn counter(m: &BTreeMap<String, f64>, key: &str) -> f64 {
    m.get(&format!("reachmap_mavlink_{key}"))
        .copied()
        .unwrap_or(0.0)
}

fn import_ema(db: &Path) {
    let out = reachmap()
        .args(["import", "csv"])
        .arg(root().join("data/sites/ema.csv"))
        .arg("--db")
        .arg(db)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn rally_points_are_the_reach_answer_and_bad_input_never_stops_the_bridge() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("catalogue.db");
    import_ema(&db);

    let http_port = free_tcp_port();
    let server = format!("http://127.0.0.1:{http_port}");
    let _serve = Killed(
        reachmap()
            .env("REACHMAP_API_KEY", API_KEY)
            .args(["serve", "--bind", &format!("127.0.0.1:{http_port}"), "--db"])
            .arg(&db)
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_until("serve /readyz", Duration::from_secs(120), || {
        get(&format!("{server}/readyz"))
    });

    let config = dir.path().join("vehicles.toml");
    std::fs::write(&config, "[vehicles]\n1 = \"c182\"\n").unwrap();
    let (udp_port, metrics_port) = (free_udp_port(), free_tcp_port());
    let log_path = dir.path().join("bridge.log");
    let mut bridge = Killed(
        reachmap()
            .args([
                "mavlink",
                "--connect",
                &format!("udpin:127.0.0.1:{udp_port}"),
            ])
            .arg("--config")
            .arg(&config)
            .arg("--db")
            .arg(&db)
            .args([
                "--rally",
                &RALLY.to_string(),
                "--rate-hz",
                "2",
                "--stale-s",
                "2",
            ])
            .args(["--metrics-bind", &format!("127.0.0.1:{metrics_port}")])
            .args(["--server", &server])
            .env("REACHMAP_API_KEY", API_KEY)
            .stderr(std::fs::File::create(&log_path).unwrap())
            .spawn()
            .unwrap(),
    );
    let _log = LogOnPanic(log_path.clone());
    let metrics_url = format!("http://127.0.0.1:{metrics_port}/metrics");
    wait_until("the bridge's /metrics", Duration::from_secs(60), || {
        get(&metrics_url)
    });
    let mut peer = Peer::start(udp_port);

    // 14 km north of the EGNX aiming point at 2000 m, heading 180, wind 270/5 m/s, 45 m/s EAS.
    let s1 = State {
        lat_e7: 529_570_000,
        lon_e7: -13_281_000,
        alt_mm: 2_000_000,
        hdg_cdeg: 18_000,
        wind_from: 270.0,
        wind_speed: 5.0,
        airspeed: 45.0,
    };
    peer.send(s1.command(1, true));
    let r1 = peer.upload_of(&server, &s1);
    // --server: the same state is in the server's fleet view as mavlink-1.
    let fleet: Value = wait_until("mavlink-1 in the fleet", Duration::from_secs(30), || {
        get(&format!("{server}/v1/fleet/mavlink-1")).and_then(|b| serde_json::from_str(&b).ok())
    });
    assert_eq!(
        fleet["report"]["lat"].as_f64(),
        Some(f64::from(s1.lat_e7) * 1e-7),
        "{fleet}"
    );
    assert_eq!(fleet["report"]["aircraft"], "c182", "{fleet}");

    // The same state for 3 s: no new upload (nothing changed).
    let quiet = peer.during(Duration::from_secs(3));
    assert!(
        !quiet.iter().any(|e| e["event"] == "count"),
        "re-uploaded without a change: {quiet:?}"
    );

    // The wind turns to 090/5: the ranked set changes and is uploaded again.
    let s2 = State {
        wind_from: 90.0,
        ..s1
    };
    peer.send(s2.command(1, true));
    let r2 = peer.upload_of(&server, &s2);
    assert_ne!(r1, r2);

    // Bad input: a vehicle with no aircraft mapping, malformed frames, an unknown system id.
    peer.send(s2.command(7, true));
    peer.send(json!({"cmd": "malformed"}));
    peer.send(json!({"cmd": "unknown_system", "sysid": 42}));

    // Stale telemetry: the position stops; once it is older than --stale-s the wind turns back
    // to 270 and nothing is uploaded.
    peer.send(s2.command(1, false));
    peer.during(Duration::from_secs(3));
    let s3 = s1;
    peer.send(s3.command(1, false));
    let stale = peer.during(Duration::from_secs(4));
    assert!(
        !stale
            .iter()
            .any(|e| e["event"] == "count" || e["event"] == "rally"),
        "uploaded from stale telemetry: {stale:?}"
    );
    assert!(
        !stale
            .iter()
            .any(|e| e["event"] == "count" && e["sysid"] == 7),
        "an unmapped vehicle got rally points"
    );
    let m = metrics(&metrics_url);
    assert!(
        counter(&m, "stale_inputs_total{input=\"position\"}") >= 1.0,
        "{m:?}"
    );

    // The position comes back: the answer for the wind now blowing is uploaded.
    peer.send(s3.command(1, true));
    let r3 = peer.upload_of(&server, &s3);
    assert_ne!(r2, r3);

    // HIGH_LATENCY2 with the engine-failure flag: a STATUSTEXT within one second.
    peer.send(json!({"cmd": "hl2", "sysid": 1, "engine": true}));
    let sent = peer.next("hl2_sent", Duration::from_secs(10), |_| true);
    let alarm = peer.next("statustext", Duration::from_secs(10), |e| {
        e["text"].as_str().unwrap().starts_with("ENGINE OUT")
    });
    let latency_s = alarm["t"].as_f64().unwrap() - sent["t"].as_f64().unwrap();
    eprintln!("engine-failure STATUSTEXT {latency_s:.3} s after HIGH_LATENCY2: {alarm}");
    assert!(latency_s < 1.0, "{latency_s} s");
    assert_eq!(alarm["severity"], 2, "MAV_SEVERITY_CRITICAL");

    // The connection drops for 4 s and comes back from another port; the bridge answers there.
    peer.send(json!({"cmd": "drop", "seconds": 4}));
    peer.next("reopened", Duration::from_secs(20), |_| true);
    let s4 = State {
        alt_mm: 1_500_000,
        ..s3
    };
    peer.send(s4.command(1, true));
    let r4 = peer.upload_of(&server, &s4);
    assert_ne!(r3, r4, "the descent changed the reachable set");

    let expected = [
        ("malformed_frames_total{reason=\"crc\"}", 1.0),
        ("malformed_frames_total{reason=\"garbage\"}", 1.0),
        ("malformed_frames_total{reason=\"truncated\"}", 1.0),
        ("unknown_system_total", 3.0),
        ("unmapped_vehicle_total", 1.0),
        ("link_down_total", 1.0),
        ("link_up_total", 2.0),
        ("rally_uploads_total{outcome=\"accepted\"}", 4.0),
        ("statustexts_total{occasion=\"engine_failed\"}", 1.0),
        ("fleet_pushes_total{outcome=\"ok\"}", 1.0),
    ];
    // The peer has the last upload once it sent its MISSION_ACK; the bridge counts the upload
    // when that ACK arrives, a moment later: read the counters until they are all there.
    let started = Instant::now();
    let m = loop {
        let m = metrics(&metrics_url);
        let all = expected.iter().all(|(key, n)| counter(&m, key) >= *n);
        if all || started.elapsed() > Duration::from_secs(10) {
            break m;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    for (key, at_least) in expected {
        assert!(counter(&m, key) >= at_least, "{key} < {at_least}: {m:?}");
    }
    assert!(
        bridge.0.try_wait().unwrap().is_none(),
        "the bridge exited on bad input"
    );
    peer.send(json!({"cmd": "quit"}));
    drop(bridge);
    let log = std::fs::read_to_string(&log_path).unwrap();
    for line in [
        "malformed MAVLink input dropped",
        "no aircraft profile",
        "has sent no vehicle HEARTBEAT",
        "link down",
        "no answer from missing or stale telemetry",
        "HIGH_LATENCY2 reports the engine failed",
        // The peer answers no PARAM_REQUEST_READ here: the profile's default is flown.
        "no PARAM_VALUE for the glide speed: the profile's default glide policy is flown",
    ] {
        assert!(log.contains(line), "the log lacks `{line}`:\n{log}");
    }
}

/// `reachmap serve` and `reachmap mavlink` (vehicle 1 = c182, pushed to the server's fleet view)
/// on the EMA catalogue in `dir`: the server's URL, the bridge's log and the two processes.
fn serve_and_bridge(dir: &Path) -> (String, PathBuf, Killed, Killed, u16) {
    let db = dir.join("catalogue.db");
    import_ema(&db);
    let http_port = free_tcp_port();
    let server = format!("http://127.0.0.1:{http_port}");
    let serve = Killed(
        reachmap()
            .env("REACHMAP_API_KEY", API_KEY)
            .args(["serve", "--bind", &format!("127.0.0.1:{http_port}"), "--db"])
            .arg(&db)
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_until("serve /readyz", Duration::from_secs(120), || {
        get(&format!("{server}/readyz"))
    });
    let udp_port = free_udp_port();
    let log_path = dir.join("bridge.log");
    let bridge = Killed(
        reachmap()
            .args([
                "mavlink",
                "--connect",
                &format!("udpin:127.0.0.1:{udp_port}"),
            ])
            .args(["--aircraft", "c182", "--db"])
            .arg(&db)
            .args(["--rally", &RALLY.to_string(), "--rate-hz", "2"])
            .args(["--server", &server])
            .env("REACHMAP_API_KEY", API_KEY)
            .stderr(std::fs::File::create(&log_path).unwrap())
            .spawn()
            .unwrap(),
    );
    (server, log_path, serve, bridge, udp_port)
}

#[test]
fn the_vehicles_configured_glide_speed_is_flown() {
    let dir = tempfile::tempdir().unwrap();
    let (server, log_path, _serve, _bridge, udp_port) = serve_and_bridge(dir.path());
    let _log = LogOnPanic(log_path.clone());
    let mut peer = Peer::start(udp_port);
    // The state of the first test, the engine-out script's glide speed set to 52 m/s (EAS, as
    // ArduPilot's airspeed parameters are): the rally points are /v1/reach's at
    // glide_eas_mps=52, which differ from the speed to fly's.
    let s1 = State {
        lat_e7: 529_570_000,
        lon_e7: -13_281_000,
        alt_mm: 2_000_000,
        hdg_cdeg: 18_000,
        wind_from: 270.0,
        wind_speed: 5.0,
        airspeed: 45.0,
    };
    let mut command = s1.command(1, true);
    command["params"] = json!({"ENGOUT_GLIDE_SPD": 52.0});
    peer.send(command);
    let read = peer.next("param_read", Duration::from_secs(30), |e| e["sysid"] == 1);
    assert_eq!(read["param_id"], "ENGOUT_GLIDE_SPD", "{read}");
    assert_eq!(read["answered"], true, "{read}");
    let want = expected_with(&server, &s1, "&glide_eas_mps=52");
    assert!(!want.is_empty(), "nothing reachable at 52 m/s");
    assert_ne!(want, expected(&server, &s1), "52 m/s changes nothing here");
    let event = peer.next("rally", UPLOAD_WAIT, |e| e["sysid"] == 1);
    assert_eq!(
        received(&event),
        want,
        "rally points at the vehicle's glide speed"
    );
    // The server's fleet view is told the glide speed too, and answers at it.
    let fleet: Value = wait_until(
        "mavlink-1 reached at 52 m/s",
        Duration::from_secs(30),
        || {
            get(&format!("{server}/v1/fleet/mavlink-1"))
                .and_then(|b| serde_json::from_str::<Value>(&b).ok())
                .filter(|v| v["reach"].is_object())
        },
    );
    assert_eq!(fleet["report"]["glide_eas_mps"], 52.0, "{fleet}");
    assert_eq!(fleet["reach"]["glide_policy"], "fixed", "{fleet}");
    assert_eq!(fleet["reach"]["glide_eas_mps"], 52.0, "{fleet}");
    peer.send(json!({"cmd": "quit"}));
    let log = std::fs::read_to_string(&log_path).unwrap();
    assert!(
        log.contains("the vehicle's configured glide speed is flown"),
        "{log}"
    );
}

#[test]
fn bad_flags_are_one_line_naming_the_flag() {
    for (args, needle) in [
        (
            vec!["--connect", "udp:1.2.3.4:5", "--aircraft", "c182"],
            "--connect",
        ),
        (
            vec!["--connect", "udpin:127.0.0.1:0", "--aircraft", "nope"],
            "--aircraft",
        ),
        (vec!["--connect", "udpin:127.0.0.1:0"], "--aircraft"),
        (
            vec![
                "--connect",
                "udpin:127.0.0.1:0",
                "--aircraft",
                "c182",
                "--rally",
                "0",
            ],
            "--rally",
        ),
        (
            vec![
                "--connect",
                "udpin:127.0.0.1:0",
                "--aircraft",
                "c182",
                "--stale-s",
                "nan",
            ],
            "--stale-s",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = reachmap()
            .arg("mavlink")
            .args(&args)
            .arg("--db")
            .arg(dir.path().join("c.db"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
}
