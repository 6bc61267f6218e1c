//! The `reachmap` binary on good and bad input: every bad value is a one-line error naming the
//! flag (or file line) and the allowed range, exit code 2, never a panic.

use std::path::PathBuf;
use std::process::{Command, Output};

fn data(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(rel)
        .display()
        .to_string()
}

fn reachmap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args(args)
        .env("REACHMAP_DATA_DIR", data(""))
        .output()
        .expect("the binary runs")
}

/// A footprint command line with one flag replaced (or added).
fn footprint_with(flag: &str, value: &str) -> Vec<String> {
    let mut base: Vec<(String, String)> = [
        ("--aircraft", "c182"),
        ("--lat", "52.884"),
        ("--lon", "-1.328"),
        ("--alt", "1088"),
        ("--heading", "0"),
    ]
    .iter()
    .map(|(f, v)| (f.to_string(), v.to_string()))
    .collect();
    match base.iter_mut().find(|(f, _)| f == flag) {
        Some(entry) => entry.1 = value.to_string(),
        None => base.push((flag.to_string(), value.to_string())),
    }
    let mut args = vec!["footprint".to_string()];
    for (f, v) in base {
        args.push(f);
        args.push(v);
    }
    args
}

/// Run, expect success (stderr in the failure message) and return stdout.
fn run_ok<S: AsRef<str>>(args: &[S]) -> Vec<u8> {
    let refs: Vec<&str> = args.iter().map(AsRef::as_ref).collect();
    let out = reachmap(&refs);
    assert!(
        out.status.success(),
        "{refs:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Run, expect success and parse stdout as JSON.
fn run_json(args: &[String]) -> serde_json::Value {
    serde_json::from_slice(&run_ok(args)).expect("stdout is JSON")
}

/// Run, expect exit code 2 and a single stderr line containing every `needle`.
fn assert_usage(args: &[String], needles: &[&str]) {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = reachmap(&refs);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn nan_is_refused() {
    assert_usage(&footprint_with("--alt", "NaN"), &["--alt", "allowed range"]);
    assert_usage(
        &footprint_with("--heading", "nan"),
        &["--heading", "[0, 360]"],
    );
}

#[test]
fn infinity_is_refused() {
    assert_usage(&footprint_with("--lon", "inf"), &["--lon", "[-180, 180]"]);
    assert_usage(
        &footprint_with("--alt", "-infinity"),
        &["--alt", "allowed range"],
    );
}

#[test]
fn latitude_beyond_90_is_refused() {
    assert_usage(
        &footprint_with("--lat", "90.5"),
        &["--lat 90.5", "[-90, 90]"],
    );
    assert_usage(&footprint_with("--lat", "-91"), &["--lat -91", "[-90, 90]"]);
}

#[test]
fn unknown_aircraft_is_refused_with_the_list() {
    assert_usage(
        &footprint_with("--aircraft", "concorde"),
        &["--aircraft", "unknown aircraft `concorde`", "c182"],
    );
}

#[test]
fn wind_at_or_above_0_9_best_glide_is_refused() {
    // C182 V_io = 46.115 m/s: 0.9 × = 41.50 m/s = 80.7 kt.
    assert_usage(
        &footprint_with("--wind", "270/81kt"),
        &["--wind", "0.9", "80.7"],
    );
    assert_usage(&footprint_with("--wind", "270/42mps"), &["--wind", "80.7"]);
    assert_usage(
        &footprint_with("--wind", "270/ten"),
        &["--wind", "FROM/SPEED"],
    );
}

#[test]
fn bank_outside_the_allowed_range_is_refused() {
    assert_usage(&footprint_with("--bank", "0"), &["--bank 0", "(0, 60]"]);
    assert_usage(&footprint_with("--bank", "80"), &["--bank 80", "(0, 60]"]);
    assert_usage(&footprint_with("--bank", "-10"), &["--bank -10", "(0, 60]"]);
}

#[test]
fn floor_above_the_aircraft_is_refused() {
    assert_usage(
        &footprint_with("--floor", "1200"),
        &["--floor 1200", "below --alt 1088"],
    );
}

#[test]
fn malformed_sites_files_are_refused_with_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    std::fs::write(
        &csv,
        "id,name,lat1,lon1,lat2,lon2,elevation_m\nA,Ok,52.8,-1.3,52.81,-1.3,90\nB,Bad,152.8,-1.3,52.81,-1.3,90\n",
    )
    .unwrap();
    let mut args = footprint_with("--wind", "270/10kt");
    args[0] = "reach".into();
    args.push("--sites".into());
    args.push(csv.display().to_string());
    assert_usage(&args, &["--sites", "line 3", "lat1 152.8", "[-90, 90]"]);
    let gj = dir.path().join("bad.geojson");
    std::fs::write(&gj, r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"id":"A"},"geometry":{"type":"LineString","coordinates":[[0,52],[0.01,52]]}}]}"#).unwrap();
    *args.last_mut().unwrap() = gj.display().to_string();
    assert_usage(&args, &["--sites", "feature 1", "elevation_m"]);
}

#[test]
fn circuit_bank_outside_the_valid_range_names_it() {
    let args: Vec<String> = [
        "circuit",
        "--aircraft",
        "c182",
        "--model",
        "paper",
        "--sites",
        &data("sites/ema.csv"),
        "--site",
        "EGNX-09-27",
        "--circuit-bank",
        "15",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_usage(&args, &["--circuit-bank 15", "21.0°–69.0°", "c182"]);
}

#[test]
fn the_circuit_is_flown_at_the_configured_speeds_and_echoes_them() {
    // Paper model (σ = 1): legs at 52 m/s EAS give the final leg Y2 = 152.4·V/Vs(V) with the
    // C182's Vs(V) = A V³ + B/V (A = 1.758145e-5, B = 79.5104), 1980.64 m; turns at the
    // constant-lift 52·2^{1/4} m/s, radius V²/(g tan 45°) (method §14.16, eq 92).
    let circuit = |extra: &[&str]| -> Vec<String> {
        let mut args: Vec<String> = [
            "circuit",
            "--aircraft",
            "c182",
            "--model",
            "paper",
            "--sites",
            &data("sites/ema.csv"),
            "--site",
            "EGNX-09-27",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        args.extend(extra.iter().map(|s| s.to_string()));
        args
    };
    let doc = run_json(&circuit(&["--glide-eas-mps", "52"]));
    let y2 = 152.4 * 52.0 / (1.758145e-5 * 52f64.powi(3) + 79.5104 / 52.0);
    let final_leg = doc["final_leg_m"].as_f64().unwrap();
    assert!((final_leg - y2).abs() < 0.01, "{final_leg} vs {y2}");
    assert_eq!(doc["glide_eas_mps"], 52.0);
    let turn = doc["turn_eas_mps"].as_f64().unwrap();
    assert!((turn - 52.0 * 2f64.powf(0.25)).abs() < 1e-9, "{turn}");
    let radius = doc["radius_m"].as_f64().unwrap();
    assert!((radius - turn * turn / 9.80665).abs() < 1e-6, "{radius}");
    // Without configured speeds: the paper's best-glide circuit, no speeds echoed.
    let paper = run_json(&circuit(&[]));
    assert!((paper["final_leg_m"].as_f64().unwrap() - 2038.1).abs() < 0.1);
    assert!(paper.get("glide_eas_mps").is_none());
    let geo = run_json(&circuit(&["--turn-eas-kt", "110", "--format", "geojson"]));
    let props = &geo["features"][0]["properties"];
    assert!((props["turn_eas_mps"].as_f64().unwrap() - 110.0 * 1852.0 / 3600.0).abs() < 1e-9);
    // A turn speed alone keeps the legs at best glide, V_io = 46.115 m/s (method §3).
    assert!((props["glide_eas_mps"].as_f64().unwrap() - 46.115).abs() < 0.001);
    assert_usage(
        &circuit(&["--turn-eas-mps", "35"]),
        &[
            "--turn-eas-mps 35",
            "[36.0, 90.0] m/s EAS for c182 at 45.0° bank",
        ],
    );
    assert_usage(
        &circuit(&["--glide-eas-mps", "100"]),
        &["--glide-eas-mps 100", "[30.3, 90.0] m/s EAS for c182"],
    );
    // At 55 m/s every constant-lift circuit turn loses more than a base leg leaves (least at
    // 45°: Δh90 = π V² γ/(g sin 2φ) = 77.0 m > 76.2 m).
    assert_usage(
        &circuit(&["--glide-eas-mps", "55"]),
        &[
            "--circuit-bank",
            "no circuit bank",
            "with legs at 55.0 m/s EAS",
        ],
    );
    // A turn speed is checked at the circuit bank, whose stall floor grows by √(sec φ).
    assert_usage(
        &circuit(&["--turn-eas-mps", "40", "--circuit-bank", "60"]),
        &["--turn-eas-mps 40", "at 60.0° bank"],
    );
    // Turns at 40 m/s lose over 76.2 m per 90° below 15.3°: the range at those speeds is named.
    assert_usage(
        &circuit(&["--turn-eas-mps", "40", "--circuit-bank", "15"]),
        &[
            "--circuit-bank 15",
            "15.3°–55.1°",
            "with legs at 46.1 m/s EAS and turns at 40.0 m/s EAS",
        ],
    );
}

#[test]
fn footprint_json_and_geojson_are_well_formed() {
    let args = footprint_with("--wind", "270/10kt");
    let doc = run_json(&args);
    let samples = doc["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 72);
    for key in [
        "bearing_deg",
        "max_range_m",
        "end_lat",
        "end_lon",
        "turn_deg",
        "time_s",
    ] {
        assert!(samples[0][key].is_number(), "{key}");
    }
    let mut args = args;
    args.extend(["--format".into(), "geojson".into()]);
    let doc = run_json(&args);
    assert_eq!(doc["type"], "Feature");
    let ring = doc["geometry"]["coordinates"][0].as_array().unwrap();
    assert_eq!(ring.first(), ring.last());
    // RFC 7946 order is [lon, lat]: near −1.3, 52.9 here.
    let p = ring[0].as_array().unwrap();
    assert!(
        (p[0].as_f64().unwrap() + 1.3).abs() < 0.5 && (p[1].as_f64().unwrap() - 52.9).abs() < 0.5
    );
}

#[test]
fn heading_fan_json_has_the_issue_schema() {
    let mut args = footprint_with("--fan", "heading");
    args.extend([
        "--model".into(),
        "paper".into(),
        "--step".into(),
        "90".into(),
    ]);
    let doc = run_json(&args);
    let samples = doc["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 5);
    for key in [
        "turn_deg",
        "final_heading_deg",
        "end_east_m",
        "end_north_m",
        "end_lat",
        "end_lon",
        "ground_range_m",
        "time_s",
        "turn_height_loss_m",
    ] {
        assert!(samples[0][key].is_number(), "{key}");
    }
    // Straight ahead in still air: h_av × L/D = 1088 × 13.3731.
    let ahead = &samples[2];
    assert_eq!(ahead["turn_deg"], 0.0);
    assert!((ahead["end_north_m"].as_f64().unwrap() - 1088.0 * 13.3731).abs() < 1.0);
}

#[test]
fn footprint_png_is_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig14.png");
    let mut args = footprint_with("--alt", "800");
    for a in [
        "--floor", "152.4", "--bank", "10", "--wind", "270/10kt", "--format", "png", "--out",
    ] {
        args.push(a.into());
    }
    args.push(out.display().to_string());
    run_ok(&args);
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // Without --out it is a usage error.
    args.truncate(args.len() - 2);
    assert_usage(&args, &["--format png", "--out"]);
}

#[test]
fn polar_fit_with_turn_samples_stores_a_per_bank_correction() {
    // The C182 parabola sampled wings level, and banked glides 2 % (30°) and 3.3 % (60°) above
    // the turn sink of method §2, eq 3, Vs(V, n) = A V³ + B n²/V, at speeds inside the fitted
    // range.
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    let sink = |v: f64, n: f64| 1.758145e-5 * v * v * v + 79.5104 * n * n / v;
    let mut level = String::from("v_eas_mps,sink_mps\n");
    for i in 0..=220 {
        let v = 30.0 + 0.25 * f64::from(i);
        level.push_str(&format!("{v},{}\n", sink(v, 1.0)));
    }
    std::fs::write(path("level.csv"), level).unwrap();
    let mut turns = String::from("bank_deg,v_eas_mps,sink_mps\n");
    for (bank, k) in [(30.0f64, 1.02), (60.0, 1.033)] {
        let n = 1.0 / bank.to_radians().cos();
        for v in [62.0, 70.0, 78.0] {
            turns.push_str(&format!("{bank},{v},{}\n", k * sink(v, n)));
        }
    }
    std::fs::write(path("turns.csv"), turns).unwrap();
    let fit = |turn_csv: &str| {
        [
            "polar",
            "fit",
            "--samples",
            &path("level.csv"),
            "--weight-n",
            "13793",
            "--turn-samples",
            turn_csv,
        ]
        .map(String::from)
    };
    let args = fit(&path("turns.csv"));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let toml = String::from_utf8(run_ok(&refs)).unwrap();
    assert!(
        toml.contains("[turn_sink]") && toml.contains("turns.csv"),
        "{toml}"
    );
    std::fs::write(path("fitted.toml"), &toml).unwrap();
    let ac = reachmap::aircraft::load(std::path::Path::new(&path("fitted.toml"))).unwrap();
    let c = ac.polar.turn_correction().unwrap();
    let factors: Vec<f64> = c
        .banks()
        .iter()
        .flat_map(|b| b.points.iter().map(|p| p.1))
        .collect();
    // The measured polar's n^{3/2} rule is that of method §2, eq 3 exactly, to the
    // interpolation of its points: a factor per bank and speed (62, 70, 78 m/s, method §14.17,
    // eq 102), each the bank's.
    assert_eq!(factors.len(), 6, "{factors:?}");
    assert!(
        factors[..3].iter().all(|k| (k - 1.02).abs() < 2e-3)
            && factors[3..].iter().all(|k| (k - 1.033).abs() < 2e-3),
        "{factors:?}"
    );
    assert!(
        toml.contains("speeds_eas_mps = [62.0000, 70.0000, 78.0000, 62.0000, 70.0000, 78.0000]"),
        "{toml}"
    );
    // Bad files: one bank only, a negative sink.
    std::fs::write(
        path("one.csv"),
        "bank_deg,v_eas_mps,sink_mps\n30,62,4.9\n30,70,5.3\n",
    )
    .unwrap();
    assert_usage(
        &fit(&path("one.csv")),
        &["--turn-samples", "at least two different banks"],
    );
    std::fs::write(
        path("neg.csv"),
        "bank_deg,v_eas_mps,sink_mps\n30,62,4.9\n45,70,-5.3\n",
    )
    .unwrap();
    assert_usage(
        &fit(&path("neg.csv")),
        &["--turn-samples", "line 3", "sink_mps -5.3", "(0, ∞)"],
    );
}

#[test]
fn polar_fit_prints_a_profile_that_is_a_valid_aircraft() {
    // C182 parabola (method §2: A = 1.758145e-5, B = 79.5104) sampled 30–85 m/s with a
    // deterministic ±0.05 m/s ripple and two gross outliers.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("c182-log.csv");
    let mut text = String::from("v_eas_mps,sink_mps\n");
    for i in 0..=220 {
        let v = 30.0 + 0.25 * f64::from(i);
        let sink = 1.758145e-5 * v * v * v + 79.5104 / v + 0.05 * (f64::from(i) * 2.3).sin();
        text.push_str(&format!("{v},{sink}\n"));
    }
    text.push_str("45.0,9.0\n60.0,0.2\n");
    std::fs::write(&csv, text).unwrap();
    let toml = String::from_utf8(run_ok(&[
        "polar",
        "fit",
        "--samples",
        &csv.display().to_string(),
        "--weight-n",
        "13793",
    ]))
    .unwrap();
    assert!(
        toml.contains("rms = ") && toml.contains("id = \"c182-log\""),
        "{toml}"
    );
    let profile = dir.path().join("c182-log.toml");
    std::fs::write(&profile, &toml).unwrap();
    let ac = reachmap::aircraft::load(&profile).unwrap();
    let best = ac.polar.best_glide();
    assert!(
        (best.v_eas_mps / 46.115 - 1.0).abs() < 0.03,
        "{}",
        best.v_eas_mps
    );
    assert!(
        (best.glide_ratio / 13.3731 - 1.0).abs() < 0.02,
        "{}",
        best.glide_ratio
    );
    let mut args = footprint_with("--aircraft", &profile.display().to_string());
    args.extend(["--step".into(), "30".into()]);
    run_ok(&args);
    assert_usage(
        &[
            "polar",
            "fit",
            "--samples",
            &csv.display().to_string(),
            "--weight-n",
            "-5",
        ]
        .map(String::from),
        &["--weight-n -5", "(0, ∞)"],
    );
}

#[test]
fn eas_mps_returns_its_kinetic_energy_straight_ahead() {
    // Still air, corrected model: from 60 m/s EAS the slow-down to best glide 46.1150 m/s at
    // 1088 m (σ = 0.899646) returns (60² − 46.1150²)/(2g σ) = 83.50 m of height, flown at the
    // horizontal glide ratio √(V² − Vs²)/Vs = 45.98590/3.44835 = 13.3356: 1113.5 m more range.
    let ahead = |extra: &[&str]| {
        let mut args = footprint_with("--fan", "heading");
        args.extend(["--step", "90", "--format", "json"].map(String::from));
        args.extend(extra.iter().map(|s| s.to_string()));
        let doc = run_json(&args);
        let s = doc["samples"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["turn_deg"] == 0.0)
            .unwrap()
            .clone();
        s["end_north_m"].as_f64().unwrap()
    };
    let gain = ahead(&["--eas-mps", "60"]) - ahead(&[]);
    assert!((gain - 1113.5).abs() < 0.5, "{gain}");
    let mut paper = footprint_with("--eas-mps", "60");
    paper.extend(["--model", "paper"].map(String::from));
    assert_usage(&paper, &["--eas-mps", "corrected"]);
    assert_usage(&footprint_with("--eas-mps", "150"), &["--eas-mps", "150"]);
}

#[test]
fn a_configured_glide_speed_is_flown_echoed_and_checked() {
    // Still air, corrected model, straight ahead from 1088 m to sea level at 55 m/s EAS: the
    // still-air range is h·√(V² − Vs²)/Vs (method §14.16, eq 87) with the C182's
    // Vs(55) = A·55³ + B/55 = 4.37076 m/s (A = 1.758145e-5, B = 79.5104): 13647.7 m.
    let run = |extra: &[&str]| {
        let mut args = footprint_with("--fan", "heading");
        args.extend(["--step", "90", "--format", "json"].map(String::from));
        args.extend(extra.iter().map(|s| s.to_string()));
        run_json(&args)
    };
    let ahead = |doc: &serde_json::Value| {
        doc["samples"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["turn_deg"] == 0.0)
            .unwrap()["end_north_m"]
            .as_f64()
            .unwrap()
    };
    let doc = run(&["--glide-eas-mps", "55"]);
    let vs = 1.758145e-5 * 55f64.powi(3) + 79.5104 / 55.0;
    let want = 1088.0 * (55.0f64 * 55.0 - vs * vs).sqrt() / vs;
    assert!(
        (ahead(&doc) - want).abs() < 0.5,
        "{} vs {want}",
        ahead(&doc)
    );
    assert!(ahead(&doc) < ahead(&run(&[])));
    assert_eq!(doc["speeds"]["glide_policy"], "fixed");
    assert_eq!(doc["speeds"]["glide_eas_mps"], 55.0);
    let turn = doc["speeds"]["turn_eas_mps"].as_f64().unwrap();
    // The echo is printed to 0.01 m/s: within half of that of V·√(sec 45°).
    assert!((turn - 55.0 * 2f64.powf(0.25)).abs() <= 0.005, "{turn}");
    assert_eq!(
        run(&["--turn-eas-mps", "60"])["speeds"]["turn_eas_mps"],
        60.0
    );
    assert_usage(
        &footprint_with("--glide-eas-mps", "20"),
        &["--glide-eas-mps 20", "[30.3, 90.0] m/s EAS for c182"],
    );
    assert_usage(
        &footprint_with("--glide-eas-mps", "100"),
        &["--glide-eas-mps 100", "[30.3, 90.0] m/s EAS for c182"],
    );
    assert_usage(
        &footprint_with("--turn-eas-mps", "35"),
        &[
            "--turn-eas-mps 35",
            "[36.0, 90.0] m/s EAS for c182 at 45.0° bank",
        ],
    );
}

#[test]
fn a_missing_or_projected_dem_is_refused_before_serving_or_flying() {
    let s = |v: &[&str]| v.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    assert_usage(
        &s(&[
            "serve",
            "--bind",
            "127.0.0.1:0",
            "--dem",
            "/nonexistent.vrt",
        ]),
        &["dem: DEM /nonexistent.vrt: no such file"],
    );
    let dir = tempfile::tempdir().unwrap();
    let utm = dir.path().join("utm.tif");
    let driver = gdal::DriverManager::get_driver_by_name("GTiff").unwrap();
    let mut ds = driver
        .create_with_band_type::<i16, _>(&utm, 2, 2, 1)
        .unwrap();
    ds.set_geo_transform(&[500_000.0, 90.0, 0.0, 5_800_000.0, 0.0, -90.0])
        .unwrap();
    ds.set_spatial_ref(&gdal::spatial_ref::SpatialRef::from_epsg(32630).unwrap())
        .unwrap();
    drop(ds);
    let utm = utm.display().to_string();
    assert_usage(
        &s(&["serve", "--bind", "127.0.0.1:0", "--dem", &utm]),
        &["unsupported CRS", "EPSG:4326"],
    );
    let mut reach = footprint_with("--dem", "/nonexistent.vrt");
    reach[0] = "reach".to_string();
    reach.extend(s(&["--sites", &data("sites/ema.csv")]));
    assert_usage(&reach, &["--dem: DEM /nonexistent.vrt: no such file"]);
    assert_usage(
        &footprint_with("--dem", &utm),
        &["--dem: DEM", "unsupported CRS"],
    );
    assert_usage(
        &s(&[
            "raster",
            "--bbox",
            "-1.4,52.8,-1.3,52.9",
            "--aircraft",
            "c182",
            "--sites",
            &data("sites/ema.csv"),
            "--out",
            "/dev/null",
            "--dem",
            "/nonexistent.vrt",
        ]),
        &["--dem: DEM /nonexistent.vrt: no such file"],
    );
}

/// With a DEM the footprint's samples are the same bearings, each cut no farther out than the
/// flat one and saying how it was checked (East Midlands: the coarse world DEM); without one they
/// carry no terrain fields.
#[test]
fn a_good_dem_cuts_the_footprint_at_terrain_plus_clearance() {
    let base = footprint_with("--step", "45");
    let mut with_dem = base.clone();
    with_dem.extend(["--dem".to_string(), data("dem/reachmap.vrt")]);
    let flat: serde_json::Value = serde_json::from_slice(&run_ok(&base)).unwrap();
    let over: serde_json::Value = serde_json::from_slice(&run_ok(&with_dem)).unwrap();
    let (flat, over) = (
        flat["samples"].as_array().unwrap(),
        over["samples"].as_array().unwrap(),
    );
    assert_eq!(flat.len(), over.len());
    for (f, o) in flat.iter().zip(over) {
        assert!(f.get("terrain").is_none(), "{f}");
        assert_eq!(f["bearing_deg"], o["bearing_deg"]);
        assert_eq!(o["terrain"], "coarse", "{o}");
        // Over the flat East Midlands every glide is cut where it comes down to the ground
        // plus 150 m, before it reaches the 0 m floor.
        assert_eq!(o["terrain_cut"], true, "{o}");
        assert!(o["cut_alt_m"].as_f64().unwrap() - o["cut_terrain_m"].as_f64().unwrap() <= 150.0);
    }
}

#[test]
fn altitude_in_feet_and_speeds_in_knots_are_one_unit_each() {
    assert_usage(
        &footprint_with("--alt-ft", "3570"),
        &["give one of --alt and --alt-ft, not both"],
    );
    assert_usage(
        &footprint_with("--glide-eas-kt", "500"),
        &["--glide-eas-kt", "allowed range"],
    );
    let mut kt = footprint_with("--glide-eas-kt", "100");
    kt.extend(["--glide-eas-mps".to_string(), "51".to_string()]);
    assert_usage(&kt, &["--glide-eas-mps and --glide-eas-kt"]);
    // --alt-ft alone: 3570 ft = 1088.136 m, the same footprint as --alt 1088.136.
    let feet: Vec<String> = footprint_with("--alt", "1088.136")
        .into_iter()
        .map(|a| if a == "--alt" { "--alt-ft".into() } else { a })
        .map(|a| if a == "1088.136" { "3570".into() } else { a })
        .collect();
    assert_eq!(
        run_json(&feet),
        run_json(&footprint_with("--alt", "1088.136"))
    );
}

#[test]
fn reach_as_a_qgc_plan_has_the_json_answer_s_reachable_joins_as_rally_points() {
    let base: Vec<String> = [
        "reach",
        "--aircraft",
        "c182",
        "--sites",
        &data("sites/ema.csv"),
        "--lat",
        "52.884909",
        "--lon",
        "-1.328115",
        "--alt",
        "1088",
        "--heading",
        "0",
        "--wind",
        "270/10kt",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let answer = run_json(&base);
    let mut args = base.clone();
    args.extend(["--format", "qgc-plan", "--rally-points", "1"].map(String::from));
    let plan = run_json(&args);
    assert_eq!(plan["fileType"], "Plan");
    assert_eq!(plan["rallyPoints"]["version"], 2);
    let best = &answer["sites"][0];
    assert_eq!(best["reachable"], true);
    assert_eq!(
        plan["rallyPoints"]["points"],
        serde_json::json!([[best["join_lat"], best["join_lon"], best["join_alt_m"]]])
    );
}

/// `reachmap raster` flies the configured speeds as the map routes do: a glide speed changes the
/// field, one outside the polar is a usage error naming the flag and the range.
#[test]
fn raster_takes_the_configured_speeds() {
    let dir = tempfile::tempdir().unwrap();
    let raster = |out: &str, extra: &[&str]| {
        let path = dir.path().join(out).display().to_string();
        let mut args = vec![
            "raster",
            "--bbox",
            "-1.6,52.7,-1.1,53.0",
            "--res-m",
            "2000",
            "--aircraft",
            "c182",
            "--sites",
            &data("sites/ema.csv"),
            "--out",
            &path,
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
        args.extend(extra.iter().map(|s| s.to_string()));
        args
    };
    run_ok(&raster("default.tif", &[]));
    run_ok(&raster("fast.tif", &["--glide-eas-mps", "52"]));
    let read = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
    assert_ne!(read("default.tif"), read("fast.tif"));
    // The file says what it was flown at (gdalinfo lists it); the default one says nothing.
    use gdal::Metadata;
    let item = |name: &str, key: &str| {
        gdal::Dataset::open(dir.path().join(name))
            .unwrap()
            .metadata_item(key, "")
    };
    assert_eq!(item("fast.tif", "GLIDE_POLICY").as_deref(), Some("fixed"));
    assert_eq!(item("fast.tif", "GLIDE_EAS_MPS").as_deref(), Some("52"));
    // 52·2^{1/4} at the profile's 45° bank (method §5, eq 25).
    assert_eq!(item("fast.tif", "TURN_EAS_MPS").as_deref(), Some("61.84"));
    assert_eq!(item("default.tif", "GLIDE_POLICY"), None);
    assert_usage(
        &raster("bad.tif", &["--glide-eas-mps", "25"]),
        &["--glide-eas-mps 25", "[30.3, 90.0]"],
    );
    assert_usage(
        &raster("bad.tif", &["--turn-eas-kt", "60"]),
        &["--turn-eas-kt", "45.0° bank"],
    );
}

/// `reachmap reach --circuit-bank` other than the flight's bank: every option states the
/// circuit's speeds (legs at best glide 46.115 m/s, turns at V_io·√(sec 30°) = 49.55 m/s).
#[test]
fn reach_options_state_the_circuits_speeds_at_another_bank() {
    let mut args = footprint_with("--bank", "45");
    args[0] = "reach".to_string();
    args.extend(["--sites".to_string(), data("sites/ema.csv")]);
    let plain = run_json(&args);
    let rows = |doc: &serde_json::Value| doc["sites"].as_array().unwrap().clone();
    assert!(rows(&plain)
        .iter()
        .all(|s| s.get("circuit_schedule").is_none()));
    args.extend(["--circuit-bank".to_string(), "30".to_string()]);
    let at_30 = run_json(&args);
    assert!(!rows(&at_30).is_empty());
    for site in rows(&at_30) {
        assert_eq!(
            site["circuit_schedule"],
            serde_json::json!({"bank_deg": 30.0, "turn_eas_mps": 49.55, "leg_eas_mps": 46.12}),
            "{site}"
        );
    }
}
