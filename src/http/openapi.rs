//! `GET /openapi.json`: the OpenAPI 3.1 description generated from the handlers' annotations
//! (utoipa), so the document cannot drift from the code. No UI is served.

use super::state::AppState;
use super::{aircraft, error, footprint, health, reach, sites, wind_cases};
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::Router;
use std::sync::{Arc, OnceLock};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};

/// The API description; every handler's `#[utoipa::path]` is listed here.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "reachmap",
        description = "Engine-out glide reachability: which landing sites an aircraft can still reach, \
                       its glide footprint, and the landing-site catalogue. Units are in field names; \
                       errors are RFC 9457 application/problem+json."
    ),
    paths(
        health::healthz,
        health::readyz,
        health::get_metrics,
        openapi_json,
        wind_cases::list,
        wind_cases::show,
        wind_cases::create,
        sites::list,
        sites::show,
        sites::create,
        sites::replace,
        sites::remove,
        reach::get_reach,
        reach::post_batch,
        aircraft::list,
        aircraft::show,
        footprint::get_footprint,
    ),
    components(schemas(error::Problem, error::InvalidParam)),
    modifiers(&BearerKey, &TileRoutes),
    tags(
        (name = "operations", description = "health, readiness, metrics, this document"),
        (name = "wind", description = "named wind profiles"),
        (name = "aircraft", description = "aircraft profiles"),
        (name = "reach", description = "reachable landing sites"),
        (name = "sites", description = "the landing-site catalogue (GeoJSON)"),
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

/// The map routes (tiles, point height, raster), whose handlers carry no utoipa annotations:
/// described here so the document lists every route the service serves.
struct TileRoutes;

impl Modify for TileRoutes {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::path::{HttpMethod, OperationBuilder, ParameterBuilder, ParameterIn};
        use utoipa::openapi::{ObjectBuilder, Required, ResponseBuilder, Type};
        let path_param = |name: &str, what: &str| {
            ParameterBuilder::new()
                .name(name)
                .parameter_in(ParameterIn::Path)
                .required(Required::True)
                .description(Some(what))
                .schema(Some(ObjectBuilder::new().schema_type(Type::String)))
                .build()
        };
        let op = |summary: &str, ok: &str, params: Vec<utoipa::openapi::path::Parameter>| {
            let mut b = OperationBuilder::new()
                .tag("tiles")
                .summary(Some(summary))
                .response("200", ResponseBuilder::new().description(ok).build())
                .response(
                    "404",
                    ResponseBuilder::new()
                        .description(
                            "unknown aircraft / wind case, or outside the data (problem+json)",
                        )
                        .build(),
                );
            for p in params {
                b = b.parameter(p);
            }
            b.build()
        };
        let aw = || {
            vec![
                path_param("aircraft", "aircraft profile id"),
                path_param("wind_case", "wind case id"),
            ]
        };
        let mut tile_params = aw();
        tile_params.push(path_param("z", "zoom"));
        tile_params.push(path_param("x", "column"));
        tile_params.push(path_param(
            "y",
            "row, with `.png`, `@2x.png` or `.terrarium.png`",
        ));
        let paths = &mut openapi.paths;
        paths.add_path_operation(
            "/v1/tiles/legend.png",
            vec![HttpMethod::Get],
            op(
                "colour legend of the reachable-height tiles",
                "PNG",
                Vec::new(),
            ),
        );
        paths.add_path_operation(
            "/v1/tiles/{aircraft}/{wind_case}/tilejson.json",
            vec![HttpMethod::Get],
            op(
                "TileJSON 3.0 of the reachable-height layers",
                "TileJSON",
                aw(),
            ),
        );
        paths.add_path_operation(
            "/v1/tiles/{aircraft}/{wind_case}/{z}/{x}/{y}",
            vec![HttpMethod::Get],
            op(
                "reachable-height XYZ tile (colour or Terrarium PNG; ETag / 304)",
                "PNG",
                tile_params,
            ),
        );
        paths.add_path_operation(
            "/v1/reach/height",
            vec![HttpMethod::Get],
            op("reachable height at one point", "JSON", Vec::new()),
        );
        paths.add_path_operation(
            "/v1/raster",
            vec![HttpMethod::Get],
            op("reachable-height raster over a box", "GeoTIFF", Vec::new()),
        );
    }
}

/// The document, rendered once.
fn document() -> &'static str {
    static DOC: OnceLock<String> = OnceLock::new();
    DOC.get_or_init(|| ApiDoc::openapi().to_pretty_json().unwrap_or_default())
}

/// This OpenAPI document.
#[utoipa::path(get, path = "/openapi.json", tag = "operations",
    responses((status = 200, description = "OpenAPI 3.1 document", content_type = "application/json")))]
pub async fn openapi_json() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "application/json")], document())
}

/// `GET /openapi.json`.
pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/openapi.json", get(openapi_json))
}
