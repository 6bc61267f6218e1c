//! `reachmap raster`: the reachable-height field (docs/tiles.md) over a bounding box as a Float32
//! GeoTIFF (EPSG:4326, nodata −9999), written through GDAL.

use std::path::PathBuf;

use clap::Args;

use super::db::DbArg;
use super::dem_arg::DemArg;
use super::flight_args::SpeedArgs;
use super::wind_arg::{constant_wind, read_wind_profile};
use super::CliError;
use crate::aircraft;
use crate::catalogue::landing::LandingFilter;
use crate::catalogue::Site;
use crate::flight::numeric::stop::NeverStop;
use crate::flight::Wind;
use crate::terrain::statement::raster_metadata;
use crate::tiles::encode::colour_ramp::ColourRamp;
use crate::tiles::encode::geotiff::{write_geotiff, Layout};
use crate::tiles::field::reach_map::ReachMap;
use crate::tiles::grid::raster_grid::RasterGrid;
use crate::tiles::grid::xyz::Bounds;

/// Flags of `reachmap raster`.
#[derive(Debug, Clone, Args)]
pub struct RasterArgs {
    /// Area `W,S,E,N` in degrees (−180 ≤ W < E ≤ 180, −90 ≤ S < N ≤ 90).
    #[arg(long, allow_hyphen_values = true)]
    pub bbox: String,
    /// Cell size in metres ((0, 100000], default 100).
    #[arg(long, default_value_t = 100.0)]
    pub res_m: f64,
    /// Aircraft profile: a shipped id (e.g. c182) or a path to a profile .toml.
    #[arg(long)]
    pub aircraft: String,
    /// Constant wind FROM/SPEED{kt|mps}, e.g. 270/10kt, or `calm` (default).
    #[arg(long, default_value = "calm", conflicts_with = "wind_profile")]
    pub wind: String,
    /// Wind profile CSV `alt_m,from_deg,speed_mps` (method §8) instead of --wind.
    #[arg(long)]
    pub wind_profile: Option<PathBuf>,
    /// Sites file (any file `reachmap import` reads: CSV, GeoJSON, .cup) instead of the
    /// catalogue database.
    #[arg(long)]
    pub sites: Option<PathBuf>,
    /// The catalogue database (used without --sites).
    #[command(flatten)]
    pub db: DbArg,
    /// Output GeoTIFF path.
    #[arg(long)]
    pub out: PathBuf,
    /// `gtiff` (a tiled GeoTIFF, default) or `cog` (a Cloud-Optimized GeoTIFF: 256-pixel tiles
    /// and overviews, for HTTP range reads).
    #[arg(long, default_value = "gtiff", value_parser = clap::builder::PossibleValuesParser::new(Layout::NAMES))]
    pub format: String,
    /// The DEM paths are checked against.
    #[command(flatten)]
    pub terrain: DemArg,
    /// The configured airspeeds of the legs, turns and circuits (default: the profile's).
    #[command(flatten)]
    pub speeds: SpeedArgs,
}

/// Parse `W,S,E,N`.
fn parse_bbox(text: &str) -> Result<Bounds, CliError> {
    let bad = |why: String| CliError::usage(format!("--bbox `{text}`: {why}"));
    let v: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad("must be W,S,E,N, four numbers in degrees".to_string()))?;
    let [w, s, e, n] = v[..] else {
        return Err(bad("must be W,S,E,N, four numbers in degrees".to_string()));
    };
    Bounds::new(w, s, e, n).map_err(|e| bad(e.to_string()))
}

/// Run `reachmap raster`.
pub fn run(args: &RasterArgs) -> Result<(), CliError> {
    let bounds = parse_bbox(&args.bbox)?;
    let terrain = args.terrain.open()?;
    if !(args.res_m.is_finite() && args.res_m > 0.0 && args.res_m <= 100_000.0) {
        return Err(CliError::usage(format!(
            "--res-m {} out of range: (0, 100000] m",
            args.res_m
        )));
    }
    let grid = RasterGrid::new(bounds, args.res_m)
        .map_err(|e| CliError::usage(format!("--res-m: {e}")))?;
    let profile = aircraft::resolve(&args.aircraft)
        .map_err(|e| CliError::usage(format!("--aircraft: {e}")))?;
    let wind = match (&args.wind_profile, args.wind.as_str()) {
        (Some(path), _) => read_wind_profile(path)?.wind(),
        (None, "calm") => Wind::Calm,
        (None, text) => constant_wind(text)?.wind(),
    };
    let sites: Vec<Site> = match &args.sites {
        Some(path) => super::reach::sites_file(path)?,
        None => {
            let filter = LandingFilter::default();
            let mut sites = args.db.load_index()?.sites().to_vec();
            sites.retain(|s| filter.accepts(s));
            sites
        }
    };
    let speeds = args.speeds.checked(&profile, profile.default_bank_rad)?;
    let map = ReachMap::for_aircraft(
        &sites,
        &profile,
        wind,
        &speeds,
        ColourRamp::default_ramp().cap_alt_m(),
    )
    .map_err(|e| CliError::usage(format!("--aircraft: {e}")))?;
    let values = match &terrain {
        Some(t) => map
            .raster_over_terrain(&grid, &t.dem, &t.settings, &NeverStop)
            .map_err(|e| CliError::Other(e.into()))?,
        None => map.raster(&grid).map_err(|e| CliError::Other(e.into()))?,
    };
    let layout = Layout::named(&args.format).unwrap_or_default();
    let mut metadata = raster_metadata(terrain.as_ref().map(|t| (t.dem.path(), &t.settings)));
    if let Some(s) = map.speeds() {
        metadata.extend(s.raster_metadata());
    }
    write_geotiff(&args.out, &grid, &values, layout, &metadata)
        .map_err(|e| CliError::Other(anyhow::anyhow!("{}: {e}", args.out.display())))?;
    let reachable = values.iter().filter(|v| v.is_some()).count();
    println!(
        "{}: {}x{} cells of {} m, {} reachable below {} m{}",
        args.out.display(),
        grid.width,
        grid.height,
        args.res_m,
        reachable,
        map.cap_alt_m(),
        terrain.as_ref().map_or(String::new(), |t| format!(
            ", over {} with {} m clearance ({} m in the circuit area)",
            t.dem.path(),
            t.settings.clearances.en_route_m(),
            t.settings.clearances.circuit_m()
        ))
    );
    Ok(())
}
