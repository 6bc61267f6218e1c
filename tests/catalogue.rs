//! Catalogue integration tests on the shipped real files: an OurAirports extract (Great Britain,
//! cut from `data/ourairports/*.csv.gz` inside the test), the SeeYou sample, the EMA GeoJSON and
//! CSV, the R-tree against brute force, the DEM fill, and the all-or-nothing rollback of a large
//! import whose last row is malformed.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use reachmap::catalogue::import::{run_import, Format, ImportError, ImportOptions, ImportReport};
use reachmap::catalogue::{ElevationSource, SiteFilter, SiteIndex, SiteKind, SqliteStore, Store};
use reachmap::geodesy::{distance_m, LatLon, LocalFrame};
use reachmap::terrain::{GdalDem, Terrain};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(rel)
}

fn options() -> ImportOptions<'static> {
    ImportOptions {
        source: None,
        terrain: None,
        progress: None,
    }
}

fn import(
    store: &mut SqliteStore,
    format: Format,
    files: &[PathBuf],
) -> Result<ImportReport, ImportError> {
    run_import(store, format, files, &options())
}

/// Lines of a gzipped CSV (header first).
fn gz_lines(path: &Path) -> Vec<String> {
    let f = std::fs::File::open(path).unwrap();
    BufReader::new(flate2::read::MultiGzDecoder::new(f))
        .lines()
        .map(Result::unwrap)
        .collect()
}

/// The Great Britain extract of the shipped OurAirports dump: airports with `iso_country` GB
/// and their runways, written as plain CSV files into `dir`.
fn gb_extract(dir: &Path) -> [PathBuf; 2] {
    let airports = gz_lines(&data("ourairports/airports.csv.gz"));
    let mut gb_ids = std::collections::HashSet::new();
    let mut out = vec![airports[0].clone()];
    for line in &airports[1..] {
        let rec: Vec<&str> = line.split(',').collect();
        if line.contains(",\"GB\",\"GB-") {
            gb_ids.insert(rec[0].to_owned());
            out.push(line.clone());
        }
    }
    let runways = gz_lines(&data("ourairports/runways.csv.gz"));
    let mut rw = vec![runways[0].clone()];
    rw.extend(
        runways[1..]
            .iter()
            .filter(|l| gb_ids.contains(l.split(',').nth(1).unwrap_or("")))
            .cloned(),
    );
    let a = dir.join("airports.csv");
    let r = dir.join("runways.csv");
    std::fs::write(&a, out.join("\n") + "\n").unwrap();
    std::fs::write(&r, rw.join("\n") + "\n").unwrap();
    [a, r]
}

#[test]
fn ourairports_gb_extract_imports_real_runways_and_reimport_updates_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let files = gb_extract(dir.path());
    let mut store = SqliteStore::open(&dir.path().join("c.db")).unwrap();
    let report = import(&mut store, Format::OurAirports, &files).unwrap();
    assert!(report.inserted > 300, "{report:?}");
    assert_eq!(report.updated, 0);
    assert!(
        report.skipped.get("heliport").copied().unwrap_or(0) > 0,
        "{report:?}"
    );
    assert_eq!(store.count().unwrap(), report.inserted);

    // EGNX 09/27, runways.csv row 239595: thresholds 52.830601,-1.34957 → 52.831402,-1.30667;
    // length_ft 9495; elevations le 306 ft = 93.3 m, he 282 ft = 86.0 m. The thresholds' bearing
    // is 88.24° (2893 m east, 89 m north; site.rs test); le_heading_degT says 88.
    let sites = store.all_sites().unwrap();
    let egnx = sites
        .iter()
        .find(|s| s.name.contains("(EGNX) 09/27"))
        .expect("EGNX 09/27");
    assert_eq!(egnx.kind, SiteKind::Runway);
    assert!(!egnx.approximate);
    assert_eq!(egnx.ends[0].position, LatLon::new(52.830601, -1.349570));
    assert!((egnx.length_m.unwrap() - 9495.0 * 0.3048).abs() < 0.01);
    assert!((egnx.landing_heading_rad(0).unwrap().to_degrees() - 88.2).abs() < 0.1);
    assert!((egnx.ends[0].elevation.catalogue_m.unwrap() - 306.0 * 0.3048).abs() < 1e-9);
    assert_eq!(egnx.elevation_source(), ElevationSource::Catalogue);

    // Derby EGBD 05/23 (row 249971) has no threshold coordinates but le_heading_degT 52 and
    // length_ft 1794: an approximate site at the airport point on 052° true.
    let derby = sites
        .iter()
        .find(|s| s.name.contains("(EGBD) 05/23"))
        .expect("EGBD 05/23");
    assert!(derby.approximate);
    let h = derby.landing_heading_rad(0).unwrap().to_degrees();
    assert!((h - 52.0).abs() < 0.01, "{h}");
    assert!((derby.length_m.unwrap() - 1794.0 * 0.3048).abs() < 1e-9);
    assert!(distance_m(derby.aiming_point(), LatLon::new(52.859699, -1.6175)) < 0.01);

    let again = import(&mut store, Format::OurAirports, &files).unwrap();
    assert_eq!((again.inserted, again.updated), (0, report.inserted));
    assert_eq!(store.count().unwrap(), report.inserted);
    assert_eq!(store.all_sites().unwrap(), sites);
}

#[test]
fn malformed_last_row_of_a_large_import_rolls_everything_back() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("c.db");
    let mut store = SqliteStore::open(&db).unwrap();
    import(&mut store, Format::Csv, &[data("sites/ema.csv")]).unwrap();
    let before = store.all_sites().unwrap();
    assert_eq!(before.len(), 5);

    // The whole world runways file plus one row whose length_ft is not a number.
    let mut runways = gz_lines(&data("ourairports/runways.csv.gz"));
    let n = runways.len();
    runways.push("999999999,2450,\"EGNX\",long,150,\"ASP\",1,0,\"09\",,,,,,\"27\",,,,,".to_owned());
    let bad = dir.path().join("runways.csv");
    let mut f = std::fs::File::create(&bad).unwrap();
    f.write_all((runways.join("\n") + "\n").as_bytes()).unwrap();
    drop(f);
    let err = import(
        &mut store,
        Format::OurAirports,
        &[data("ourairports/airports.csv.gz"), bad.clone()],
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains(&format!("runways.csv:line {}", n + 1)) && msg.contains("length_ft"),
        "{msg}"
    );
    drop(store);
    let mut store = SqliteStore::open(&db).unwrap();
    assert_eq!(store.all_sites().unwrap(), before);
}

#[test]
fn seeyou_sample_cup_with_dem_fill() {
    let mut store = SqliteStore::open_in_memory().unwrap();
    let dem = GdalDem::open(&data("dem/reachmap.vrt")).unwrap();
    let opts = ImportOptions {
        source: None,
        terrain: Some(&dem as &dyn Terrain),
        progress: None,
    };
    let report = run_import(&mut store, Format::Cup, &[data("sites/sample.cup")], &opts).unwrap();
    // 14 waypoints; one (an E/W runway, designator without digits) has no `rwdir`.
    assert_eq!(report.inserted, 13, "{report:?}");
    assert_eq!(
        report.skipped.get("no runway direction or length"),
        Some(&1)
    );
    let k18i = store.site("cup:sample:K18I").unwrap().expect("K18I");
    // "3641.732N","08423.481W", 417.6 m, style 5, rwdir 039, 914 m, 23 m.
    let centre = k18i.aiming_point();
    assert!(
        distance_m(
            centre,
            LatLon::new(36.0 + 41.732 / 60.0, -(84.0 + 23.481 / 60.0))
        ) < 0.5
    );
    assert!((k18i.landing_heading_rad(0).unwrap().to_degrees() - 39.0).abs() < 0.01);
    assert_eq!((k18i.length_m, k18i.width_m), (Some(914.0), Some(23.0)));
    assert_eq!(k18i.surface, reachmap::catalogue::SurfaceClass::Paved);
    assert!(k18i.approximate);
    // Both sources, catalogue preferred (417.6 m); each end's DEM value is the DEM at that end.
    for end in &k18i.ends {
        assert_eq!(end.elevation.value_m(), Some(417.6));
        assert_eq!(end.elevation.dem_m, dem.elevation_m(end.position).unwrap());
    }
    // At the waypoint the bilinear value lies within the 5×5 pixels around K18I, 373…413 m
    // (data/README.md, gdallocationinfo).
    let at_waypoint = dem.elevation_m(centre).unwrap().unwrap();
    assert!((373.0..=413.0).contains(&at_waypoint), "{at_waypoint}");
}

#[test]
fn geojson_linestring_point_polygon_and_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = SqliteStore::open_in_memory().unwrap();
    let r = import(&mut store, Format::GeoJson, &[data("sites/ema.geojson")]).unwrap();
    assert_eq!(r.inserted, 5);
    let egnx = store.site("geojson:ema:EGNX-09-27").unwrap().unwrap();
    assert_eq!(egnx.ends[1].position, LatLon::new(52.831402, -1.30667));
    assert_eq!(egnx.ends[0].elevation.catalogue_m, Some(93.3));

    let fields = dir.path().join("fields.geojson");
    std::fs::write(
        &fields,
        r#"{"type":"FeatureCollection","features":[
        {"type":"Feature","properties":{"id":"p","name":"Point field","heading_deg":90,"length_m":400,"surface":"grass"},
         "geometry":{"type":"Point","coordinates":[-1.2,52.9]}},
        {"type":"Feature","properties":{"id":"poly","kind":"field"},
         "geometry":{"type":"Polygon","coordinates":[[[-1.0,52.9],[-0.99,52.9],[-0.99,52.901],[-1.0,52.901],[-1.0,52.9]]]}},
        {"type":"Feature","properties":{"id":"lake","kind":"water"},
         "geometry":{"type":"LineString","coordinates":[[-1.1,52.95],[-1.09,52.95]]}}
        ]}"#,
    )
    .unwrap();
    let r = import(&mut store, Format::GeoJson, &[fields]).unwrap();
    assert_eq!(r.inserted, 3);
    let p = store.site("geojson:fields:p").unwrap().unwrap();
    let span = |s: &reachmap::catalogue::Site| {
        LocalFrame::new(s.ends[0].position)
            .to_local(s.ends[1].position)
            .norm()
    };
    assert!((span(&p) - 400.0).abs() < 0.1, "{}", span(&p));
    assert!((p.landing_heading_rad(0).unwrap().to_degrees() - 90.0).abs() < 0.01);
    // 0.01° of longitude at 52.9° (N·cos φ·0.01° = 672.9 m on WGS84) is longer than 0.001° of
    // latitude (111 m): an E-W axis that long.
    let poly = store.site("geojson:fields:poly").unwrap().unwrap();
    let h = poly.landing_heading_rad(0).unwrap().to_degrees();
    assert!((h - 90.0).abs() < 0.5 || (h - 270.0).abs() < 0.5, "{h}");
    assert!(
        (poly.length_m.unwrap() - 672.9).abs() < 0.5,
        "{:?}",
        poly.length_m
    );
    assert!(poly.polygon.as_ref().is_some_and(|r| r.len() == 5));

    let index = SiteIndex::build(store.all_sites().unwrap());
    let near = index.within_radius(LatLon::new(52.95, -1.095), 2000.0, SiteFilter::default());
    assert!(near.iter().all(|h| h.site.kind != SiteKind::Water));
    let with_water = SiteFilter {
        include_water: true,
        include_closed: false,
    };
    assert!(index
        .within_radius(LatLon::new(52.95, -1.095), 2000.0, with_water)
        .iter()
        .any(|h| h.site.kind == SiteKind::Water));

    let bad = dir.path().join("bad.geojson");
    std::fs::write(
        &bad,
        r#"{"type":"FeatureCollection","features":[
        {"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[-1.1,52.95],[-1.09,52.95]]}},
        {"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[-1.1,95.0],[-1.09,52.95]]}}
        ]}"#,
    )
    .unwrap();
    let count = store.count().unwrap();
    let e = import(&mut store, Format::GeoJson, &[bad])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.geojson:feature 2") && e.contains("latitude"),
        "{e}"
    );
    assert_eq!(store.count().unwrap(), count);
}

#[test]
fn simple_csv_and_its_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = SqliteStore::open_in_memory().unwrap();
    let r = import(&mut store, Format::Csv, &[data("sites/ema.csv")]).unwrap();
    assert_eq!(r.inserted, 5);
    let langar = store.site("csv:ema:GB-0030-01-19").unwrap().unwrap();
    assert_eq!(langar.ends[0].position, LatLon::new(52.897857, -0.900994));
    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "id,name,lat,lon,heading_deg,length_m\na,A,52.9,-1.2,90,400\nb,B,52.9,-1.2,east,400\n",
    )
    .unwrap();
    let e = import(&mut store, Format::Csv, &[bad])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.csv:line 3") && e.contains("heading_deg"),
        "{e}"
    );
    assert_eq!(store.count().unwrap(), 5);
}

#[test]
fn index_matches_brute_force_on_the_gb_extract() {
    let dir = tempfile::tempdir().unwrap();
    let files = gb_extract(dir.path());
    let mut store = SqliteStore::open_in_memory().unwrap();
    import(&mut store, Format::OurAirports, &files).unwrap();
    let index = SiteIndex::build(store.all_sites().unwrap());
    let all = SiteFilter {
        include_water: true,
        include_closed: true,
    };
    for (lat, lon, radius_m) in [
        (52.8311, -1.32806, 30_000.0),
        (57.0, -4.0, 80_000.0),
        (51.5, 0.0, 5_000.0),
    ] {
        let c = LatLon::new(lat, lon);
        let mut brute: Vec<&str> = index
            .sites()
            .iter()
            .filter(|s| distance_m(c, s.aiming_point()) <= radius_m)
            .map(|s| s.id.as_str())
            .collect();
        brute.sort_unstable();
        let mut got: Vec<&str> = index
            .within_radius(c, radius_m, all)
            .iter()
            .map(|h| h.site.id.as_str())
            .collect();
        got.sort_unstable();
        assert_eq!(got, brute, "radius query at {c:?}");

        let nearest = index.nearest(c, 5, all);
        let mut dists: Vec<f64> = index
            .sites()
            .iter()
            .map(|s| distance_m(c, s.aiming_point()))
            .collect();
        dists.sort_by(f64::total_cmp);
        for (h, d) in nearest.iter().zip(&dists) {
            assert!((h.distance_m - d).abs() < 1e-6);
        }
    }
}

/// Run the `reachmap` binary; (exit code, stdout, stderr).
fn reachmap(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args(args)
        .env_remove("REACHMAP_DB")
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_import_sites_near_show_and_reach_from_the_db() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("cli.db");
    let db = db.to_str().unwrap();
    let csv = data("sites/ema.csv");
    let (code, out, _) = reachmap(&["import", "csv", csv.to_str().unwrap(), "--db", db]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.starts_with("imported 5 sites (5 new, 0 updated)"),
        "{out}"
    );

    let (code, out, err) = reachmap(&[
        "sites",
        "near",
        "--lat",
        "52.8311",
        "--lon",
        "-1.32806",
        "--radius-km",
        "25",
        "--db",
        db,
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let fc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(fc["type"], "FeatureCollection");
    let feats = fc["features"].as_array().unwrap();
    // EGNX (0 km) and the two Nottingham City runways (19.4 km); Langar (29.6 km) is outside.
    assert_eq!(feats.len(), 3, "{out}");
    let p = &feats[0]["properties"];
    assert_eq!(p["id"], "csv:ema:EGNX-09-27");
    assert_eq!(
        (p["elevation_m"].as_f64(), p["elevation_source"].as_str()),
        (Some(93.3), Some("catalogue"))
    );
    assert_eq!(p["source"], "csv:ema");
    assert_eq!(feats[0]["geometry"]["type"], "LineString");

    let (code, out, _) = reachmap(&["sites", "show", "csv:ema:GB-0030-01-19", "--db", db]);
    assert_eq!(code, 0);
    assert!(out.contains("Langar Airfield 01/19"), "{out}");
    let (code, _, err) = reachmap(&["sites", "show", "nope", "--db", db]);
    assert_eq!(code, 2, "{err}");

    // The paper's EMA scenario (README): 6 km north of EGNX at 1088 m, reach from the DB.
    let (code, out, err) = reachmap(&[
        "reach",
        "--aircraft",
        "c182",
        "--db",
        db,
        "--radius-km",
        "40",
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
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let best = &doc["sites"][0];
    assert_eq!(best["site_id"], "csv:ema:EGNX-09-27");
    assert_eq!(best["reachable"], true);

    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "id,name,lat1,lon1,lat2,lon2\nx,X,52.9,-1.2,52.91,-1.2\ny,Y,52.9,-1.2,north,-1.2\n",
    )
    .unwrap();
    let (code, _, err) = reachmap(&["import", "csv", bad.to_str().unwrap(), "--db", db]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.csv:line 3") && err.contains("lat2") && err.contains("unchanged"),
        "{err}"
    );
    let (_, out, _) = reachmap(&["sites", "show", "csv:bad:x", "--db", db]);
    assert!(out.is_empty());
}

/// Import `bad` (a `format` file) with the real binary into a catalogue holding the EMA sites;
/// returns stderr after checking the exit code is 2 and the catalogue is unchanged.
fn refused_import(format: &str, name: &str, text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("c.db");
    let db = db.to_str().unwrap();
    let ema = data("sites/ema.csv");
    let (code, out, err) = reachmap(&["import", "csv", ema.to_str().unwrap(), "--db", db]);
    assert_eq!(code, 0, "{out}{err}");
    let before = SqliteStore::open(Path::new(db))
        .unwrap()
        .all_sites()
        .unwrap();
    let bad = dir.path().join(name);
    std::fs::write(&bad, text).unwrap();
    let (code, out, err) = reachmap(&["import", format, bad.to_str().unwrap(), "--db", db]);
    assert_eq!(code, 2, "{out}{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let after = SqliteStore::open(Path::new(db))
        .unwrap()
        .all_sites()
        .unwrap();
    assert_eq!(after, before, "the catalogue changed");
    err
}

#[test]
fn the_1e308_runway_is_refused_and_the_catalogue_unchanged() {
    let err = refused_import(
        "csv",
        "huge.csv",
        "id,lat,lon,heading_deg,length_m\nok,52.9,-1.2,90,400\nhuge,52.9,-1.2,90,1e308\n",
    );
    assert!(
        err.contains("huge.csv:line 3") && err.contains("not on the globe"),
        "{err}"
    );
    // Within the globe but longer than any runway: the range is named.
    let err = refused_import(
        "csv",
        "long.csv",
        "id,lat,lon,heading_deg,length_m\nlong,52.9,-1.2,90,25000\n",
    );
    assert!(
        err.contains("long.csv:line 2") && err.contains("20000"),
        "{err}"
    );
    let err = refused_import(
        "geojson",
        "huge.geojson",
        r#"{"type":"FeatureCollection","features":[{"type":"Feature",
            "properties":{"heading_deg":90,"length_m":1e308},
            "geometry":{"type":"Point","coordinates":[-1.2,52.9]}}]}"#,
    );
    assert!(err.contains("huge.geojson:feature 1"), "{err}");
    // SeeYou CUP: 1e308 nautical miles is infinite metres (it became an infinite length).
    let cup_head = "name,code,country,lat,lon,elev,style,rwdir,rwlen,rwwidth,freq,desc\n";
    let err = refused_import(
        "cup",
        "huge.cup",
        &format!("{cup_head}Field,F1,GB,5253.000N,00120.000W,50m,3,90,1e308nm,,,\n"),
    );
    assert!(
        err.contains("huge.cup:line 2") && err.contains("rwlen"),
        "{err}"
    );
    let err = refused_import(
        "cup",
        "high.cup",
        &format!("{cup_head}Field,F1,GB,5253.000N,00120.000W,1e308ft,3,90,400m,,,\n"),
    );
    assert!(
        err.contains("high.cup:line 2") && err.contains("elevation"),
        "{err}"
    );
    let err = refused_import(
        "csv",
        "negative.csv",
        "id,lat1,lon1,lat2,lon2,width_m\nw,52.9,-1.2,52.91,-1.2,-30\n",
    );
    assert!(
        err.contains("negative.csv:line 2") && err.contains("width_m"),
        "{err}"
    );
}

#[test]
fn the_unterminated_quote_is_refused_naming_its_line() {
    // Mid-file, the open quote swallows the next row (the csv crate would merge them).
    let err = refused_import(
        "csv",
        "quote.csv",
        "id,name,lat1,lon1,lat2,lon2\na,\"Alpha,52.9,-1.2,52.91,-1.2\nb,\"Bravo\",52.8,-1.2,52.81,-1.2\n",
    );
    assert!(
        err.contains("quote.csv:line 2") && err.contains("unterminated quote"),
        "{err}"
    );
    // In the last field of the file, which the csv crate just ends there.
    let err = refused_import(
        "csv",
        "end.csv",
        "id,name,lat1,lon1,lat2,lon2\na,Alpha,52.9,-1.2,52.91,-1.2\nb,Bravo,52.8,-1.2,52.81,\"-1.2",
    );
    assert!(
        err.contains("end.csv:line 3") && err.contains("unterminated quote"),
        "{err}"
    );
    let err = refused_import(
        "cup",
        "quote.cup",
        "name,code,country,lat,lon,elev,style,rwdir,rwlen,rwwidth,freq,desc\n\
         \"Field,F1,GB,5253.000N,00120.000W,50m,3,90,400m,,,\n\
         \"Other\",F2,GB,5254.000N,00120.000W,50m,3,90,400m,,,\n",
    );
    assert!(
        err.contains("quote.cup:line 2") && err.contains("unterminated quote"),
        "{err}"
    );
}

#[test]
fn the_duplicate_id_in_one_file_is_refused() {
    let err = refused_import(
        "csv",
        "dup.csv",
        "id,lat1,lon1,lat2,lon2\nx,52.9,-1.2,52.91,-1.2\ny,52.8,-1.2,52.81,-1.2\nx,52.7,-1.2,52.71,-1.2\n",
    );
    assert!(
        err.contains("dup.csv:line 4") && err.contains("`x` repeats the one at line 2"),
        "{err}"
    );
    let err = refused_import(
        "geojson",
        "dup.geojson",
        r#"{"type":"FeatureCollection","features":[
            {"type":"Feature","properties":{"id":"a"},
             "geometry":{"type":"LineString","coordinates":[[-1.2,52.9],[-1.2,52.91]]}},
            {"type":"Feature","properties":{"id":"a"},
             "geometry":{"type":"LineString","coordinates":[[-1.3,52.9],[-1.3,52.91]]}}]}"#,
    );
    assert!(
        err.contains("dup.geojson:feature 2") && err.contains("feature 1"),
        "{err}"
    );
}

/// The reach answer's landing headings, degrees, rounded to a tenth.
fn landing_headings_deg(doc: &serde_json::Value) -> Vec<f64> {
    doc["sites"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["landing_heading_deg"].as_f64().unwrap() * 10.0).round() / 10.0)
        .collect()
}

#[test]
fn a_one_way_site_offers_only_its_landing_direction_from_a_file_and_from_the_db() {
    // EGNX's real thresholds, landing only from the western one: 088.2° true (the OurAirports
    // le_heading_degT), never 268.2°.
    let dir = tempfile::tempdir().unwrap();
    let gj = dir.path().join("oneway.geojson");
    std::fs::write(
        &gj,
        r#"{"type":"FeatureCollection","features":[{"type":"Feature",
            "properties":{"id":"EGNX-09","elevation_m":93.3,"one_way":true},
            "geometry":{"type":"LineString","coordinates":[[-1.34957,52.830601],[-1.30667,52.831402]]}}]}"#,
    )
    .unwrap();
    let gj = gj.to_str().unwrap();
    let db = dir.path().join("oneway.db");
    let db = db.to_str().unwrap();
    let (code, out, err) = reachmap(&["import", "geojson", gj, "--db", db]);
    assert_eq!(code, 0, "{out} {err}");
    let ema = [
        "reach",
        "--aircraft",
        "c182",
        "--lat",
        "52.884909",
        "--lon",
        "-1.328115",
        "--alt",
        "1088",
        "--heading",
        "0",
    ];
    for source in [["--sites", gj], ["--db", db]] {
        let args: Vec<&str> = ema.iter().copied().chain(source).collect();
        let (code, out, err) = reachmap(&args);
        assert_eq!(code, 0, "{source:?}: {err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(landing_headings_deg(&doc), [88.2], "{source:?}: {out}");
    }
}
