//! `reachmap sites near|show|check`: query the catalogue. `near` and `show` print a table or an
//! RFC 7946 FeatureCollection (`--format json`); `check` lists the site ends whose catalogue and
//! DEM elevations differ by more than a threshold (30 m by default).

use std::path::PathBuf;
use std::time::Instant;

use serde_json::{json, Map};

use super::db::DbArg;
use super::CliError;
use crate::catalogue::cross_check::{cross_check, DEFAULT_THRESHOLD_M};
use crate::catalogue::feature::{feature_collection, site_feature};
use crate::catalogue::{Site, SiteFilter, SiteIndex};
use crate::geodesy::LatLon;
use crate::terrain::{GdalDem, Terrain};

/// Output format.
#[derive(Debug, Clone, Copy, Default, clap::ValueEnum)]
pub enum OutputFormat {
    /// A human-readable table.
    #[default]
    Table,
    /// An RFC 7946 FeatureCollection.
    Json,
}

/// Arguments of `reachmap sites`.
#[derive(Debug, clap::Args)]
pub struct SitesArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: SitesCommand,
}

/// The `sites` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum SitesCommand {
    /// Sites whose aiming point is within a radius of a position, nearest first. Prints the
    /// load, index-build and query times to stderr.
    Near {
        /// Latitude, degrees north [-90, 90].
        #[arg(long, allow_hyphen_values = true)]
        lat: f64,
        /// Longitude, degrees east [-180, 180].
        #[arg(long, allow_hyphen_values = true)]
        lon: f64,
        /// Radius in km (0, 20000].
        #[arg(long)]
        radius_km: f64,
        /// Include water landing areas.
        #[arg(long)]
        include_water: bool,
        /// Include runways of closed aerodromes.
        #[arg(long)]
        include_closed: bool,
        /// The catalogue database.
        #[command(flatten)]
        db: DbArg,
        /// Output format.
        #[arg(long, value_enum, default_value_t)]
        format: OutputFormat,
    },
    /// One site by id (e.g. `ourairports:269408`).
    Show {
        /// Catalogue id.
        id: String,
        /// The catalogue database.
        #[command(flatten)]
        db: DbArg,
        /// Output format.
        #[arg(long, value_enum, default_value_t)]
        format: OutputFormat,
    },
    /// List site ends whose catalogue and DEM elevations differ by more than --threshold-m.
    Check {
        /// DEM to sample now (default: the DEM elevations stored by `import --dem`).
        #[arg(long)]
        dem: Option<PathBuf>,
        /// Threshold in metres (> 0).
        #[arg(long, default_value_t = DEFAULT_THRESHOLD_M)]
        threshold_m: f64,
        /// The catalogue database.
        #[command(flatten)]
        db: DbArg,
    },
}

/// Run `reachmap sites`.
pub fn run(args: SitesArgs) -> Result<(), CliError> {
    match args.command {
        SitesCommand::Near {
            lat,
            lon,
            radius_km,
            include_water,
            include_closed,
            db,
            format,
        } => {
            if !(-90.0..=90.0).contains(&lat) {
                return Err(CliError::usage(format!("--lat {lat}: allowed [-90, 90]")));
            }
            if !(-180.0..=180.0).contains(&lon) {
                return Err(CliError::usage(format!("--lon {lon}: allowed [-180, 180]")));
            }
            if !(radius_km > 0.0 && radius_km <= 20_000.0) {
                return Err(CliError::usage(format!(
                    "--radius-km {radius_km}: allowed (0, 20000]"
                )));
            }
            let started = Instant::now();
            let sites = db.open()?.all_sites().map_err(anyhow::Error::from)?;
            let loaded = started.elapsed();
            let index = SiteIndex::build(sites);
            let built = started.elapsed() - loaded;
            let filter = SiteFilter {
                include_water,
                include_closed,
            };
            let hits = index.within_radius(LatLon::new(lat, lon), radius_km * 1000.0, filter);
            let queried = started.elapsed() - loaded - built;
            eprintln!(
                "{} of {} sites within {radius_km} km; load {:.1} ms, index build {:.1} ms, query {:.3} ms",
                hits.len(),
                index.len(),
                loaded.as_secs_f64() * 1e3,
                built.as_secs_f64() * 1e3,
                queried.as_secs_f64() * 1e3
            );
            let rows: Vec<(&Site, Option<f64>)> =
                hits.iter().map(|h| (h.site, Some(h.distance_m))).collect();
            print_sites(&rows, format)
        }
        SitesCommand::Show { id, db, format } => {
            let site = db
                .open()?
                .site(&id)
                .map_err(anyhow::Error::from)?
                .ok_or_else(|| {
                    CliError::usage(format!("no site with id {id:?} in {}", db.db.display()))
                })?;
            print_sites(&[(&site, None)], format)
        }
        SitesCommand::Check {
            dem,
            threshold_m,
            db,
        } => {
            if !(threshold_m > 0.0 && threshold_m.is_finite()) {
                return Err(CliError::usage(format!(
                    "--threshold-m {threshold_m}: allowed > 0"
                )));
            }
            let dem = match &dem {
                Some(p) => {
                    Some(GdalDem::open(p).map_err(|e| CliError::usage(format!("--dem: {e}")))?)
                }
                None => None,
            };
            let sites = db.open()?.all_sites().map_err(anyhow::Error::from)?;
            let list = cross_check(&sites, dem.as_ref().map(|d| d as &dyn Terrain), threshold_m)
                .map_err(anyhow::Error::from)?;
            println!(
                "{} site ends differ from the DEM by more than {threshold_m} m (of {} sites)",
                list.len(),
                sites.len()
            );
            println!(
                "{:<24} {:<6} {:>9} {:>9} {:>8}  name",
                "id", "end", "cat_m", "dem_m", "diff_m"
            );
            for d in &list {
                println!(
                    "{:<24} {:<6} {:>9.1} {:>9.1} {:>+8.1}  {}",
                    d.site_id,
                    d.end,
                    d.catalogue_m,
                    d.dem_m,
                    d.difference_m(),
                    d.name
                );
            }
            Ok(())
        }
    }
}

fn print_sites(rows: &[(&Site, Option<f64>)], format: OutputFormat) -> Result<(), CliError> {
    match format {
        OutputFormat::Json => {
            let features = rows
                .iter()
                .map(|(site, d)| {
                    let mut extra = Map::new();
                    if let Some(d) = d {
                        extra.insert("distance_m".into(), json!((d * 10.0).round() / 10.0));
                    }
                    site_feature(site, extra)
                })
                .collect();
            // Through a serde_json value, whose maps sort their keys (see catalogue::feature).
            let fc = serde_json::to_value(feature_collection(features, Map::new()))
                .map_err(|e| CliError::Other(e.into()))?;
            println!("{fc}");
        }
        OutputFormat::Table => {
            println!(
                "{:<24} {:>8} {:>7} {:<9} {:>7} {:<7} {:<6}  name",
                "id", "dist_km", "elev_m", "elev_src", "len_m", "surface", "kind"
            );
            for (site, d) in rows {
                let opt =
                    |v: Option<f64>, p: usize| v.map_or("-".to_owned(), |v| format!("{v:.p$}"));
                println!(
                    "{:<24} {:>8} {:>7} {:<9} {:>7} {:<7} {:<6}  {}{}",
                    site.id,
                    opt(d.map(|d| d / 1000.0), 2),
                    opt(site.elevation_m(), 1),
                    site.elevation_source().as_str(),
                    opt(site.length_m, 0),
                    site.surface.as_str(),
                    site.kind.as_str(),
                    site.name,
                    if site.approximate {
                        " (approximate)"
                    } else {
                        ""
                    }
                );
            }
        }
    }
    Ok(())
}
