//! The simple sites CSV: a header row, then one site per row.
//!
//! Required: `id`, and either the two thresholds `lat1,lon1,lat2,lon2` (degrees; a runway or strip
//! from point 1 to point 2, the core CLI's format) or a centre with a direction,
//! `lat,lon,heading_deg,length_m` (a field). Optional: `name`, `elevation_m`, `length_m`,
//! `width_m`, `surface`, `kind` (`runway`, `field`, `water`).

use std::path::Path;

use super::validate::{self, dimension_m, Records};
use super::{csv_error, csv_reader, field, number, Columns, ImportError, SiteSink};
use crate::catalogue::site::{ends_from_centre, Elevation, Site, SiteEnd, SiteKind, SurfaceClass};
use crate::geodesy::{distance_m, LatLon};

/// Stream the rows of `path` into `sink` under `source`.
pub fn read(path: &Path, source: &str, sink: &mut dyn SiteSink) -> Result<(), ImportError> {
    let mut reader = csv_reader(path)?;
    let cols = Columns::new(reader.headers().map_err(|e| csv_error(path, e))?);
    let id_c = cols.require(path, "id")?;
    let thresholds = ["lat1", "lon1", "lat2", "lon2"].map(|n| cols.find(n));
    let centre = ["lat", "lon", "heading_deg"].map(|n| cols.find(n));
    let two_points = thresholds.iter().all(Option::is_some);
    if !two_points && centre.iter().any(Option::is_none) {
        return Err(ImportError::at_line(
            path,
            1,
            "header needs lat1,lon1,lat2,lon2 or lat,lon,heading_deg,length_m",
        ));
    }
    let (name_c, elev_c, len_c, width_c, surf_c, kind_c) = (
        cols.find("name"),
        cols.find("elevation_m"),
        cols.find("length_m"),
        cols.find("width_m"),
        cols.find("surface"),
        cols.find("kind"),
    );
    let mut checks = Records::new(path);
    let mut line = 1;
    for (n, record) in reader.records().enumerate() {
        let (record, at) = validate::record(path, record)?;
        line = at;
        sink.progress(n as u64, None);
        let num = |name: &str, c: Option<usize>| number(path, line, name, field(&record, c));
        let need = |name: &str, c: Option<usize>| -> Result<f64, ImportError> {
            num(name, c)?
                .ok_or_else(|| ImportError::at_line(path, line, format!("`{name}` is empty")))
        };
        let source_id = field(&record, Some(id_c))
            .ok_or_else(|| ImportError::at_line(path, line, "`id` is empty"))?
            .to_owned();
        let elevation = Elevation::catalogue(num("elevation_m", elev_c)?);
        let loc = format!("line {line}");
        let dimension = |name: &str, c: Option<usize>| {
            dimension_m(name, num(name, c)?).map_err(|m| ImportError::at_line(path, line, m))
        };
        let mut length_m = dimension("length_m", len_c)?;
        // A coordinate in [−limit, limit] degrees, named when it is not.
        let coordinate = |name: &str, c: Option<usize>, limit: f64| -> Result<f64, ImportError> {
            let v = need(name, c)?;
            if v.abs() <= limit {
                Ok(v)
            } else {
                Err(ImportError::at_line(
                    path,
                    line,
                    format!("{name} {v} is outside [-{limit}, {limit}]"),
                ))
            }
        };
        let ends = if two_points {
            let [la1, lo1, la2, lo2] = thresholds;
            let a = LatLon::new(
                coordinate("lat1", la1, 90.0)?,
                coordinate("lon1", lo1, 180.0)?,
            );
            let b = LatLon::new(
                coordinate("lat2", la2, 90.0)?,
                coordinate("lon2", lo2, 180.0)?,
            );
            if distance_m(a, b) < 1.0 {
                return Err(ImportError::at_line(
                    path,
                    line,
                    "the two thresholds coincide",
                ));
            }
            length_m = length_m.or(Some(distance_m(a, b)));
            let end = |position| SiteEnd {
                ident: String::new(),
                position,
                elevation,
            };
            [end(a), end(b)]
        } else {
            let [lat_c, lon_c, hdg_c] = centre;
            let c = LatLon::new(
                coordinate("lat", lat_c, 90.0)?,
                coordinate("lon", lon_c, 180.0)?,
            );
            let heading_deg = need("heading_deg", hdg_c)?;
            let len = length_m.ok_or_else(|| {
                ImportError::at_line(path, line, "`length_m` is needed with lat,lon,heading_deg")
            })?;
            ends_from_centre(
                c,
                heading_deg.to_radians(),
                len,
                Default::default(),
                elevation,
            )
        };
        let surface_raw = field(&record, surf_c).map(str::to_owned);
        let surface = SurfaceClass::classify(surface_raw.as_deref().unwrap_or(""));
        let kind = match field(&record, kind_c) {
            Some(k) => SiteKind::parse(k).ok_or_else(|| {
                ImportError::at_line(
                    path,
                    line,
                    format!("`kind` = {k:?}: allowed runway, field, water"),
                )
            })?,
            None if surface == SurfaceClass::Water => SiteKind::Water,
            None if two_points => SiteKind::Runway,
            None => SiteKind::Field,
        };
        let name = field(&record, name_c).unwrap_or(&source_id).to_owned();
        let site = Site {
            length_m,
            width_m: dimension("width_m", width_c)?,
            surface,
            surface_raw,
            ..Site::new(source, source_id, name, kind, ends)
        };
        checks.site(&loc, &site)?;
        sink.site(site).map_err(|e| e.located(path, &loc))?;
    }
    validate::reader_quotes_closed(path, line, &reader)
}
