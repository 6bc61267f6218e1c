//! A sites file read into memory instead of into the store: the `--sites` of `reach`, `circuit`
//! and `raster`. The format follows the extension (`.csv`, `.geojson` or `.json`, `.cup`, each
//! optionally `.gz`) and the file goes through that format's importer, so a sites file is any
//! file `reachmap import` reads, into the same [`Site`]s.
//!
//! A planner needs every site's elevation: a site without one is refused, naming its line or
//! feature (the importers already refuse an id seen before in the file, and an elevation outside
//! [[`MIN_ELEVATION_M`], [`MAX_ELEVATION_M`]]). The sites keep the file's own ids (`EGNX-09-27`, not `csv:ema:EGNX-09-27`).

use std::path::Path;

use super::{default_source, read_file, Format, ImportError, SiteSink};
use crate::catalogue::site::Site;

/// Lowest accepted threshold elevation (m AMSL, every importer): the Dead Sea shore is at −430 m.
pub const MIN_ELEVATION_M: f64 = -500.0;
/// Highest accepted threshold elevation (m AMSL, every importer): the highest airfields are near
/// 4400 m, the highest summit 8849 m.
pub const MAX_ELEVATION_M: f64 = 9000.0;

/// Collects the sites of one file, refusing what a planner cannot use.
#[derive(Default)]
struct FileSites {
    sites: Vec<Site>,
}

impl SiteSink for FileSites {
    fn site(&mut self, mut site: Site) -> Result<(), ImportError> {
        let refuse = |message: String| Err(ImportError::Refused(message));
        if site.elevation_m().is_none() {
            return refuse("has no `elevation_m` (m AMSL), which a planner needs".into());
        }
        site.id = site.source_id.clone();
        self.sites.push(site);
        Ok(())
    }

    fn skip(&mut self, _reason: &str) {}

    fn progress(&mut self, _done: u64, _total: Option<u64>) {}
}

/// Read the sites file `path` (see the module docs).
pub fn load(path: &Path) -> Result<Vec<Site>, ImportError> {
    let name = path.to_string_lossy().to_ascii_lowercase();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    let format = if name.ends_with(".csv") {
        Format::Csv
    } else if name.ends_with(".geojson") || name.ends_with(".json") {
        Format::GeoJson
    } else if name.ends_with(".cup") {
        Format::Cup
    } else {
        return Err(ImportError::Files(format!(
            "{}: unknown extension, expected .csv, .geojson, .json or .cup",
            path.display()
        )));
    };
    let mut sink = FileSites::default();
    read_file(format, path, &default_source(format, path), &mut sink)?;
    if sink.sites.is_empty() {
        return Err(ImportError::Files(format!(
            "{}: contains no landing sites",
            path.display()
        )));
    }
    Ok(sink.sites)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geodesy::LatLon;

    const CSV: &str = "id,name,lat1,lon1,lat2,lon2,elevation_m\n\
        EGNX,East Midlands,52.830601,-1.349570,52.831402,-1.306670,93\n";

    fn load_text(name: &str, text: &str) -> Result<Vec<Site>, String> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        load(&path).map_err(|e| {
            let prefix = format!("{}:", path.display());
            e.to_string().trim_start_matches(&prefix).to_string()
        })
    }

    #[test]
    fn csv_round_trip() {
        let r = load_text("s.csv", CSV).unwrap();
        assert_eq!(r.len(), 1);
        assert_eq!(
            (r[0].id.as_str(), r[0].name.as_str()),
            ("EGNX", "East Midlands")
        );
        assert_eq!(r[0].ends[0].position, LatLon::new(52.830601, -1.349570));
        assert_eq!(r[0].ends[1].position, LatLon::new(52.831402, -1.306670));
        assert_eq!(r[0].elevation_m(), Some(93.0));
    }

    #[test]
    fn csv_errors_name_the_line_and_range() {
        let e = load_text("s.csv", &format!("{CSV}X,Bad,95,0,52,0,10\n")).unwrap_err();
        assert_eq!(e, "line 3: lat1 95 is outside [-90, 90]");
        let e = load_text("s.csv", &format!("{CSV}X,Bad,52,0,52,zz,10\n")).unwrap_err();
        assert_eq!(e, "line 3: `lon2` = \"zz\" is not a finite number");
        let e = load_text("s.csv", &format!("{CSV}X,Bad,52,0,52,0.01,9999\n")).unwrap_err();
        assert_eq!(
            e,
            "line 3: threshold 1 elevation 9999 m: allowed -500 ..= 9000 m AMSL"
        );
        let e = load_text("s.csv", &format!("{CSV}X,Bad,52,0,52,0.01,\n")).unwrap_err();
        assert!(e.starts_with("line 3: has no `elevation_m`"), "{e}");
        let e = load_text("s.csv", "a,b\n").unwrap_err();
        assert_eq!(e, "line 1: header has no `id` column");
        let e = load_text("s.csv", &format!("{CSV}EGNX,Again,52,0,52,0.01,10\n")).unwrap_err();
        assert!(
            e.starts_with("line 3: id `EGNX` repeats the one at line 2"),
            "{e}"
        );
    }

    #[test]
    fn geojson_runway() {
        let text = r#"{"type":"FeatureCollection","features":[
            {"type":"Feature","properties":{"id":"EGNX","name":"East Midlands","elevation_m":93},
             "geometry":{"type":"LineString","coordinates":[[-1.349570,52.830601],[-1.306670,52.831402]]}}]}"#;
        let r = load_text("s.geojson", text).unwrap();
        assert_eq!(r[0].ends[0].position, LatLon::new(52.830601, -1.349570));
        assert_eq!(
            (r[0].id.as_str(), r[0].name.as_str()),
            ("EGNX", "East Midlands")
        );
    }

    #[test]
    fn geojson_errors_name_the_feature() {
        let text = r#"{"type":"FeatureCollection","features":[
            {"type":"Feature","properties":{"id":"A","elevation_m":93},
             "geometry":{"type":"LineString","coordinates":[[0,52],[0.01,52]]}},
            {"type":"Feature","properties":{"id":"B"},
             "geometry":{"type":"LineString","coordinates":[[0,53],[0.01,53]]}}]}"#;
        let e = load_text("s.geojson", text).unwrap_err();
        assert!(e.starts_with("feature 2: has no `elevation_m`"), "{e}");
        assert!(load_text("s.json", "{").unwrap_err().contains("not JSON"));
        let none = r#"{"type":"FeatureCollection","features":[]}"#;
        assert!(load_text("s.geojson", none)
            .unwrap_err()
            .ends_with("contains no landing sites"));
        assert!(load_text("s.txt", CSV)
            .unwrap_err()
            .contains("unknown extension"));
    }
}
