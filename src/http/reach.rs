//! `GET /v1/reach` and `POST /v1/reach/batch`: which catalogue sites the aircraft can still
//! reach, ranked by excess glide distance (method §10–§11), through
//! [`crate::flight::reach::table`]: with a wind case (`calm` when no wind is given) off the
//! case's glide table, with an ad-hoc constant `wind=` off the aircraft's σ-normalised table
//! (method §14.18); with `exact=true` (or a `glide_factor` below 1) through the exact
//! [`crate::flight::reach`].
//!
//! Speed: only sites inside a conservative glide-range bound are solved. The R-tree returns the
//! sites within `(alt − z_min − h_final)·(G + w_max/Vs_min) + delay + circuit offset` of the
//! aircraft (z_min the catalogue's lowest elevation, h_final the lowest join height, 500 ft),
//! then each site is kept only if its excess bound (the same with the site's own elevation and
//! only the wind component toward it, minus the least distance to a join point) is ≥ 0. No site
//! outside the bound can be reached by any manoeuvre: per metre of height lost no flight path
//! moves the aircraft farther toward a point than G + max(w·û, 0)/Vs_min.

use super::compute::Deadline;
use super::error::{ApiError, InvalidParam};
use super::input::flight_query::{FlightQuery, FLIGHT_PARAMS};
use super::input::json_body::JsonBody;
use super::input::params::QueryParams;
use super::input::spec::{closed, left_open, Kind, Param};
use super::input::terrain_query::{TerrainQuery, TERRAIN_PARAMS};
use super::reach_response::{MarginsEcho, ReachEcho, ReachResponse};
use super::state::{AppState, Catalogue};
use crate::catalogue::landing::site_options;
use crate::catalogue::SiteFilter;
use crate::flight::manoeuvre::circuit::{flown_bank_range, FINAL_JOIN_HEIGHT_M};
use crate::flight::numeric::stop::Stop;
use crate::flight::reach::bounds::join_offset_bound_m;
use crate::flight::reach::rank::best_k;
use crate::flight::reach::table::reach_with_table_until;
use crate::flight::reach::terrain::check_reach_terrain;
use crate::flight::reach::{
    reach_until, LandingOption, Margins, ReachError, ReachQuery, ReachResult, StartTurns,
    CIRCUIT_SIGMA_HEIGHT_M,
};
use crate::flight::table::glide_table::GlideTable;
use crate::flight::table::sigma_table::{ConstantWindGlides, SigmaTable};
use crate::flight::Vec2;
use crate::http::glide_tables::{
    build_glide_table, build_profile_table, build_sigma_table, ensure, GlideTables, TableKey,
    TABLE_BUILD_US,
};
use crate::http::input::flight_query::GlidesKey;
use crate::qgc_plan::RallyPoint;
use crate::situation::answer::ReachSite;
use crate::situation::{circuit_speeds_note, CircuitScheduleEcho};
use crate::terrain::DemGrid;
use axum::extract::{Query, State};
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::sync::Arc;
use std::time::Instant;
use utoipa::ToSchema;

/// Most results one answer lists.
pub const MAX_LIMIT: usize = 100;
/// Largest explicit search radius (km).
pub const MAX_RADIUS_KM: f64 = 500.0;
/// Solver time one query may ask for, µs of one core (release build): 2 s. The estimate is the
/// worst case, every landing option inside the glide bound solved, at the per-option costs below.
pub const WORK_BUDGET_US: u64 = 2_000_000;
/// With `include_unreachable`, sites are searched within this many times the glide-range bound.
const UNREACHABLE_RADIUS_FACTOR: f64 = 2.0;
/// Cost of one landing option read off a glide table, µs (docs/performance.md).
const TABLE_OPTION_US: u64 = 5;
/// Cost of one landing option solved exactly, µs (docs/performance.md: 1.4–5.5 ms).
const EXACT_OPTION_US: u64 = 5_000;

/// The parameters of `GET /v1/reach` besides the flight's.
pub const REACH_PARAMS: &[Param] = &[
    Param::query(
        "circuit_bank_deg",
        closed(0.0, 90.0, "degrees", None),
        "circuit bank (default: the profile's default bank; checked against the banks valid at every candidate site)",
    ),
    Param::query(
        "margin_m",
        closed(0.0, 10_000.0, "m", Some(0.0)),
        "height to spare on arrival at the join point",
    ),
    Param::query(
        "margin_fraction",
        closed(0.0, 1.0, "fraction", Some(0.0)),
        "extra distance to spare, as a fraction of the distance to the join point",
    ),
    Param::query(
        "glide_factor",
        left_open(0.0, 1.0, "fraction", Some(1.0)),
        "plan with this fraction of the polar's L/D",
    ),
    Param::query(
        "limit",
        Kind::Integer {
            min: 1,
            max: MAX_LIMIT as u64,
            default: Some(10),
        },
        "landing options to return",
    ),
    Param::query(
        "radius_km",
        closed(0.0, MAX_RADIUS_KM, "km", None),
        "cap on the search radius (default: the glide-range bound)",
    ),
    Param::query(
        "exact",
        Kind::Boolean { default: false },
        "solve every option exactly instead of from a glide table (the wind case's, or for an ad-hoc \
         wind= the aircraft's σ-normalised one)",
    ),
    Param::query(
        "include_unreachable",
        Kind::Integer {
            min: 0,
            max: MAX_LIMIT as u64,
            default: Some(0),
        },
        "also list the N best landing options that are not reachable, with their deficit_m, under \
         `unreachable`: the sites within twice the glide-range bound (capped by radius_km) are all \
         solved",
    ),
];

/// A validated reach query.
struct Parsed {
    flight: FlightQuery,
    exact: bool,
    circuit_bank_deg: Option<f64>,
    margins: Margins,
    limit: usize,
    include_unreachable: usize,
    radius_km: Option<f64>,
    terrain: TerrainQuery,
}

fn parse(pairs: Vec<(String, String)>, state: &AppState) -> Result<Parsed, ApiError> {
    let mut q = QueryParams::of(pairs, &[FLIGHT_PARAMS, REACH_PARAMS, TERRAIN_PARAMS]);
    let flight = FlightQuery::parse(&mut q, state.all_aircraft(), &state.wind_cases());
    let circuit_bank_deg = q.number("circuit_bank_deg");
    // A value that failed its check is replaced by 0 here; `finish` refuses the request.
    let margins = Margins {
        arrival_height_m: q.number("margin_m").unwrap_or_default(),
        distance_fraction: q.number("margin_fraction").unwrap_or_default(),
        glide_ratio_factor: q.number("glide_factor").unwrap_or_default(),
    };
    let limit = q.integer("limit").unwrap_or_default() as usize;
    let include_unreachable = q.integer("include_unreachable").unwrap_or_default() as usize;
    let radius_km = q.number("radius_km");
    let exact = q.boolean("exact");
    let terrain = TerrainQuery::parse(&mut q, state.config.clearances, state.terrain.as_ref());
    q.finish()?;
    let flight = flight.ok_or_else(|| ApiError::internal("flight parse without error"))?;
    Ok(Parsed {
        flight,
        exact,
        circuit_bank_deg,
        margins,
        limit,
        include_unreachable,
        radius_km,
        terrain,
    })
}

/// The 422 of a query whose worst-case solver time is above [`WORK_BUDGET_US`], naming the
/// parameters that narrow it.
fn over_budget(p: &Parsed, options: usize, cost_us: u64) -> ApiError {
    let what = format!(
        "at least {options} landing options inside the glide range, at least {:.1} s of solver time: above the {:.0} s allowed",
        cost_us as f64 * 1e-6,
        WORK_BUDGET_US as f64 * 1e-6
    );
    let mut params = vec![InvalidParam::new(
        "radius_km",
        format!("{what}; give a smaller radius_km (or a lower alt_m)"),
    )];
    let solver_param = if p.exact {
        Some("exact")
    } else if p.margins.glide_ratio_factor != 1.0 {
        Some("glide_factor")
    } else {
        None
    };
    if let Some(name) = solver_param {
        params.push(InvalidParam::new(
            name,
            "solved exactly (about 1000 times the cost of the table solver): leave it out",
        ));
    }
    params.push(InvalidParam::new(
        "limit",
        format!("{}: fewer results need fewer options solved", p.limit),
    ));
    ApiError::Unprocessable(params)
}

/// A validated query ready to solve against one catalogue snapshot: its landing options inside
/// the glide bound, its solver (a glide table or exact) and that work's estimated cost (its
/// table's build not counted: see [`missing_table_us`]).
struct Prepared {
    started: Instant,
    catalogue: Arc<Catalogue>,
    bank_deg: f64,
    radius_m: f64,
    options: Vec<(LandingOption, f64)>,
    query: ReachQuery,
    cost_us: u64,
}

/// Find the landing options of one validated query in the current catalogue snapshot (the
/// R-tree, microseconds) and refuse it (422) if solving them could exceed [`WORK_BUDGET_US`].
fn prepare(p: &Parsed, state: &AppState) -> Result<Prepared, ApiError> {
    let started = Instant::now();
    let f = &p.flight.situation;
    let catalogue = state.catalogue();
    let bank_deg = p
        .circuit_bank_deg
        .unwrap_or(f.aircraft.default_bank_rad.to_degrees());
    let bank_rad = bank_deg.to_radians();
    // The largest circuit a reachable site can have: σ at the aircraft's altitude + 300 m.
    let offset_m = join_offset_bound_m(
        &f.aircraft.polar,
        &f.speeds,
        f.descent
            .atmosphere
            .sigma(f.start.alt_m + CIRCUIT_SIGMA_HEIGHT_M),
        bank_rad,
    );
    // No join point is lower than the final join height above its site (method §10).
    let mut radius_m = p
        .flight
        .range
        .range_m(f.start.alt_m - catalogue.min_elevation_m - FINAL_JOIN_HEIGHT_M)
        + offset_m;
    // The closest misses lie beyond the bound: look twice as far and keep every site there.
    let misses_too = p.include_unreachable > 0;
    if misses_too {
        radius_m *= UNREACHABLE_RADIUS_FACTOR;
    }
    if let Some(r) = p.radius_km {
        radius_m = radius_m.min(r * 1000.0);
    }
    let option_us = if glides_key(p).is_some() {
        TABLE_OPTION_US
    } else {
        EXACT_OPTION_US
    };
    let centre = f.frame.origin();
    // Walked lazily (near, not exact, distance order) so a refusal stops early; each option
    // keeps its site, to be handed on nearest first (as the catalogue orders them) once the
    // query is accepted: only then are the sites' geodesics computed.
    let mut options: Vec<(usize, (LandingOption, f64))> = Vec::new();
    let mut taken = Vec::new();
    let (mut bank_lo, mut bank_hi) = (0.0_f64, f64::INFINITY);
    let mut no_circuit = None;
    for h in catalogue
        .index
        .walk_within_radius(centre, radius_m, SiteFilter::default())
    {
        let Some(z) = h.site.elevation_m() else {
            continue;
        };
        let iap = f.frame.to_local(h.site.aiming_point());
        let dist_m = iap.norm();
        let (toward, chord) = if dist_m > offset_m {
            let theta = (offset_m / dist_m).asin();
            (iap * (1.0 / dist_m), 2.0 * (theta / 2.0).sin())
        } else {
            (Vec2::ZERO, 2.0)
        };
        let excess_bound_m =
            p.flight
                .range
                .toward_m(f.start.alt_m - z - FINAL_JOIN_HEIGHT_M, toward, chord)
                - (dist_m - offset_m).max(0.0);
        if z >= f.start.alt_m || (excess_bound_m < 0.0 && !misses_too) {
            continue;
        }
        let sigma = f.descent.atmosphere.sigma(z + CIRCUIT_SIGMA_HEIGHT_M);
        let (lo, hi) = match flown_bank_range(&f.aircraft.polar, &f.speeds, sigma) {
            Ok(range) => range,
            Err(e) => {
                no_circuit.get_or_insert(e);
                continue;
            }
        };
        taken.push(h);
        for option in site_options(h.index, h.site, &f.frame) {
            options.push((taken.len() - 1, (option, excess_bound_m)));
            bank_lo = bank_lo.max(lo);
            bank_hi = bank_hi.min(hi);
        }
        // Refused as soon as it is over: gathering every option of a huge radius would itself
        // be the CPU work the budget keeps off these (async) threads.
        let cost_us = options.len() as u64 * option_us;
        if cost_us > WORK_BUDGET_US {
            return Err(over_budget(p, options.len(), cost_us));
        }
    }
    let distances: Vec<f64> = taken.iter().map(|h| h.distance_m()).collect();
    options.sort_by(|a, b| distances[a.0].total_cmp(&distances[b.0]));
    let options: Vec<(LandingOption, f64)> = options.into_iter().map(|(_, o)| o).collect();
    let at_speeds = circuit_speeds_note(&f.speeds, &f.aircraft.polar, bank_rad);
    // At configured speeds no circuit may fit at all (its turns losing more than a base leg
    // leaves): said, rather than an empty answer.
    if let (true, Some(e), false) = (options.is_empty(), no_circuit, at_speeds.is_empty()) {
        return Err(ApiError::Unprocessable(vec![InvalidParam::new(
            "circuit_bank_deg",
            format!("{bank_deg:.1}: {e}{at_speeds}"),
        )]));
    }
    let bank_ok = (bank_lo.to_degrees() - 1e-9..=bank_hi.to_degrees() + 1e-9).contains(&bank_deg);
    if !options.is_empty() && !bank_ok {
        return Err(ApiError::Unprocessable(vec![InvalidParam::new(
            "circuit_bank_deg",
            format!(
                "{bank_deg:.1} is outside the range valid for {} at every candidate site: {:.1} ..= {:.1} degrees{at_speeds}",
                f.aircraft.id,
                bank_lo.to_degrees(),
                bank_hi.to_degrees()
            ),
        )]));
    }
    let query = ReachQuery {
        start: f.start,
        delay_s: f.delay_s,
        circuit_bank_rad: bank_rad,
        circuit_speeds: f.speeds,
        margins: p.margins,
    };
    let cost_us = options.len() as u64 * option_us;
    Ok(Prepared {
        started,
        catalogue,
        bank_deg,
        radius_m,
        options,
        query,
        cost_us,
    })
}

/// The table a query is read off, if any: its wind case's glide table or the σ-normalised
/// table of its constant wind, unless the query asks for the exact solver or scales the glide
/// ratio (the tables have the profile's own polar).
fn glides_key(p: &Parsed) -> Option<&GlidesKey> {
    (!p.exact && p.margins.glide_ratio_factor == 1.0).then_some(&p.flight.glides)
}

/// Make sure the table `p` is read off is held before `p` is solved: the first
/// queries of a new wind wait for its one build ([`ensure`]) without holding a solver thread.
async fn ensure_table(p: &Parsed, state: &Arc<AppState>) -> Result<(), ApiError> {
    let f = &p.flight.situation;
    let wind_build = || {
        let descent = f.model.table_descent(
            &f.aircraft,
            f.descent.wind.clone(),
            f.echo.speeds.glide_eas_mps,
        );
        move || build_glide_table(&descent).map_err(|e| ApiError::internal_from("glide table", e))
    };
    match glides_key(p) {
        None => Ok(()),
        Some(GlidesKey::Table(key)) => {
            ensure(
                state,
                |s| &s.glide_tables,
                &state.table_builds,
                key,
                wind_build(),
            )
            .await
        }
        Some(GlidesKey::Profile(key)) => {
            let (st, k, aircraft, model) =
                (state.clone(), key.clone(), f.aircraft.clone(), f.model);
            let (wind, glide_eas_mps) = (f.descent.wind.clone(), f.echo.speeds.glide_eas_mps);
            let build = move || {
                let descent = || model.table_descent(&aircraft, wind, glide_eas_mps);
                build_profile_table(&st.sigma_tables, &k, &aircraft, model, descent)
                    .map_err(|e| ApiError::internal_from("glide table", e))
            };
            ensure(
                state,
                |s| &s.profile_tables,
                &state.table_builds,
                key,
                build,
            )
            .await
        }
        Some(GlidesKey::Sigma(key)) => {
            let (aircraft, model, k) = (f.aircraft.clone(), f.model, key.clone());
            let build = move || Ok(build_sigma_table(&k, &aircraft, model));
            ensure(state, |s| &*s.sigma_tables, &state.table_builds, key, build).await
        }
    }
}

/// [`TABLE_BUILD_US`] when the table the query is read off is not built yet, else 0 (a table
/// evicted since [`ensure_table`]): counted so that the build runs on a solver thread.
fn missing_table_us(p: &Parsed, state: &AppState) -> u64 {
    let built = match glides_key(p) {
        None => true,
        Some(GlidesKey::Table(key)) => state.glide_tables.contains(key),
        Some(GlidesKey::Profile(key)) => state.profile_tables.contains(key),
        Some(GlidesKey::Sigma(key)) => state.sigma_tables.contains(key),
    };
    if built {
        0
    } else {
        TABLE_BUILD_US
    }
}

/// A table fetched for one query (see [`glides_key`]).
enum Tables {
    Wind(Arc<GlideTable>),
    Sigma(Arc<SigmaTable>),
}

/// How one query's landing options are solved.
enum Solver<'a> {
    Table(&'a GlideTable),
    Sigma(ConstantWindGlides<'a>),
    Exact,
}

impl Solver<'_> {
    /// The answer's `solver` field.
    fn name(&self) -> &'static str {
        match self {
            Solver::Table(_) => "table",
            Solver::Sigma(_) => "sigma_table",
            Solver::Exact => "exact",
        }
    }
}

/// Solve a prepared query, giving up when `stop` says so (a 503).
fn solve(
    p: &Parsed,
    state: &AppState,
    prep: Prepared,
    stop: &dyn Stop,
) -> Result<ReachResponse, ApiError> {
    let f = &p.flight.situation;
    let (options, query) = (prep.options, prep.query);
    // The table is fetched here, on a solver thread: a miss builds it (tens of milliseconds).
    let wind_table = |cache: &GlideTables, key: &TableKey| {
        cache
            .get_or_build(key, || {
                f.model.table_descent(
                    &f.aircraft,
                    f.descent.wind.clone(),
                    f.echo.speeds.glide_eas_mps,
                )
            })
            .map(Tables::Wind)
            .map_err(|e| ApiError::internal_from(format!("glide table {key:?}"), e))
    };
    let tables = glides_key(p)
        .map(|key| match key {
            GlidesKey::Table(key) => wind_table(&state.glide_tables, key),
            GlidesKey::Profile(key) => state
                .profile_tables
                .get_or_build_profile(&state.sigma_tables, key, &f.aircraft, f.model, || {
                    f.model.table_descent(
                        &f.aircraft,
                        f.descent.wind.clone(),
                        f.echo.speeds.glide_eas_mps,
                    )
                })
                .map(Tables::Wind)
                .map_err(|e| ApiError::internal_from(format!("glide table {key:?}"), e)),
            GlidesKey::Sigma(key) => Ok(Tables::Sigma(state.sigma_tables.get_or_build(
                key,
                &f.aircraft,
                f.model,
            ))),
        })
        .transpose()?;
    let solver = match &tables {
        Some(Tables::Wind(t)) => Solver::Table(t),
        Some(Tables::Sigma(t)) => {
            ConstantWindGlides::new(t, &f.descent).map_or(Solver::Exact, Solver::Sigma)
        }
        None => Solver::Exact,
    };
    let candidates = options.len();
    // DEM reads block: this runs on a solver thread, never on the async runtime.
    p.terrain.check_ground(&f.frame, f.start.alt_m)?;
    let grid = p
        .terrain
        .dem
        .as_deref()
        .map(|dem| DemGrid::new(dem, &f.frame))
        .transpose()
        .map_err(|e| ApiError::internal_from("DEM read", e))?;
    // The best unreachable options can rank anywhere after the reachable ones: solve them all.
    let k = if p.include_unreachable > 0 {
        options.len()
    } else {
        p.limit
    };
    // Composed once: every batch's flat solve and terrain check turn on them.
    let turns = StartTurns::new(&f.descent, &query).map_err(ReachError::from)?;
    let (results, solved) = best_k(options, k, |batch| {
        let mut results = match &solver {
            Solver::Table(t) => reach_with_table_until(&f.descent, *t, &query, &turns, batch, stop),
            Solver::Sigma(g) => reach_with_table_until(&f.descent, g, &query, &turns, batch, stop),
            Solver::Exact => reach_until(&f.descent, &query, batch, stop),
        }?;
        if let Some(grid) = &grid {
            check_reach_terrain(
                &f.descent,
                &query,
                &turns,
                &mut results,
                grid,
                &p.terrain.settings,
            )
            .map_err(|e| ApiError::internal_from("terrain check", e))?;
        }
        Ok::<_, ApiError>(results)
    })?;
    let dem = p.terrain.dem.as_deref();
    let circuit = CircuitScheduleEcho::of(
        &f.speeds,
        &f.aircraft.polar,
        query.circuit_bank_rad,
        f.descent.turn_model.bank_rad,
    );
    let row = |r: &ReachResult| {
        ReachSite::new(
            r,
            &prep.catalogue.index.sites()[r.option.site_index],
            &f.frame,
            circuit,
            dem,
        )
    };
    let sites = results.iter().take(p.limit).map(row).collect();
    let unreachable = (p.include_unreachable > 0).then(|| {
        results
            .iter()
            .filter(|r| !r.reachable)
            .take(p.include_unreachable)
            .map(row)
            .collect()
    });
    Ok(ReachResponse {
        query: ReachEcho {
            flight: p.flight.echo.clone(),
            circuit_bank_deg: prep.bank_deg,
            limit: p.limit,
            radius_km: prep.radius_m / 1000.0,
            terrain: p.terrain.echo(),
        },
        sites,
        unreachable,
        margins: MarginsEcho {
            arrival_height_m: p.margins.arrival_height_m,
            distance_fraction: p.margins.distance_fraction,
            glide_ratio_factor: p.margins.glide_ratio_factor,
        },
        candidates,
        solved,
        solver: solver.name(),
        computation_ms: prep.started.elapsed().as_secs_f64() * 1000.0,
    })
}

/// One query given as `GET /v1/reach` parameter pairs (a batch item, a fleet report): parsed,
/// prepared and solved on the calling thread (a solver thread), until `stop` says so.
pub fn answer(
    pairs: Vec<(String, String)>,
    state: &AppState,
    stop: &dyn Stop,
) -> Result<ReachResponse, ApiError> {
    let p = parse(pairs, state)?;
    let prepared = prepare(&p, state)?;
    solve(&p, state, prepared, stop)
}

/// Check one query given as parameter pairs as `GET /v1/reach` would (the same 4xx), the
/// aircraft's height above the terrain included, without solving it. Blocking on a server with
/// a DEM (it is read).
pub fn check(pairs: Vec<(String, String)>, state: &AppState) -> Result<(), ApiError> {
    let p = parse(pairs, state)?;
    p.terrain
        .check_ground(&p.flight.situation.frame, p.flight.situation.start.alt_m)
}

/// Reachable landing sites for one aircraft state.
#[utoipa::path(get, path = "/v1/reach", tag = "reach", operation_id = "getReach",
    responses((status = 200, body = ReachResponse),
              super::error::ParamRefusals,
              super::error::UnavailableRefusal))]
pub async fn get_reach(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Json<ReachResponse>, ApiError> {
    let parsed = parse(pairs, &state)?;
    if !state.is_ready() {
        return Err(ApiError::NotReady);
    }
    // Prepared first, so a query refused there never has a table built for it.
    let prepared = prepare(&parsed, &state)?;
    ensure_table(&parsed, &state).await?;
    let cost_us = prepared.cost_us + missing_table_us(&parsed, &state);
    let st = state.clone();
    state
        .compute
        .run(cost_us, move |deadline| {
            solve(&parsed, &st, prepared, deadline)
        })
        .await
        .map(Json)
}

/// The reach answer of one query as a QGroundControl `.plan` file: rally points at the circuit
/// join points of its reachable options (at most `limit`, best first), at their join altitude
/// AMSL ([`crate::qgc_plan`]).
#[utoipa::path(get, path = "/v1/reach.plan", tag = "reach", operation_id = "getReachPlan",
    responses((status = 200, description = "QGroundControl plan file (fileType Plan, version 1): empty mission and geofence, rallyPoints version 2 [lat, lon, alt m AMSL]", content_type = "application/json"),
              super::error::ParamRefusals,
              super::error::UnavailableRefusal))]
pub async fn get_reach_plan(
    state: State<Arc<AppState>>,
    pairs: Query<Vec<(String, String)>>,
) -> Result<impl IntoResponse, ApiError> {
    let Json(answer) = get_reach(state, pairs).await?;
    let q = &answer.query.flight;
    let plan = crate::qgc_plan::plan((q.lat, q.lon, q.alt_m), &rally_points(&answer));
    Ok((
        [(
            header::CONTENT_DISPOSITION,
            "attachment; filename=\"reach.plan\"",
        )],
        Json(plan),
    ))
}

/// The rally points of an answer: its reachable options' join points, in rank order.
pub fn rally_points(answer: &ReachResponse) -> Vec<RallyPoint> {
    answer
        .sites
        .iter()
        .filter(|s| s.reachable)
        .map(|s| RallyPoint {
            lat_deg: s.join_lat,
            lon_deg: s.join_lon,
            alt_m: s.join_alt_m,
            site_id: s.site_id.clone(),
            runway: s.facts.runway.clone(),
            join: s.join,
        })
        .collect()
}

/// A batch of reach queries (a fleet).
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BatchRequest {
    /// Each query is an object of the `GET /v1/reach` parameters (numbers or strings), e.g.
    /// `{"lat": 52.9, "lon": -1.35, "alt_m": 1088, "heading_deg": 0, "aircraft": "c182"}`.
    #[schema(value_type = Vec<Object>)]
    pub queries: Vec<serde_json::Map<String, Value>>,
}

/// One batch item: the answer, or the problem with that query.
#[derive(Debug, Serialize, ToSchema)]
pub struct BatchItem {
    /// HTTP-like status of this item (200, 400, 422).
    pub status: u16,
    /// The answer (status 200).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub result: Option<ReachResponse>,
    /// The problem (otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub problem: Option<super::error::Problem>,
}

/// The batch answer, in request order.
#[derive(Debug, Serialize, ToSchema)]
pub struct BatchResponse {
    /// One item per query.
    pub results: Vec<BatchItem>,
    /// Server-side computation time for the whole batch, ms.
    pub computation_ms: f64,
}

fn pairs_of(obj: &serde_json::Map<String, Value>) -> Result<Vec<(String, String)>, ApiError> {
    obj.iter()
        .map(|(k, v)| match v {
            Value::String(s) => Ok((k.clone(), s.clone())),
            Value::Number(n) => Ok((k.clone(), n.to_string())),
            Value::Bool(b) => Ok((k.clone(), b.to_string())),
            _ => Err(ApiError::bad_param(
                k.clone(),
                "must be a number or a string",
            )),
        })
        .collect()
}

/// Reach for many aircraft states in one request (at most `batch_max`, default 256).
#[utoipa::path(post, path = "/v1/reach/batch", tag = "reach", operation_id = "postReachBatch",
    request_body = BatchRequest,
    responses((status = 200, body = BatchResponse),
              super::error::ParamRefusals,
              (status = 413, body = super::error::Problem, content_type = "application/problem+json"),
              super::error::UnavailableRefusal))]
pub async fn post_batch(
    State(state): State<Arc<AppState>>,
    JsonBody(req): JsonBody<BatchRequest>,
) -> Result<Json<BatchResponse>, ApiError> {
    let max = state.config.batch_max;
    if req.queries.is_empty() || req.queries.len() > max {
        return Err(ApiError::out_of_range(
            "queries",
            format!("{} queries; allowed 1 ..= {max}", req.queries.len()),
        ));
    }
    if !state.is_ready() {
        return Err(ApiError::NotReady);
    }
    let started = Instant::now();
    let st = state.clone();
    // Past the deadline no further item is solved and the whole batch is a 503.
    let results = state
        .compute
        .run(u64::MAX, move |deadline: &Deadline| {
            req.queries
                .iter()
                .map(|obj| {
                    deadline.check()?;
                    let answer = pairs_of(obj).and_then(|pairs| answer(pairs, &st, deadline));
                    Ok(match answer {
                        Ok(r) => BatchItem {
                            status: 200,
                            result: Some(r),
                            problem: None,
                        },
                        Err(e) => {
                            let problem = e.to_problem();
                            BatchItem {
                                status: problem.status,
                                result: None,
                                problem: Some(problem),
                            }
                        }
                    })
                })
                .collect::<Result<Vec<_>, ApiError>>()
        })
        .await?;
    Ok(Json(BatchResponse {
        results,
        computation_ms: started.elapsed().as_secs_f64() * 1000.0,
    }))
}

/// The reach routes.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/v1/reach", get(get_reach))
        .route("/v1/reach.plan", get(get_reach_plan))
        .route("/v1/reach/batch", post(post_batch))
}
