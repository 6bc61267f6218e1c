//! `GET /openapi.json`: the OpenAPI 3.1 description. The JSON routes' responses and bodies come
//! from the handlers' annotations (utoipa); every route's parameters — type, unit, range,
//! default — are written from the same [`Param`] specs the handlers validate with, and the map
//! routes (tiles, TileJSON, legend, point height, raster) are described here, so the document
//! cannot drift from the code. `servers` is the service's public URL. No UI is served.

use super::input::flight_query::FLIGHT_PARAMS;
use super::input::map_speeds::SPEED_PARAMS;
use super::input::spec::{Kind, Location, Param};
use super::input::terrain_query::TERRAIN_PARAMS;
use super::public_url::base_url;
use super::state::AppState;
use super::wind_cases;
use super::{
    aircraft, contours, error, fleet, footprint, health, raster, reach, reach_height, sites,
    terrain_tiles, tiles, web,
};
use crate::situation::Interval;
use axum::extract::State;
use axum::http::header;
use axum::http::request::Parts;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::Router;
use serde_json::{json, Map, Value};
use std::sync::{Arc, OnceLock};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi, PartialSchema, ToSchema};

/// The API description; every handler's `#[utoipa::path]` is listed here.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "reachmap",
        description = "Engine-out glide reachability: which landing sites an aircraft can still reach, \
                       its glide footprint, maps of the altitude needed to reach a site, and the \
                       landing-site catalogue. Units are in field names; errors are RFC 9457 \
                       application/problem+json."
    ),
    paths(
        health::healthz,
        health::readyz,
        health::get_metrics,
        openapi_json,
        wind_cases::list,
        wind_cases::show,
        wind_cases::create,
        wind_cases::replace,
        wind_cases::remove,
        sites::list,
        sites::show,
        sites::create,
        sites::replace,
        sites::remove,
        reach::get_reach,
        reach::get_reach_plan,
        reach::post_batch,
        aircraft::list,
        aircraft::show,
        footprint::get_footprint,
        fleet::put_vehicle,
        fleet::list,
        fleet::show,
        fleet::remove,
        fleet::stream,
        web::index,
        web::file,
    ),
    components(schemas(error::Problem, error::InvalidParam)),
    modifiers(&BearerKey),
    tags(
        (name = "operations", description = "health, readiness, metrics, this document"),
        (name = "wind", description = "named wind profiles"),
        (name = "aircraft", description = "aircraft profiles"),
        (name = "reach", description = "reachable landing sites"),
        (name = "sites", description = "the landing-site catalogue (GeoJSON)"),
        (name = "dashboard", description = "the fleet dashboard page and its files"),
        (name = "fleet", description = "live vehicles, their reach, and its event stream"),
        (name = "tiles", description = "maps of the reachable height: XYZ tiles, TileJSON, raster"),
    )
)]
pub struct ApiDoc;

/// Adds the `api_key` bearer security scheme that the write endpoints require.
struct BearerKey;

impl Modify for BearerKey {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "api_key",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some("the `api_key` of the service configuration"))
                    .build(),
            ),
        );
    }
}

/// The parameters of each (path, method), from the specs the handlers validate with.
fn route_params() -> Vec<(&'static str, &'static str, Vec<&'static Param>)> {
    let all = |groups: &[&'static [Param]]| groups.iter().flat_map(|g| g.iter()).collect();
    let id = || all(&[ID_PARAM]);
    vec![
        (
            "/v1/reach",
            "get",
            all(&[FLIGHT_PARAMS, reach::REACH_PARAMS, TERRAIN_PARAMS]),
        ),
        (
            "/v1/footprint",
            "get",
            all(&[FLIGHT_PARAMS, footprint::FOOTPRINT_PARAMS, TERRAIN_PARAMS]),
        ),
        ("/v1/sites", "get", all(&[sites::LIST_PARAMS])),
        ("/v1/sites/{id}", "get", id()),
        ("/v1/sites/{id}", "put", id()),
        ("/v1/sites/{id}", "delete", id()),
        ("/v1/aircraft/{id}", "get", id()),
        ("/v1/wind-cases/{id}", "get", id()),
        (
            "/v1/reach/height",
            "get",
            all(&[reach_height::HEIGHT_PARAMS, TERRAIN_PARAMS, SPEED_PARAMS]),
        ),
        (
            "/v1/raster",
            "get",
            all(&[raster::RASTER_PARAMS, TERRAIN_PARAMS, SPEED_PARAMS]),
        ),
        (
            "/v1/contours/{aircraft}/{wind_case}",
            "get",
            all(&[
                tiles::MAP_PATH,
                contours::CONTOUR_PARAMS,
                TERRAIN_PARAMS,
                SPEED_PARAMS,
            ]),
        ),
        (
            "/v1/tiles/{aircraft}/{wind_case}/tilejson.json",
            "get",
            all(&[
                tiles::MAP_PATH,
                tiles::TILEJSON_QUERY,
                TERRAIN_PARAMS,
                SPEED_PARAMS,
            ]),
        ),
        (
            "/v1/tiles/{aircraft}/{wind_case}/{z}/{x}/{y}",
            "get",
            all(&[
                tiles::MAP_PATH,
                tiles::TILE_PATH,
                TERRAIN_PARAMS,
                SPEED_PARAMS,
            ]),
        ),
        ("/v1/wmts/WMTSCapabilities.xml", "get", all(&[SPEED_PARAMS])),
        (
            "/v1/terrain/{z}/{x}/{y}",
            "get",
            // The reach tiles' `z` and `x`, then the terrain tile's own `y`.
            all(&[&tiles::TILE_PATH[..2], terrain_tiles::TERRAIN_Y]),
        ),
    ]
}

/// The `{id}` of a resource.
const ID_PARAM: &[Param] = &[Param::path(
    "id",
    Kind::Text { default: None },
    "the resource's id",
)];

/// `minimum`/`exclusiveMinimum` and `maximum`/`exclusiveMaximum` of `range` (finite ends only).
fn bounds(schema: &mut Map<String, Value>, range: &Interval) {
    let ends = [
        (range.lo, range.lo_open, "minimum", "exclusiveMinimum"),
        (range.hi, range.hi_open, "maximum", "exclusiveMaximum"),
    ];
    for (v, open, closed_key, open_key) in ends {
        if v.is_finite() {
            let key = if open { open_key } else { closed_key };
            schema.insert(key.into(), json!(v));
        }
    }
}

/// A schema object of JSON type `ty`.
fn typed(ty: &str) -> Map<String, Value> {
    let mut schema = Map::new();
    schema.insert("type".into(), json!(ty));
    schema
}

/// One parameter as an OpenAPI Parameter Object.
fn parameter(p: &Param) -> Value {
    let (mut schema, default, unit) = match &p.kind {
        Kind::Number {
            range,
            unit,
            default,
        } => {
            let mut schema = typed("number");
            bounds(&mut schema, range);
            (schema, default.map(|d| json!(d)), *unit)
        }
        Kind::Integer { min, max, default } => {
            let mut schema = typed("integer");
            schema.insert("minimum".into(), json!(min));
            schema.insert("maximum".into(), json!(max));
            (schema, default.map(|d| json!(d)), "")
        }
        Kind::Boolean { default } => (typed("boolean"), Some(json!(default)), ""),
        Kind::Text { default } => (typed("string"), default.map(|d| json!(d)), ""),
        Kind::OneOf { values, default } => {
            let mut schema = typed("string");
            schema.insert("enum".into(), json!(values));
            (schema, default.map(|d| json!(d)), "")
        }
        Kind::List { parts, unit } => {
            let items: Vec<Value> = parts
                .iter()
                .map(|(name, range)| {
                    let mut item = typed("number");
                    item.insert("title".into(), json!(name));
                    bounds(&mut item, range);
                    Value::Object(item)
                })
                .collect();
            let mut schema = typed("array");
            schema.insert("prefixItems".into(), Value::Array(items));
            schema.insert("items".into(), json!(false));
            schema.insert("minItems".into(), json!(parts.len()));
            schema.insert("maxItems".into(), json!(parts.len()));
            (schema, None, *unit)
        }
    };
    if let Some(d) = default {
        schema.insert("default".into(), d);
    }
    let list = matches!(p.kind, Kind::List { .. });
    let description = if unit.is_empty() {
        p.description.to_string()
    } else {
        format!("{}; unit: {unit}", p.description)
    };
    let mut out = json!({
        "name": p.name,
        "in": match p.location { Location::Query => "query", Location::Path => "path" },
        "required": p.required,
        "description": description,
        "schema": schema,
    });
    if !unit.is_empty() {
        out["x-unit"] = json!(unit);
    }
    if list {
        out["style"] = json!("form");
        out["explode"] = json!(false);
    }
    out
}

/// A problem+json response.
fn problem(description: &str) -> Value {
    json!({"description": description, "content": {"application/problem+json": {
        "schema": {"$ref": "#/components/schemas/Problem"}}}})
}

/// A binary response of `media_type`.
fn binary(description: &str, media_type: &str) -> Value {
    json!({"description": description, "content": {media_type: {
        "schema": {"type": "string", "contentMediaType": media_type}}}})
}

/// `response` with `headers`.
fn with_headers(mut response: Value, headers: &Value) -> Value {
    response["headers"] = headers.clone();
    response
}

/// A JSON response whose body is the component schema `name`.
fn json_body(description: &str, name: &str) -> Value {
    json!({"description": description, "content": {"application/json": {
        "schema": {"$ref": format!("#/components/schemas/{name}")}}}})
}

/// A map route's problem responses: (status, description).
type Problems<'a> = &'a [(&'a str, &'a str)];

/// The map routes' 503 while the catalogue loads.
const LOADING: (&str, &str) = ("503", "the catalogue is still loading");
/// The map routes' 422 for speeds the aircraft cannot fly.
const SPEED_OUT_OF_RANGE: (&str, &str) = (
    "422",
    "a parameter out of range (a speed outside the aircraft's polar, or one no circuit can be flown at)",
);

/// A map route's operation (tag `tiles`): `ok` as its 200 response, with the ETag and the 304 of
/// a matched `If-None-Match` when `cached`, and `problems` as problem+json responses.
fn map_operation(id: &str, summary: &str, ok: Value, cached: bool, problems: Problems) -> Value {
    let mut responses = Map::new();
    if cached {
        let etag = json!({"ETag": {"description": "strong validator (FNV-1a 64 of the bytes)",
                                   "schema": {"type": "string"}}});
        responses.insert("200".into(), with_headers(ok, &etag));
        responses.insert(
            "304".into(),
            json!({"description": "not modified (If-None-Match matched the ETag)"}),
        );
    } else {
        responses.insert("200".into(), ok);
    }
    for (status, description) in problems {
        responses.insert((*status).into(), problem(description));
    }
    json!({"operationId": id, "tags": ["tiles"], "summary": summary, "responses": responses})
}

/// The map routes, whose handlers carry no utoipa annotations (parameters are added with the
/// others by [`route_params`]).
fn map_routes() -> Vec<(&'static str, &'static str, Value)> {
    let tile_json = || json_body("TileJSON 3.0.0", "TileJson");
    vec![
        (
            "/v1/tiles/legend.png",
            "get",
            map_operation(
                "getLegend",
                "colour legend of the reachable-height tiles",
                binary("the colour ramp with its altitudes", "image/png"),
                true,
                &[],
            ),
        ),
        (
            "/v1/tiles/{aircraft}/{wind_case}/tilejson.json",
            "get",
            map_operation(
                "getTileJson",
                "TileJSON 3.0.0 of the reachable-height tiles",
                tile_json(),
                false,
                &[
                    ("400", "bad query parameter"),
                    ("404", "unknown aircraft or wind case, or no sites"),
                    SPEED_OUT_OF_RANGE,
                    LOADING,
                ],
            ),
        ),
        (
            "/v1/tiles/{aircraft}/{wind_case}/{z}/{x}/{y}",
            "get",
            map_operation(
                "getTile",
                "reachable-height XYZ tile: colour, Terrarium or terrain-RGB PNG (terrain-aware on a server with a DEM unless terrain=false)",
                binary("PNG tile", "image/png"),
                true,
                &[
                    ("400", "malformed tile address or query parameter"),
                    ("404", "unknown aircraft or wind case, a zoom below the minimum, or outside the data"),
                    SPEED_OUT_OF_RANGE,
                    LOADING,
                ],
            ),
        ),
        (
            "/v1/terrain/tilejson.json",
            "get",
            map_operation(
                "getTerrainTileJson",
                "TileJSON 3.0.0 of the terrain tiles of the server's DEM",
                tile_json(),
                true,
                &[("404", "the server has no DEM")],
            ),
        ),
        (
            "/v1/terrain/{z}/{x}/{y}",
            "get",
            map_operation(
                "getTerrainTile",
                "the server's DEM as a Terrarium XYZ tile (the DEM pixel under each pixel centre; nodata transparent)",
                binary("Terrarium PNG tile", "image/png"),
                true,
                &[
                    ("400", "malformed tile address"),
                    ("404", "no DEM, a zoom below the TileJSON's minzoom, or outside the DEM"),
                    ("503", "every solver thread is busy"),
                ],
            ),
        ),
        (
            "/v1/wmts/WMTSCapabilities.xml",
            "get",
            map_operation(
                "getWmtsCapabilities",
                "OGC WMTS 1.0.0 capabilities (RESTful): one layer per aircraft, wind case and encoding (with glide_eas_mps / turn_eas_mps: flown at those speeds, for the aircraft that can fly them)",
                binary("WMTS capabilities", "application/xml"),
                true,
                &[
                    ("400", "malformed speed parameter"),
                    ("422", "speeds no aircraft can fly"),
                    LOADING,
                ],
            ),
        ),
        (
            "/v1/reach/height",
            "get",
            map_operation(
                "getReachHeight",
                "reachable height at one point and the landing that achieves it",
                json_body("the required altitude", "ReachHeightDto"),
                false,
                &[
                    ("400", "bad query parameter"),
                    ("404", "unknown aircraft or wind case"),
                    ("422", "parameter out of range"),
                    LOADING,
                ],
            ),
        ),
        (
            "/v1/raster",
            "get",
            map_operation(
                "getRaster",
                "reachable-height raster over a box: Float32 GeoTIFF, EPSG:4326, nodata -9999",
                binary("GeoTIFF", "image/tiff"),
                true,
                &[
                    ("400", "bad query parameter"),
                    ("404", "unknown aircraft or wind case"),
                    ("422", "parameter out of range, or too many cells"),
                    LOADING,
                ],
            ),
        ),
        (
            "/v1/contours/{aircraft}/{wind_case}",
            "get",
            map_operation(
                "getContours",
                "isolines of the required altitude AMSL every interval_m: GeoJSON MultiLineStrings (property required_alt_m); the path's {wind_case} is followed by .geojson",
                json!({"description": "GeoJSON FeatureCollection",
                       "content": {"application/geo+json": {"schema": {"$ref": "#/components/schemas/ContourFeatureCollection"}}}}),
                true,
                &[
                    ("400", "bad query parameter, or a path not ending in .geojson"),
                    ("404", "unknown aircraft or wind case"),
                    ("422", "parameter out of range, too many cells or too many levels"),
                    LOADING,
                ],
            ),
        ),
    ]
}

/// RFC 7946 schemas of the GeoJSON the service writes (sites, the footprint).
fn geojson_schemas() -> Vec<(&'static str, Value)> {
    let position = json!({"type": "array", "items": {"type": "number"}, "minItems": 2,
                          "maxItems": 3, "description": "[lon, lat] in degrees"});
    let geometry = json!({
        "type": "object", "required": ["type", "coordinates"],
        "description": "RFC 7946 geometry, [lon, lat] order",
        "properties": {
            "type": {"type": "string", "enum": ["Point", "LineString", "Polygon",
                                                "MultiPoint", "MultiLineString", "MultiPolygon"]},
            "coordinates": {"type": "array", "description": "a position or nested arrays of positions",
                            "items": {}},
            "bbox": {"type": "array", "items": {"type": "number"}}
        }
    });
    let feature = |name: &str, props: Value| {
        json!({"type": "object", "required": ["type", "geometry", "properties"],
               "description": name,
               "properties": {"type": {"const": "Feature"}, "id": {"type": ["string", "number"]},
                              "bbox": {"type": "array", "items": {"type": "number"}},
                              "geometry": {"oneOf": [{"$ref": "#/components/schemas/GeoJsonGeometry"},
                                                     {"type": "null"}]},
                              "properties": props}})
    };
    let site_props = json!({"type": "object", "required": ["id", "name", "kind", "source", "source_id"],
    "properties": {
        "id": {"type": "string", "description": "`source:source_id`"},
        "name": {"type": "string"}, "source": {"type": "string"}, "source_id": {"type": "string"},
        "kind": {"type": "string"}, "surface": {"type": "string"},
        "elevation_m": {"type": ["number", "null"], "description": "m AMSL"},
        "elevation_source": {"type": "string"},
        "length_m": {"type": ["number", "null"]}, "width_m": {"type": ["number", "null"]},
        "lighted": {"type": "boolean"}, "closed": {"type": "boolean"},
        "approximate": {"type": "boolean"}, "directions": {"type": "string"},
        "aiming_point": position, "ends": {"type": "array", "items": {"type": "object"}},
        "distance_m": {"type": "number", "description": "from `near`, m (near= queries only)"}
    }});
    let footprint_props = json!({"type": "object", "required": ["query", "samples"],
    "properties": {
        "query": {"$ref": "#/components/schemas/FlightEcho"},
        "fan": {"type": "string", "enum": ["bearing", "heading"]},
        "floor_m": {"type": "number", "description": "m AMSL"},
        "step_deg": {"type": "number"},
        "samples": {"type": "array", "items": {"type": "object"}},
        "computation_ms": {"type": "number"}
    }});
    vec![
        ("GeoJsonGeometry", geometry),
        ("SiteFeature", feature("a landing site", site_props)),
        (
            "SiteFeatureCollection",
            json!({"type": "object", "required": ["type", "features"],
                   "properties": {"type": {"const": "FeatureCollection"},
                                  "features": {"type": "array", "items": {"$ref": "#/components/schemas/SiteFeature"}},
                                  "total": {"type": "integer"}, "offset": {"type": "integer"},
                                  "limit": {"type": "integer"},
                                  "next_offset": {"type": ["integer", "null"]}}}),
        ),
        (
            "FootprintFeature",
            feature("the glide footprint (Polygon)", footprint_props),
        ),
        (
            "ContourFeatureCollection",
            json!({"type": "object", "required": ["type", "features", "cap_alt_m", "res_m"],
                   "properties": {"type": {"const": "FeatureCollection"},
                                  "features": {"type": "array", "items": feature(
                                      "one isoline level (MultiLineString)",
                                      json!({"type": "object", "required": ["required_alt_m", "interval_m"],
                                             "properties": {"required_alt_m": {"type": "number", "description": "m AMSL"},
                                                            "interval_m": {"type": "number", "description": "m"}}}))},
                                  "cap_alt_m": {"type": "number", "description": "m AMSL: cells not reachable below it count as it"},
                                  "terrain": {"$ref": "#/components/schemas/TerrainEcho"},
                                  "res_m": {"type": "number", "description": "cell size the lines are traced on, m"}}}),
        ),
    ]
}

/// The schema of each GeoJSON response, by operation id.
fn geojson_body(operation_id: &str) -> &'static str {
    match operation_id {
        "listSites" => "SiteFeatureCollection",
        "getFootprint" => "FootprintFeature",
        _ => "SiteFeature",
    }
}

/// The component schemas of types no annotated handler names.
fn extra_schemas() -> Vec<(String, Value)> {
    let mut out = Vec::new();
    let mut add =
        |name: String, schema: utoipa::openapi::RefOr<utoipa::openapi::schema::Schema>| {
            out.push((name, serde_json::to_value(schema).unwrap_or(Value::Null)));
        };
    add(
        crate::tiles::grid::tilejson::TileJson::name().into_owned(),
        crate::tiles::grid::tilejson::TileJson::schema(),
    );
    add(
        crate::tiles::grid::tilejson::TileTerrain::name().into_owned(),
        crate::tiles::grid::tilejson::TileTerrain::schema(),
    );
    add(
        crate::situation::answer::SpeedsFlown::name().into_owned(),
        crate::situation::answer::SpeedsFlown::schema(),
    );
    add(
        reach_height::ReachHeightDto::name().into_owned(),
        reach_height::ReachHeightDto::schema(),
    );
    add(
        reach_height::HeightTerrain::name().into_owned(),
        reach_height::HeightTerrain::schema(),
    );
    add(
        super::input::terrain_query::TerrainEcho::name().into_owned(),
        super::input::terrain_query::TerrainEcho::schema(),
    );
    out
}

/// The annotated document completed: the map routes, every route's parameters from its specs,
/// GeoJSON schemas on the GeoJSON responses.
fn complete() -> Value {
    let mut doc = serde_json::to_value(ApiDoc::openapi()).unwrap_or(Value::Null);
    for (path, method, op) in map_routes() {
        doc["paths"][path][method] = op;
    }
    for (path, method, params) in route_params() {
        doc["paths"][path][method]["parameters"] =
            Value::Array(params.into_iter().map(parameter).collect());
    }
    for (name, schema) in geojson_schemas() {
        doc["components"]["schemas"][name] = schema;
    }
    for (name, schema) in extra_schemas() {
        if doc["components"]["schemas"].get(&name).is_none() {
            doc["components"]["schemas"][name] = schema;
        }
    }
    if let Some(paths) = doc["paths"].as_object_mut() {
        for item in paths.values_mut().filter_map(Value::as_object_mut) {
            for op in item.values_mut() {
                let id = op["operationId"].as_str().unwrap_or("").to_string();
                if let Some(responses) = op["responses"].as_object_mut() {
                    for r in responses.values_mut() {
                        let geo = r
                            .get_mut("content")
                            .and_then(|c| c.get_mut("application/geo+json"));
                        if let Some(geo) = geo {
                            geo["schema"] = json!({"$ref": format!("#/components/schemas/{}", geojson_body(&id))});
                        }
                    }
                }
            }
        }
    }
    doc
}

/// The document for a service reached at `base_url` ([`base_url`]).
pub fn document(base_url: &str) -> Value {
    static DOC: OnceLock<Value> = OnceLock::new();
    let mut doc = DOC.get_or_init(complete).clone();
    doc["servers"] = json!([{"url": base_url, "description": "this service"}]);
    doc
}

/// This OpenAPI document.
#[utoipa::path(get, path = "/openapi.json", tag = "operations", operation_id = "getOpenApi",
    responses((status = 200, description = "OpenAPI 3.1 document", content_type = "application/json")))]
pub async fn openapi_json(State(state): State<Arc<AppState>>, parts: Parts) -> impl IntoResponse {
    let doc = document(&base_url(&state.config, &parts));
    (
        [(header::CONTENT_TYPE, "application/json")],
        serde_json::to_string_pretty(&doc).unwrap_or_default(),
    )
}

/// `GET /openapi.json`.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/openapi.json", get(openapi_json))
}
