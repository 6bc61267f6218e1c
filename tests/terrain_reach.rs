//! Terrain-aware reach against an independent reference: GeoTIFFs written through GDAL by the
//! test (a ridge across the track, a valley between two ridges, a cliff at the DEM's edge, a nodata
//! hole) and the real Cumberland Mountains of `data/dem/jacksboro_3arcsec.tif` with the real
//! McCreary County airport (K18I) on it. The reference samples each flown path every 5 m on the
//! bilinear surface GDAL's point sampler gives ([`GdalDem::elevation_m`], not the grid the check
//! walks) and finds the least slack (height above terrain minus the clearance that applies).
//!
//! Safety: the production slack is never above the reference's. Tightness: it is below it by at
//! most 5 % of the reference clearance plus one cell's relief plus the height the path loses
//! across one cell (and the reference's own 5 m sampling error).

use std::path::{Path, PathBuf};

use gdal::raster::Buffer;
use gdal::spatial_ref::SpatialRef;
use gdal::DriverManager;
use reachmap::catalogue::import::sites_file;
use reachmap::catalogue::landing::landing_options;
use reachmap::flight::manoeuvre::circuit::Circuit;
use reachmap::flight::manoeuvre::descent::{Descent, State};
use reachmap::flight::reach::terrain::{check_reach_terrain, FlownPath, PathPlan, TerrainSettings};
use reachmap::flight::reach::{
    reach, LandingOption, Margins, ReachQuery, ReachResult, StartTurns, CIRCUIT_SIGMA_HEIGHT_M,
};
use reachmap::flight::terrain::TerrainGrid;
use reachmap::flight::test_support::{c182, terrain_full_walk, terrain_verdicts};
use reachmap::flight::{Atmosphere, Physics, SpeedPolicy, TurnModel, Vec2, Wind};
use reachmap::geodesy::{LatLon, LocalFrame};
use reachmap::terrain::{DemCache, DemGrid, GdalDem, Terrain};

const NODATA: f64 = -9999.0;
/// 3″ pixels, as the shipped fine DEM.
const PIXEL_DEG: f64 = 1.0 / 1200.0;
/// Where the synthetic DEMs lie (45° N, 10° E); their frames are centred here.
const ORIGIN: LatLon = LatLon {
    lat_deg: 45.0,
    lon_deg: 10.0,
};

/// A Float32 GeoTIFF of 3″ pixels spanning `x` × `y` metres (east, north) of the frame at
/// [`ORIGIN`], with `z(local point)` at each pixel centre (`None`: nodata).
fn write_dem(path: &Path, x: (f64, f64), y: (f64, f64), z: impl Fn(Vec2) -> Option<f64>) {
    let frame = LocalFrame::new(ORIGIN);
    let (sw, ne) = (
        frame.to_latlon(Vec2::new(x.0, y.0)),
        frame.to_latlon(Vec2::new(x.1, y.1)),
    );
    let cols = ((ne.lon_deg - sw.lon_deg) / PIXEL_DEG).ceil() as usize;
    let rows = ((ne.lat_deg - sw.lat_deg) / PIXEL_DEG).ceil() as usize;
    let driver = DriverManager::get_driver_by_name("GTiff").unwrap();
    let mut ds = driver
        .create_with_band_type::<f32, _>(path, cols, rows, 1)
        .unwrap();
    ds.set_geo_transform(&[sw.lon_deg, PIXEL_DEG, 0.0, ne.lat_deg, 0.0, -PIXEL_DEG])
        .unwrap();
    ds.set_spatial_ref(&SpatialRef::from_epsg(4326).unwrap())
        .unwrap();
    let mut band = ds.rasterband(1).unwrap();
    band.set_no_data_value(Some(NODATA)).unwrap();
    let mut data = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        for c in 0..cols {
            let p = LatLon::new(
                ne.lat_deg - (r as f64 + 0.5) * PIXEL_DEG,
                sw.lon_deg + (c as f64 + 0.5) * PIXEL_DEG,
            );
            data.push(z(frame.to_local(p)).unwrap_or(NODATA) as f32);
        }
    }
    band.write((0, 0), (cols, rows), &mut Buffer::new((cols, rows), data))
        .unwrap();
}

fn descent() -> Descent {
    Descent {
        polar: c182(),
        wind: Wind::Calm,
        turn_model: TurnModel::instant(45f64.to_radians()),
        atmosphere: Atmosphere::Isa,
        policy: SpeedPolicy::BestGlide,
        physics: Physics::SmallAngle,
    }
}

fn query(alt_m: f64, heading_deg: f64) -> ReachQuery {
    ReachQuery {
        start: State {
            position: Vec2::ZERO,
            alt_m,
            heading_rad: heading_deg.to_radians(),
            time_s: 0.0,
        },
        delay_s: 3.0,
        circuit_bank_rad: 45f64.to_radians(),
        circuit_speeds: Default::default(),
        margins: Margins::default(),
    }
}

/// A site landing north at `iap` (local metres of the aircraft's frame), elevation `z`.
fn site(index: usize, iap: Vec2, z: f64) -> LandingOption {
    LandingOption {
        site_index: index,
        iap,
        landing_heading_rad: 0.0,
        elevation_m: z,
    }
}

/// What the dense reference found on one flown path.
#[derive(Debug)]
struct Reference {
    /// Least slack over known terrain (m), with the path's clearance above terrain there.
    slack_m: f64,
    clearance_m: f64,
    /// Largest relief of the 2 × 2 posts around a sample.
    relief_m: f64,
    /// Steepest descent of the path (m per m).
    slope: f64,
    /// Some sample lay over unknown terrain.
    unknown: bool,
}

/// The reference: every part of `path` sampled every 5 m on GDAL's bilinear surface.
fn reference(
    dem: &GdalDem,
    frame: &LocalFrame,
    path: &FlownPath,
    s: &TerrainSettings,
) -> Reference {
    let g = dem.geo_transform();
    let (w, h) = dem.size();
    let mut out = Reference {
        slack_m: f64::INFINITY,
        clearance_m: f64::INFINITY,
        relief_m: 0.0,
        slope: 0.0,
        unknown: false,
    };
    let sample = |p: Vec2, alt: f64, required: f64, out: &mut Reference| {
        let ll = frame.to_latlon(p);
        // Posts are pixel centres; the terrain between them is known, the outer half pixel
        // (where GDAL's sampler holds the edge value) is not between posts: unknown, as the
        // check says.
        let (u, v) = ((ll.lon_deg - g[0]) / g[1], (ll.lat_deg - g[3]) / g[5]);
        let between = u >= 0.5 && v >= 0.5 && u <= w as f64 - 0.5 && v <= h as f64 - 0.5;
        let Some(z) = dem.elevation_m(ll).unwrap().filter(|_| between) else {
            out.unknown = true;
            return;
        };
        let col = (u - 0.5).floor();
        let row = (v - 0.5).floor();
        if col >= 0.0 && row >= 0.0 && (col as usize) + 1 < w && (row as usize) + 1 < h {
            let posts: Vec<f64> = dem
                .read_window::<f64>(col as usize, row as usize, 2, 2)
                .unwrap();
            if posts.iter().all(|&v| v != NODATA) {
                let hi = posts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let lo = posts.iter().copied().fold(f64::INFINITY, f64::min);
                out.relief_m = out.relief_m.max(hi - lo);
            }
        }
        if alt - z - required < out.slack_m {
            out.slack_m = alt - z - required;
            out.clearance_m = alt - z;
        }
    };
    let c = s.clearances;
    for (part, required) in [
        (&path.en_route, c.en_route_m()),
        (&path.circuit, c.circuit_m()),
    ] {
        for w in part.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = (b.position - a.position).norm();
            if len > 0.0 {
                out.slope = out.slope.max((a.alt_m - b.alt_m) / len);
            }
            let n = (len / 5.0).ceil().max(1.0) as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                sample(
                    a.position + (b.position - a.position) * t,
                    a.alt_m + (b.alt_m - a.alt_m) * t,
                    required,
                    &mut out,
                );
            }
        }
    }
    for k in &path.key_points {
        sample(k.position, k.alt_m, c.circuit_m(), &mut out);
    }
    out
}

/// Solve and check `options` from `query` over the DEM at `dem_path` in `frame`, then hold every
/// checked option to the reference; returns the results.
fn checked(
    dem_path: &Path,
    frame: &LocalFrame,
    q: &ReachQuery,
    options: &[LandingOption],
) -> Vec<ReachResult> {
    let d = descent();
    let settings = TerrainSettings::default();
    let cache = DemCache::open(dem_path, 16 << 20).unwrap();
    let grid = DemGrid::new(&cache, frame).unwrap();
    let gdal = GdalDem::open(dem_path).unwrap();
    let cell = grid.geometry();
    let diagonal = cell.col_step_m().hypot(cell.row_step_m());
    let mut results = reach(&d, q, options).unwrap();
    check_reach_terrain(
        &d,
        q,
        &StartTurns::new(&d, q).unwrap(),
        &mut results,
        &grid,
        &settings,
    )
    .unwrap();
    let delayed = d.delay(q.start, q.delay_s, f64::NEG_INFINITY).unwrap();
    let turns = d.turn_paths(delayed).unwrap();
    let best = d.polar.best_glide();
    for r in &results {
        let Some(t) = r.terrain else {
            assert!(r.turn_rad.is_none(), "{r:?}");
            continue;
        };
        let sigma = d
            .atmosphere
            .sigma(r.option.elevation_m + CIRCUIT_SIGMA_HEIGHT_M);
        let circuit =
            Circuit::at_bank(best.v_eas_mps, best.glide_ratio, sigma, q.circuit_bank_rad).unwrap();
        let path = PathPlan::new(&d, q, delayed, &turns, &circuit, r)
            .unwrap()
            .unwrap()
            .flown(&d)
            .unwrap();
        let reference = reference(&gdal, frame, &path, &settings);
        assert_eq!(
            t.first_unknown.is_some(),
            reference.unknown,
            "{t:?} {reference:?}"
        );
        let Some(c) = t.critical else {
            assert!(reference.slack_m.is_infinite());
            continue;
        };
        let slack = c.clearance_m() - t.required_clearance_m;
        let sampling =
            (reference.relief_m / cell.col_step_m().min(cell.row_step_m()) + reference.slope) * 5.0;
        let bound = 0.05 * reference.clearance_m.abs()
            + reference.relief_m
            + reference.slope * diagonal
            + sampling;
        assert!(
            slack <= reference.slack_m + 1e-6,
            "unsafe: slack {slack} above the reference {reference:?} ({t:?})"
        );
        assert!(
            slack >= reference.slack_m - bound,
            "too pessimistic: slack {slack}, reference {reference:?}, bound {bound}"
        );
        if reference.slack_m < 0.0 {
            assert!(t.blocked && !r.reachable, "{t:?}");
        }
        eprintln!(
            "site {} {:.0}°: slack {slack:.1} m, reference {:.1} m, bound {bound:.1} m, blocked {}",
            r.option.site_index,
            r.option.landing_heading_rad.to_degrees(),
            reference.slack_m,
            t.blocked
        );
    }
    results
}

fn by_site(results: &[ReachResult], i: usize) -> &ReachResult {
    results.iter().find(|r| r.option.site_index == i).unwrap()
}

/// A 1100 m ridge across the track 6 km north blocks the site 14 km north that the flat earth
/// calls reachable; the critical point is on the ridge.
#[test]
fn a_ridge_across_the_track_blocks_the_site_behind_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ridge.tif");
    write_dem(&path, (-8000.0, 8000.0), (-3000.0, 20_000.0), |p| {
        Some(200.0 + 900.0 * (-((p.y - 6000.0) / 300.0).powi(2)).exp())
    });
    let frame = LocalFrame::new(ORIGIN);
    let q = query(1500.0, 0.0);
    let options = [site(0, Vec2::new(0.0, 14_000.0), 200.0)];
    let flat = reach(&descent(), &q, &options).unwrap();
    assert!(flat[0].reachable, "{:?}", flat[0]);
    let results = checked(&path, &frame, &q, &options);
    let t = results[0].terrain.unwrap();
    assert!(t.blocked && !results[0].reachable, "{t:?}");
    let c = t.critical.unwrap();
    assert!((c.position.y - 6000.0).abs() < 400.0, "{c:?}");
    assert!(c.terrain_m > 1000.0 && t.first_unknown.is_none() && !t.coarse);
}

/// Down a valley between two 1200 m ridges the site ahead stays reachable; the site beyond the
/// eastern ridge is blocked.
#[test]
fn a_valley_between_two_ridges_lets_the_path_along_it_through() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("valley.tif");
    write_dem(&path, (-9000.0, 12_000.0), (-3000.0, 20_000.0), |p| {
        let ridge = |x0: f64| 1000.0 * (-((p.x - x0) / 500.0).powi(2)).exp();
        Some(200.0 + ridge(-2500.0) + ridge(2500.0))
    });
    let frame = LocalFrame::new(ORIGIN);
    let q = query(1400.0, 0.0);
    let options = [
        site(0, Vec2::new(0.0, 14_000.0), 200.0),
        site(1, Vec2::new(7000.0, 11_000.0), 200.0),
    ];
    let results = checked(&path, &frame, &q, &options);
    let (along, beyond) = (by_site(&results, 0), by_site(&results, 1));
    assert!(along.reachable, "{along:?}");
    assert!(!along.terrain.unwrap().blocked);
    let t = beyond.terrain.unwrap();
    assert!(t.blocked && !beyond.reachable, "{t:?}");
    assert!(t.critical.unwrap().terrain_m > 900.0, "{t:?}");
    assert_eq!(results[0].option.site_index, 0);
}

/// An 800 m plateau that ends in a cliff at the DEM's northern edge: the path over it is checked
/// (and blocked: it crosses the plateau too low), and beyond the edge the terrain is unknown, said
/// where it starts, not taken as sea level.
#[test]
fn a_cliff_at_the_dem_edge_is_checked_and_beyond_it_is_unknown() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cliff.tif");
    write_dem(&path, (-8000.0, 8000.0), (-3000.0, 8000.0), |p| {
        Some(if p.y > 5000.0 { 800.0 } else { 200.0 })
    });
    let frame = LocalFrame::new(ORIGIN);
    let q = query(1500.0, 0.0);
    let options = [site(0, Vec2::new(0.0, 14_000.0), 200.0)];
    let results = checked(&path, &frame, &q, &options);
    let t = results[0].terrain.unwrap();
    let u = t.first_unknown.unwrap();
    assert!((u.y - 8000.0).abs() < 200.0, "{u:?}");
    let c = t.critical.unwrap();
    assert_eq!(c.terrain_m, 800.0);
    assert!(c.position.y > 4900.0 && c.position.y < 8100.0, "{c:?}");
    assert!(t.blocked, "{t:?}");
}

/// A nodata hole under the track: unknown there, stated; the known ground elsewhere is checked.
#[test]
fn a_nodata_hole_is_unknown_not_sea_level() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hole.tif");
    write_dem(&path, (-8000.0, 8000.0), (-3000.0, 20_000.0), |p| {
        ((p - Vec2::new(0.0, 6000.0)).norm() > 1000.0).then_some(250.0)
    });
    let frame = LocalFrame::new(ORIGIN);
    let q = query(1500.0, 0.0);
    let options = [site(0, Vec2::new(0.0, 14_000.0), 200.0)];
    let results = checked(&path, &frame, &q, &options);
    let t = results[0].terrain.unwrap();
    let u = t.first_unknown.unwrap();
    assert!((u.y - 5000.0).abs() < 200.0, "{u:?}");
    assert!(!t.blocked && results[0].reachable, "{t:?}");
    assert_eq!(t.critical.unwrap().terrain_m, 250.0);
}

/// The real Cumberland Mountains (236–1076 m) and the real McCreary County airport (K18I,
/// runway 04/22) on the shipped 3″ DEM: aircraft south and east of it over the ridges.
#[test]
fn cumberland_mountains_reach_k18i_against_the_reference() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data");
    let dem = data.join("dem/jacksboro_3arcsec.tif");
    let sites = sites_file::load(&data.join("sites/cumberland.csv")).unwrap();
    let k18i: Vec<_> = sites.iter().take(1).cloned().collect();
    assert_eq!(k18i[0].id, "K18I-04-22");
    let mut blocked = 0;
    for (lat, lon, alt, heading) in [
        (36.60, -84.25, 2200.0, 300.0),
        (36.52, -84.18, 2400.0, 0.0),
        (36.62, -84.32, 1500.0, 330.0),
        (36.50, -84.30, 1800.0, 0.0),
    ] {
        let frame = LocalFrame::new(LatLon::new(lat, lon));
        let options = landing_options(k18i.iter().enumerate(), &frame);
        let results = checked(&dem, &frame, &query(alt, heading), &options);
        blocked += results
            .iter()
            .filter(|r| r.terrain.is_some_and(|t| t.blocked))
            .count();
    }
    eprintln!("{blocked} blocked options");
}

/// Over the real Cumberland Mountains with the four Cumberland sites, from 40 seeded random
/// starts (position, altitude, heading, calm or a constant wind): every option's verdict as
/// `check_reach_terrain` finds it, taking only the glide altitudes that can matter, equals to the
/// bit the full walk's: the flown path with every altitude taken, checked cell by cell.
#[test]
fn cumberland_verdicts_equal_the_full_walk() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data");
    let cache = DemCache::open(&data.join("dem/jacksboro_3arcsec.tif"), 16 << 20).unwrap();
    let sites = sites_file::load(&data.join("sites/cumberland.csv")).unwrap();
    let settings = TerrainSettings::default();
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut checked, mut blocked) = (0, 0);
    for case in 0..40 {
        let start = LatLon::new(uniform(36.45, 36.75), uniform(-84.45, -84.05));
        let (alt, heading) = (uniform(900.0, 2500.0), uniform(0.0, 360.0));
        let wind = if case % 2 == 0 {
            Wind::Calm
        } else {
            Wind::Constant(Vec2::heading(uniform(0.0, 6.3)) * uniform(0.0, 10.0))
        };
        let d = Descent { wind, ..descent() };
        let frame = LocalFrame::new(start);
        let grid = DemGrid::new(&cache, &frame).unwrap();
        let options = landing_options(sites.iter().enumerate(), &frame);
        let q = query(alt, heading);
        let mut results = reach(&d, &q, &options).unwrap();
        let want = terrain_full_walk(&d, &q, &results, &grid, &settings);
        check_reach_terrain(
            &d,
            &q,
            &StartTurns::new(&d, &q).unwrap(),
            &mut results,
            &grid,
            &settings,
        )
        .unwrap();
        let got = terrain_verdicts(&results);
        assert_eq!(got, want, "case {case}: {start:?} at {alt:.0} m");
        checked += got.iter().filter(|g| g.2.is_some()).count();
        blocked += got
            .iter()
            .filter(|g| g.2.is_some_and(|t| t.blocked))
            .count();
    }
    assert!(
        checked > 100 && blocked > 10,
        "{checked} checked, {blocked} blocked"
    );
    eprintln!("{checked} options checked, {blocked} blocked");
}
