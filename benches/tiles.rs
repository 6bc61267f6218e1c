//! Benchmarks of the tile and table-driven reach paths over the shipped OurAirports catalogue: (a)
//! a reach query, pruned (R-tree within the glide bound, then the table-driven method §11 solver,
//! with the exact solver as the baseline of the same run) versus brute force (the exact solver over
//! every landing option of the catalogue); (b) one 256×256 tile at zoom 10 over the East
//! Midlands; (c) the glide-table build per wind case; (d) terrain-aware against flat over the
//! Cumberland Mountains: a z10 tile and a reach query. Figures and commands: docs/performance.md.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use reachmap::catalogue::import::{ourairports, ImportError, SiteSink};
use reachmap::catalogue::landing::landing_options;
use reachmap::catalogue::{Site, SiteFilter, SiteIndex};
use reachmap::flight::manoeuvre::circuit::Circuit;
use reachmap::flight::manoeuvre::descent::{Descent, State};
use reachmap::flight::reach::table::reach_with_table;
use reachmap::flight::reach::{reach, LandingOption, Margins, ReachQuery, CIRCUIT_SIGMA_HEIGHT_M};
use reachmap::flight::table::glide_table::{GlideTable, TableGrid};
use reachmap::flight::table::sigma_table::SigmaTable;
use reachmap::flight::test_support::c182;
use reachmap::flight::{
    from_met, Atmosphere, Hemisphere, Physics, SpeedPolicy, TurnModel, Wind, WindProfile,
};
use reachmap::geodesy::{LatLon, LocalFrame};
use reachmap::tiles::field::reach_map::ReachMap;
use reachmap::tiles::grid::xyz::TileId;

const KT: f64 = 1852.0 / 3600.0;

/// Collects imported sites in memory.
#[derive(Default)]
struct VecSink(Vec<Site>);

impl SiteSink for VecSink {
    fn site(&mut self, site: Site) -> Result<(), ImportError> {
        self.0.push(site);
        Ok(())
    }
    fn skip(&mut self, _reason: &str) {}
    fn progress(&mut self, _done: u64, _total: Option<u64>) {}
}

/// The shipped world catalogue (OurAirports), usable sites only.
fn catalogue() -> Vec<Site> {
    let mut sink = VecSink::default();
    ourairports::read(
        Path::new("data/ourairports/airports.csv.gz"),
        Path::new("data/ourairports/runways.csv.gz"),
        "ourairports",
        &mut sink,
    )
    .unwrap();
    let filter = SiteFilter::default();
    sink.0
        .into_iter()
        .filter(|s| filter.accepts(s) && s.elevation_m().is_some())
        .collect()
}

fn winds() -> Vec<(&'static str, Wind)> {
    vec![
        ("calm", Wind::Calm),
        (
            "constant_270_20kt",
            Wind::Constant(from_met(270f64.to_radians(), 20.0 * KT)),
        ),
        (
            "rule_of_thumb_250_25kt",
            Wind::Profile(
                WindProfile::rule_of_thumb(
                    250f64.to_radians(),
                    25.0 * KT,
                    60.0,
                    Hemisphere::Northern,
                )
                .unwrap(),
            ),
        ),
    ]
}

/// The shipped C182 in `wind`, corrected model, 45° instant bank.
fn descent(wind: Wind) -> Descent {
    Descent {
        polar: c182(),
        wind,
        turn_model: TurnModel::instant(45f64.to_radians()),
        atmosphere: Atmosphere::Isa,
        policy: SpeedPolicy::Optimal,
        physics: Physics::ENERGY,
    }
}

fn table(descent: &Descent) -> GlideTable {
    GlideTable::for_descent(descent, TableGrid::standard()).unwrap()
}

/// The aircraft of method §12's EMA scenario: 6 km north of EGNX, 1088 m, heading 000.
fn ema_start() -> LatLon {
    LatLon::new(52.8854, -1.3281)
}

fn bench_reach(c: &mut Criterion) {
    let sites = catalogue();
    let index = SiteIndex::build(sites.clone());
    let wind = Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT));
    let descent = Descent {
        turn_model: TurnModel::default(),
        ..descent(wind)
    };
    let frame = LocalFrame::new(ema_start());
    let query = ReachQuery {
        start: State::at_origin(1088.0, 0.0),
        delay_s: 0.0,
        circuit_bank_rad: 45f64.to_radians(),
        circuit_speeds: Default::default(),
        margins: Margins::default(),
    };
    let t = table(&descent);
    // Glide bound from the table: no straight glide covers more than g_max per metre; the turn
    // adds at most a turn diameter and its drift (≤ 2 km for the C182 at 45°, 10 kt), the circuit
    // join lies within 3 km of the aiming point.
    let min_elev = sites
        .iter()
        .filter_map(|s| s.elevation_m())
        .fold(f64::INFINITY, f64::min);
    let radius_m = (query.start.alt_m - min_elev) * t.g_max() + 5_000.0;
    // Sites where no circuit can be flown at 45° (high elevations) make `reach` fail: leave them
    // out.
    let best = descent.polar.best_glide();
    let flyable = |o: &LandingOption| {
        let sigma = Atmosphere::Isa.sigma(o.elevation_m + CIRCUIT_SIGMA_HEIGHT_M);
        Circuit::at_bank(
            best.v_eas_mps,
            best.glide_ratio,
            sigma,
            query.circuit_bank_rad,
        )
        .is_ok()
    };
    let pruned = |tabled: bool| -> usize {
        let hits = index.within_radius(ema_start(), radius_m, SiteFilter::default());
        let mut options: Vec<LandingOption> =
            landing_options(hits.iter().map(|h| (h.index, h.site)), &frame);
        options.retain(flyable);
        let results = if tabled {
            reach_with_table(&descent, &t, &query, &options)
        } else {
            reach(&descent, &query, &options)
        };
        results.unwrap().iter().filter(|r| r.reachable).count()
    };
    let mut all: Vec<LandingOption> = landing_options(index.sites().iter().enumerate(), &frame);
    all.retain(flyable);
    // Brute force solves every landing option of the catalogue exactly. At ~1-5 ms per option
    // (docs/performance.md) a full pass takes minutes, so it is timed on an evenly spaced sample of
    // options and scaled to the whole catalogue (the cost is linear in the option count).
    let step = (all.len() / 400).max(1);
    let sample: Vec<LandingOption> = all.iter().step_by(step).copied().collect();
    let t0 = Instant::now();
    let sampled = reach(&descent, &query, &sample).unwrap();
    let per_option_s = t0.elapsed().as_secs_f64() / sample.len() as f64;
    // Pruning is sound on the sample: nothing outside the radius is reachable.
    let far = sampled.iter().filter(|r| r.option.iap.norm() > radius_m);
    assert!(far.clone().all(|r| !r.reachable));
    eprintln!(
        "reach brute force: {} landing options; {per_option_s:.6} s per option over {} sampled => {:.1} s per query; radius {radius_m:.0} m; {} reachable (pruned)",
        all.len(),
        sample.len(),
        per_option_s * all.len() as f64,
        pruned(false)
    );
    assert_eq!(
        pruned(true),
        pruned(false),
        "table and exact agree on what is reachable"
    );
    let mut g = c.benchmark_group("reach_ema_world_catalogue");
    g.bench_function("pruned_table_solver", |b| {
        b.iter(|| black_box(pruned(true)))
    });
    g.bench_function("pruned_exact_solver", |b| {
        b.iter(|| black_box(pruned(false)))
    });
    g.finish();
    let mut g = c.benchmark_group("reach_ema_brute_force");
    g.sample_size(10);
    g.bench_function("table_solver_all_options", |b| {
        b.iter(|| black_box(reach_with_table(&descent, &t, &query, &all).unwrap().len()))
    });
    g.finish();
}

fn bench_table_build(c: &mut Criterion) {
    let mut g = c.benchmark_group("table_build");
    let sigma = SigmaTable::for_descent(&descent(Wind::Calm), 0.9 * c182().best_glide().v_eas_mps);
    for (name, wind) in winds() {
        let d = descent(wind);
        g.bench_function(name, |b| b.iter(|| black_box(table(&d))));
        // The same table with its nodes read off the aircraft's σ table (method §14.18, eq 96).
        let read_off = format!("{name}_read_off_sigma_table");
        g.bench_function(&read_off, |b| {
            b.iter(|| black_box(sigma.glide_table(&d, TableGrid::standard()).unwrap()))
        });
    }
    g.finish();
}

/// Both sides' composed turns from one start (`Descent::turn_paths`, method §5, §9): what every
/// table-driven reach query computes first, in each wind of [`winds`].
fn bench_turn_paths(c: &mut Criterion) {
    let mut g = c.benchmark_group("turn_paths");
    let start = State::at_origin(1500.0, 0.3);
    for (name, wind) in winds() {
        let d = descent(wind);
        g.bench_function(name, |b| b.iter(|| black_box(d.turn_paths(start).unwrap())));
    }
    g.finish();
}

/// Nanoseconds this thread has spent on a CPU (Linux `/proc/thread-self/schedstat`, first field),
/// `None` where that file is not available.
fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Tiles a batch of [`cpu_ms`]: 40 of 3 ms or more.
const TILE_CALLS: u32 = 40;
/// Reach queries a batch of [`cpu_ms`]: 4 000 of 40 µs or more, 160 ms.
const QUERY_CALLS: u32 = 4_000;

/// Median and minimum over 7 batches of the mean on-CPU milliseconds per call of `f`, `calls`
/// calls a batch (the kernel updates the counter about every 4 ms, so a batch must take far
/// longer: 40 tiles of milliseconds, thousands of queries of microseconds): unlike wall time, not
/// inflated when other processes share the cores (docs/performance.md).
fn cpu_ms(calls: u32, mut f: impl FnMut()) -> Option<(f64, f64)> {
    // `cargo test` runs this file once as a test (no `--bench`): the figures are for benchmarks
    // only, and 280 tiles of a debug build would add a minute to every test run.
    if !std::env::args().any(|a| a == "--bench") {
        return None;
    }
    const BATCHES: usize = 7;
    let mut ms = Vec::with_capacity(BATCHES);
    for _ in 0..BATCHES {
        let t0 = thread_cpu_ns()?;
        for _ in 0..calls {
            f();
        }
        ms.push((thread_cpu_ns()? - t0) as f64 * 1e-6 / f64::from(calls));
    }
    ms.sort_by(f64::total_cmp);
    Some((ms[BATCHES / 2], ms[0]))
}

fn bench_tile(c: &mut Criterion) {
    let sites = catalogue();
    let mut g = c.benchmark_group("tile_z10_256_east_midlands");
    for (name, wind) in winds() {
        let d = descent(wind);
        let t = Arc::new(table(&d));
        let map = ReachMap::new(&sites, d, t, Default::default(), 3000.0);
        let tile = TileId::containing(LatLon::new(52.87, -1.1), 10).unwrap();
        let (grid, targets) = map.tile(tile, 256).unwrap();
        let reachable = grid.cells.iter().filter(|c| c.is_some()).count();
        let pairs = (targets.len() * grid.cells.len()) as f64;
        if let Some((median, min)) = cpu_ms(TILE_CALLS, || {
            black_box(map.tile(tile, 256).unwrap());
        }) {
            eprintln!(
                "tile {name}: {} candidate landing directions, {reachable} of 65536 pixels reachable; on-CPU median {median:.2} ms (min {min:.2}) = {:.2e} site-pixel pairs/s",
                targets.len(),
                pairs / (median * 1e-3)
            );
        }
        g.bench_function(name, |b| b.iter(|| black_box(map.tile(tile, 256))));
    }
    g.finish();
}

/// The four sites of `data/sites/cumberland.csv`, around the shipped 3″ Jacksboro DEM.
fn cumberland() -> Vec<Site> {
    let mut sink = VecSink::default();
    reachmap::catalogue::import::csv::read(
        Path::new("data/sites/cumberland.csv"),
        "cumberland",
        &mut sink,
    )
    .unwrap();
    sink.0
}

/// Terrain-aware against flat, in the same run, over the Cumberland Mountains (the fine DEM,
/// the four Cumberland sites, C182 in calm air): (a) the z10 256² tile over the ridges south-east
/// of K18I, the sweep of method §14.11, eq 93; (b) a reach query from over the ridges (the
/// table-driven solve, then the flown path of each option checked against the DEM).
fn bench_terrain(c: &mut Criterion) {
    use reachmap::flight::numeric::stop::NeverStop;
    use reachmap::flight::reach::table::reach_with_table_until;
    use reachmap::flight::reach::terrain::{check_reach_terrain, TerrainSettings};
    use reachmap::flight::reach::StartTurns;
    use reachmap::terrain::{DemCache, DemGrid};
    use reachmap::tiles::field::sweep_cache::{SweepCache, DEFAULT_SWEEP_CACHE_BYTES};
    let sites = cumberland();
    let dem = DemCache::open(Path::new("data/dem/jacksboro_3arcsec.tif"), 64 << 20).unwrap();
    let settings = TerrainSettings::default();
    let d = descent(Wind::Calm);
    let t = Arc::new(table(&d));
    let map = ReachMap::new(&sites, d.clone(), t.clone(), Default::default(), 3000.0);
    let tile = TileId::new(10, 272, 400).unwrap();
    let flat_tile = || black_box(map.tile(tile, 256).unwrap());
    let terrain_tile = |sweeps: &SweepCache| {
        black_box(
            map.tile_over_terrain(tile, 256, &dem, sweeps, &settings, &NeverStop)
                .unwrap(),
        )
    };
    // Warm: the join fields the tile reads were swept before (the steady state of a server);
    // cold: a fresh cache per tile, so the tile sweeps every chunk it reads.
    let warm = SweepCache::new(DEFAULT_SWEEP_CACHE_BYTES);
    drop(terrain_tile(&warm));
    let cold_tile = || terrain_tile(&SweepCache::new(DEFAULT_SWEEP_CACHE_BYTES));
    if let (Some((flat, _)), Some((on, on_min)), Some((first, first_min))) = (
        cpu_ms(TILE_CALLS, || drop(flat_tile())),
        cpu_ms(TILE_CALLS, || drop(terrain_tile(&warm))),
        cpu_ms(TILE_CALLS, || drop(cold_tile())),
    ) {
        let s = warm.stats();
        eprintln!(
            "terrain tile z10 256² over Cumberland: flat on-CPU median {flat:.2} ms; terrain-aware warm {on:.2} ms (min {on_min:.2}) = {:.2} × flat, cold {first:.1} ms (min {first_min:.1}) = {:.1} × flat; {} join fields, {} chunks, {:.1} MB swept",
            on / flat,
            first / flat,
            s.fields,
            s.chunks_swept,
            s.bytes as f64 / 1e6
        );
    }
    let mut g = c.benchmark_group("terrain_tile_z10_256_cumberland");
    g.sample_size(20);
    g.bench_function("flat", |b| b.iter(flat_tile));
    g.bench_function("terrain", |b| b.iter(|| terrain_tile(&warm)));
    g.bench_function("terrain_cold", |b| b.iter(cold_tile));
    g.finish();

    let start = LatLon::new(36.62, -84.30);
    let frame = LocalFrame::new(start);
    let options: Vec<LandingOption> = landing_options(sites.iter().enumerate(), &frame);
    let query = ReachQuery {
        start: State::at_origin(1500.0, 0.0),
        delay_s: 3.0,
        circuit_bank_rad: 45f64.to_radians(),
        circuit_speeds: Default::default(),
        margins: Margins::default(),
    };
    let flat_reach = || black_box(reach_with_table(&d, &*t, &query, &options).unwrap());
    let terrain_reach = || {
        let turns = StartTurns::new(&d, &query).unwrap();
        let mut results =
            reach_with_table_until(&d, &*t, &query, &turns, &options, &NeverStop).unwrap();
        let grid = DemGrid::new(&dem, &frame).unwrap();
        check_reach_terrain(&d, &query, &turns, &mut results, &grid, &settings).unwrap();
        black_box(results)
    };
    let blocked = terrain_reach()
        .iter()
        .filter(|r| r.terrain.is_some_and(|t| t.blocked))
        .count();
    if let (Some((flat, flat_min)), Some((on, on_min))) = (
        cpu_ms(QUERY_CALLS, || drop(flat_reach())),
        cpu_ms(QUERY_CALLS, || drop(terrain_reach())),
    ) {
        eprintln!(
            "terrain reach over Cumberland ({} options, {blocked} blocked): flat on-CPU median {:.1} µs (min {:.1}), terrain-aware {:.1} µs (min {:.1}) = {:.2} × flat",
            options.len(),
            flat * 1e3,
            flat_min * 1e3,
            on * 1e3,
            on_min * 1e3,
            on / flat
        );
    }
    let mut g = c.benchmark_group("terrain_reach_cumberland");
    g.bench_function("flat", |b| b.iter(flat_reach));
    g.bench_function("terrain", |b| b.iter(terrain_reach));
    g.finish();
}

criterion_group!(
    benches,
    bench_table_build,
    bench_turn_paths,
    bench_tile,
    bench_reach,
    bench_terrain
);
criterion_main!(benches);
