//! Sites as RFC 7946 GeoJSON features (for `reachmap sites --format json` and the HTTP API),
//! built as `geojson` types. Callers write them through `serde_json::to_value`, whose maps sort
//! their keys: the order reachmap has always written (the types themselves write `type` first).
//!
//! Geometry: the polygon outline when the site has one, else a LineString from the first end to
//! the second. Properties: `id`, `name`, `elevation_m`, `elevation_source`, `source`,
//! `source_id`, `kind`, `surface`, `surface_raw`, `length_m`, `width_m`, `lighted`, `closed`,
//! `approximate`, `directions`, `aiming_point` ([lon, lat]) and `ends` (per threshold: `ident`,
//! `lat`, `lon`, `elevation_m`, `elevation_source`, `catalogue_elevation_m`, `dem_elevation_m`,
//! `dem_difference_m`, `landing_heading_deg` when a landing may start there).

use geojson::feature::Id;
use geojson::{Feature, FeatureCollection, GeometryValue};
use serde_json::{json, Map, Value};

use super::site::Site;
use crate::rounding::{coordinate, metres, to_places};

/// One site as a GeoJSON Feature; `extra` properties (e.g. `distance_m`) are merged in.
pub fn site_feature(site: &Site, extra: Map<String, Value>) -> Feature {
    let lonlat = |p: crate::geodesy::LatLon| [coordinate(p.lon_deg), coordinate(p.lat_deg)];
    let geometry = match &site.polygon {
        Some(ring) => GeometryValue::new_polygon([ring.iter().map(|p| lonlat(*p))]),
        None => GeometryValue::new_line_string([
            lonlat(site.ends[0].position),
            lonlat(site.ends[1].position),
        ]),
    };
    let landing_from = site.landing_ends();
    let ends: Vec<Value> = site
        .ends
        .iter()
        .enumerate()
        .map(|(i, e)| {
            json!({
                "ident": e.ident,
                "lat": coordinate(e.position.lat_deg),
                "lon": coordinate(e.position.lon_deg),
                "elevation_m": e.elevation.value_m().map(metres),
                "elevation_source": e.elevation.source().as_str(),
                "catalogue_elevation_m": e.elevation.catalogue_m.map(metres),
                "dem_elevation_m": e.elevation.dem_m.map(metres),
                "dem_difference_m": e.elevation.difference_m().map(metres),
                "landing_heading_deg": landing_from
                    .contains(&i)
                    .then(|| site.landing_heading_rad(i))
                    .flatten()
                    .map(|h| to_places(h.to_degrees(), 1)),
            })
        })
        .collect();
    let props = json!({
        "id": site.id,
        "name": site.name,
        "elevation_m": site.elevation_m().map(metres),
        "elevation_source": site.elevation_source().as_str(),
        "source": site.source,
        "source_id": site.source_id,
        "kind": site.kind.as_str(),
        "surface": site.surface.as_str(),
        "surface_raw": site.surface_raw,
        "length_m": site.length_m.map(metres),
        "width_m": site.width_m.map(metres),
        "lighted": site.lighted,
        "closed": site.closed,
        "approximate": site.approximate,
        "directions": site.directions.as_str(),
        "aiming_point": lonlat(site.aiming_point()),
        "ends": ends,
    });
    let mut properties = match props {
        Value::Object(map) => map,
        _ => Map::new(),
    };
    properties.extend(extra);
    Feature {
        geometry: Some(geometry.into()),
        id: Some(Id::String(site.id.clone())),
        properties: Some(properties),
        ..Feature::default()
    }
}

/// A FeatureCollection of features, with `members` (e.g. paging) beside `features`.
pub fn feature_collection(
    features: Vec<Feature>,
    members: Map<String, Value>,
) -> FeatureCollection {
    FeatureCollection {
        bbox: None,
        features,
        foreign_members: (!members.is_empty()).then_some(members),
    }
}
