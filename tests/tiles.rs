//! Tiles end to end: a rendered tile decoded back from its PNG agrees with the field it encodes.

use reachmap::flight::manoeuvre::circuit::Circuit;
use reachmap::flight::reach::height::ReachHeightOptions;
use reachmap::flight::table::glide_table::{GlideTable, TableGrid};
use reachmap::flight::test_support::{c182, exact_start_alt_m};
use reachmap::geodesy::{LatLon, LocalFrame};
use reachmap::tiles::encode::field_png::terrarium_pixels;
use reachmap::tiles::encode::png_encode::{encode, Effort};
use reachmap::tiles::encode::terrarium;
use reachmap::tiles::field::inputs::{FieldInputs, GeoTarget};
use reachmap::tiles::field::sample::sample_tile;
use reachmap::tiles::grid::xyz::TileId;

/// C182 best glide (method §3): V_io (EAS) and L/D.
const V_IO: f64 = 46.1150;
const G: f64 = 13.3731;

/// A tile's RGBA as a map client sees it (a transparent colour expanded to alpha 0).
fn decode_png(bytes: &[u8]) -> (u32, Vec<u8>) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, buf)
}

#[test]
fn still_air_flat_single_site_tile_is_the_analytic_cone() {
    // One site (EMA-like: 93 m, runway 27) and the paper model's still-air table (σ ≡ 1, best
    // glide: the glide ratio is G at every altitude); flat ground.
    use reachmap::flight::manoeuvre::descent::Descent;
    use reachmap::flight::{Atmosphere, Physics, SpeedPolicy, TurnModel, Wind};
    let iap = LatLon::new(52.8311, -1.3281);
    let circuit = Circuit::at_bank(V_IO, G, 1.0, 45f64.to_radians()).unwrap();
    let heading = 270f64.to_radians();
    let targets = [GeoTarget::new(0, iap, heading, 93.0, &circuit)];
    let descent = Descent {
        polar: c182(),
        wind: Wind::Calm,
        turn_model: TurnModel::default(),
        atmosphere: Atmosphere::SeaLevel,
        policy: SpeedPolicy::BestGlide,
        physics: Physics::SmallAngle,
    };
    let table = GlideTable::for_descent(&descent, TableGrid::standard()).unwrap();
    let inputs = FieldInputs {
        targets: &targets,
        descent: &descent,
        table: &table,
        options: ReachHeightOptions::default(),
        cap_alt_m: 4000.0,
    };
    let tile = TileId::containing(iap, 10).unwrap();
    let png = encode(
        &terrarium_pixels(&sample_tile(tile, 256, &inputs).unwrap()),
        Effort::Small,
    )
    .unwrap();
    let (w, px) = decode_png(&png);
    assert_eq!(w, 256);
    let frame = LocalFrame::new(iap);
    let mut checked = 0;
    for row in (3..256).step_by(11) {
        for col in (5..256).step_by(13) {
            let i = ((row * 256 + col) * 4) as usize;
            assert_eq!(px[i + 3], 255, "pixel ({col}, {row}) should be reachable");
            let got = terrarium::decode([px[i], px[i + 1], px[i + 2]]);
            let p = frame.to_local(tile.pixel_centre(col, row, 256));
            let j = circuit.join(reachmap::flight::Vec2::ZERO, heading, p);
            let cone = 93.0 + j.height_m + (j.point - p).norm() / G;
            // Terrarium resolution 1/256 m; tangent-plane differences stay below 0.05 %.
            let tol = 5f64.max(0.005 * (cone - 93.0 - j.height_m));
            assert!(
                (got - cone).abs() < tol,
                "({col}, {row}): {got} vs cone {cone}"
            );
            checked += 1;
        }
    }
    assert!(checked > 300);
}

#[test]
fn terrarium_pixels_equal_the_exact_minimum_over_sites_in_a_wind_profile() {
    use reachmap::flight::manoeuvre::descent::Descent;
    use reachmap::flight::{
        Atmosphere, Hemisphere, Physics, SpeedPolicy, TurnModel, Wind, WindProfile,
    };
    use reachmap::tiles::field::reach_map::ReachMap;
    let sites =
        reachmap::catalogue::import::sites_file::load(std::path::Path::new("data/sites/ema.csv"))
            .unwrap();
    let polar = c182();
    let kt = 1852.0 / 3600.0;
    let wind = Wind::Profile(
        WindProfile::rule_of_thumb(250f64.to_radians(), 25.0 * kt, 60.0, Hemisphere::Northern)
            .unwrap(),
    );
    let descent = Descent {
        polar: polar.clone(),
        wind: wind.clone(),
        turn_model: TurnModel::instant(45f64.to_radians()),
        atmosphere: Atmosphere::Isa,
        policy: SpeedPolicy::Optimal,
        physics: Physics::ENERGY,
    };
    let table = GlideTable::for_descent(&descent, TableGrid::standard()).unwrap();
    let map = ReachMap::new(
        &sites,
        descent,
        std::sync::Arc::new(table),
        ReachHeightOptions::default(),
        3000.0,
    );
    let tile = TileId::containing(LatLon::new(52.87, -1.1), 10).unwrap();
    let (grid, targets) = map.tile(tile, 256).unwrap();
    let png = encode(&terrarium_pixels(&grid), Effort::Small).unwrap();
    let (_, px) = decode_png(&png);
    let mut checked = 0;
    for row in (7..256).step_by(31) {
        for col in (3..256).step_by(29) {
            let i = ((row * 256 + col) * 4) as usize;
            let ll = tile.pixel_centre(col, row, 256);
            let frame = LocalFrame::new(ll);
            // Exact: the minimum over every landing direction of every site, each at its Table 1 join.
            let exact = targets
                .iter()
                .map(|t| {
                    let local = t.in_frame(&frame);
                    let (_, _, join, join_alt) = local.join_for(reachmap::flight::Vec2::ZERO);
                    let (chi, d) = (join.bearing(), join.norm());
                    exact_start_alt_m(&polar, &wind, Physics::ENERGY, chi, join_alt, d)
                })
                .fold(f64::INFINITY, f64::min);
            if exact > 3000.0 {
                assert_eq!(
                    px[i + 3],
                    0,
                    "({col}, {row}) above the cap must be transparent"
                );
                continue;
            }
            assert_eq!(px[i + 3], 255, "({col}, {row}) reachable at {exact}");
            let got = terrarium::decode([px[i], px[i + 1], px[i + 2]]);
            let floor = grid.cells[(row * 256 + col) as usize].unwrap().join_alt_m;
            let tol = 5f64.max(0.005 * (exact - floor));
            assert!(
                (got - exact).abs() < tol,
                "({col}, {row}): tile {got} vs exact {exact}"
            );
            checked += 1;
        }
    }
    assert!(checked > 50, "{checked}");
    // The point query agrees with the tile pixel and names a shipped site.
    let p = tile.pixel_centre(100, 100, 256);
    let at = map.at(p).unwrap().unwrap();
    let cell = grid.cells[100 * 256 + 100].unwrap();
    assert!((at.required_alt_m - cell.required_alt_m).abs() < 1.0);
    assert!(sites.iter().any(|s| s.id == at.site_id));
}

/// Collects imported sites in memory.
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

fn ema_state() -> std::sync::Arc<reachmap::http::state::AppState> {
    ema_state_with(reachmap::config::Config::default().map_cache_bytes)
}

/// The East Midlands catalogue in a state keeping at most `map_cache_bytes` of maps.
fn ema_state_with(map_cache_bytes: usize) -> std::sync::Arc<reachmap::http::state::AppState> {
    use reachmap::http::state::{AppState, Catalogue};
    let mut sink = VecSink::default();
    reachmap::catalogue::import::csv::read(
        std::path::Path::new("data/sites/ema.csv"),
        "ema",
        &mut sink,
    )
    .unwrap();
    let config = reachmap::config::Config {
        data_dir: "data".into(),
        map_cache_bytes,
        ..Default::default()
    };
    let state = std::sync::Arc::new(AppState::new(config));
    state.replace_catalogue(Catalogue::new(sink.0), 1);
    state.set_ready(true);
    state
}

async fn get(
    app: &axum::Router,
    uri: &str,
    inm: Option<&str>,
) -> (u16, axum::http::HeaderMap, Vec<u8>) {
    use tower::ServiceExt;
    let mut req = axum::http::Request::get(uri).header("host", "127.0.0.1:8080");
    if let Some(e) = inm {
        req = req.header("if-none-match", e);
    }
    let resp = app
        .clone()
        .oneshot(req.body(axum::body::Body::empty()).unwrap())
        .await
        .unwrap();
    let status = resp.status().as_u16();
    let headers = resp.headers().clone();
    let body = axum::body::to_bytes(resp.into_body(), 1 << 26)
        .await
        .unwrap()
        .to_vec();
    (status, headers, body)
}

/// A `/metrics` gauge's value.
async fn gauge(app: &axum::Router, name: &str) -> usize {
    let (_, _, body) = get(app, "/metrics", None).await;
    let text = String::from_utf8(body).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{name} ")))
        .unwrap_or_else(|| panic!("no {name} in {text}"))
        .parse()
        .unwrap()
}

/// The finding: every (aircraft, wind case) map (about 18 MB over the world catalogue) was
/// kept without bound. The map cache is bounded in bytes and `/metrics` shows its use; a map
/// larger than the whole cache is built for its request and not kept.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_map_cache_is_bounded_in_bytes_and_shown_in_metrics() {
    let t = TileId::containing(LatLon::new(52.87, -1.1), 10).unwrap();
    let uri = format!("/v1/tiles/c182/calm/10/{}/{}.png", t.x, t.y);
    let app = reachmap::http::app(ema_state());
    assert_eq!(gauge(&app, "reachmap_map_cache_bytes").await, 0);
    assert_eq!(get(&app, &uri, None).await.0, 200);
    let held = gauge(&app, "reachmap_map_cache_bytes").await;
    assert!(held > 0, "the map is kept");
    assert!(held <= gauge(&app, "reachmap_map_cache_capacity_bytes").await);
    assert!(
        gauge(&app, "reachmap_tile_cache_bytes").await > 0,
        "and its tile"
    );
    let app = reachmap::http::app(ema_state_with(held - 1));
    assert_eq!(get(&app, &uri, None).await.0, 200);
    assert_eq!(
        gauge(&app, "reachmap_map_cache_bytes").await,
        0,
        "too big to keep"
    );
    assert_eq!(
        gauge(&app, "reachmap_map_cache_capacity_bytes").await,
        held - 1
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tile_is_served_fast_encoded_then_smaller_with_the_same_etag_and_pixels() {
    let app = reachmap::http::app(ema_state());
    for suffix in ["png", "terrarium.png"] {
        let t = TileId::containing(LatLon::new(52.87, -1.1), 10).unwrap();
        let uri = format!("/v1/tiles/c182/calm/10/{}/{}.{suffix}", t.x, t.y);
        let (status, h, fast) = get(&app, &uri, None).await;
        assert_eq!(status, 200);
        let etag = h["etag"].to_str().unwrap().to_string();
        assert!(etag.starts_with("W/\""), "{etag}");
        // The background re-encoding swaps the cached tile for a smaller one.
        let started = std::time::Instant::now();
        let small = loop {
            let (status, h, body) = get(&app, &uri, None).await;
            assert_eq!((status, h["etag"].to_str().unwrap()), (200, etag.as_str()));
            if body.len() < fast.len() {
                break body;
            }
            assert!(started.elapsed().as_secs() < 60, "{uri} never re-encoded");
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        };
        assert!(
            small.len() * 10 < fast.len() * 8,
            "{uri}: {} -> {} bytes",
            fast.len(),
            small.len()
        );
        assert_eq!(decode_png(&small), decode_png(&fast), "{uri}");
        // A client holding the fast tile's ETag revalidates to a 304.
        assert_eq!(get(&app, &uri, Some(&etag)).await.0, 304);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_tiles_etag_bounds_tilejson_legend_point_and_raster() {
    let app = reachmap::http::app(ema_state());
    let t = TileId::containing(LatLon::new(52.87, -1.1), 10).unwrap();
    let uri = format!("/v1/tiles/c182/calm/10/{}/{}.png", t.x, t.y);
    let (status, h, body) = get(&app, &uri, None).await;
    assert_eq!(status, 200);
    assert_eq!(h["content-type"], "image/png");
    assert_eq!(h["cache-control"], "public, max-age=60, must-revalidate");
    let etag = h["etag"].to_str().unwrap().to_string();
    assert_eq!(decode_png(&body).0, 256);
    // Rendered: the field's and the encoder's milliseconds; then served from the tile cache.
    let timing = h["server-timing"].to_str().unwrap();
    let durations: Vec<f64> = ["field;dur=", "encode;dur="]
        .iter()
        .map(|k| {
            let after = &timing[timing.find(k).unwrap_or_else(|| panic!("{timing}")) + k.len()..];
            after.split(',').next().unwrap().parse().unwrap()
        })
        .collect();
    assert!(durations.iter().all(|&ms| ms > 0.0), "{timing}");
    let (status, h, body) = get(&app, &uri, Some(&etag)).await;
    assert_eq!((status, body.len()), (304, 0));
    assert_eq!(h["server-timing"], "cache;desc=hit");
    let (status, _, body) = get(
        &app,
        &format!("/v1/tiles/c182/calm/10/{}/{}@2x.terrarium.png", t.x, t.y),
        None,
    )
    .await;
    assert_eq!((status, decode_png(&body).0), (200, 512));
    // Far from every site (Pacific) and below the minimum zoom: 404, never 500.
    let far = TileId::containing(LatLon::new(-20.0, -140.0), 10).unwrap();
    assert_eq!(
        get(
            &app,
            &format!("/v1/tiles/c182/calm/10/{}/{}.png", far.x, far.y),
            None
        )
        .await
        .0,
        404
    );
    assert_eq!(
        get(&app, "/v1/tiles/c182/calm/2/1/1.png", None).await.0,
        404
    );
    for bad in [
        "/v1/tiles/c182/calm/10/5000/1.png",
        "/v1/tiles/c182/calm/99/0/0.png",
        "/v1/tiles/c182/calm/10/1/x.png",
        "/v1/tiles/c182/calm/10/1/1.jpg",
    ] {
        assert_eq!(get(&app, bad, None).await.0, 400, "{bad}");
    }
    assert_eq!(
        get(&app, "/v1/tiles/nosuch/calm/10/1/1.png", None).await.0,
        404
    );
    assert_eq!(
        get(&app, "/v1/tiles/c182/nosuch/10/1/1.png", None).await.0,
        404
    );
    // TileJSON 3.0 with absolute URLs and bounds around the sites.
    let (status, _, body) = get(&app, "/v1/tiles/c182/calm/tilejson.json", None).await;
    assert_eq!(status, 200);
    let tj: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(tj["tilejson"], "3.0.0");
    assert_eq!(
        tj["tiles"][0],
        "http://127.0.0.1:8080/v1/tiles/c182/calm/{z}/{x}/{y}.png"
    );
    let b = tj["bounds"].as_array().unwrap();
    assert!(b[0].as_f64().unwrap() < -1.35 && b[2].as_f64().unwrap() > -0.9);
    let (status, h, _) = get(&app, "/v1/tiles/legend.png", None).await;
    assert_eq!(
        (status, h["content-type"].to_str().unwrap()),
        (200, "image/png")
    );
    // The point answer.
    let (status, _, body) = get(
        &app,
        "/v1/reach/height?lat=52.95&lon=-1.2&aircraft=c182&wind_case=calm",
        None,
    )
    .await;
    assert_eq!(status, 200);
    let r: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(r["reachable"], true);
    assert!(r["site_id"].as_str().unwrap().starts_with("ema:"));
    for k in [
        "required_alt_m",
        "landing_heading_deg",
        "join_lat",
        "join_lon",
        "join_alt_m",
    ] {
        assert!(r[k].is_number(), "{k}: {r}");
    }
    assert_eq!(
        get(&app, "/v1/reach/height?lat=95&lon=0", None).await.0,
        422
    );
    // The raster, read back through GDAL.
    let (status, h, body) = get(
        &app,
        "/v1/raster?bbox=-1.4,52.8,-1.0,53.0&res_m=500&aircraft=c182&wind_case=calm",
        None,
    )
    .await;
    assert_eq!(
        (status, h["content-type"].to_str().unwrap()),
        (200, "image/tiff")
    );
    let name = "/vsimem/tiles_test_raster.tif";
    gdal::vsi::create_mem_file(name, body).unwrap();
    let ds = gdal::Dataset::open(name).unwrap();
    let gt = ds.geo_transform().unwrap();
    assert_eq!((gt[0], gt[3]), (-1.4, 53.0));
    let band = ds.rasterband(1).unwrap();
    assert_eq!(band.no_data_value(), Some(-9999.0));
    let (w, hgt) = ds.raster_size();
    let data = band.read_band_as::<f32>().unwrap();
    // Cell (col, row) agrees with the point answer at its centre.
    let (col, row) = (w / 3, hgt / 2);
    let lon = gt[0] + (col as f64 + 0.5) * gt[1];
    let lat = gt[3] + (row as f64 + 0.5) * gt[5];
    let (_, _, body) = get(&app, &format!("/v1/reach/height?lat={lat}&lon={lon}"), None).await;
    let r: serde_json::Value = serde_json::from_slice(&body).unwrap();
    let cell = f64::from(data.data()[row * w + col]);
    // Same field, evaluated in two tangent planes (the raster block's and the point's own): they
    // differ by the planes' distortion, parts per million of the glide distance.
    assert!(
        (cell - r["required_alt_m"].as_f64().unwrap()).abs() < 0.1,
        "{cell} vs {r}"
    );
    assert_eq!(
        get(&app, "/v1/raster?bbox=-10,40,10,60&res_m=10", None)
            .await
            .0,
        422
    );
    // The same field as a Cloud-Optimized GeoTIFF: GDAL reports the COG layout, same values.
    let (status, h, body) = get(
        &app,
        "/v1/raster?bbox=-1.4,52.8,-1.0,53.0&res_m=500&aircraft=c182&wind_case=calm&format=cog",
        None,
    )
    .await;
    assert_eq!(status, 200);
    assert!(h["content-disposition"]
        .to_str()
        .unwrap()
        .contains("reach.cog.tif"));
    let name = "/vsimem/tiles_test_raster.cog.tif";
    gdal::vsi::create_mem_file(name, body).unwrap();
    let cog = gdal::Dataset::open(name).unwrap();
    use gdal::Metadata;
    assert_eq!(
        cog.metadata_item("LAYOUT", "IMAGE_STRUCTURE").as_deref(),
        Some("COG")
    );
    let cog_data = cog.rasterband(1).unwrap().read_band_as::<f32>().unwrap();
    assert_eq!(cog_data.data(), data.data());
    let (status, _, body) = get(
        &app,
        "/v1/raster?bbox=-1.4,52.8,-1.0,53.0&res_m=500&aircraft=c182&wind_case=calm&format=png",
        None,
    )
    .await;
    assert_eq!(status, 400);
    assert!(String::from_utf8_lossy(&body).contains("format"));
}

#[test]
fn cli_raster_writes_a_georeferenced_float32_geotiff() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reach.tif");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args([
            "raster",
            "--bbox",
            "-1.5,52.75,-0.8,53.0",
            "--res-m",
            "400",
            "--aircraft",
            "c182",
            "--wind",
            "270/15kt",
        ])
        .args(["--sites", "data/sites/ema.csv", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let ds = gdal::Dataset::open(&out).unwrap();
    let gt = ds.geo_transform().unwrap();
    assert_eq!((gt[0], gt[3]), (-1.5, 53.0));
    // 400 m cells: 400 / 111 132 degrees of latitude.
    assert!((gt[5] + 400.0 / 111_132.0).abs() < 1e-12);
    assert_eq!(ds.spatial_ref().unwrap().auth_code().unwrap(), 4326);
    let band = ds.rasterband(1).unwrap();
    assert_eq!(band.band_type(), gdal::raster::GdalDataType::Float32);
    assert_eq!(band.no_data_value(), Some(-9999.0));
    let data = band.read_band_as::<f32>().unwrap();
    // Every cell is reachable below 3000 m this close to five runways; minimum near a join altitude.
    let min = data.data().iter().copied().fold(f32::INFINITY, f32::min);
    assert!(data.data().iter().all(|v| *v != -9999.0));
    assert!((36.9 + 152.4..400.0).contains(&f64::from(min)), "{min}");
    // Bad input is a one-line usage error, exit code 2.
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args([
            "raster",
            "--bbox",
            "1,2,3",
            "--aircraft",
            "c182",
            "--sites",
            "data/sites/ema.csv",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--bbox"));
}

/// McCreary County airport (K18I, from `data/sites/cumberland.csv`, the one site on the DEM) on a
/// server checking paths against the shipped 3″ Jacksboro DEM.
fn cumberland_state() -> std::sync::Arc<reachmap::http::state::AppState> {
    use reachmap::http::state::{AppState, Catalogue};
    let mut sink = VecSink::default();
    reachmap::catalogue::import::csv::read(
        std::path::Path::new("data/sites/cumberland.csv"),
        "cumberland",
        &mut sink,
    )
    .unwrap();
    let config = reachmap::config::Config {
        data_dir: "data".into(),
        ..Default::default()
    };
    let dem = reachmap::terrain::DemCache::open(
        std::path::Path::new("data/dem/jacksboro_3arcsec.tif"),
        16 << 20,
    )
    .unwrap();
    let state = std::sync::Arc::new(AppState::new(config).with_terrain(std::sync::Arc::new(dem)));
    let k18i = sink.0.into_iter().filter(|s| s.name.contains("McCreary"));
    state.replace_catalogue(Catalogue::new(k18i.collect()), 1);
    state.set_ready(true);
    state
}

/// South-east of McCreary County airport (K18I) over the Cumberland ridges the terrain-aware
/// reachable height is never below a dense reference (the straight glide to the same join, sampled
/// every 10 m on GDAL's bilinear surface, held to the circuit clearance within 3 km of the site —
/// more than any circuit area — and the en-route one beyond) and at most 5 % plus one cell's relief
/// (and the height lost across a cell) above the same reference held to the en-route clearance
/// everywhere. Where the terrain raises it, it says so and names the critical point.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn terrain_aware_reach_height_over_the_cumberland_mountains() {
    use reachmap::terrain::{GdalDem, Terrain};
    let app = reachmap::http::app(cumberland_state());
    let dem = GdalDem::open(std::path::Path::new("data/dem/jacksboro_3arcsec.tif")).unwrap();
    let k18i = LatLon::new(36.695525, -84.391345);
    let mut limited = 0;
    for (lat, lon) in [
        (36.62, -84.30),
        (36.60, -84.25),
        (36.55, -84.20),
        (36.66, -84.33),
        (36.52, -84.28),
    ] {
        let uri = format!("/v1/reach/height?lat={lat}&lon={lon}&aircraft=c182&wind_case=calm");
        let (status, _, body) = get(&app, &uri, None).await;
        assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
        let on: serde_json::Value = serde_json::from_slice(&body).unwrap();
        let (_, _, body) = get(&app, &format!("{uri}&terrain=false"), None).await;
        let off: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(on["terrain"], true, "{on}");
        assert_eq!(off["terrain"], false);
        assert!(off.get("terrain_limited").is_none(), "{off}");
        if on["reachable"] != true {
            continue;
        }
        let h = on["required_alt_m"].as_f64().unwrap();
        let join = LatLon::new(
            on["join_lat"].as_f64().unwrap(),
            on["join_lon"].as_f64().unwrap(),
        );
        let join_alt = on["join_alt_m"].as_f64().unwrap();
        // The flat glide to this join: still air, so the same slope all the way.
        let frame = LocalFrame::new(LatLon::new(lat, lon));
        let j = frame.to_local(join);
        let flat_same_join = {
            let (_, _, body) = get(&app, &format!("{uri}&terrain=false"), None).await;
            let v: serde_json::Value = serde_json::from_slice(&body).unwrap();
            (v["join_lat"] == on["join_lat"]).then(|| v["required_alt_m"].as_f64().unwrap())
        };
        let Some(flat) = flat_same_join else {
            // The terrain moved the answer to another landing: it is no lower than the flat one.
            assert!(h >= off["required_alt_m"].as_f64().unwrap() - 1e-6);
            continue;
        };
        let slope = (flat - join_alt) / j.norm();
        let site = frame.to_local(k18i);
        let (mut low, mut high, mut relief) = (flat, flat, 0.0f64);
        let n = (j.norm() / 10.0).ceil() as usize;
        for k in 0..=n {
            let q = j * (k as f64 / n as f64);
            let Some(z) = dem.elevation_m(frame.to_latlon(q)).unwrap() else {
                continue;
            };
            let lost = q.norm() * slope;
            let near_site = (q - site).norm() < 3000.0;
            low = low.max(z + if near_site { 50.0 } else { 150.0 } + lost);
            high = high.max(z + 150.0 + lost);
            relief = relief.max(
                dem.elevation_m(frame.to_latlon(q + reachmap::flight::Vec2::new(80.0, 95.0)))
                    .unwrap()
                    .map_or(0.0, |z2| (z2 - z).abs()),
            );
        }
        assert!(
            h >= low - 1e-6,
            "({lat}, {lon}): {h} below the reference {low}"
        );
        let bound = 0.05 * (high - join_alt) + relief + slope * 120.0;
        assert!(
            h <= high + bound,
            "({lat}, {lon}): {h} more than {bound} above the reference {high}"
        );
        assert!(h >= flat - 1e-6);
        if on["terrain_limited"] == true {
            limited += 1;
            assert!(h > flat, "{on}");
            assert!(on["critical_lat"].is_number() && on["critical_terrain_m"].is_number());
        }
        assert_eq!(on["terrain_state"], "checked", "{on}");
        eprintln!(
            "({lat}, {lon}): flat {flat:.0} m, terrain {h:.0} m, reference {low:.0}..{high:.0} m"
        );
    }
    assert!(limited > 0, "the ridges raise the height somewhere");
}

/// The isolines over East Midlands, checked against the raster of the same box and cells: every
/// vertex of the 1 000 m line lies between two neighbouring cells on either side of 1 000 m.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn contours_separate_the_raster_cells_below_and_above_their_level() {
    let app = reachmap::http::app(ema_state());
    let q = "bbox=-1.6,52.6,-0.9,53.1&res_m=500";
    let (status, h, body) = get(
        &app,
        &format!("/v1/contours/c182/calm.geojson?{q}&interval_m=500"),
        None,
    )
    .await;
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    assert_eq!(h["content-type"], "application/geo+json");
    let doc: serde_json::Value = serde_json::from_slice(&body).unwrap();
    let levels: Vec<f64> = doc["features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["properties"]["required_alt_m"].as_f64().unwrap())
        .collect();
    assert!(levels.contains(&1000.0), "{levels:?}");
    assert!(levels.iter().all(|l| l % 500.0 == 0.0));
    let (_, _, tif) = get(
        &app,
        &format!("/v1/raster?{q}&aircraft=c182&wind_case=calm"),
        None,
    )
    .await;
    let name = "/vsimem/tiles_test_contours.tif";
    gdal::vsi::create_mem_file(name, tif).unwrap();
    let ds = gdal::Dataset::open(name).unwrap();
    let gt = ds.geo_transform().unwrap();
    let (w, _) = ds.raster_size();
    let cells = ds.rasterband(1).unwrap().read_band_as::<f32>().unwrap();
    let cap = doc["cap_alt_m"].as_f64().unwrap();
    let value = |c: usize, r: usize| {
        let v = f64::from(cells.data()[r * w + c]);
        if v == -9999.0 {
            cap
        } else {
            v
        }
    };
    let line = doc["features"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["properties"]["required_alt_m"] == 1000.0)
        .unwrap();
    let mut vertices = 0;
    for part in line["geometry"]["coordinates"].as_array().unwrap() {
        for p in part.as_array().unwrap() {
            let (lon, lat) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
            // Cell units with centres on integers; 1e-7° coordinates are within 1e-4 cells.
            let x = (lon - gt[0]) / gt[1] - 0.5;
            let y = (lat - gt[3]) / gt[5] - 0.5;
            let (a, b) = if (y - y.round()).abs() < 1e-3 {
                let r = y.round() as usize;
                (
                    value(x.floor() as usize, r),
                    value(x.floor() as usize + 1, r),
                )
            } else {
                assert!(
                    (x - x.round()).abs() < 1e-3,
                    "({x}, {y}) is on no cell edge"
                );
                let c = x.round() as usize;
                (
                    value(c, y.floor() as usize),
                    value(c, y.floor() as usize + 1),
                )
            };
            assert!((a < 1000.0) != (b < 1000.0), "vertex between {a} and {b} m");
            vertices += 1;
        }
    }
    assert!(vertices > 20, "{vertices}");
    // Bad input: 4xx problems naming the parameter.
    for (uri, status, name) in [
        (
            format!("/v1/contours/c182/calm.geojson?{q}&interval_m=0"),
            422,
            "interval_m",
        ),
        (
            format!("/v1/contours/c182/calm.geojson?{q}&interval_m=1e9"),
            422,
            "interval_m",
        ),
        (
            "/v1/contours/c182/calm.geojson?bbox=-10,40,10,60&res_m=10".to_string(),
            422,
            "res_m",
        ),
        (format!("/v1/contours/c182/calm.json?{q}"), 400, "wind_case"),
        (format!("/v1/contours/c182/nope.geojson?{q}"), 404, ""),
    ] {
        let (s, h, body) = get(&app, &uri, None).await;
        assert_eq!(s, status, "{uri}: {}", String::from_utf8_lossy(&body));
        assert_eq!(h["content-type"], "application/problem+json", "{uri}");
        assert!(String::from_utf8_lossy(&body).contains(name), "{uri}");
    }
}

/// `/v1/raster` and `/v1/contours` over the Cumberland ridges on a server with a DEM: the
/// terrain-aware field (method §14.11, eq 90), stated in the GeoTIFF's metadata; never below
/// the flat-earth field of the same cells, raised somewhere by the ridges, equal to the point
/// answer of `/v1/reach/height` at a cell's centre; `terrain=false` is the flat field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn terrain_aware_raster_and_contours_over_the_cumberland_mountains() {
    use gdal::Metadata;
    let app = reachmap::http::app(cumberland_state());
    let q = "bbox=-84.35,36.55,-84.20,36.67&res_m=1000&aircraft=c182&wind_case=calm";
    let read = |name: &str, body: Vec<u8>| {
        let path = format!("/vsimem/tiles_test_{name}.tif");
        gdal::vsi::create_mem_file(&path, body).unwrap();
        let ds = gdal::Dataset::open(&path).unwrap();
        let data = ds.rasterband(1).unwrap().read_band_as::<f32>().unwrap();
        (ds, data.data().to_vec())
    };
    let (status, _, body) = get(&app, &format!("/v1/raster?{q}"), None).await;
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    let (on, on_values) = read("terrain_on", body);
    assert_eq!(on.metadata_item("TERRAIN", "").as_deref(), Some("checked"));
    assert_eq!(
        on.metadata_item("TERRAIN_CLEARANCE_M", "").as_deref(),
        Some("150")
    );
    let (_, _, body) = get(&app, &format!("/v1/raster?{q}&terrain=false"), None).await;
    let (off, off_values) = read("terrain_off", body);
    assert_eq!(off.metadata_item("TERRAIN", "").as_deref(), Some("off"));
    let mut raised = 0;
    for (t, f) in on_values.iter().zip(&off_values) {
        match (*t == -9999.0, *f == -9999.0) {
            (false, false) => {
                // The flat field is the tile kernel's (within its 1 m tolerance of the exact
                // table answer); terrain only ever raises the height.
                assert!(t + 1.0 >= *f, "terrain {t} below flat {f}");
                raised += usize::from(*t > f + 10.0);
            }
            (true, _) => {}
            (false, true) => panic!("reachable over terrain ({t}) but not over a flat earth"),
        }
    }
    assert!(raised > 0, "the ridges raise the height somewhere");
    let gt = on.geo_transform().unwrap();
    let (w, h) = on.raster_size();
    let (col, row) = (w / 2, h / 3);
    let (lat, lon) = (
        gt[3] + (row as f64 + 0.5) * gt[5],
        gt[0] + (col as f64 + 0.5) * gt[1],
    );
    let (_, _, body) = get(
        &app,
        &format!("/v1/reach/height?lat={lat}&lon={lon}&aircraft=c182&wind_case=calm"),
        None,
    )
    .await;
    let point: serde_json::Value = serde_json::from_slice(&body).unwrap();
    let cell = f64::from(on_values[row * w + col]);
    // The same cell walk in two tangent planes (the raster's centre, the point's own).
    assert!(
        (cell - point["required_alt_m"].as_f64().unwrap()).abs() < 1.0,
        "{cell} vs {point}"
    );
    // Too many cells for a terrain-aware raster over HTTP: 422 naming res_m; fine flat.
    let big = "bbox=-84.6,36.4,-84.0,36.8&res_m=100&aircraft=c182&wind_case=calm";
    let (status, _, body) = get(&app, &format!("/v1/raster?{big}"), None).await;
    assert_eq!(status, 422);
    assert!(String::from_utf8_lossy(&body).contains("res_m"));
    assert_eq!(
        get(&app, &format!("/v1/raster?{big}&terrain=false"), None)
            .await
            .0,
        200
    );
    // The contours of the same field say how they used the terrain.
    let (status, _, body) = get(
        &app,
        "/v1/contours/c182/calm.geojson?bbox=-84.35,36.55,-84.20,36.67&res_m=1000&interval_m=250",
        None,
    )
    .await;
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    let doc: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(doc["terrain"]["terrain"], true, "{}", doc["terrain"]);
    assert!(!doc["features"].as_array().unwrap().is_empty());
}

/// The C182's calm-air reach map over the Cumberland sites (up to 3000 m) and the shipped
/// 3″ Jacksboro DEM (16 MiB of blocks): what the terrain tile tests render.
fn cumberland_map_and_dem() -> (
    reachmap::tiles::field::reach_map::ReachMap,
    reachmap::terrain::DemCache,
) {
    let sites = cumberland_sites();
    let aircraft = reachmap::aircraft::resolve("c182").unwrap();
    let map = reachmap::tiles::field::reach_map::ReachMap::for_aircraft(
        &sites,
        &aircraft,
        reachmap::flight::Wind::Calm,
        &Default::default(),
        3000.0,
    )
    .unwrap();
    let dem = reachmap::terrain::DemCache::open(
        std::path::Path::new("data/dem/jacksboro_3arcsec.tif"),
        16 << 20,
    )
    .unwrap();
    (map, dem)
}

/// The four Cumberland sites of `data/sites/cumberland.csv`.
fn cumberland_sites() -> Vec<reachmap::catalogue::Site> {
    let mut sink = VecSink::default();
    reachmap::catalogue::import::csv::read(
        std::path::Path::new("data/sites/cumberland.csv"),
        "cumberland",
        &mut sink,
    )
    .unwrap();
    sink.0
}

/// Terrain-aware XYZ tiles over the Cumberland Mountains (the shipped 3″ Jacksboro DEM, the four
/// real sites around it, C182 in calm air) against the per-pixel cell walk of `raster --dem` and
/// `/v1/reach/height` (`reach_height_over_terrain` on the DEM itself, in the plane of the pixel's
/// block, where the tile takes its flat value), every
/// 8th pixel of a z10 tile (DEM cells, the sweep unpooled) and of a z9 tile (pooled 3 × 2 cells):
/// never more than 1 m (the tile kernel's tolerance) below the walk, and above it by at most
/// 5 % of the height above the join plus one cell's relief (the largest of the DEM) and the
/// glide over one pooled cell. Where the walk met no data the tile says so; nowhere is it below
/// the flat tile; the ridges raise it somewhere.
#[test]
fn terrain_aware_tiles_hold_to_the_per_pixel_walk_over_the_cumberland_mountains() {
    use reachmap::flight::numeric::stop::NeverStop;
    use reachmap::flight::reach::terrain::{reach_height_over_terrain, TerrainSettings};
    use reachmap::terrain::DemGrid;
    use reachmap::tiles::field::sample::block_frame;
    use reachmap::tiles::field::sweep_cache::{SweepCache, DEFAULT_SWEEP_CACHE_BYTES};
    let (map, dem) = cumberland_map_and_dem();
    let (cols, rows) = dem.size();
    let mut relief = 0.0f64;
    for r in 0..rows as i64 - 1 {
        for c in 0..cols as i64 - 1 {
            let z: Vec<f64> = [(0, 0), (1, 0), (0, 1), (1, 1)]
                .iter()
                .filter_map(|(dc, dr)| dem.pixel_m(c + dc, r + dr).unwrap())
                .collect();
            if z.len() == 4 {
                let hi = z.iter().copied().fold(f64::MIN, f64::max);
                let lo = z.iter().copied().fold(f64::MAX, f64::min);
                relief = relief.max(hi - lo);
            }
        }
    }
    let settings = TerrainSettings::default();
    let opts = ReachHeightOptions::default();
    let sweeps = SweepCache::new(DEFAULT_SWEEP_CACHE_BYTES);
    for (z, x, y, pooled_cell_m) in [(10, 272, 400, 93.0), (9, 136, 200, 3.0 * 93.0)] {
        let tile = TileId::new(z, x, y).unwrap();
        let (grid, unknown) = map
            .tile_over_terrain(tile, 256, &dem, &sweeps, &settings, &NeverStop)
            .unwrap();
        let (flat, _) = map.tile(tile, 256).unwrap();
        let b = tile.bounds();
        let geo = map.candidates(&b);
        let lons: Vec<f64> = (0..256)
            .map(|c| tile.pixel_centre(c, 0, 256).lon_deg)
            .collect();
        let lats: Vec<f64> = (0..256)
            .map(|r| tile.pixel_centre(0, r, 256).lat_deg)
            .collect();
        let (mut checked, mut limited, mut over_unknown, mut worst) = (0, 0, 0, 0.0f64);
        for r in (3..256).step_by(8) {
            for c in (5..256).step_by(8) {
                let i = r * 256 + c;
                // The walk in the plane the tile takes this pixel's flat value in (its block's).
                let (_, _, frame) = block_frame(&lons, &lats, c / 16 * 16, r / 16 * 16);
                let fine = DemGrid::new(&dem, &frame).unwrap();
                let local: Vec<_> = geo.iter().map(|t| t.in_frame(&frame)).collect();
                let p = frame.to_local(LatLon::new(lats[r], lons[c]));
                let walk = reach_height_over_terrain(
                    p,
                    &local,
                    map.table(),
                    &opts,
                    map.cap_alt_m(),
                    &fine,
                    &settings,
                )
                .unwrap();
                match (grid.cells[i], walk) {
                    (Some(g), Some((w, t))) => {
                        let (g, h) = (g.required_alt_m, w.required_alt_m);
                        let bound = 0.05 * (h - w.join_alt_m) + relief + pooled_cell_m / 9.0;
                        assert!(
                            g >= h - 1.0,
                            "{z}/{x}/{y} ({c}, {r}): tile {g} below walk {h}"
                        );
                        assert!(
                            g <= h + bound,
                            "{z}/{x}/{y} ({c}, {r}): tile {g} more than {bound} above walk {h}"
                        );
                        worst = worst.max(g - h);
                        if t.flat_glide.first_unknown.is_some() {
                            assert!(unknown[i], "{z}/{x}/{y} ({c}, {r}): the walk met no data");
                            over_unknown += 1;
                        }
                        limited += usize::from(t.limited());
                        checked += 1;
                    }
                    (None, None) => {}
                    // The sweep may raise a value past the cap the walk stays just under.
                    (None, Some((w, _))) => assert!(
                        w.required_alt_m + 0.05 * (w.required_alt_m - w.join_alt_m) + relief
                            >= map.cap_alt_m(),
                        "{z}/{x}/{y} ({c}, {r}): tile unreachable, walk {w:?}"
                    ),
                    (Some(g), None) => panic!("{z}/{x}/{y} ({c}, {r}): tile {g:?}, walk none"),
                }
            }
        }
        for (i, (t, f)) in grid.cells.iter().zip(&flat.cells).enumerate() {
            if let (Some(t), Some(f)) = (t, f) {
                assert!(
                    t.required_alt_m >= f.required_alt_m - 1.0,
                    "{z}/{x}/{y} pixel {i}: {t:?} below the flat tile's {f:?}"
                );
            }
        }
        eprintln!(
            "{z}/{x}/{y}: {checked} pixels checked, {limited} raised, {over_unknown} over no data, \
             tile at most {worst:.1} m above the walk (largest cell relief {relief:.1} m)"
        );
        assert!(
            checked > 500 && limited > 20,
            "{checked} checked, {limited} raised"
        );
    }
}

/// Terrain-aware tiles over the Cumberland Mountains read off join fields kept in a
/// [`SweepCache`](reachmap::tiles::field::sweep_cache::SweepCache): a tile rendered with warm
/// fields (swept before by itself and by its neighbour) has exactly the values, so the encoded
/// bytes, of one rendered cold, sweeps nothing more, and a cache whose budget is below what
/// the tiles sweep drops fields to keep it (and still renders the same tiles).
#[test]
fn terrain_tiles_from_warm_sweeps_are_the_cold_ones_and_the_cache_keeps_its_budget() {
    use reachmap::flight::numeric::stop::NeverStop;
    use reachmap::flight::reach::terrain::TerrainSettings;
    use reachmap::tiles::field::sweep_cache::SweepCache;
    let (map, dem) = cumberland_map_and_dem();
    let settings = TerrainSettings::default();
    let (here, east) = (
        TileId::new(10, 272, 400).unwrap(),
        TileId::new(10, 273, 400).unwrap(),
    );
    let render = |tile, sweeps: &SweepCache| {
        let (grid, unknown) = map
            .tile_over_terrain(tile, 64, &dem, sweeps, &settings, &NeverStop)
            .unwrap();
        let png = encode(&terrarium_pixels(&grid), Effort::Fast).unwrap();
        (grid.cells, unknown, png)
    };
    let warm = SweepCache::new(1 << 30);
    let cold_here = render(here, &warm);
    let swept_here = warm.stats();
    assert!(
        swept_here.chunks_swept > 0 && swept_here.bytes > 0,
        "{swept_here:?}"
    );
    let cold_east = render(east, &SweepCache::new(1 << 30));
    assert_eq!(
        render(east, &warm),
        cold_east,
        "east from fields its neighbour swept"
    );
    let swept = warm.stats();
    assert_eq!(
        render(here, &warm),
        cold_here,
        "a warm tile is the cold one"
    );
    assert_eq!(warm.stats(), swept, "a warm tile sweeps nothing");
    assert_eq!(swept.evicted, 0);
    // A budget of half what the two tiles swept: fields are dropped, the budget holds.
    let small = SweepCache::new(swept.bytes / 2);
    for tile in [here, east, here] {
        let got = render(tile, &small);
        assert_eq!(
            got,
            if tile == here { &cold_here } else { &cold_east }.clone()
        );
        let s = small.stats();
        assert!(s.bytes <= small.budget_bytes(), "{s:?}");
    }
    assert!(small.stats().evicted > 0, "{:?}", small.stats());
    // No budget: every tile sweeps its own.
    let none = SweepCache::new(0);
    assert_eq!(render(here, &none), cold_here);
    assert_eq!((none.stats().fields, none.stats().bytes), (0, 0));
}

/// The tile routes on a server with a DEM: terrain-aware by default, `terrain=false` and other
/// clearances give other tiles with other ETags, bad clearances are 422 problems naming the
/// parameter, and the TileJSON states the DEM and clearances and carries them in its tile URL.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tile_routes_take_the_terrain_parameters() {
    let app = reachmap::http::app(cumberland_state());
    let base = "/v1/tiles/c182/calm/11/544/800.terrarium.png";
    let (status, h, on) = get(&app, base, None).await;
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&on));
    let etag = |h: &axum::http::HeaderMap| h["etag"].to_str().unwrap().to_string();
    let (status, h_off, off) = get(&app, &format!("{base}?terrain=false"), None).await;
    assert_eq!(status, 200);
    let (status, h_hi, hi) = get(&app, &format!("{base}?terrain_clearance_m=600"), None).await;
    assert_eq!(status, 200);
    assert!(on != off && on != hi && off != hi, "three different tiles");
    assert!(etag(&h) != etag(&h_off) && etag(&h) != etag(&h_hi));
    let (status, h_same, same) = get(
        &app,
        &format!("{base}?terrain_clearance_m=150&circuit_clearance_m=50"),
        None,
    )
    .await;
    assert_eq!(status, 200);
    assert_eq!(etag(&h_same), etag(&h), "the defaults, spelt out");
    assert_eq!(decode_png(&same), decode_png(&on));
    for (query, name) in [
        ("terrain_clearance_m=-1", "terrain_clearance_m"),
        ("circuit_clearance_m=200", "circuit_clearance_m"),
        (
            "terrain_clearance_m=100&circuit_clearance_m=120",
            "circuit_clearance_m",
        ),
    ] {
        let (status, _, body) = get(&app, &format!("{base}?{query}"), None).await;
        let problem: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(status, 422, "{query}: {problem}");
        assert_eq!(problem["invalid_params"][0]["name"], name, "{problem}");
    }
    let (status, _, _) = get(&app, &format!("{base}?clearance=1"), None).await;
    assert_eq!(status, 400, "an unknown parameter");
    let (_, _, body) = get(&app, "/v1/tiles/c182/calm/tilejson.json", None).await;
    let tj: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(tj["terrain"], "checked", "{tj}");
    assert_eq!(tj["terrain_dem"], "data/dem/jacksboro_3arcsec.tif");
    assert_eq!(tj["terrain_clearance_m"], 150.0);
    let cell = tj["terrain_cell_m"].as_f64().unwrap();
    assert!((cell - 92.6).abs() < 0.5, "{cell}");
    assert!(tj["tiles"][0]
        .as_str()
        .unwrap()
        .ends_with(".png?terrain_clearance_m=150&circuit_clearance_m=50"));
    let (_, _, body) = get(
        &app,
        "/v1/tiles/c182/calm/tilejson.json?terrain=false",
        None,
    )
    .await;
    let tj: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(tj["terrain"], "off", "{tj}");
    assert!(tj["tiles"][0].as_str().unwrap().ends_with("?terrain=false"));
    // Without a DEM: no terrain statement, and terrain=true is refused.
    let flat = reachmap::http::app(ema_state());
    let (_, _, body) = get(&flat, "/v1/tiles/c182/calm/tilejson.json", None).await;
    let tj: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert!(tj.get("terrain").is_none(), "{tj}");
    let (status, _, _) = get(
        &flat,
        "/v1/tiles/c182/calm/10/510/337.png?terrain=true",
        None,
    )
    .await;
    assert_eq!(status, 422);
}
