//! Importers: OurAirports CSV, GeoJSON, SeeYou `.cup`, simple CSV. Each parser streams [`Site`]s
//! into a [`SiteSink`]; [`run_import`] wires the sink to one store transaction, so a malformed
//! record anywhere (even the last line) leaves the catalogue exactly as it was.
//!
//! Every import reports how many sites were inserted, updated in place (same source and source
//! id) and skipped, with the reason for each skip.

pub mod csv;
pub mod cup;
pub mod geojson;
pub mod ourairports;
pub mod sites_file;
pub mod validate;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use super::site::{Elevation, Site};
use super::sql::StoreError;
use super::store::{ImportTx, Store, Upsert};
use crate::terrain::{Terrain, TerrainError};

/// The formats `reachmap import` understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// OurAirports `airports.csv` + `runways.csv` (optionally `.gz`).
    OurAirports,
    /// RFC 7946 GeoJSON FeatureCollection.
    GeoJson,
    /// SeeYou `.cup` waypoints.
    Cup,
    /// The simple sites CSV.
    Csv,
}

/// An import failure: names the file and the line or feature at fault.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A record is malformed.
    #[error("{file}:{location}: {message}")]
    Malformed {
        /// The file.
        file: PathBuf,
        /// `line N` or `feature N` (1-based).
        location: String,
        /// What is wrong, naming the field and what is allowed.
        message: String,
    },
    /// The wrong number of files for the format.
    #[error("{0}")]
    Files(String),
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The DEM failed.
    #[error(transparent)]
    Terrain(#[from] TerrainError),
    /// A [`SiteSink`] refused a site (why); the reader turns it into [`ImportError::Malformed`]
    /// at the record ([`ImportError::located`]).
    #[error("{0}")]
    Refused(String),
}

impl ImportError {
    /// A malformed-record error at `line` (1-based) of `file`.
    pub fn at_line(file: &Path, line: u64, message: impl Into<String>) -> Self {
        ImportError::Malformed {
            file: file.to_path_buf(),
            location: format!("line {line}"),
            message: message.into(),
        }
    }

    /// A sink's [`ImportError::Refused`] as a malformed record at `location` of `file`; any
    /// other error unchanged.
    pub fn located(self, file: &Path, location: &str) -> Self {
        match self {
            ImportError::Refused(message) => ImportError::Malformed {
                file: file.to_path_buf(),
                location: location.to_owned(),
                message,
            },
            other => other,
        }
    }
}

/// Counts of one import.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ImportReport {
    /// Sites added.
    pub inserted: usize,
    /// Sites updated in place (same source and source id as an existing one).
    pub updated: usize,
    /// Records skipped, by reason.
    pub skipped: BTreeMap<String, usize>,
    /// Site ends whose elevation came from the DEM because the catalogue had none.
    pub dem_filled: usize,
}

impl ImportReport {
    /// Sites written (inserted + updated).
    pub fn imported(&self) -> usize {
        self.inserted + self.updated
    }

    /// Records skipped, all reasons.
    pub fn skipped_total(&self) -> usize {
        self.skipped.values().sum()
    }
}

/// Where a parser puts what it reads.
pub trait SiteSink {
    /// Store one site, or refuse it ([`ImportError::Refused`]: the reader names the record).
    fn site(&mut self, site: Site) -> Result<(), ImportError>;
    /// Count one skipped record with its reason (a short fixed phrase, used as a key).
    fn skip(&mut self, reason: &str);
    /// Records processed so far, of `total` when known.
    fn progress(&mut self, done: u64, total: Option<u64>);
}

/// Options of an import.
pub struct ImportOptions<'a> {
    /// Source name override (default: per format, e.g. `ourairports`, `cup:<file stem>`).
    pub source: Option<String>,
    /// DEM to fill in (and cross-check) elevations.
    pub terrain: Option<&'a dyn Terrain>,
    /// Progress callback: (records done, total when known).
    pub progress: Option<&'a dyn Fn(u64, Option<u64>)>,
}

struct Session<'a, 't> {
    tx: Box<dyn ImportTx + 't>,
    terrain: Option<&'a dyn Terrain>,
    progress: Option<&'a dyn Fn(u64, Option<u64>)>,
    report: ImportReport,
}

impl SiteSink for Session<'_, '_> {
    fn site(&mut self, mut site: Site) -> Result<(), ImportError> {
        if let Some(t) = self.terrain {
            for end in &mut site.ends {
                fill_dem(t, &mut end.elevation, end.position, &mut self.report)?;
            }
        }
        match self.tx.upsert(&site)? {
            Upsert::Inserted => self.report.inserted += 1,
            Upsert::Updated => self.report.updated += 1,
        }
        Ok(())
    }

    fn skip(&mut self, reason: &str) {
        *self.report.skipped.entry(reason.to_owned()).or_default() += 1;
    }

    fn progress(&mut self, done: u64, total: Option<u64>) {
        if let Some(p) = self.progress {
            p(done, total);
        }
    }
}

fn fill_dem(
    terrain: &dyn Terrain,
    elevation: &mut Elevation,
    at: crate::geodesy::LatLon,
    report: &mut ImportReport,
) -> Result<(), ImportError> {
    elevation.dem_m = terrain.elevation_m(at)?;
    if elevation.catalogue_m.is_none() && elevation.dem_m.is_some() {
        report.dem_filled += 1;
    }
    Ok(())
}

/// Import `files` of `format` into `store` as one transaction: all or nothing.
pub fn run_import(
    store: &mut dyn Store,
    format: Format,
    files: &[PathBuf],
    options: &ImportOptions<'_>,
) -> Result<ImportReport, ImportError> {
    let mut session = Session {
        tx: store.begin_import()?,
        terrain: options.terrain,
        progress: options.progress,
        report: ImportReport::default(),
    };
    match format {
        Format::OurAirports => {
            let [airports, runways] = files else {
                return Err(ImportError::Files(
                    "ourairports needs exactly two files: airports.csv runways.csv".into(),
                ));
            };
            ourairports::read(
                airports,
                runways,
                options.source.as_deref().unwrap_or("ourairports"),
                &mut session,
            )?;
        }
        Format::GeoJson | Format::Cup | Format::Csv => {
            if files.is_empty() {
                return Err(ImportError::Files("no files to import".into()));
            }
            for file in files {
                let source = options
                    .source
                    .clone()
                    .unwrap_or_else(|| default_source(format, file));
                read_file(format, file, &source, &mut session)?;
            }
        }
    }
    let Session { tx, report, .. } = session;
    tx.commit()?;
    Ok(report)
}

/// The source name of a one-file format's import of `file` without a `--source`:
/// `geojson:<stem>`, `cup:<stem>`, `csv:<stem>`.
pub fn default_source(format: Format, file: &Path) -> String {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = match format {
        Format::OurAirports => "ourairports",
        Format::GeoJson => "geojson",
        Format::Cup => "cup",
        Format::Csv => "csv",
    };
    format!("{prefix}:{stem}")
}

/// Stream the sites of one file of a one-file format into `sink` under `source` (OurAirports,
/// which needs two files, reads nothing here).
pub fn read_file(
    format: Format,
    file: &Path,
    source: &str,
    sink: &mut dyn SiteSink,
) -> Result<(), ImportError> {
    match format {
        Format::GeoJson => geojson::read(file, source, sink),
        Format::Cup => cup::read(file, source, sink),
        Format::Csv => csv::read(file, source, sink),
        Format::OurAirports => Err(ImportError::Files(
            "ourairports needs exactly two files: airports.csv runways.csv".into(),
        )),
    }
}

/// Open a file for reading, transparently gunzipping names ending in `.gz`.
pub fn open_maybe_gz(path: &Path) -> Result<Box<dyn Read>, ImportError> {
    let file = File::open(path).map_err(|source| ImportError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    let reader = BufReader::with_capacity(1 << 16, file);
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
    {
        Ok(Box::new(flate2::read::MultiGzDecoder::new(reader)))
    } else {
        Ok(Box::new(reader))
    }
}

/// The whole text of `path`, gunzipped when it ends in `.gz` (see [`open_maybe_gz`]).
pub fn read_text_maybe_gz(path: &Path) -> Result<String, ImportError> {
    let mut text = String::new();
    open_maybe_gz(path)?
        .read_to_string(&mut text)
        .map_err(|source| ImportError::Io {
            file: path.to_path_buf(),
            source,
        })?;
    Ok(text)
}

/// Column positions of a CSV header, looked up by (case-insensitive) name.
pub(crate) struct Columns {
    names: Vec<String>,
}

impl Columns {
    pub(crate) fn new(header: &::csv::StringRecord) -> Self {
        Columns {
            names: header
                .iter()
                .map(|h| h.trim().trim_start_matches('\u{feff}').to_ascii_lowercase())
                .collect(),
        }
    }

    /// Index of an optional column.
    pub(crate) fn find(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Index of a required column, or a line-1 error naming it.
    pub(crate) fn require(&self, file: &Path, name: &str) -> Result<usize, ImportError> {
        self.find(name)
            .ok_or_else(|| ImportError::at_line(file, 1, format!("header has no `{name}` column")))
    }
}

/// A field of a CSV record, trimmed, `None` when empty or the column is absent.
pub(crate) fn field(record: &::csv::StringRecord, col: Option<usize>) -> Option<&str> {
    col.and_then(|c| record.get(c))
        .map(str::trim)
        .filter(|s| !s.is_empty())
}

/// Parse an optional number field; a non-number or non-finite value is a malformed record.
pub(crate) fn number(
    file: &Path,
    line: u64,
    name: &str,
    value: Option<&str>,
) -> Result<Option<f64>, ImportError> {
    match value {
        None => Ok(None),
        Some(text) => match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(ImportError::at_line(
                file,
                line,
                format!("`{name}` = {text:?} is not a finite number"),
            )),
        },
    }
}

/// Check a latitude/longitude pair is on the globe.
pub(crate) fn check_lat_lon(
    file: &Path,
    location: &str,
    lat_deg: f64,
    lon_deg: f64,
) -> Result<crate::geodesy::LatLon, ImportError> {
    if (-90.0..=90.0).contains(&lat_deg) && (-180.0..=180.0).contains(&lon_deg) {
        Ok(crate::geodesy::LatLon::new(lat_deg, lon_deg))
    } else {
        Err(ImportError::Malformed {
            file: file.to_path_buf(),
            location: location.to_owned(),
            message: format!(
                "position ({lat_deg}, {lon_deg}) outside latitude [-90, 90], longitude [-180, 180]"
            ),
        })
    }
}

/// Read a whole CSV-like file (optionally gzipped) into a `csv::Reader` with a header row,
/// counting its quotes for [`validate::reader_quotes_closed`].
pub(crate) fn csv_reader(
    path: &Path,
) -> Result<::csv::Reader<validate::QuoteCounting<Box<dyn Read>>>, ImportError> {
    Ok(::csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .from_reader(validate::QuoteCounting::new(open_maybe_gz(path)?)))
}

/// Map a `csv` crate error to a located import error.
pub(crate) fn csv_error(file: &Path, e: ::csv::Error) -> ImportError {
    let line = e.position().map(|p| p.line()).unwrap_or(0);
    ImportError::at_line(file, line, e.to_string())
}
