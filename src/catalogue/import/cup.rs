//! SeeYou `.cup` waypoint files (columns `name,code,country,lat,lon,elev,style,rwdir,rwlen,
//! rwwidth,freq,desc`; the task section after `-----Related Tasks-----` is ignored).
//!
//! Styles 2 (grass airfield), 3 (outlanding field), 4 (gliding airfield) and 5 (solid airfield)
//! are landable; every other style is skipped. A landable waypoint becomes a site centred on the
//! waypoint, `rwlen` long on heading `rwdir` (taken as true; SeeYou does not say, and files made
//! from designators are magnetic), so it is flagged `approximate`. Without `rwdir` or `rwlen` it
//! is skipped. Units: `m` (default), `ft`, `nm`, `ml` (statute mile). Style 5 is paved, 2 grass.

use std::path::Path;

use super::validate::{self, dimension_m, Records};
use super::{check_lat_lon, field, read_text_maybe_gz, Columns, ImportError, SiteSink};
use crate::catalogue::site::{ends_from_centre, Elevation, Site, SiteKind, SurfaceClass};

/// Parse a CUP coordinate: `DDMM.mmmN` (latitude, `deg_digits` = 2) or `DDDMM.mmmW` (longitude,
/// 3). Returns signed decimal degrees. Degrees and minutes are plain digits (minutes with one
/// optional decimal point), so `1e308N` or `36-5.0N` are refused rather than read as numbers.
pub fn parse_coordinate(text: &str, deg_digits: usize) -> Option<f64> {
    let text = text.trim();
    let hemi = text.chars().last()?.to_ascii_uppercase();
    let sign = match hemi {
        'N' | 'E' => 1.0,
        'S' | 'W' => -1.0,
        _ => return None,
    };
    let body = &text[..text.len() - 1];
    if body.len() < deg_digits + 2
        || !body.is_char_boundary(deg_digits)
        || !body[..deg_digits].bytes().all(|b| b.is_ascii_digit())
        || !body[deg_digits..]
            .bytes()
            .all(|b| b.is_ascii_digit() || b == b'.')
    {
        return None;
    }
    let deg: f64 = body[..deg_digits].parse().ok()?;
    let min: f64 = body[deg_digits..].parse().ok()?;
    (min < 60.0 && deg >= 0.0).then_some(sign * (deg + min / 60.0))
}

/// Parse a CUP distance with unit (`417.6m`, `1370ft`, `1.2nm`, `0.5ml`; no unit = metres) into
/// metres; `None` unless the metres are finite (`1e308nm` overflows to infinity in the product).
pub fn parse_distance_m(text: &str) -> Option<f64> {
    let t = text.trim().to_ascii_lowercase();
    let (num, factor) = if let Some(n) = t.strip_suffix("ft") {
        (n, 0.3048)
    } else if let Some(n) = t.strip_suffix("nm") {
        (n, 1852.0)
    } else if let Some(n) = t.strip_suffix("ml") {
        (n, 1609.344)
    } else if let Some(n) = t.strip_suffix('m') {
        (n, 1.0)
    } else {
        (t.as_str(), 1.0)
    };
    num.trim()
        .parse::<f64>()
        .ok()
        .map(|v| v * factor)
        .filter(|m| m.is_finite())
}

/// Lines as the CSV reader ends them (`\r\n`, a lone `\r` or a lone `\n`, and a last line
/// without one): at least as many as its records, so progress never passes its total.
fn csv_lines(text: &str) -> u64 {
    let b = text.as_bytes();
    let ends = (0..b.len())
        .filter(|&i| b[i] == b'\n' || (b[i] == b'\r' && b.get(i + 1) != Some(&b'\n')))
        .count();
    let unterminated = !matches!(b.last(), None | Some(b'\n' | b'\r'));
    (ends + usize::from(unterminated)) as u64
}

/// Stream the landable waypoints of `path` into `sink` under `source`.
pub fn read(path: &Path, source: &str, sink: &mut dyn SiteSink) -> Result<(), ImportError> {
    let text = read_text_maybe_gz(path)?;
    let waypoints = match text.find("-----Related Tasks-----") {
        Some(i) => &text[..i],
        None => &text[..],
    };
    let total = csv_lines(waypoints).saturating_sub(1);
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .from_reader(waypoints.as_bytes());
    let cols = Columns::new(reader.headers().map_err(|e| super::csv_error(path, e))?);
    let name_c = cols.require(path, "name")?;
    let code_c = cols.find("code");
    let lat_c = cols.require(path, "lat")?;
    let lon_c = cols.require(path, "lon")?;
    let elev_c = cols.find("elev");
    let style_c = cols.require(path, "style")?;
    let rwdir_c = cols.find("rwdir");
    let rwlen_c = cols.find("rwlen");
    let rwwidth_c = cols.find("rwwidth");
    let mut checks = Records::new(path);
    let mut line = 1;
    for (n, record) in reader.records().enumerate() {
        let (record, at) = validate::record(path, record)?;
        line = at;
        sink.progress(n as u64, Some(total));
        let loc = format!("line {line}");
        let bad = |name: &str, v: Option<&str>| {
            ImportError::at_line(
                path,
                line,
                format!("`{name}` = {:?} is malformed", v.unwrap_or("")),
            )
        };
        let style_text = field(&record, Some(style_c));
        let style: u32 = style_text
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad("style", style_text))?;
        if !(2..=5).contains(&style) {
            sink.skip("style not landable (only 2-5)");
            continue;
        }
        let lat_text = field(&record, Some(lat_c));
        let lat = lat_text
            .and_then(|t| parse_coordinate(t, 2))
            .ok_or_else(|| bad("lat (DDMM.mmmN)", lat_text))?;
        let lon_text = field(&record, Some(lon_c));
        let lon = lon_text
            .and_then(|t| parse_coordinate(t, 3))
            .ok_or_else(|| bad("lon (DDDMM.mmmE)", lon_text))?;
        let centre = check_lat_lon(path, &loc, lat, lon)?;
        let distance = |name: &str, c: Option<usize>| -> Result<Option<f64>, ImportError> {
            match field(&record, c) {
                None => Ok(None),
                Some(t) => parse_distance_m(t)
                    .map(Some)
                    .ok_or_else(|| bad(name, Some(t))),
            }
        };
        let elevation_m = distance("elev", elev_c)?;
        let dimension = |name: &str, c: Option<usize>| {
            dimension_m(name, distance(name, c)?).map_err(|m| ImportError::at_line(path, line, m))
        };
        let length_m = dimension("rwlen", rwlen_c)?;
        let width_m = dimension("rwwidth", rwwidth_c)?;
        let rwdir_text = field(&record, rwdir_c);
        let rwdir = match rwdir_text {
            None => None,
            Some(t) => Some(
                t.parse::<f64>()
                    .ok()
                    .filter(|d| (0.0..=360.0).contains(d))
                    .ok_or_else(|| bad("rwdir (0-360)", Some(t)))?,
            ),
        };
        let (Some(rwdir), Some(length_m)) = (rwdir, length_m) else {
            sink.skip("no runway direction or length");
            continue;
        };
        let name = field(&record, Some(name_c)).unwrap_or("").to_owned();
        let source_id = field(&record, code_c).map_or_else(|| name.clone(), str::to_owned);
        let (kind, surface) = match style {
            2 => (SiteKind::Runway, SurfaceClass::Grass),
            3 => (SiteKind::Field, SurfaceClass::Unknown),
            5 => (SiteKind::Runway, SurfaceClass::Paved),
            _ => (SiteKind::Runway, SurfaceClass::Unknown),
        };
        let idents = [
            format!("{:02.0}", (rwdir / 10.0).round()),
            format!("{:02.0}", (((rwdir + 180.0) % 360.0) / 10.0).round()),
        ];
        let ends = ends_from_centre(
            centre,
            rwdir.to_radians(),
            length_m,
            idents,
            Elevation::catalogue(elevation_m),
        );
        let site = Site {
            length_m: Some(length_m),
            width_m,
            surface,
            surface_raw: Some(format!("cup style {style}")),
            approximate: true,
            ..Site::new(source, source_id, name, kind, ends)
        };
        checks.site(&loc, &site)?;
        sink.site(site).map_err(|e| e.located(path, &loc))?;
    }
    let quotes = waypoints.bytes().filter(|&b| b == b'"').count() as u64;
    validate::quotes_closed(path, line, quotes)?;
    sink.progress(total, Some(total));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_counted_as_the_csv_reader_ends_them() {
        assert_eq!(csv_lines(""), 0);
        assert_eq!(csv_lines("a\nb\n"), 2);
        assert_eq!(csv_lines("a\r\nb"), 2);
        assert_eq!(csv_lines("a\rb\rc\r\n"), 3);
        assert_eq!(csv_lines("a\n\rb"), 3);
    }

    #[test]
    fn coordinates() {
        // 36°41.732' N = 36.695533°, 84°23.481' W = −84.39135° (K18I in data/sites/sample.cup).
        assert!((parse_coordinate("3641.732N", 2).unwrap() - 36.695533).abs() < 1e-6);
        assert!((parse_coordinate("08423.481W", 3).unwrap() + 84.39135).abs() < 1e-6);
        assert_eq!(parse_coordinate("3661.000N", 2), None);
        assert_eq!(parse_coordinate("3641.732X", 2), None);
        // Found by the import_cup fuzz target: `1e3` parsed as 1000° of longitude.
        assert_eq!(parse_coordinate("1e308n", 3), None);
        assert_eq!(parse_coordinate("1e308n", 2), None);
        assert_eq!(parse_coordinate("36-5.0N", 2), None);
        assert_eq!(parse_coordinate("36inf N", 2), None);
        assert_eq!(parse_coordinate("3641.7.2N", 2), None);
    }

    #[test]
    fn distances() {
        assert_eq!(parse_distance_m("914m"), Some(914.0));
        assert!((parse_distance_m("1370ft").unwrap() - 417.576).abs() < 1e-9);
        assert_eq!(parse_distance_m("1nm"), Some(1852.0));
        assert_eq!(parse_distance_m("12"), Some(12.0));
        assert_eq!(parse_distance_m("abc"), None);
    }

    #[test]
    fn a_distance_that_overflows_in_its_unit_is_refused() {
        // 1e308 is a finite f64; times 1852 m per nautical mile it is not.
        assert_eq!(parse_distance_m("1e308nm"), None);
        assert_eq!(parse_distance_m("1e308ft"), Some(1e308 * 0.3048));
        assert_eq!(parse_distance_m("inf"), None);
        assert_eq!(parse_distance_m("NaNm"), None);
    }
}
