//! Golden outputs: the exact bytes the binary prints for a fixed set of CLI commands and HTTP
//! queries (reach, footprint, circuit, `/v1/reach`, `/v1/reach/height`, `/v1/footprint`, tiles).
//!
//! A change that moves code must leave every file under `tests/golden/` byte-identical. A change
//! that means to alter an answer regenerates them (`REACHMAP_BLESS=1 cargo test --test golden`)
//! in its own commit, and says why. Run-dependent fields (`computation_ms`, `computed_at`) are
//! removed before comparing.

use serde_json::Value;
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn data(rel: &str) -> String {
    root().join("data").join(rel).display().to_string()
}

fn reachmap() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_reachmap"));
    c.env("REACHMAP_DATA_DIR", data(""))
        .env_remove("REACHMAP_DB")
        .env_remove("REACHMAP_CONFIG")
        .env_remove("REACHMAP_BIND");
    c
}

/// Fields whose values depend on the run (timings, clocks), removed before comparing.
const VOLATILE: [&str; 3] = ["computation_ms", "computed_at", "elapsed_ms"];

fn scrub(v: &mut Value) {
    match v {
        Value::Object(map) => {
            for key in VOLATILE {
                map.remove(key);
            }
            map.values_mut().for_each(scrub);
        }
        Value::Array(items) => items.iter_mut().for_each(scrub),
        _ => {}
    }
}

/// Canonical bytes of a JSON document (volatile fields removed) or the raw bytes otherwise.
fn canonical(bytes: &[u8], json: bool) -> Vec<u8> {
    if !json {
        return bytes.to_vec();
    }
    let mut v: Value = serde_json::from_slice(bytes)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(bytes)));
    scrub(&mut v);
    let mut out = serde_json::to_vec_pretty(&v).expect("serialisable");
    out.push(b'\n');
    out
}

/// Compare `actual` against `tests/golden/<name>` (or write it when blessing); returns a
/// mismatch description instead of panicking, so every case is reported at once.
fn check(name: &str, actual: &[u8], json: bool, failures: &mut Vec<String>) {
    let path = root().join("tests/golden").join(name);
    let actual = canonical(actual, json);
    if std::env::var_os("REACHMAP_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &actual).unwrap();
        return;
    }
    match std::fs::read(&path) {
        Ok(expected) if expected == actual => {}
        Ok(expected) => failures.push(format!(
            "{name}: differs ({} bytes expected, {} bytes now); first difference at byte {}",
            expected.len(),
            actual.len(),
            expected
                .iter()
                .zip(&actual)
                .position(|(a, b)| a != b)
                .unwrap_or(expected.len().min(actual.len()))
        )),
        Err(e) => failures.push(format!("{name}: {e} (REACHMAP_BLESS=1 writes it)")),
    }
}

fn run_cli(args: &[&str]) -> Vec<u8> {
    let out = reachmap().args(args).output().expect("the binary runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

const EMA: [&str; 10] = [
    "--lat",
    "52.884909",
    "--lon",
    "-1.328115",
    "--alt",
    "1088",
    "--heading",
    "0",
    "--aircraft",
    "c182",
];

#[test]
fn cli_outputs_are_unchanged() {
    let sites = data("sites/ema.csv");
    let cases: Vec<(&str, Vec<&str>)> = vec![
        (
            "cli/reach_ema_wind.json",
            vec!["reach", "--sites", &sites, "--wind", "270/10kt"],
        ),
        (
            "cli/reach_ema_wind_table.txt",
            vec![
                "reach", "--sites", &sites, "--wind", "270/10kt", "--format", "table",
            ],
        ),
        (
            "cli/reach_ema_calm_delay_margins.json",
            vec![
                "reach",
                "--sites",
                &sites,
                "--delay-s",
                "30",
                "--margin-m",
                "100",
                "--margin-fraction",
                "0.1",
                "--glide-factor",
                "0.9",
            ],
        ),
        (
            "cli/reach_ema_paper.json",
            vec![
                "reach", "--sites", &sites, "--wind", "270/10kt", "--model", "paper",
            ],
        ),
        (
            "cli/reach_ema_eas.json",
            vec!["reach", "--sites", &sites, "--eas-mps", "60"],
        ),
        (
            "cli/footprint_fan_paper.json",
            vec![
                "footprint",
                "--model",
                "paper",
                "--fan",
                "heading",
                "--step",
                "30",
                "--floor",
                "152.4",
                "--bank",
                "10",
                "--wind",
                "270/10kt",
            ],
        ),
        (
            "cli/footprint_envelope.json",
            vec!["footprint", "--step", "15", "--wind", "270/10kt"],
        ),
        (
            "cli/footprint_envelope.geojson",
            vec!["footprint", "--step", "30", "--format", "geojson"],
        ),
    ];
    let mut failures = Vec::new();
    for (name, extra) in cases {
        let (cmd, rest) = extra.split_first().unwrap();
        let mut args = vec![*cmd];
        args.extend(EMA);
        args.extend(rest);
        let json = !name.ends_with(".txt");
        check(name, &run_cli(&args), json, &mut failures);
    }
    let circuit = run_cli(&[
        "circuit",
        "--aircraft",
        "c182",
        "--sites",
        &sites,
        "--site",
        "EGNX-09-27",
    ]);
    check("cli/circuit_egnx.json", &circuit, true, &mut failures);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `reachmap serve` on a loopback port over a catalogue imported from the shipped EMA sites.
struct Served {
    child: Child,
    base: String,
    _dir: tempfile::TempDir,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve() -> Served {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("golden.db");
    let db_s = db.display().to_string();
    let out = reachmap()
        .args(["import", "csv", &data("sites/ema.csv"), "--db", &db_s])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut child = reachmap()
        .args(["serve", "--db", &db_s, "--bind", "127.0.0.1:0"])
        .env("REACHMAP_API_KEY", "golden")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let mut line = String::new();
    BufReader::new(stdout).read_line(&mut line).unwrap();
    let base = line
        .trim()
        .strip_prefix("reachmap: listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_string();
    let served = Served {
        child,
        base,
        _dir: dir,
    };
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        if let Ok(r) = ureq::get(&format!("{}/readyz", served.base)).call() {
            if r.status() == 200 {
                break;
            }
        }
        assert!(Instant::now() < deadline, "the server never became ready");
        std::thread::sleep(Duration::from_millis(100));
    }
    served
}

fn get(base: &str, path: &str) -> Vec<u8> {
    let resp = match ureq::get(&format!("{base}{path}")).call() {
        Ok(r) => r,
        Err(ureq::Error::Status(code, r)) => {
            panic!("{path}: {code} {}", r.into_string().unwrap_or_default())
        }
        Err(e) => panic!("{path}: {e}"),
    };
    let mut body = Vec::new();
    resp.into_reader().read_to_end(&mut body).unwrap();
    body
}

#[test]
fn http_outputs_are_unchanged() {
    let s = serve();
    let case = serde_json::json!({"id": "w270", "knots": [
        {"alt_m": 0.0, "from_deg": 270.0, "speed_mps": 5.0},
        {"alt_m": 2000.0, "from_deg": 290.0, "speed_mps": 12.0}
    ]});
    let created = ureq::post(&format!("{}/v1/wind-cases", s.base))
        .set("Authorization", "Bearer golden")
        .send_json(case)
        .expect("the wind case is created");
    assert_eq!(created.status(), 201);
    let ema = "lat=52.884909&lon=-1.328115&alt_m=1088&heading_deg=0&aircraft=c182";
    let cases: Vec<(&str, String)> = vec![
        ("http/reach_calm.json", format!("/v1/reach?{ema}")),
        (
            "http/reach_wind.json",
            format!("/v1/reach?{ema}&wind=270/10kt"),
        ),
        (
            "http/reach_calm_delay_margins.json",
            format!("/v1/reach?{ema}&delay_s=30&margin_m=100&margin_fraction=0.1&glide_factor=0.9"),
        ),
        (
            "http/reach_eas.json",
            format!("/v1/reach?{ema}&eas_mps=60&limit=3"),
        ),
        (
            "http/reach_height_ema.json",
            "/v1/reach/height?lat=52.95&lon=-1.2&aircraft=c182&wind_case=calm".to_string(),
        ),
        (
            "http/reach_height_far.json",
            "/v1/reach/height?lat=53.4&lon=-2.0&aircraft=c182&wind_case=calm".to_string(),
        ),
        (
            "http/footprint_ema.json",
            format!("/v1/footprint?{ema}&step_deg=30&wind=270/10kt"),
        ),
        (
            "http/tile_z10_508_334.png",
            "/v1/tiles/c182/calm/10/508/334.png".to_string(),
        ),
        (
            "http/reach_wind_case.json",
            format!("/v1/reach?{ema}&wind_case=w270"),
        ),
        (
            "http/tile_z10_508_334_w270.png",
            "/v1/tiles/c182/w270/10/508/334.png".to_string(),
        ),
        (
            "http/tile_z8_127_83.png",
            "/v1/tiles/c182/calm/8/127/83.png".to_string(),
        ),
        (
            "http/tile_z9_254_167.terrarium.png",
            "/v1/tiles/c182/calm/9/254/167.terrarium.png".to_string(),
        ),
    ];
    let mut failures = Vec::new();
    for (name, path) in cases {
        let json = name.ends_with(".json");
        check(name, &get(&s.base, &path), json, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
