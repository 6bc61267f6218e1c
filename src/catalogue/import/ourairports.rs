//! OurAirports `airports.csv` + `runways.csv` (<https://ourairports.com/data/>, public domain),
//! plain or gzipped, one site per runway.
//!
//! - A runway with both threshold coordinates becomes a full runway (ends = the thresholds).
//! - A runway without them becomes an approximate site centred on the airport reference point,
//!   `length_ft` long, on the true heading `le_heading_degT` (or `he_heading_degT` − 180°) when
//!   given, else on the heading its designator implies (`09` → 90°). Designators are *magnetic*
//!   and no geomagnetic model is applied: the designator heading is used as if true, so the error
//!   is the local declination (within ±15° over most of the populated world, up to ±20° or more
//!   at high latitudes) plus up to ±5° of designator rounding. Such sites are flagged
//!   `approximate` and their position is the airport point, not the runway.
//! - Skipped, with the reason counted: closed runways, heliports, balloonports, helipads
//!   (`H1`…), runways of airports not in `airports.csv`, approximate runways with neither a
//!   length nor a usable heading, runways whose thresholds lie more than 20 km from their
//!   airport (coordinate errors in the source), and runways so near a pole that the local frame
//!   puts their aiming point off the runway (the South Pole's NZSP).
//! - Every other record goes through [`super::validate`]: a value out of range is an error.
//! - Airports of type `closed` keep their runways with `closed = true` (a disused airfield is a
//!   field still worth knowing about in a forced landing; landing options exclude it by default).
//! - Seaplane bases and `WATER` surfaces become water sites.
//! - Elevation: the threshold's `le/he_elevation_ft` when present, else the airport's
//!   `elevation_ft` (feet × 0.3048).

use std::collections::HashMap;
use std::path::Path;

use super::validate::{self, dimension_m, Records};
use super::{check_lat_lon, csv_error, csv_reader, field, number, Columns, ImportError, SiteSink};
use crate::catalogue::site::{ends_from_centre, Elevation, Site, SiteEnd, SiteKind, SurfaceClass};
use crate::geodesy::{distance_m, LatLon};

/// Feet to metres (exact).
const FT_M: f64 = 0.3048;
/// Thresholds closer than this are treated as missing (data errors in the dump).
const MIN_THRESHOLD_SEPARATION_M: f64 = 30.0;
/// A runway whose threshold midpoint is farther than this from its airport point has wrong
/// coordinates (the 2026-02 dump has e.g. Laboulaye SASQ's runway 1300 km away, in the Andes).
const MAX_RUNWAY_OFFSET_M: f64 = 20_000.0;

struct Airport {
    ident: String,
    kind: String,
    name: String,
    position: LatLon,
    elevation_m: Option<f64>,
}

fn read_airports(path: &Path) -> Result<HashMap<String, Airport>, ImportError> {
    let mut reader = csv_reader(path)?;
    let cols = Columns::new(reader.headers().map_err(|e| csv_error(path, e))?);
    let id = cols.require(path, "id")?;
    let ident = cols.require(path, "ident")?;
    let kind = cols.require(path, "type")?;
    let name = cols.require(path, "name")?;
    let lat = cols.require(path, "latitude_deg")?;
    let lon = cols.require(path, "longitude_deg")?;
    let elev = cols.require(path, "elevation_ft")?;
    let mut airports = HashMap::new();
    let mut line = 1;
    for record in reader.records() {
        let (record, at) = validate::record(path, record)?;
        line = at;
        let missing = |what: &str| ImportError::at_line(path, line, format!("`{what}` is empty"));
        let key = field(&record, Some(id)).ok_or_else(|| missing("id"))?;
        let lat_deg = number(path, line, "latitude_deg", field(&record, Some(lat)))?
            .ok_or_else(|| missing("latitude_deg"))?;
        let lon_deg = number(path, line, "longitude_deg", field(&record, Some(lon)))?
            .ok_or_else(|| missing("longitude_deg"))?;
        let position = check_lat_lon(path, &format!("line {line}"), lat_deg, lon_deg)?;
        let elevation_m = number(path, line, "elevation_ft", field(&record, Some(elev)))?;
        let first = airports.insert(
            key.to_owned(),
            Airport {
                ident: field(&record, Some(ident)).unwrap_or("").to_owned(),
                kind: field(&record, Some(kind)).unwrap_or("").to_owned(),
                name: field(&record, Some(name)).unwrap_or("").to_owned(),
                position,
                elevation_m: elevation_m.map(|ft| ft * FT_M),
            },
        );
        if first.is_some() {
            return Err(ImportError::at_line(
                path,
                line,
                format!("airport id `{key}` repeats an earlier line: ids are unique within a file"),
            ));
        }
    }
    validate::reader_quotes_closed(path, line, &reader)?;
    Ok(airports)
}

/// True heading (degrees) a runway designator implies, ignoring declination: `09L` → 90,
/// `36` → 360, `N` → 0, `NE` → 45. `None` for helipads and anything else.
pub fn designator_heading_deg(ident: &str) -> Option<f64> {
    let ident = ident.trim().to_ascii_uppercase();
    let digits: String = ident.chars().take_while(|c| c.is_ascii_digit()).collect();
    if !digits.is_empty() {
        let suffix = &ident[digits.len()..];
        let n: u32 = digits.parse().ok()?;
        let suffix_ok = suffix.len() <= 1 && suffix.chars().all(|c| "LCRGWSTU".contains(c));
        return ((1..=36).contains(&n) && suffix_ok).then_some(f64::from(n) * 10.0);
    }
    const COMPASS: [&str; 8] = ["N", "NE", "E", "SE", "S", "SW", "W", "NW"];
    COMPASS
        .iter()
        .position(|c| *c == ident)
        .map(|i| i as f64 * 45.0)
}

/// Column indices of `runways.csv`.
struct RunwayColumns {
    id: usize,
    airport_ref: usize,
    length_ft: usize,
    width_ft: usize,
    surface: usize,
    lighted: usize,
    closed: usize,
    le: EndColumns,
    he: EndColumns,
}

struct EndColumns {
    ident: usize,
    lat: usize,
    lon: usize,
    elevation_ft: usize,
    heading_deg_t: usize,
}

impl RunwayColumns {
    fn new(path: &Path, cols: &Columns) -> Result<Self, ImportError> {
        let end = |p: &str| -> Result<EndColumns, ImportError> {
            Ok(EndColumns {
                ident: cols.require(path, &format!("{p}_ident"))?,
                lat: cols.require(path, &format!("{p}_latitude_deg"))?,
                lon: cols.require(path, &format!("{p}_longitude_deg"))?,
                elevation_ft: cols.require(path, &format!("{p}_elevation_ft"))?,
                heading_deg_t: cols.require(path, &format!("{p}_heading_degt"))?,
            })
        };
        Ok(RunwayColumns {
            id: cols.require(path, "id")?,
            airport_ref: cols.require(path, "airport_ref")?,
            length_ft: cols.require(path, "length_ft")?,
            width_ft: cols.require(path, "width_ft")?,
            surface: cols.require(path, "surface")?,
            lighted: cols.require(path, "lighted")?,
            closed: cols.require(path, "closed")?,
            le: end("le")?,
            he: end("he")?,
        })
    }
}

/// One runway end as read: designator, position when both coordinates are present, elevation
/// (m), true heading (deg).
struct EndRecord {
    ident: String,
    position: Option<LatLon>,
    elevation_m: Option<f64>,
    heading_deg: Option<f64>,
}

fn read_end(
    path: &Path,
    line: u64,
    record: &::csv::StringRecord,
    c: &EndColumns,
    prefix: &str,
) -> Result<EndRecord, ImportError> {
    // The number in column `col`, named `{prefix}_{name}` in its error.
    let end_number = |name: &str, col: usize| {
        number(
            path,
            line,
            &format!("{prefix}_{name}"),
            field(record, Some(col)),
        )
    };
    let lat = end_number("latitude_deg", c.lat)?;
    let lon = end_number("longitude_deg", c.lon)?;
    let position = match (lat, lon) {
        (Some(lat), Some(lon)) => Some(check_lat_lon(path, &format!("line {line}"), lat, lon)?),
        _ => None,
    };
    Ok(EndRecord {
        ident: field(record, Some(c.ident)).unwrap_or("").to_owned(),
        position,
        elevation_m: end_number("elevation_ft", c.elevation_ft)?.map(|ft| ft * FT_M),
        heading_deg: end_number("heading_degT", c.heading_deg_t)?,
    })
}

fn is_helipad(ident: &str) -> bool {
    let mut chars = ident.chars();
    matches!(chars.next(), Some('H' | 'h')) && chars.next().is_some_and(|c| c.is_ascii_digit())
}

/// Stream the runways of `runways` (joined to `airports`) into `sink` under `source`.
pub fn read(
    airports: &Path,
    runways: &Path,
    source: &str,
    sink: &mut dyn SiteSink,
) -> Result<(), ImportError> {
    let airports_by_id = read_airports(airports)?;
    let total = csv_reader(runways)?.byte_records().count() as u64;
    let mut reader = csv_reader(runways)?;
    let cols = RunwayColumns::new(
        runways,
        &Columns::new(reader.headers().map_err(|e| csv_error(runways, e))?),
    )?;
    let mut checks = Records::new(runways);
    let mut line = 1;
    for (n, record) in reader.records().enumerate() {
        let (record, at) = validate::record(runways, record)?;
        line = at;
        let loc = format!("line {line}");
        if n % 1024 == 0 {
            sink.progress(n as u64, Some(total));
        }
        // Validate every field first, so a malformed record fails even if it would be skipped.
        let source_id = field(&record, Some(cols.id))
            .ok_or_else(|| ImportError::at_line(runways, line, "`id` is empty"))?;
        let le = read_end(runways, line, &record, &cols.le, "le")?;
        let he = read_end(runways, line, &record, &cols.he, "he")?;
        let feet = |name: &str, c: usize| -> Result<Option<f64>, ImportError> {
            let ft = number(runways, line, name, field(&record, Some(c)))?;
            let ft = dimension_m(name, ft).map_err(|m| ImportError::at_line(runways, line, m))?;
            Ok(ft.map(|ft| ft * FT_M))
        };
        let length_m = feet("length_ft", cols.length_ft)?;
        let width_m = feet("width_ft", cols.width_ft)?;
        if field(&record, Some(cols.closed)) == Some("1") {
            sink.skip("runway closed");
            continue;
        }
        let Some(airport) =
            field(&record, Some(cols.airport_ref)).and_then(|r| airports_by_id.get(r))
        else {
            sink.skip("airport not in airports file");
            continue;
        };
        match airport.kind.as_str() {
            "heliport" => {
                sink.skip("heliport");
                continue;
            }
            "balloonport" => {
                sink.skip("balloonport");
                continue;
            }
            _ => {}
        }
        if is_helipad(&le.ident) {
            sink.skip("helipad");
            continue;
        }
        let surface_raw = field(&record, Some(cols.surface)).map(str::to_owned);
        let surface = SurfaceClass::classify(surface_raw.as_deref().unwrap_or(""));
        let kind = if surface == SurfaceClass::Water || airport.kind == "seaplane_base" {
            SiteKind::Water
        } else {
            SiteKind::Runway
        };
        let elevation = |e: Option<f64>| Elevation::catalogue(e.or(airport.elevation_m));
        let full = match (le.position, he.position) {
            (Some(a), Some(b)) if distance_m(a, b) >= MIN_THRESHOLD_SEPARATION_M => Some((a, b)),
            _ => None,
        };
        if let Some((a, b)) = full {
            let mid = crate::geodesy::LocalFrame::new(a);
            let centre = mid.to_latlon(mid.to_local(b) * 0.5);
            if distance_m(centre, airport.position) > MAX_RUNWAY_OFFSET_M {
                sink.skip("thresholds more than 20 km from the airport");
                continue;
            }
        }
        let (ends, length_m, approximate) = if let Some((a, b)) = full {
            let ends = [
                SiteEnd {
                    ident: le.ident.clone(),
                    position: a,
                    elevation: elevation(le.elevation_m),
                },
                SiteEnd {
                    ident: he.ident.clone(),
                    position: b,
                    elevation: elevation(he.elevation_m),
                },
            ];
            (ends, length_m.or(Some(distance_m(a, b))), false)
        } else {
            let heading_deg = le
                .heading_deg
                .or(he.heading_deg.map(|h| h - 180.0))
                .or_else(|| designator_heading_deg(&le.ident))
                .or_else(|| designator_heading_deg(&he.ident).map(|h| h - 180.0));
            let (Some(heading_deg), Some(len)) = (heading_deg, length_m) else {
                sink.skip("no thresholds, and no length or heading");
                continue;
            };
            let ends = ends_from_centre(
                airport.position,
                heading_deg.rem_euclid(360.0).to_radians(),
                len,
                [le.ident.clone(), he.ident.clone()],
                elevation(None),
            );
            (ends, Some(len), true)
        };
        let designators = [le.ident.as_str(), he.ident.as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join("/");
        let name = format!("{} ({}) {}", airport.name, airport.ident, designators);
        let site = Site {
            length_m,
            width_m,
            surface,
            surface_raw,
            lighted: field(&record, Some(cols.lighted)) == Some("1"),
            closed: airport.kind == "closed",
            approximate,
            ..Site::new(source, source_id.to_owned(), name, kind, ends)
        };
        // The source is right about polar runways (NZSP); the local frame is not.
        if !validate::aim_between_thresholds(&site) {
            sink.skip("aiming point off the runway (local frame fails near a pole)");
            continue;
        }
        checks.site(&loc, &site)?;
        sink.site(site)?;
    }
    validate::reader_quotes_closed(runways, line, &reader)?;
    sink.progress(total, Some(total));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn designators() {
        assert_eq!(designator_heading_deg("09"), Some(90.0));
        assert_eq!(designator_heading_deg("27L"), Some(270.0));
        assert_eq!(designator_heading_deg("36"), Some(360.0));
        assert_eq!(designator_heading_deg("NE"), Some(45.0));
        assert_eq!(designator_heading_deg("H1"), None);
        assert_eq!(designator_heading_deg("37"), None);
        assert_eq!(designator_heading_deg("00"), None);
        assert!(is_helipad("H1") && !is_helipad("HE"));
    }
}
