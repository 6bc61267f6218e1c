//! Terrain tests on real files: rasters written through GDAL inside the test (GeoTIFF, SRTM
//! `.hgt`, a projected CRS) and read back, and the shipped DEMs at known points.

use std::path::{Path, PathBuf};

use gdal::raster::{Buffer, RasterCreationOptions};
use gdal::spatial_ref::SpatialRef;
use gdal::{Dataset, DriverManager};
use reachmap::geodesy::LatLon;
use reachmap::terrain::{GdalDem, Terrain, TerrainError};

const NODATA: f64 = -32768.0;

/// v(c, r) = 100 + 10·c + 1000·r: bilinear interpolation of a linear field is exact, so the
/// expected value anywhere between pixel centres is the same formula at fractional (c, r).
fn linear(c: f64, r: f64) -> f64 {
    100.0 + 10.0 * c + 1000.0 * r
}

/// A 4 × 3 Int16 GeoTIFF, 0.5° pixels, origin (10° E, 50° N), EPSG:4326, pixel (3, 2) nodata.
fn write_geotiff(path: &Path, epsg: u32) {
    let driver = DriverManager::get_driver_by_name("GTiff").unwrap();
    let mut ds = driver
        .create_with_band_type::<i16, _>(path, 4, 3, 1)
        .unwrap();
    ds.set_geo_transform(&[10.0, 0.5, 0.0, 50.0, 0.0, -0.5])
        .unwrap();
    ds.set_spatial_ref(&SpatialRef::from_epsg(epsg).unwrap())
        .unwrap();
    let mut band = ds.rasterband(1).unwrap();
    band.set_no_data_value(Some(NODATA)).unwrap();
    let mut data = Vec::new();
    for r in 0..3 {
        for c in 0..4 {
            data.push(if (c, r) == (3, 2) {
                NODATA as i16
            } else {
                linear(c as f64, r as f64) as i16
            });
        }
    }
    band.write((0, 0), (4, 3), &mut Buffer::new((4, 3), data))
        .unwrap();
}

#[test]
fn geotiff_written_through_gdal_reads_back_georeferenced_bilinear_with_nodata() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.tif");
    write_geotiff(&path, 4326);

    let raw = Dataset::open(&path).unwrap();
    assert_eq!(
        raw.geo_transform().unwrap(),
        [10.0, 0.5, 0.0, 50.0, 0.0, -0.5]
    );
    assert_eq!(raw.spatial_ref().unwrap().auth_code().unwrap(), 4326);

    let dem = GdalDem::open(&path).unwrap();
    assert_eq!(dem.size(), (4, 3));
    // Centre of pixel (1, 1): lon 10.75, lat 49.25 → the pixel value.
    let at = |lat, lon| dem.elevation_m(LatLon::new(lat, lon)).unwrap();
    assert_eq!(at(49.25, 10.75), Some(linear(1.0, 1.0)));
    // Between centres: lon 10.9 → c = 0.9/0.5 − 0.5 = 1.3; lat 49.1 → r = 1.3.
    let v = at(49.1, 10.9).unwrap();
    assert!((v - linear(1.3, 1.3)).abs() < 1e-9, "{v}");
    // Within half a pixel of the west edge the edge column is held: c clamps to 0.
    let v = at(49.25, 10.1).unwrap();
    assert!((v - linear(0.0, 1.0)).abs() < 1e-9, "{v}");
    // Inside the nodata pixel (3, 2): no elevation.
    assert_eq!(at(48.75, 11.75), None);
    // Pixel (2, 2) with the nodata neighbour (3, 2) in its stencil: weights renormalised over
    // the valid centres (2,1), (3,1), (2,2) — a value of the plane stays on it.
    let v = at(48.85, 11.4).unwrap();
    let expect = {
        // c = 1.4/0.5 − 0.5 = 2.3, r = 1.15/0.5 − 0.5 = 1.8: stencil (2..3, 1..2), tx 0.3, ty 0.8.
        let (tx, ty) = (0.3, 0.8);
        let w = [(1.0 - tx) * (1.0 - ty), tx * (1.0 - ty), (1.0 - tx) * ty];
        let vals = [linear(2.0, 1.0), linear(3.0, 1.0), linear(2.0, 2.0)];
        w.iter().zip(vals).map(|(w, v)| w * v).sum::<f64>() / w.iter().sum::<f64>()
    };
    assert!((v - expect).abs() < 1e-9, "{v} vs {expect}");
    // Outside the raster.
    assert_eq!(at(51.0, 10.5), None);
    assert_eq!(at(49.0, 9.99), None);
    assert!(matches!(
        dem.elevation_m(LatLon::new(f64::NAN, 10.0)),
        Err(TerrainError::NotFinite { .. })
    ));
}

#[test]
fn projected_crs_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("utm.tif");
    write_geotiff(&path, 32630);
    let err = GdalDem::open(&path).unwrap_err();
    assert!(matches!(err, TerrainError::UnsupportedCrs { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("UTM zone 30N") && msg.contains("gdalwarp -t_srs EPSG:4326"),
        "{msg}"
    );
}

#[test]
fn srtm_hgt_tile_reads_with_its_implicit_georeference() {
    // An SRTM-3 tile N36W085 (1201 × 1201, 3″) written by GDAL's SRTMHGT driver; GDAL derives
    // the georeference from the file name alone.
    let dir = tempfile::tempdir().unwrap();
    let mem = DriverManager::get_driver_by_name("MEM").unwrap();
    let mut ds = mem
        .create_with_band_type::<i16, _>("", 1201, 1201, 1)
        .unwrap();
    let d = 1.0 / 1200.0;
    ds.set_geo_transform(&[-85.0 - d / 2.0, d, 0.0, 37.0 + d / 2.0, 0.0, -d])
        .unwrap();
    ds.set_spatial_ref(&SpatialRef::from_epsg(4326).unwrap())
        .unwrap();
    let data: Vec<i16> = (0..1201 * 1201).map(|i| (i % 1201) as i16).collect();
    ds.rasterband(1)
        .unwrap()
        .write((0, 0), (1201, 1201), &mut Buffer::new((1201, 1201), data))
        .unwrap();
    let path: PathBuf = dir.path().join("N36W085.hgt");
    let hgt = DriverManager::get_driver_by_name("SRTMHGT").unwrap();
    ds.create_copy(&hgt, &path, &RasterCreationOptions::new())
        .unwrap();
    drop(ds);

    let dem = GdalDem::open(&path).unwrap();
    // Column c is at lon −85 + c/1200, value c: at lon −84.5 + 0.3/1200, c = 600.3.
    let v = dem
        .elevation_m(LatLon::new(36.5, -84.5 + 0.3 / 1200.0))
        .unwrap()
        .unwrap();
    assert!((v - 600.3).abs() < 1e-6, "{v}");
}

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/dem")
        .join(rel)
}

/// Centre of the 3″ pixel of the fine DEM containing `p` (edges from data/README.md).
fn fine_pixel_centre(p: LatLon) -> LatLon {
    let d = 1.0 / 1200.0;
    let (west, north) = (-84.41375, 36.44625 + 344.0 * d);
    let c = ((p.lon_deg - west) / d).floor();
    let r = ((north - p.lat_deg) / d).floor();
    LatLon::new(north - (r + 0.5) * d, west + (c + 0.5) * d)
}

#[test]
fn shipped_dems_at_known_points() {
    // K18I McCreary County (36.695525, −84.391345): `gdallocationinfo` gives 379 m for the pixel
    // containing it in both the fine DEM and the VRT (data/README.md); at the pixel centre
    // bilinear interpolation returns the pixel value itself.
    let k18i = fine_pixel_centre(LatLon::new(36.695525, -84.391345));
    let fine = GdalDem::open(&data("jacksboro_3arcsec.tif")).unwrap();
    let vrt = GdalDem::open(&data("reachmap.vrt")).unwrap();
    assert!(fine
        .elevation_m(k18i)
        .unwrap()
        .is_some_and(|v| (v - 379.0).abs() < 1e-6));
    // The VRT's origin is written to 1e-9° (−180.000416667), a 4e-7-pixel offset: 1 cm at most.
    let near = |v: Option<f64>, want: f64| v.is_some_and(|v| (v - want).abs() < 0.01);
    assert!(near(vrt.elevation_m(k18i).unwrap(), 379.0));
    // Precedence check points of data/README.md (fine / world / VRT), at pixel centres.
    for (lat, lon, fine_m) in [
        (36.60, -84.30, 470.0),
        (36.50, -84.15, 276.0),
        (36.70, -84.10, 401.0),
    ] {
        let p = fine_pixel_centre(LatLon::new(lat, lon));
        assert!(near(vrt.elevation_m(p).unwrap(), fine_m), "{p:?}");
        assert!(near(fine.elevation_m(p).unwrap(), fine_m), "{p:?}");
    }
    let world = GdalDem::open(&data("world_5arcmin.tif")).unwrap();
    // Mid-Atlantic is ocean: nodata. Denver (39.7392, −104.9903) is in
    // row 603, column 900 (row = ⌊(90 − lat)·12⌋); that cell holds 1622 m.
    assert_eq!(world.elevation_m(LatLon::new(30.0, -40.0)).unwrap(), None);
    let denver_cell = LatLon::new(90.0 - (603.0 + 0.5) / 12.0, -180.0 + (900.0 + 0.5) / 12.0);
    assert_eq!(world.elevation_m(denver_cell).unwrap(), Some(1622.0));
    // EGNX via the VRT, bilinear between coarse cells: 84 m in data/README.md (83.7 numpy).
    let egnx = vrt
        .elevation_m(LatLon::new(52.8311, -1.32806))
        .unwrap()
        .unwrap();
    assert!((egnx - 83.7).abs() < 2.0, "{egnx}");
}

// ---- The block cache, the grid adapter and the conservative path check through GDAL ----

use reachmap::flight::terrain::{path_clearance, PathPoint, QualitySettings, TerrainGrid};
use reachmap::flight::Vec2;
use reachmap::geodesy::LocalFrame;
use reachmap::terrain::{DemCache, DemGrid, PixelReader};

/// Every pixel of the fine DEM read through a cache two blocks small equals GDAL's own read, the
/// cache never holds more than its budget (or one block), and two threads sharing it agree.
#[test]
fn cached_blocks_equal_direct_reads_within_the_budget_across_threads() {
    let path = data("jacksboro_3arcsec.tif");
    let direct = GdalDem::open(&path).unwrap();
    let (w, h) = direct.size();
    let all: Vec<f64> = direct.read_window::<f64>(0, 0, w, h).unwrap();
    let (bw, bh) = direct.block_size();
    let block_bytes = bw * bh * 4;
    let budget = 2 * block_bytes;
    let cache = std::sync::Arc::new(DemCache::open(&path, budget).unwrap());
    let threads: Vec<_> = (0..2)
        .map(|k| {
            let (cache, all) = (cache.clone(), all.clone());
            std::thread::spawn(move || {
                let mut peak = 0;
                // Thread 0 walks rows, thread 1 columns: both sweep every block repeatedly.
                for i in 0..w * h {
                    let (c, r) = if k == 0 {
                        (i % w, i / w)
                    } else {
                        (i / h, i % h)
                    };
                    let got = cache.pixel_m(c as i64, r as i64).unwrap();
                    assert_eq!(got, Some(all[r * w + c]), "pixel ({c}, {r})");
                    peak = peak.max(cache.stats().bytes);
                }
                peak
            })
        })
        .collect();
    for t in threads {
        assert!(t.join().unwrap() <= budget.max(block_bytes));
    }
    let s = cache.stats();
    assert!(s.misses >= 4, "each of the 2 × 2 blocks was read: {s:?}");
    assert!(s.hits > s.misses * 1000, "{s:?}");
    assert_eq!(cache.pixel_m(-1, 0).unwrap(), None);
    assert_eq!(cache.pixel_m(w as i64, 0).unwrap(), None);
}

/// The highest post of a window read through the cache (one run per block it overlaps) equals
/// the highest of GDAL's own read of it, for windows inside one block, across block edges and
/// corners (where a reader holds up to four blocks), one post wide and many; a window that
/// leaves the raster is unknown.
#[test]
fn window_tops_equal_direct_reads_across_block_edges() {
    let path = data("jacksboro_3arcsec.tif");
    let direct = GdalDem::open(&path).unwrap();
    let (w, h) = direct.size();
    let all: Vec<f64> = direct.read_window::<f64>(0, 0, w, h).unwrap();
    let (bw, bh) = direct.block_size();
    assert!(
        w > bw && h > bh,
        "the test needs 2 × 2 blocks: {:?}",
        (w, h)
    );
    let cache = DemCache::open(&path, 64 << 20).unwrap();
    let mut reader = PixelReader::new(&cache);
    let top = |c0: usize, r0: usize, cols: usize, rows: usize| {
        (r0..=r0 + rows)
            .flat_map(|r| (c0..=c0 + cols).map(move |c| (c, r)))
            .map(|(c, r)| all[r * w + c])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut next = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n as u64) as usize
    };
    let mut windows = vec![
        (bw - 1, 0, 1, 1),
        (0, bh - 1, 1, 1),
        (bw - 1, bh - 1, 1, 1),
        (bw - 3, bh - 2, 5, 4),
        (0, 0, w - 1, h - 1),
    ];
    for _ in 0..2000 {
        let (cols, rows) = (1 + next(12), 1 + next(12));
        // Half of them near the block corner, so most of those cross an edge.
        let (c, r) = if next(2) == 0 {
            (bw - 1 - next(cols + 1), bh - 1 - next(rows + 1))
        } else {
            (next(w - cols), next(h - rows))
        };
        windows.push((c, r, cols, rows));
    }
    for (c, r, cols, rows) in windows {
        let got = reader
            .window_top_m(c as i64, r as i64, cols as i64, rows as i64)
            .unwrap();
        assert_eq!(
            got,
            Some(top(c, r, cols, rows)),
            "window {:?}",
            (c, r, cols, rows)
        );
    }
    for (c, r) in [(-1, 0), (0, -1), (w as i64 - 1, 0), (0, h as i64 - 1)] {
        assert_eq!(reader.window_top_m(c, r, 1, 1).unwrap(), None, "({c}, {r})");
    }
}

#[test]
fn a_missing_or_projected_dem_is_refused_with_its_reason() {
    let e = DemCache::open(Path::new("/nonexistent/dem.tif"), 1 << 20).unwrap_err();
    assert_eq!(e.to_string(), "DEM /nonexistent/dem.tif: no such file");
    let dir = tempfile::tempdir().unwrap();
    let utm = dir.path().join("utm.tif");
    write_geotiff(&utm, 32630);
    let e = DemCache::open(&utm, 1 << 20).unwrap_err();
    assert!(matches!(e, TerrainError::UnsupportedCrs { .. }), "{e}");
    assert!(!e.to_string().contains('\n'));
}

/// The reference for a path on a real DEM: sampled every `step_m` on the bilinear surface of
/// [`GdalDem::elevation_m`] (an implementation independent of the grid and its cache), with the
/// relief of the 2 × 2 posts around each sample read straight from GDAL.
struct DenseReference {
    min_clearance_m: f64,
    max_relief_m: f64,
}

fn dense_reference(
    dem: &GdalDem,
    frame: &LocalFrame,
    a: PathPoint,
    b: PathPoint,
    step_m: f64,
) -> DenseReference {
    let len = (b.position - a.position).norm();
    let n = (len / step_m).ceil() as usize;
    let g = dem.geo_transform();
    let mut out = DenseReference {
        min_clearance_m: f64::INFINITY,
        max_relief_m: 0.0,
    };
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let p = frame.to_latlon(a.position + (b.position - a.position) * t);
        let z = dem.elevation_m(p).unwrap().expect("inside the DEM");
        let alt = a.alt_m + t * (b.alt_m - a.alt_m);
        out.min_clearance_m = out.min_clearance_m.min(alt - z);
        // Posts are pixel centres: the cell around p spans pixels ⌊x − ½⌋ ..= ⌊x − ½⌋ + 1.
        let col = ((p.lon_deg - g[0]) / g[1] - 0.5).floor() as usize;
        let row = ((p.lat_deg - g[3]) / g[5] - 0.5).floor() as usize;
        let posts: Vec<f64> = dem.read_window::<f64>(col, row, 2, 2).unwrap();
        let hi = posts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lo = posts.iter().copied().fold(f64::INFINITY, f64::min);
        out.max_relief_m = out.max_relief_m.max(hi - lo);
    }
    out
}

/// Across the Cumberland Mountains of the shipped fine DEM (236–1076 m), from McCreary County
/// airport (K18I) south-east over Pine Mountain: the check is never above the dense reference
/// and below it by at most one cell's relief plus the height lost across one cell.
#[test]
fn cumberland_mountains_paths_are_safe_and_tight_against_a_dense_reference() {
    let path = data("jacksboro_3arcsec.tif");
    let reference_dem = GdalDem::open(&path).unwrap();
    let cache = DemCache::open(&path, 8 << 20).unwrap();
    let k18i = LatLon::new(36.695525, -84.391345);
    let frame = LocalFrame::new(k18i);
    let grid = DemGrid::new(&cache, &frame).unwrap();
    let geometry = grid.geometry();
    // 3″: 92.6 m north-south, 74.4 m east-west at 36.7° N.
    assert!((geometry.row_step_m() - 92.6).abs() < 0.2, "{geometry:?}");
    assert!((geometry.col_step_m() - 74.4).abs() < 0.3, "{geometry:?}");
    let to = |lat: f64, lon: f64| frame.to_local(LatLon::new(lat, lon));
    let cases = [
        // Over the ridges to the south-east, descending from 1400 m to 600 m.
        (to(36.695525, -84.391345), 1400.0, to(36.47, -84.12), 600.0),
        // Westward along the valley floor, level at 700 m.
        (to(36.60, -84.10), 700.0, to(36.58, -84.39), 700.0),
        // A short final glide into the high ground, 1200 m to 900 m.
        (to(36.52, -84.35), 1200.0, to(36.47, -84.30), 900.0),
    ];
    for (i, (a, alt_a, b, alt_b)) in cases.into_iter().enumerate() {
        let (pa, pb) = (
            PathPoint {
                position: a,
                alt_m: alt_a,
            },
            PathPoint {
                position: b,
                alt_m: alt_b,
            },
        );
        let got = path_clearance(&grid, &[pa, pb], &QualitySettings::default()).unwrap();
        let r = dense_reference(&reference_dem, &frame, pa, pb, 5.0);
        let p = got.min_clearance_m().unwrap();
        let diagonal = geometry.col_step_m().hypot(geometry.row_step_m());
        let slope = (alt_a - alt_b).abs() / (b - a).norm();
        // The reference's own 5 m sampling can miss a corner by the surface slope over 5 m.
        let sampling = (r.max_relief_m / geometry.col_step_m() + slope) * 5.0;
        let bound = r.max_relief_m + slope * diagonal + sampling;
        assert!(got.is_known() && !got.coarse, "case {i}: {got:?}");
        assert!(
            p <= r.min_clearance_m + 1e-6,
            "case {i}: {p} above the reference {}",
            r.min_clearance_m
        );
        assert!(
            p >= r.min_clearance_m - bound,
            "case {i}: {p} more than {bound} below the reference {}",
            r.min_clearance_m
        );
        let c = got.critical.unwrap();
        assert!((236.0..=1076.0).contains(&c.terrain_m), "case {i}: {c:?}");
        eprintln!(
            "case {i}: check {p:.1} m, reference {:.1} m, bound {bound:.1} m, {} cells, critical {c:?}",
            r.min_clearance_m, got.cells
        );
    }
}

/// Through the shipped VRT mosaic the cell size stated is that of the data under the path: 3″
/// over the fine DEM, 5′ (9.3 km, coarse) where the mosaic paints the world DEM.
#[test]
fn the_mosaic_states_the_cell_size_of_the_source_under_the_path() {
    let cache = DemCache::open(&data("reachmap.vrt"), 8 << 20).unwrap();
    let over_fine = LocalFrame::new(LatLon::new(36.6, -84.25));
    let grid = DemGrid::new(&cache, &over_fine).unwrap();
    let a = PathPoint {
        position: Vec2::new(-3000.0, 0.0),
        alt_m: 1500.0,
    };
    let b = PathPoint {
        position: Vec2::new(3000.0, 1000.0),
        alt_m: 1200.0,
    };
    let fine = path_clearance(&grid, &[a, b], &QualitySettings::default()).unwrap();
    assert!(!fine.coarse && (fine.cell_m - 92.6).abs() < 0.2, "{fine:?}");
    let egnx = LocalFrame::new(LatLon::new(52.8311, -1.32806));
    let grid = DemGrid::new(&cache, &egnx).unwrap();
    let coarse = path_clearance(&grid, &[a, b], &QualitySettings::default()).unwrap();
    assert!(
        coarse.coarse && (coarse.cell_m - 9266.0).abs() < 20.0,
        "{coarse:?}"
    );
    // East Midlands ground (about 30–130 m) is far below a 1200 m path.
    let c = coarse.critical.unwrap();
    assert!(c.terrain_m > 0.0 && c.terrain_m < 200.0, "{c:?}");
}

/// The cache's max-pooled cover (method §14.11, eq 98) against the cells themselves, over the
/// whole fine GeoTIFF and past its edges, and over the mosaic where the 3″ DEM meets the 5′
/// world DEM: each block's top is the highest post of its cells and the ring of cells around
/// them, its source cell the one they all share, and there is none where one of them is unknown
/// or their sources differ.
#[test]
fn the_cover_is_the_highest_post_and_the_shared_source_of_each_block_and_its_ring() {
    use reachmap::flight::terrain::Cell;
    let reference = |grid: &DemGrid, n: i64, block: Cell| {
        let first = Cell {
            col: block.col * n - 1,
            row: block.row * n - 1,
        };
        let source = grid.source_cell_m(first);
        let shared = (first.row..first.row + n + 2).all(|row| {
            (first.col..first.col + n + 2)
                .all(|col| grid.source_cell_m(Cell { col, row }).to_bits() == source.to_bits())
        });
        let top = grid.block_top_m(first, n + 2, n + 2).unwrap();
        top.filter(|_| shared).map(|z| (z, source))
    };
    let check =
        |path: &str, centre: LatLon, cols: std::ops::Range<i64>, rows: std::ops::Range<i64>| {
            let cache = DemCache::open(&data(path), 16 << 20).unwrap();
            let grid = DemGrid::new(&cache, &LocalFrame::new(centre)).unwrap();
            let n = grid.pool_cells().unwrap();
            let (mut known, mut none) = (0, 0);
            for row in rows {
                for col in cols.clone() {
                    let block = Cell { col, row };
                    let got = grid.pooled_cover_m(block).unwrap();
                    assert_eq!(got, reference(&grid, n, block), "{path} {block:?}");
                    if got.is_some() {
                        known += 1;
                    } else {
                        none += 1;
                    }
                }
            }
            (known, none)
        };
    // The 403 × 344 GeoTIFF: 4-cell blocks −2 ..= 101 by −2 ..= 86 reach past every edge.
    let (known, none) = check(
        "jacksboro_3arcsec.tif",
        LatLon::new(36.6, -84.25),
        -2..102,
        -2..87,
    );
    assert!(known > 8000 && none > 300, "{known} known, {none} not");
    // The mosaic: the fine DEM's west edge at pixel column 114 704, rows 63 921 ..= 64 264; the
    // blocks astride it mix the 5′ and 3″ sources.
    let (known, none) = check(
        "reachmap.vrt",
        LatLon::new(36.6, -84.4),
        28_668..28_684,
        15_978..15_986,
    );
    assert!(known > 40 && none >= 8, "{known} known, {none} not");
}
