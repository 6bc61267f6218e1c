//! The checks every importer applies to each record before its site reaches the store, so bad
//! data is refused with its `file:line` (or `feature N`) instead of being stored: lengths and
//! widths in range, every derived position finite and on the globe, the aiming point between
//! the thresholds, no id twice in one file, and strict CSV quoting (a quoted field may not run
//! over a line break, a file may not end inside quotes).

use std::collections::hash_map::{Entry, HashMap};
use std::io::Read;
use std::path::Path;

use super::sites_file::{MAX_ELEVATION_M, MIN_ELEVATION_M};
use super::ImportError;
use crate::catalogue::site::Site;
use crate::geodesy::{distance_m, LatLon};

/// Longest site accepted, metres: declared length and the distance between the thresholds.
pub const MAX_LENGTH_M: f64 = 20_000.0;
/// Widest site accepted, metres (water lanes on lakes are a few kilometres wide).
pub const MAX_WIDTH_M: f64 = 5_000.0;

fn malformed(file: &Path, location: &str, message: String) -> ImportError {
    ImportError::Malformed {
        file: file.to_path_buf(),
        location: location.to_owned(),
        message,
    }
}

/// A length or width as read: 0 means unknown (OurAirports writes 0 for an unknown length) and
/// becomes `None`; a negative value is malformed (the message names `name`). The upper bound is
/// checked on the finished site.
pub(crate) fn dimension_m(name: &str, value: Option<f64>) -> Result<Option<f64>, String> {
    match value {
        Some(v) if v < 0.0 => Err(format!(
            "`{name}` = {v} is negative: allowed 0 (unknown) or a positive length"
        )),
        Some(0.0) => Ok(None),
        v => Ok(v),
    }
}

fn on_globe(p: LatLon) -> bool {
    (-90.0..=90.0).contains(&p.lat_deg) && (-180.0..=180.0).contains(&p.lon_deg)
}

/// The checks on a finished site, naming the field at fault and its allowed range.
fn check_site(site: &Site) -> Result<(), String> {
    for (i, end) in site.ends.iter().enumerate() {
        let p = end.position;
        if !on_globe(p) {
            return Err(format!(
                "threshold {} at ({}, {}) is not on the globe (latitude -90 ..= 90, longitude \
                 -180 ..= 180): check the position, length and heading",
                i + 1,
                p.lat_deg,
                p.lon_deg
            ));
        }
    }
    for (i, end) in site.ends.iter().enumerate() {
        let e = &end.elevation;
        if let Some(z) = [e.catalogue_m, e.dem_m]
            .into_iter()
            .flatten()
            .find(|z| !(MIN_ELEVATION_M..=MAX_ELEVATION_M).contains(z))
        {
            return Err(format!(
                "threshold {} elevation {z} m: allowed {MIN_ELEVATION_M} ..= {MAX_ELEVATION_M} m AMSL",
                i + 1,
            ));
        }
    }
    let in_range = |v: Option<f64>, max: f64| v.is_none_or(|v| v > 0.0 && v <= max);
    if !in_range(site.length_m, MAX_LENGTH_M) {
        return Err(format!(
            "`length_m` = {}: allowed 0 < length_m <= {MAX_LENGTH_M} m",
            site.length_m.unwrap_or_default()
        ));
    }
    if !in_range(site.width_m, MAX_WIDTH_M) {
        return Err(format!(
            "`width_m` = {}: allowed 0 < width_m <= {MAX_WIDTH_M} m",
            site.width_m.unwrap_or_default()
        ));
    }
    let span_m = site.threshold_distance_m();
    if span_m.is_nan() || span_m > MAX_LENGTH_M {
        return Err(format!(
            "the thresholds are {span_m:.0} m apart: allowed at most {MAX_LENGTH_M} m"
        ));
    }
    if !aim_between_thresholds(site) {
        let aim = site.aiming_point();
        return Err(format!(
            "the aiming point ({}, {}) is not between the thresholds",
            aim.lat_deg, aim.lon_deg
        ));
    }
    Ok(())
}

/// Whether the aiming point (the local-frame midpoint) is on the globe and about half the
/// thresholds' span from either end: within 0.6 of the span plus 1 m, which allows for the
/// frame's distortion of a 20 km site at high latitude, not a point off the site. Within a few
/// kilometres of a pole the frame itself fails that test.
pub fn aim_between_thresholds(site: &Site) -> bool {
    let aim = site.aiming_point();
    let reach_m = 0.6 * site.threshold_distance_m() + 1.0;
    on_globe(aim)
        && site
            .ends
            .iter()
            .all(|e| distance_m(aim, e.position) <= reach_m)
}

/// The per-file checks of one importer: [`Records::site`] on every site before it is stored.
pub(crate) struct Records<'f> {
    file: &'f Path,
    /// Location of the first record with each source id.
    seen: HashMap<String, String>,
}

impl<'f> Records<'f> {
    /// Checks for the records of `file`.
    pub(crate) fn new(file: &'f Path) -> Self {
        Records {
            file,
            seen: HashMap::new(),
        }
    }

    /// Check `site`, read at `location` (`line N`, `feature N`): its values and that no earlier
    /// record of the file had its source id.
    pub(crate) fn site(&mut self, location: &str, site: &Site) -> Result<(), ImportError> {
        check_site(site).map_err(|m| malformed(self.file, location, m))?;
        match self.seen.entry(site.source_id.clone()) {
            Entry::Occupied(first) => Err(malformed(
                self.file,
                location,
                format!(
                    "id `{}` repeats the one at {}: ids are unique within a file",
                    site.source_id,
                    first.get()
                ),
            )),
            Entry::Vacant(v) => {
                v.insert(location.to_owned());
                Ok(())
            }
        }
    }
}

/// A reader that counts the `"` bytes it passes, so the end of a CSV file can be checked for an
/// unclosed quote (the `csv` crate ends such a field at the end of the file without complaint).
pub(crate) struct QuoteCounting<R> {
    inner: R,
    quotes: u64,
}

impl<R> QuoteCounting<R> {
    /// Count the quotes of `inner`.
    pub(crate) fn new(inner: R) -> Self {
        QuoteCounting { inner, quotes: 0 }
    }
}

impl<R: Read> Read for QuoteCounting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.quotes += buf[..n].iter().filter(|&&b| b == b'"').count() as u64;
        Ok(n)
    }
}

/// One record as read from `file`, with the line it starts at, once it is well-formed CSV on
/// one line ([`one_line`]).
pub(crate) fn record(
    file: &Path,
    read: Result<::csv::StringRecord, ::csv::Error>,
) -> Result<(::csv::StringRecord, u64), ImportError> {
    let record = read.map_err(|e| super::csv_error(file, e))?;
    let line = record.position().map_or(0, |p| p.line());
    one_line(file, line, &record)?;
    Ok((record, line))
}

/// Strict quoting for one record starting at `line`: a field holding a line break is a quote
/// left open that swallowed the following line(s). No sites format has multi-line fields.
pub(crate) fn one_line(
    file: &Path,
    line: u64,
    record: &::csv::StringRecord,
) -> Result<(), ImportError> {
    if record.iter().any(|f| f.contains(['\n', '\r'])) {
        return Err(ImportError::at_line(
            file,
            line,
            "unterminated quote: a quoted field runs over the end of the line",
        ));
    }
    Ok(())
}

/// Strict quoting at the end of a file of `quotes` quote characters whose last record started at
/// `last_line`: an odd count means the file ends inside a quoted field.
pub(crate) fn quotes_closed(file: &Path, last_line: u64, quotes: u64) -> Result<(), ImportError> {
    if quotes % 2 == 1 {
        return Err(ImportError::at_line(
            file,
            last_line,
            "unterminated quote: the file ends inside a quoted field",
        ));
    }
    Ok(())
}

/// [`quotes_closed`] for a CSV reader over a [`QuoteCounting`] input, once it reached the end.
pub(crate) fn reader_quotes_closed<R: Read>(
    file: &Path,
    last_line: u64,
    reader: &::csv::Reader<QuoteCounting<R>>,
) -> Result<(), ImportError> {
    quotes_closed(file, last_line, reader.get_ref().quotes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::site::{test_field, SurfaceClass};

    fn strip(centre: LatLon, length_m: f64) -> Site {
        Site {
            name: "strip".into(),
            width_m: Some(30.0),
            surface: SurfaceClass::Grass,
            ..test_field(1, centre, 0.3, length_m)
        }
    }

    #[test]
    fn sane_sites_pass_and_each_bad_value_is_named() {
        let c = LatLon::new(52.9, -1.1);
        check_site(&strip(c, 800.0)).unwrap();
        // 20 km is allowed, just beyond is not (the declared length and the thresholds' span).
        check_site(&strip(c, MAX_LENGTH_M - 1.0)).unwrap();
        let e = check_site(&strip(c, MAX_LENGTH_M + 10.0)).unwrap_err();
        assert!(e.contains("length_m") && e.contains("20000"), "{e}");
        let e = check_site(&Site {
            length_m: Some(900.0),
            ..strip(c, 30_000.0)
        })
        .unwrap_err();
        assert!(e.contains("m apart: allowed at most 20000 m"), "{e}");
        let e = check_site(&strip(c, 1e308)).unwrap_err();
        assert!(e.contains("not on the globe"), "{e}");
        let e = check_site(&Site {
            width_m: Some(6000.0),
            ..strip(c, 800.0)
        })
        .unwrap_err();
        assert!(e.contains("width_m") && e.contains("5000"), "{e}");
        for z in [f64::INFINITY, f64::NAN, 1e300, -501.0, 9_001.0] {
            let mut s = strip(c, 800.0);
            s.ends[1].elevation.catalogue_m = Some(z);
            let e = check_site(&s).unwrap_err();
            assert!(
                e.contains("threshold 2 elevation") && e.contains("9000"),
                "{z}: {e}"
            );
        }
        let mut s = strip(c, 800.0);
        s.ends[0].elevation.catalogue_m = Some(-430.0);
        s.ends[1].elevation.dem_m = Some(8_849.0);
        check_site(&s).unwrap();
    }

    #[test]
    fn an_aiming_point_off_the_runway_is_refused() {
        // Thresholds on either side of the pole, 1.1 km apart over it: the local-frame midpoint
        // lands at (89.995, 90), about 790 m from each end, not between them.
        let mut s = strip(LatLon::new(52.9, -1.1), 800.0);
        s.ends[0].position = LatLon::new(89.995, 0.0);
        s.ends[1].position = LatLon::new(89.995, 180.0);
        s.length_m = None;
        let e = check_site(&s).unwrap_err();
        assert!(e.contains("aiming point"), "{e}");
    }

    #[test]
    fn quotes_are_counted_through_the_reader() {
        let text = "id,name\n1,\"a\"\"b\"\n2,\"open\n";
        let mut r = ::csv::ReaderBuilder::new().from_reader(QuoteCounting::new(text.as_bytes()));
        let records: Vec<_> = r.records().collect::<Result<_, _>>().unwrap();
        assert_eq!(records.len(), 2);
        let file = Path::new("f.csv");
        one_line(file, 2, &records[0]).unwrap();
        let e = one_line(file, 3, &records[1]).unwrap_err().to_string();
        assert!(e.starts_with("f.csv:line 3: unterminated quote"), "{e}");
        let e = reader_quotes_closed(file, 3, &r).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("ends inside"), "{e}");
    }
}
