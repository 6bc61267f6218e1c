//! `reachmap reach`: which landing sites of a sites file (or of the catalogue around the
//! aircraft) can be reached, ranked by excess glide distance (method §10–§11), as JSON or a
//! table.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use serde_json::json;

use super::dem_arg::{CliTerrain, DemArg};
use super::flight_args::{in_range, speeds_json, FlightArgs};
use super::CliError;
use crate::aircraft::Aircraft;
use crate::catalogue::import::sites_file;
use crate::catalogue::landing::{landing_options, LandingFacts};
use crate::catalogue::Site;
use crate::flight::aero::atmosphere::Atmosphere;
use crate::flight::manoeuvre::circuit::flown_bank_range;
use crate::flight::reach::terrain::check_reach_terrain;
use crate::flight::reach::{
    reach, Margins, ReachQuery, ReachResult, StartTurns, CIRCUIT_SIGMA_HEIGHT_M,
};
use crate::flight::Speeds;
use crate::qgc_plan::{plan, RallyPoint};
use crate::situation::answer::ReachSite;
use crate::situation::{circuit_speeds_note, CircuitScheduleEcho, Situation};
use crate::terrain::DemGrid;

/// Output format of `reach`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReachFormat {
    /// `{"sites": [...], "margins": {...}}`.
    Json,
    /// A human-readable table.
    Table,
    /// A QGroundControl `.plan` with the best reachable options' join points as rally points.
    QgcPlan,
}

/// Flags of `reachmap reach`.
#[derive(Debug, Clone, Args)]
pub struct ReachArgs {
    /// Aircraft, position, wind and turn flags.
    #[command(flatten)]
    pub flight: FlightArgs,
    /// Sites file: any file `reachmap import` reads (CSV id,name,lat1,lon1,lat2,lon2,elevation_m,
    /// GeoJSON runways as LineStrings between the thresholds, .cup), every site with an elevation.
    #[arg(long, required_unless_present = "db", conflicts_with = "db")]
    pub sites: Option<PathBuf>,
    /// Catalogue database instead of --sites: its sites within --radius-km of the aircraft.
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// With --db: radius around the aircraft to take sites from (km, (0, 1000], default 60).
    #[arg(long, default_value_t = 60.0)]
    pub radius_km: f64,
    /// Circuit bank (degrees; default: the profile's default bank).
    #[arg(long, allow_hyphen_values = true)]
    pub circuit_bank: Option<f64>,
    /// Height to spare on arrival at the join point (m, default 0).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub margin_m: f64,
    /// Extra distance to spare as a fraction of the distance to the join point ([0, 1], default 0).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub margin_fraction: f64,
    /// Plan with this fraction of the polar's L/D ((0, 1], default 1).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub glide_factor: f64,
    /// json, table or qgc-plan.
    #[arg(long, value_enum, default_value_t = ReachFormat::Json)]
    pub format: ReachFormat,
    /// With --format qgc-plan: rally points for the best N reachable options (default 10, as
    /// /v1/reach's limit).
    #[arg(long, default_value_t = 10)]
    pub rally_points: usize,
    /// The DEM paths are checked against.
    #[command(flatten)]
    pub terrain: DemArg,
}

/// The sites of the sites file `path` (`--sites`): one usage error naming the line or feature.
pub fn sites_file(path: &Path) -> Result<Vec<Site>, CliError> {
    sites_file::load(path).map_err(|e| CliError::usage(format!("--sites: {e}")))
}

/// Check `--circuit-bank` (default: the aircraft's bank, degrees) against every site's valid
/// range at the configured `speeds` (method §10; method §14.16, eq 92), naming the range.
pub fn circuit_bank_rad(
    flag_deg: Option<f64>,
    aircraft: &Aircraft,
    atmosphere: Atmosphere,
    sites: &[Site],
    speeds: &Speeds,
) -> Result<f64, CliError> {
    let bank_deg = flag_deg.unwrap_or(aircraft.default_bank_rad.to_degrees());
    let at_speeds = circuit_speeds_note(speeds, &aircraft.polar, bank_deg.to_radians());
    for s in sites {
        let Some(elevation_m) = s.elevation_m() else {
            continue;
        };
        let sigma = atmosphere.sigma(elevation_m + CIRCUIT_SIGMA_HEIGHT_M);
        let (lo, hi) = flown_bank_range(&aircraft.polar, speeds, sigma)
            .map_err(|e| CliError::usage(format!("--circuit-bank: {e}{at_speeds}")))?;
        let (lo, hi) = (lo.to_degrees(), hi.to_degrees());
        if !(bank_deg.is_finite() && bank_deg >= lo - 1e-9 && bank_deg <= hi + 1e-9) {
            return Err(CliError::usage(format!(
                "--circuit-bank {bank_deg} is outside the valid range {lo:.1}°–{hi:.1}° for {} at {} ({elevation_m} m){at_speeds}",
                aircraft.id, s.id
            )));
        }
    }
    Ok(bank_deg.to_radians())
}

/// Run `reachmap reach`.
pub fn run(args: &ReachArgs) -> Result<(), CliError> {
    let flight = args.flight.validate()?;
    let terrain = args.terrain.open()?;
    if let Some(t) = &terrain {
        t.check_ground(&flight.frame, flight.start.alt_m)?;
    }
    let sites = match (&args.sites, &args.db) {
        (Some(path), _) => sites_file(path)?,
        (None, db) => super::db::sites_near(db.as_deref(), flight.frame.origin(), args.radius_km)?,
    };
    let margins = Margins {
        arrival_height_m: in_range("--margin-m", args.margin_m, 0.0, 10_000.0)?,
        distance_fraction: in_range("--margin-fraction", args.margin_fraction, 0.0, 1.0)?,
        glide_ratio_factor: in_range("--glide-factor", args.glide_factor, 0.0, 1.0)?,
    };
    if margins.glide_ratio_factor == 0.0 {
        return Err(CliError::usage(
            "--glide-factor 0 is outside the allowed range (0, 1]",
        ));
    }
    let bank = circuit_bank_rad(
        args.circuit_bank,
        &flight.aircraft,
        flight.descent.atmosphere,
        &sites,
        &flight.speeds,
    )?;
    let options = landing_options(sites.iter().enumerate(), &flight.frame);
    if options.is_empty() {
        return Err(CliError::usage(
            "no usable site: none has an elevation and a landing direction",
        ));
    }
    let query = ReachQuery {
        start: flight.start,
        delay_s: flight.delay_s,
        circuit_bank_rad: bank,
        circuit_speeds: flight.speeds,
        margins,
    };
    let mut results =
        reach(&flight.descent, &query, &options).map_err(|e| CliError::Other(e.into()))?;
    if let Some(t) = &terrain {
        let grid = DemGrid::new(&t.dem, &flight.frame).map_err(|e| CliError::Other(e.into()))?;
        let turns =
            StartTurns::new(&flight.descent, &query).map_err(|e| CliError::Other(e.into()))?;
        check_reach_terrain(
            &flight.descent,
            &query,
            &turns,
            &mut results,
            &grid,
            &t.settings,
        )
        .map_err(|e| CliError::Other(anyhow::anyhow!("terrain check: {e}")))?;
    }
    match args.format {
        ReachFormat::Json => print_json(&results, &sites, &flight, &query, terrain.as_ref()),
        ReachFormat::Table => print_table(&results, &sites, terrain.is_some()),
        ReachFormat::QgcPlan => print_plan(&results, &sites, &flight, args.rally_points),
    }
}

/// The answer as a QGroundControl plan ([`crate::qgc_plan`]): the join points of the best
/// `n` reachable options, best first.
fn print_plan(
    results: &[ReachResult],
    sites: &[Site],
    flight: &Situation,
    n: usize,
) -> Result<(), CliError> {
    let points: Vec<RallyPoint> = results
        .iter()
        .filter(|r| r.reachable)
        .take(n)
        .map(|r| {
            let join = flight.frame.to_latlon(r.join.point);
            RallyPoint {
                lat_deg: join.lat_deg,
                lon_deg: join.lon_deg,
                alt_m: r.join_alt_m,
                site_id: sites[r.option.site_index].id.clone(),
                runway: LandingFacts::of(&sites[r.option.site_index], r).runway,
                join: r.join.leg.name(),
            }
        })
        .collect();
    let e = &flight.echo;
    let doc = plan((e.lat_deg, e.lon_deg, e.alt_m), &points);
    let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError::Other(e.into()))?;
    println!("{text}");
    Ok(())
}

fn print_json(
    results: &[ReachResult],
    sites: &[Site],
    flight: &Situation,
    query: &ReachQuery,
    terrain: Option<&CliTerrain>,
) -> Result<(), CliError> {
    let frame = &flight.frame;
    let m = &query.margins;
    let circuit = CircuitScheduleEcho::of(
        &flight.speeds,
        &flight.aircraft.polar,
        query.circuit_bank_rad,
        flight.descent.turn_model.bank_rad,
    );
    let sites: Vec<ReachSite> = results
        .iter()
        .map(|r| {
            ReachSite::new(
                r,
                &sites[r.option.site_index],
                frame,
                circuit,
                terrain.map(|t| &t.dem),
            )
        })
        .collect();
    let mut doc = json!({
        "sites": sites,
        "margins": {
            "arrival_height_m": m.arrival_height_m,
            "distance_fraction": m.distance_fraction,
            "glide_ratio_factor": m.glide_ratio_factor,
        },
        "speeds": speeds_json(flight),
    });
    if let (Some(t), Some(doc)) = (terrain, doc.as_object_mut()) {
        doc.insert(
            "terrain".into(),
            json!({
                "terrain_dem": t.dem.path(),
                "terrain_clearance_m": t.settings.clearances.en_route_m(),
                "circuit_clearance_m": t.settings.clearances.circuit_m(),
            }),
        );
    }
    let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError::Other(e.into()))?;
    println!("{text}");
    Ok(())
}

fn print_table(results: &[ReachResult], sites: &[Site], terrain: bool) -> Result<(), CliError> {
    println!(
        "{:<16} {:>5} {:<14} {:<8} {:>9} {:>10} {:>9} {:>9} {:>14}  reachable{}",
        "site",
        "land",
        "circuit",
        "join",
        "join alt",
        "distance",
        "req h",
        "excess",
        "after margins",
        if terrain { "  terrain" } else { "" }
    );
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.0}"));
    for r in results {
        println!(
            "{:<16} {:>4.0}° {:<14} {:<8} {:>7.0} m {:>8.0} m {:>7} m {:>7} m {:>12} m  {}{}",
            sites[r.option.site_index].id,
            r.option.landing_heading_rad.to_degrees(),
            r.join.direction.name(),
            r.join.leg.name(),
            r.join_alt_m,
            r.distance_m,
            opt(r.required_height_m),
            opt(r.excess_m),
            opt(r.excess_after_margins_m),
            if r.reachable { "yes" } else { "no" },
            r.terrain.map_or(String::new(), |t| {
                let pad = if r.reachable { 6 } else { 7 };
                format!("{:pad$}  {}", "", terrain_word(&t))
            }),
        );
    }
    Ok(())
}

/// The table's terrain column: `blocked at 512 m` (the clearance at the critical point), or the
/// state of the check.
fn terrain_word(t: &crate::flight::reach::TerrainCheck) -> String {
    let state = crate::terrain::statement::status(t.first_unknown.is_none(), t.coarse);
    match (t.blocked, t.min_clearance_m()) {
        (true, Some(c)) => format!("blocked ({c:.0} m clear, {state})"),
        _ => state.to_string(),
    }
}
