//! `GET /v1/wmts/WMTSCapabilities.xml`: OGC WMTS 1.0.0 capabilities (RESTful), so QGIS, ArcGIS
//! and GDAL add the maps from one URL. One layer per (aircraft, wind case) and encoding (colour,
//! Terrarium, terrain-RGB PNG), all in the GoogleMapsCompatible tile matrix set restricted to the zooms
//! the service serves, each with a `ResourceURL` template into the tile routes (so a layer that
//! no longer exists is a 404 problem there) and the colour legend as `LegendURL`. With
//! `glide_eas_mps` / `turn_eas_mps` the layers are flown at those speeds (their templates carry
//! them; an aircraft that cannot fly them has no layer, and speeds no aircraft can fly are a
//! 422).

use std::fmt::Write as _;
use std::sync::Arc;

use axum::extract::{Query, State};
use axum::http::request::Parts;
use axum::response::Response;
use axum::routing::get;
use axum::Router;

use super::error::ApiError;
use super::input::map_speeds::{MapSpeeds, SPEED_PARAMS};
use super::input::params::QueryParams;
use super::input::spec::query_names;
use super::input::units::{in_other_unit, param};
use super::public_url::base_url;
use super::state::AppState;
use super::tiles::{cached_response, reach_map, MAX_ADVERTISED_ZOOM, MIN_ZOOM};
use crate::situation::{Field, Notation};
use crate::tiles::grid::tilejson::Layer;
use crate::tiles::grid::xyz::MAX_LAT_DEG;

/// The OGC WMTS 1.0.0 scale denominator of GoogleMapsCompatible zoom 0 (WMTS 1.0.0 Annex E.4:
/// 2π·6 378 137 m / 256 px / 0.28 mm per pixel).
pub const Z0_SCALE_DENOMINATOR: f64 = 2.0 * std::f64::consts::PI * 6_378_137.0 / 256.0 / 0.000_28;
/// Half the Web-Mercator world, metres (the top-left corner is (−this, +this)).
const HALF_WORLD_M: f64 = std::f64::consts::PI * 6_378_137.0;

/// What each layer's pixels mean, for its abstract.
fn meaning(layer: Layer) -> &'static str {
    match layer {
        Layer::Colour => "colour ramp (GET /v1/tiles/legend.png)",
        Layer::Terrarium => "Terrarium: h = R·256 + G + B/256 − 32768 m",
        Layer::TerrainRgb => "Mapbox terrain-RGB: h = −10000 + (R·65536 + G·256 + B)·0.1 m",
    }
}

/// The routes of this resource.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/v1/wmts/WMTSCapabilities.xml", get(capabilities))
}

/// The identifier of the layer of `aircraft` in `wind_case` in `encoding`.
pub fn layer_id(aircraft: &str, wind_case: &str, encoding: &str) -> String {
    format!("{aircraft}.{wind_case}.{encoding}")
}

/// `s` with the five XML special characters escaped.
fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// `GET /v1/wmts/WMTSCapabilities.xml`.
pub async fn capabilities(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
    parts: Parts,
) -> Result<Response, ApiError> {
    // Only the speeds are read: a client's own parameters (SERVICE=WMTS, …) are ignored.
    let names = query_names(&[SPEED_PARAMS]);
    let pairs = pairs
        .into_iter()
        .filter(|(n, _)| names.contains(&n.as_str()));
    let mut q = QueryParams::new(pairs.collect(), &names);
    let given = MapSpeeds::given(&mut q);
    let name = |f: Field| param(f, in_other_unit(f, &q));
    let speed_names = [Field::GlideEas, Field::TurnEas].map(|f| (f, name(f)));
    q.finish()?;
    if !state.is_ready() {
        return Err(ApiError::NotReady);
    }
    let mut layers = Vec::new();
    let (mut refused, mut flown) = (Vec::new(), 0);
    for aircraft in state.all_aircraft().values() {
        // An aircraft that cannot fly the speeds given has no layer.
        let speeds = match MapSpeeds::checked(given, aircraft) {
            Ok(speeds) => speeds,
            Err(e) => {
                refused.extend(e.0.into_iter().map(|f| (f.field, f.reason(Notation::Rust))));
                continue;
            }
        };
        flown += 1;
        for case in state.wind_cases().keys() {
            // A pair without a map (a wind too strong for the aircraft) has no layer.
            let Ok(map) = reach_map(&state, &aircraft.id, case, &speeds).await else {
                continue;
            };
            if let Some(b) = map.data_bounds() {
                layers.push(MapLayer {
                    aircraft: aircraft.id.clone(),
                    title: aircraft.name.clone(),
                    wind_case: case.clone(),
                    query: speeds.query_pairs(),
                    bounds: [
                        b.west_deg.max(-180.0),
                        b.south_deg.max(-MAX_LAT_DEG),
                        b.east_deg.min(180.0),
                        b.north_deg.min(MAX_LAT_DEG),
                    ],
                });
            }
        }
    }
    // Speeds no aircraft can fly are refused, rather than answered with no layer.
    if flown == 0 {
        if let Some((field, _)) = refused.first() {
            let name = speed_names
                .iter()
                .find(|(f, _)| f == field)
                .map_or("glide_eas_mps", |(_, n)| n);
            let reasons: Vec<String> = refused.iter().map(|(_, r)| r.clone()).collect();
            return Err(ApiError::out_of_range(
                name,
                format!("no aircraft can fly it: {}", reasons.join("; ")),
            ));
        }
    }
    let doc = capabilities_xml(&base_url(&state.config, &parts), &layers);
    Ok(cached_response(
        &state,
        &parts.headers,
        doc.as_bytes(),
        "application/xml",
    ))
}

/// One (aircraft, wind case) map offered as layers.
#[derive(Debug, Clone, PartialEq)]
pub struct MapLayer {
    /// Aircraft profile id.
    pub aircraft: String,
    /// Its name, for the layer titles.
    pub title: String,
    /// Wind case id.
    pub wind_case: String,
    /// The map's data bounds `[W, S, E, N]`, degrees (tiles outside are 404).
    pub bounds: [f64; 4],
    /// The query its tile URLs carry, `name=value` each (the speeds given).
    pub query: Vec<String>,
}

/// The capabilities document of `layers` (each in every encoding), served below `base`.
pub fn capabilities_xml(base: &str, layers: &[MapLayer]) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<Capabilities xmlns="http://www.opengis.net/wmts/1.0" xmlns:ows="http://www.opengis.net/ows/1.1" xmlns:xlink="http://www.w3.org/1999/xlink" version="1.0.0">
  <ows:ServiceIdentification>
    <ows:Title>reachmap</ows:Title>
    <ows:Abstract>Reachable height: the minimum altitude AMSL (m) from which a glide on the best track reaches the circuit join point of a landing site</ows:Abstract>
    <ows:ServiceType>OGC WMTS</ows:ServiceType>
    <ows:ServiceTypeVersion>1.0.0</ows:ServiceTypeVersion>
  </ows:ServiceIdentification>
  <Contents>
"#
    );
    for layer in layers {
        let (id, name, case) = (&layer.aircraft, &layer.title, &layer.wind_case);
        let [w, s, e, n] = layer.bounds;
        for encoding in Layer::ALL {
            let (suffix, what) = (encoding.suffix(), meaning(encoding));
            let mut template = format!(
                "{base}/v1/tiles/{id}/{case}/{{TileMatrix}}/{{TileCol}}/{{TileRow}}.{suffix}"
            );
            if !layer.query.is_empty() {
                template.push('?');
                template.push_str(&layer.query.join("&"));
            }
            let _ = write!(
                out,
                r#"    <Layer>
      <ows:Title>{title}</ows:Title>
      <ows:Abstract>reachable height, {what}</ows:Abstract>
      <ows:WGS84BoundingBox>
        <ows:LowerCorner>{w} {s}</ows:LowerCorner>
        <ows:UpperCorner>{e} {n}</ows:UpperCorner>
      </ows:WGS84BoundingBox>
      <ows:Identifier>{layer}</ows:Identifier>
      <Style isDefault="true">
        <ows:Identifier>default</ows:Identifier>
        <LegendURL format="image/png" xlink:href="{legend}"/>
      </Style>
      <Format>image/png</Format>
      <TileMatrixSetLink>
        <TileMatrixSet>GoogleMapsCompatible</TileMatrixSet>
      </TileMatrixSetLink>
      <ResourceURL format="image/png" resourceType="tile" template="{template}"/>
    </Layer>
"#,
                title = xml(&format!("{name} — {case} — {}", encoding.name())),
                what = xml(what),
                layer = xml(&layer_id(id, case, encoding.name())),
                legend = xml(&format!("{base}/v1/tiles/legend.png")),
                template = xml(&template),
            );
        }
    }
    out.push_str(
        r#"    <TileMatrixSet>
      <ows:Identifier>GoogleMapsCompatible</ows:Identifier>
      <ows:SupportedCRS>urn:ogc:def:crs:EPSG::3857</ows:SupportedCRS>
      <WellKnownScaleSet>urn:ogc:def:wkss:OGC:1.0:GoogleMapsCompatible</WellKnownScaleSet>
"#,
    );
    for z in MIN_ZOOM..=MAX_ADVERTISED_ZOOM {
        let size = 1u64 << z;
        let _ = write!(
            out,
            r#"      <TileMatrix>
        <ows:Identifier>{z}</ows:Identifier>
        <ScaleDenominator>{scale}</ScaleDenominator>
        <TopLeftCorner>{left} {top}</TopLeftCorner>
        <TileWidth>256</TileWidth>
        <TileHeight>256</TileHeight>
        <MatrixWidth>{size}</MatrixWidth>
        <MatrixHeight>{size}</MatrixHeight>
      </TileMatrix>
"#,
            scale = scale_denominator(z),
            left = -HALF_WORLD_M,
            top = HALF_WORLD_M,
        );
    }
    out.push_str("    </TileMatrixSet>\n  </Contents>\n</Capabilities>\n");
    out
}

/// The GoogleMapsCompatible scale denominator of zoom `z`: zoom 0's halved per level.
pub fn scale_denominator(z: u8) -> f64 {
    Z0_SCALE_DENOMINATOR / f64::from(1u32 << z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_denominators_are_the_ogc_well_known_scale_set() {
        // OGC 07-057r7 (WMTS 1.0.0) Table E.4, GoogleMapsCompatible.
        assert!((scale_denominator(0) - 559_082_264.028_717_8).abs() < 1e-4);
        assert!((scale_denominator(5) - 17_471_320.750_897_43).abs() < 1e-6);
        assert!((scale_denominator(14) - 34_123.673_341_6).abs() < 1e-6);
    }

    #[test]
    fn one_layer_per_aircraft_wind_case_and_encoding_with_escaped_text() {
        let layer = |case: &str| MapLayer {
            aircraft: "c182".into(),
            title: "Cessna & co".into(),
            wind_case: case.into(),
            bounds: [-2.0, 52.0, -1.0, 53.0],
            query: Vec::new(),
        };
        let doc = capabilities_xml("http://h:1", &[layer("calm"), layer("w270")]);
        assert_eq!(doc.matches("<Layer>").count(), 6);
        assert!(doc.contains("<ows:Identifier>c182.w270.terrarium</ows:Identifier>"));
        assert!(doc.contains(
            r#"template="http://h:1/v1/tiles/c182/calm/{TileMatrix}/{TileCol}/{TileRow}.png""#
        ));
        assert!(doc.contains("Cessna &amp; co"));
        let fast = MapLayer {
            query: vec!["glide_eas_mps=52".into(), "turn_eas_mps=60".into()],
            ..layer("calm")
        };
        assert!(capabilities_xml("http://h:1", &[fast]).contains(
            r#"template="http://h:1/v1/tiles/c182/calm/{TileMatrix}/{TileCol}/{TileRow}.png?glide_eas_mps=52&amp;turn_eas_mps=60""#
        ));
        assert_eq!(
            doc.matches("<TileMatrix>").count(),
            usize::from(MAX_ADVERTISED_ZOOM - MIN_ZOOM + 1)
        );
    }
}
