//! `reachmap import ourairports|geojson|cup|csv <files...> [--db FILE] [--dem FILE]`: load a site
//! list into the catalogue as one transaction, with a progress bar and a report of what was
//! inserted, updated and skipped (and why). A malformed file is exit code 2 and changes nothing.

use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use super::db::DbArg;
use super::CliError;
use crate::catalogue::import::{run_import, Format, ImportError, ImportOptions};
use crate::terrain::{GdalDem, Terrain};

/// The file formats on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum FormatArg {
    /// OurAirports: `airports.csv runways.csv` (or `.csv.gz`).
    Ourairports,
    /// GeoJSON FeatureCollection(s).
    Geojson,
    /// SeeYou `.cup` waypoint file(s).
    Cup,
    /// Simple sites CSV file(s).
    Csv,
}

/// Arguments of `reachmap import`.
#[derive(Debug, clap::Args)]
pub struct ImportArgs {
    /// Input format.
    #[arg(value_enum)]
    pub format: FormatArg,
    /// Input files (ourairports: airports.csv runways.csv).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The catalogue database.
    #[command(flatten)]
    pub db: DbArg,
    /// DEM (GeoTIFF, .hgt, VRT) to fill missing elevations and record DEM elevations for the
    /// cross-check, e.g. data/dem/reachmap.vrt.
    #[arg(long)]
    pub dem: Option<PathBuf>,
    /// Source name to upsert under (default: `ourairports`, or `<format>:<file stem>`).
    #[arg(long)]
    pub source: Option<String>,
}

/// Run `reachmap import`.
pub fn run(args: ImportArgs) -> Result<(), CliError> {
    let format = match args.format {
        FormatArg::Ourairports => Format::OurAirports,
        FormatArg::Geojson => Format::GeoJson,
        FormatArg::Cup => Format::Cup,
        FormatArg::Csv => Format::Csv,
    };
    let dem = match &args.dem {
        Some(path) => {
            Some(GdalDem::open(path).map_err(|e| CliError::usage(format!("--dem: {e}")))?)
        }
        None => None,
    };
    let mut store = args.db.open()?;
    // A reader that knows its record count draws a bar; a streamed one (GeoJSON) a counter.
    let bar = ProgressBar::new(0);
    let counted = ProgressStyle::with_template(
        "{spinner} importing [{bar:40}] {pos}/{len} records {elapsed}",
    )
    .map_err(anyhow::Error::from)?
    .progress_chars("=> ");
    let streamed = ProgressStyle::with_template("{spinner} importing {pos} records {elapsed}")
        .map_err(anyhow::Error::from)?;
    bar.set_style(streamed.clone());
    let progress = |done: u64, total: Option<u64>| {
        match total {
            Some(t) if bar.length() != Some(t) => {
                bar.set_style(counted.clone());
                bar.set_length(t);
            }
            None if bar.length() != Some(0) => {
                bar.set_style(streamed.clone());
                bar.set_length(0);
            }
            _ => {}
        }
        bar.set_position(done);
    };
    let options = ImportOptions {
        source: args.source.clone(),
        terrain: dem.as_ref().map(|d| d as &dyn Terrain),
        progress: Some(&progress),
    };
    let started = Instant::now();
    let result = run_import(&mut *store, format, &args.files, &options);
    bar.finish_and_clear();
    let report = result.map_err(|e| match e {
        ImportError::Malformed { .. } | ImportError::Files(_) | ImportError::Io { .. } => {
            CliError::usage(format!("import failed, catalogue unchanged: {e}"))
        }
        other => CliError::Other(anyhow::anyhow!(
            "import failed, catalogue unchanged: {other}"
        )),
    })?;
    println!(
        "imported {} sites ({} new, {} updated) into {} in {:.2} s",
        report.imported(),
        report.inserted,
        report.updated,
        args.db.db.display(),
        started.elapsed().as_secs_f64()
    );
    if dem.is_some() {
        println!(
            "  {} threshold elevations taken from the DEM (catalogue had none)",
            report.dem_filled
        );
    }
    println!("skipped {}", report.skipped_total());
    for (reason, n) in &report.skipped {
        println!("  {n:>6}  {reason}");
    }
    Ok(())
}
