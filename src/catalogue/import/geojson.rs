//! GeoJSON (RFC 7946) FeatureCollections of landing sites.
//!
//! - `LineString`: a runway or strip from its first to its last coordinate (the thresholds), as in
//!   the core CLI's sites file.
//! - `Point`: a field centred there; needs properties `heading_deg` (true) and `length_m`.
//! - `Polygon`: a field outlined by its outer ring; the landing axis is the ring's principal axis
//!   (or `heading_deg` when given) and the length/width its extent along/across that axis.
//!
//! Properties (all optional): `id` (source id; default the 1-based feature number), `name`,
//! `elevation_m`, `length_m`, `width_m`, `surface`, `kind` (`runway`, `field`, `water`),
//! `one_way` (true: land only from the first end). Other geometry types are skipped.

use std::path::Path;

use serde::de::{DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_json::error::Category;
use serde_json::{Map, Value};

use super::validate::{dimension_m, Records};
use super::{check_lat_lon, open_maybe_gz, ImportError, SiteSink};
use crate::catalogue::site::{
    ends_from_centre, Directions, Elevation, Site, SiteEnd, SiteKind, SurfaceClass,
};
use crate::flight::Vec2;
use crate::geodesy::{distance_m, LatLon, LocalFrame};

/// Stream the features of `path` into `sink` under `source`: the document is parsed from the
/// reader one feature at a time, so memory holds one feature, never the whole file (a
/// million-feature collection imports in constant memory).
pub fn read(path: &Path, source: &str, sink: &mut dyn SiteSink) -> Result<(), ImportError> {
    let reader = open_maybe_gz(path)?;
    let mut de = serde_json::Deserializer::from_reader(reader);
    let mut collection = Collection {
        path,
        source,
        sink,
        checks: Records::new(path),
        features: 0,
        failure: None,
    };
    let parsed = CollectionSeed(&mut collection)
        .deserialize(&mut de)
        .and_then(|shape| de.end().map(|()| shape));
    if let Some(failure) = collection.failure {
        return Err(failure);
    }
    let shape = parsed.map_err(|e| match e.classify() {
        Category::Io => ImportError::Io {
            file: path.to_path_buf(),
            source: e.into(),
        },
        Category::Data => ImportError::at_line(
            path,
            e.line() as u64,
            format!("not a GeoJSON FeatureCollection: {e}"),
        ),
        Category::Syntax | Category::Eof => {
            ImportError::at_line(path, e.line() as u64, format!("not JSON: {e}"))
        }
    })?;
    if !(shape.is_collection && shape.has_features) {
        return Err(ImportError::Malformed {
            file: path.to_path_buf(),
            location: "document".into(),
            message: "not a GeoJSON FeatureCollection with a `features` array".into(),
        });
    }
    let total = collection.features as u64;
    collection.sink.progress(total, Some(total));
    Ok(())
}

/// The state of one streamed import: where each feature goes, and the first refusal (kept here
/// because serde's error type cannot carry an [`ImportError`]).
struct Collection<'a> {
    path: &'a Path,
    source: &'a str,
    sink: &'a mut dyn SiteSink,
    checks: Records<'a>,
    features: usize,
    failure: Option<ImportError>,
}

impl Collection<'_> {
    fn feature(&mut self, feature: &Value) -> Result<(), ImportError> {
        self.features += 1;
        let number = self.features;
        self.sink.progress(number as u64 - 1, None);
        let location = format!("feature {number}");
        let site = feature_site(self.path, number, feature, self.source).map_err(|message| {
            ImportError::Malformed {
                file: self.path.to_path_buf(),
                location: location.clone(),
                message,
            }
        })?;
        match site {
            Some(site) => {
                self.checks.site(&location, &site)?;
                self.sink
                    .site(site)
                    .map_err(|e| e.located(self.path, &location))
            }
            None => {
                self.sink.skip("geometry not LineString, Point or Polygon");
                Ok(())
            }
        }
    }
}

/// What the top-level object turned out to be.
struct Shape {
    is_collection: bool,
    has_features: bool,
}

/// The top-level object: `type` is read, `features` streamed, other members skipped.
struct CollectionSeed<'c, 'a>(&'c mut Collection<'a>);

impl<'de> DeserializeSeed<'de> for CollectionSeed<'_, '_> {
    type Value = Shape;

    fn deserialize<D: Deserializer<'de>>(self, de: D) -> Result<Shape, D::Error> {
        de.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for CollectionSeed<'_, '_> {
    type Value = Shape;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a GeoJSON FeatureCollection object")
    }

    fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<Shape, M::Error> {
        let mut shape = Shape {
            is_collection: false,
            has_features: false,
        };
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "type" => {
                    shape.is_collection = map.next_value::<Value>()? == "FeatureCollection";
                }
                "features" => {
                    shape.has_features = map.next_value_seed(FeaturesSeed(&mut *self.0))?;
                }
                _ => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        Ok(shape)
    }
}

/// The `features` array, handed to the sink one element at a time.
struct FeaturesSeed<'c, 'a>(&'c mut Collection<'a>);

impl<'de> DeserializeSeed<'de> for FeaturesSeed<'_, '_> {
    type Value = bool;

    fn deserialize<D: Deserializer<'de>>(self, de: D) -> Result<bool, D::Error> {
        de.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for FeaturesSeed<'_, '_> {
    type Value = bool;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an array of GeoJSON features")
    }

    fn visit_seq<S: SeqAccess<'de>>(self, mut seq: S) -> Result<bool, S::Error> {
        while let Some(feature) = seq.next_element::<Value>()? {
            if let Err(e) = self.0.feature(&feature) {
                self.0.failure = Some(e);
                return Err(serde::de::Error::custom("import refused"));
            }
        }
        Ok(true)
    }
}

fn position(path: &Path, number: usize, v: &Value) -> Result<LatLon, String> {
    let pair = v
        .as_array()
        .filter(|a| a.len() >= 2)
        .and_then(|a| Some((a[0].as_f64()?, a[1].as_f64()?)))
        .ok_or_else(|| format!("coordinate {v} is not [lon, lat]"))?;
    check_lat_lon(path, &format!("feature {number}"), pair.1, pair.0).map_err(|e| match e {
        ImportError::Malformed { message, .. } => message,
        other => other.to_string(),
    })
}

fn opt_number(props: &Map<String, Value>, name: &str) -> Result<Option<f64>, String> {
    match props.get(name) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => v
            .as_f64()
            .filter(|x| x.is_finite())
            .map(Some)
            .ok_or_else(|| format!("property `{name}` = {v} is not a finite number")),
    }
}

fn opt_string(props: &Map<String, Value>, name: &str) -> Option<String> {
    match props.get(name)? {
        Value::String(s) if !s.trim().is_empty() => Some(s.trim().to_owned()),
        Value::Number(n) => Some(n.to_string()),
        _ => None,
    }
}

fn feature_site(
    path: &Path,
    number: usize,
    feature: &Value,
    source: &str,
) -> Result<Option<Site>, String> {
    let empty = Map::new();
    let props = feature
        .get("properties")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let geometry = feature
        .get("geometry")
        .ok_or_else(|| "feature has no `geometry`".to_owned())?;
    let coords = geometry.get("coordinates");
    let elevation = Elevation::catalogue(opt_number(props, "elevation_m")?);
    let mut length_m = dimension_m("length_m", opt_number(props, "length_m")?)?;
    let mut width_m = dimension_m("width_m", opt_number(props, "width_m")?)?;
    let heading = opt_number(props, "heading_deg")?;
    let mut polygon = None;
    let kind_default;
    let ends = match geometry.get("type").and_then(Value::as_str) {
        Some("LineString") => {
            let pts = coords
                .and_then(Value::as_array)
                .filter(|a| a.len() >= 2)
                .ok_or_else(|| "LineString needs at least two coordinates".to_owned())?;
            let a = position(path, number, &pts[0])?;
            let b = position(path, number, &pts[pts.len() - 1])?;
            if distance_m(a, b) < 1.0 {
                return Err("LineString ends coincide".into());
            }
            length_m = length_m.or(Some(distance_m(a, b)));
            kind_default = SiteKind::Runway;
            let end = |position| SiteEnd {
                ident: String::new(),
                position,
                elevation,
            };
            [end(a), end(b)]
        }
        Some("Point") => {
            let c = position(path, number, coords.unwrap_or(&Value::Null))?;
            let (Some(h), Some(l)) = (heading, length_m) else {
                return Err("a Point field needs properties `heading_deg` and `length_m`".into());
            };
            kind_default = SiteKind::Field;
            ends_from_centre(c, h.to_radians(), l, Default::default(), elevation)
        }
        Some("Polygon") => {
            let ring = coords
                .and_then(Value::as_array)
                .and_then(|rings| rings.first())
                .and_then(Value::as_array)
                .filter(|r| r.len() >= 4)
                .ok_or_else(|| "Polygon needs an outer ring of at least 4 positions".to_owned())?;
            let ring = ring
                .iter()
                .map(|p| position(path, number, p))
                .collect::<Result<Vec<_>, _>>()?;
            let axis = principal_axis(&ring, heading.map(f64::to_radians))
                .ok_or_else(|| "Polygon is degenerate (no area)".to_owned())?;
            length_m = length_m.or(Some(axis.length_m));
            width_m = width_m.or(Some(axis.width_m));
            polygon = Some(ring);
            kind_default = SiteKind::Field;
            ends_from_centre(
                axis.centre,
                axis.heading_rad,
                axis.length_m,
                Default::default(),
                elevation,
            )
        }
        _ => return Ok(None),
    };
    let surface_raw = opt_string(props, "surface");
    let surface = SurfaceClass::classify(surface_raw.as_deref().unwrap_or(""));
    let kind = match opt_string(props, "kind") {
        Some(k) => SiteKind::parse(&k)
            .ok_or_else(|| format!("property `kind` = {k:?}: allowed runway, field, water"))?,
        None if surface == SurfaceClass::Water => SiteKind::Water,
        None => kind_default,
    };
    let source_id = opt_string(props, "id").unwrap_or_else(|| number.to_string());
    let one_way = props.get("one_way").and_then(Value::as_bool) == Some(true);
    let name = opt_string(props, "name").unwrap_or_else(|| source_id.clone());
    Ok(Some(Site {
        length_m,
        width_m,
        surface,
        surface_raw,
        directions: if one_way {
            Directions::FirstToSecond
        } else {
            Directions::Both
        },
        polygon,
        ..Site::new(source, source_id, name, kind, ends)
    }))
}

/// The landing axis of a polygon field.
#[derive(Debug, Clone, Copy)]
pub struct Axis {
    /// Centre of the extent along and across the axis.
    pub centre: LatLon,
    /// True heading of the axis, radians in `[0, π)`.
    pub heading_rad: f64,
    /// Extent of the ring along the axis (m).
    pub length_m: f64,
    /// Extent across it (m).
    pub width_m: f64,
}

/// The principal (major) axis of a ring's vertices, from their second moments in a local frame:
/// heading θ with tan 2θ' = 2·Sxy / (Sxx − Syy) (θ' from east, counter-clockwise), then the
/// extent of the vertices along and across it. `heading_rad` overrides the axis direction.
/// `None` for a ring without extent.
pub fn principal_axis(ring: &[LatLon], heading_rad: Option<f64>) -> Option<Axis> {
    let open = match ring.split_last() {
        Some((last, rest)) if rest.first() == Some(last) => rest,
        _ => ring,
    };
    let n = open.len() as f64;
    let frame = LocalFrame::new(*open.first()?);
    let pts: Vec<Vec2> = open.iter().map(|p| frame.to_local(*p)).collect();
    let mean = pts.iter().fold(Vec2::ZERO, |acc, p| acc + *p) * (1.0 / n);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in &pts {
        let d = *p - mean;
        sxx += d.x * d.x;
        syy += d.y * d.y;
        sxy += d.x * d.y;
    }
    let heading = match heading_rad {
        Some(h) => h,
        None => {
            let theta_east_ccw = 0.5 * (2.0 * sxy).atan2(sxx - syy);
            std::f64::consts::FRAC_PI_2 - theta_east_ccw
        }
    }
    .rem_euclid(std::f64::consts::PI);
    let along = Vec2::heading(heading);
    let across = Vec2::right_of(heading);
    let extent = |u: Vec2| {
        pts.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let s = p.dot(u);
                (lo.min(s), hi.max(s))
            })
    };
    let (a0, a1) = extent(along);
    let (c0, c1) = extent(across);
    if !(a1 - a0 > 1.0 && c1 - c0 >= 0.0) {
        return None;
    }
    let centre = along * (0.5 * (a0 + a1)) + across * (0.5 * (c0 + c1));
    Some(Axis {
        centre: frame.to_latlon(centre),
        heading_rad: heading,
        length_m: a1 - a0,
        width_m: c1 - c0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::import::ImportReport;

    #[test]
    fn rotated_rectangle_axis() {
        // An 800 m × 100 m rectangle whose long side runs on 030°/210°.
        let c = LatLon::new(52.9, -1.0);
        let frame = LocalFrame::new(c);
        let h = 30f64.to_radians();
        let (u, v) = (Vec2::heading(h), Vec2::right_of(h));
        let corners = [
            (-400.0, -50.0),
            (400.0, -50.0),
            (400.0, 50.0),
            (-400.0, 50.0),
            (-400.0, -50.0),
        ];
        let ring: Vec<LatLon> = corners
            .iter()
            .map(|(a, b)| frame.to_latlon(u * *a + v * *b))
            .collect();
        let axis = principal_axis(&ring, None).unwrap();
        assert!(
            (axis.heading_rad.to_degrees() - 30.0).abs() < 0.01,
            "{}",
            axis.heading_rad.to_degrees()
        );
        assert!((axis.length_m - 800.0).abs() < 0.1 && (axis.width_m - 100.0).abs() < 0.1);
        assert!(distance_m(axis.centre, c) < 0.1);
    }

    /// Collects what the reader sends.
    #[derive(Default)]
    struct Collect {
        sites: Vec<Site>,
        report: ImportReport,
        last_progress: Option<(u64, Option<u64>)>,
    }

    impl SiteSink for Collect {
        fn site(&mut self, site: Site) -> Result<(), ImportError> {
            self.sites.push(site);
            Ok(())
        }
        fn skip(&mut self, reason: &str) {
            *self.report.skipped.entry(reason.to_owned()).or_default() += 1;
        }
        fn progress(&mut self, done: u64, total: Option<u64>) {
            self.last_progress = Some((done, total));
        }
    }

    const STRIP: &str = r#"{"type":"Feature","properties":{"id":"S"},"geometry":{"type":"LineString","coordinates":[[-1.0,52.0],[-1.0,52.01]]}}"#;

    fn read_text(text: &str) -> (Result<(), ImportError>, Collect) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sites.geojson");
        std::fs::write(&path, text).unwrap();
        let mut sink = Collect::default();
        let result = read(&path, "t", &mut sink);
        (result, sink)
    }

    #[test]
    fn members_in_any_order_and_unknown_members_skipped() {
        let text = format!(
            r#"{{"bbox":[0,0,1,1],"features":[{STRIP},{{"type":"Feature","properties":{{}},"geometry":{{"type":"MultiPoint","coordinates":[]}}}}],"name":{{"a":[1,2]}},"type":"FeatureCollection"}}"#
        );
        let (result, sink) = read_text(&text);
        result.unwrap();
        assert_eq!(sink.sites.len(), 1);
        assert_eq!(sink.sites[0].source_id, "S");
        // 1-metre accuracy of the 0.01° strip: 1112 m (one hundredth of a degree of latitude).
        assert!((sink.sites[0].length_m.unwrap() - 1112.0).abs() < 5.0);
        assert_eq!(sink.report.skipped_total(), 1);
        assert_eq!(sink.last_progress, Some((2, Some(2))));
    }

    #[test]
    fn a_document_that_is_not_a_feature_collection_is_refused() {
        for text in [
            format!(r#"{{"type":"Feature","features":[{STRIP}]}}"#),
            r#"{"type":"FeatureCollection","features":{"a":1}}"#.to_owned(),
            r#"{"type":"FeatureCollection"}"#.to_owned(),
            "[1, 2]".to_owned(),
        ] {
            let (result, _) = read_text(&text);
            let message = result.unwrap_err().to_string();
            assert!(message.contains("FeatureCollection"), "{text}: {message}");
        }
    }

    #[test]
    fn a_bad_feature_is_named_and_stops_the_stream() {
        let bad = r#"{"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[-1.0,52.0]]}}"#;
        let text = format!(r#"{{"type":"FeatureCollection","features":[{STRIP},{bad},{STRIP}]}}"#);
        let (result, sink) = read_text(&text);
        let message = result.unwrap_err().to_string();
        assert!(message.contains("feature 2"), "{message}");
        assert!(message.contains("at least two coordinates"), "{message}");
        assert_eq!(sink.sites.len(), 1, "nothing after the refusal is read");
    }

    #[test]
    fn broken_json_names_its_line() {
        let text = format!("{{\"type\":\"FeatureCollection\",\n\"features\":[{STRIP},\n{{]}}");
        let (result, _) = read_text(&text);
        let message = result.unwrap_err().to_string();
        assert!(
            message.contains("not JSON") && message.contains("line 3"),
            "{message}"
        );
    }

    #[test]
    fn trailing_garbage_is_refused() {
        let text = format!(r#"{{"type":"FeatureCollection","features":[{STRIP}]}} x"#);
        let (result, _) = read_text(&text);
        assert!(result.unwrap_err().to_string().contains("not JSON"));
    }
}
