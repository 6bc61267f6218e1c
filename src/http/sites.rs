//! `/v1/sites`: the landing-site catalogue as GeoJSON (RFC 7946, `[lon, lat]` order).
//!
//! Reads come from the in-memory R-tree snapshot. Writes (`POST`, `PUT`, `DELETE`, bearer API
//! key) go to the database first; only after the commit is a new index built from the current
//! snapshot plus the change and swapped in atomically, so readers never see a half-built index
//! and the index never holds a site the database lacks. Writers are serialised.

use super::error::{ApiError, InvalidParam};
use super::input::json_body::JsonBody;
use super::input::params::QueryParams;
use super::input::spec::{closed, Kind, Param, BBOX_PARTS, POINT_PARTS};
use super::middleware::auth::WriteAccess;
use super::state::{AppState, Catalogue};
use crate::catalogue::feature::{feature_collection, site_feature};
use crate::catalogue::site::Directions;
use crate::catalogue::store::Upsert;
use crate::catalogue::{Elevation, Site, SiteEnd, SiteFilter, SiteKind, SurfaceClass};
use crate::geodesy::{distance_m, LatLon};
use axum::extract::{Path, Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use geojson::Feature;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::sync::Arc;
use utoipa::ToSchema;

/// Source name of sites created through the API (`api:<source_id>`).
pub const API_SOURCE: &str = "api";
/// Largest page.
pub const MAX_LIMIT: usize = 1000;
/// Largest `near` radius (km).
pub const MAX_RADIUS_KM: f64 = 1000.0;

/// The query parameters of `GET /v1/sites`.
pub const LIST_PARAMS: &[Param] = &[
    Param::query(
        "bbox",
        Kind::List {
            parts: BBOX_PARTS,
            unit: "degrees",
        },
        "box W,S,E,N (W > E crosses the antimeridian); exactly one of bbox, near, ident, q",
    ),
    Param::query(
        "near",
        Kind::List {
            parts: POINT_PARTS,
            unit: "degrees",
        },
        "point lat,lon; results nearest first",
    ),
    Param::query(
        "ident",
        Kind::Text { default: None },
        "aerodrome code, ICAO or local, any case (EGNX): its runways, by id; an unknown code is 422",
    ),
    Param::query(
        "q",
        Kind::Text { default: None },
        "part of the site name, any case (`midlands`): the matching sites, by id",
    ),
    Param::query(
        "radius_km",
        closed(0.0, MAX_RADIUS_KM, "km", Some(50.0)),
        "radius around `near`",
    ),
    Param::query(
        "limit",
        Kind::Integer {
            min: 1,
            max: MAX_LIMIT as u64,
            default: Some(100),
        },
        "page size",
    ),
    Param::query(
        "offset",
        Kind::Integer {
            min: 0,
            max: u64::MAX,
            default: Some(0),
        },
        "index of the first result",
    ),
    Param::query(
        "include_water",
        Kind::Boolean { default: false },
        "include water landing areas",
    ),
    Param::query(
        "include_closed",
        Kind::Boolean { default: false },
        "include closed aerodromes",
    ),
];

/// Longest `ident` and `q` (bytes).
const MAX_SEARCH_BYTES: usize = 100;

/// List sites in a bounding box, near a point, of an aerodrome code or by name, paged.
#[utoipa::path(get, path = "/v1/sites", tag = "sites", operation_id = "listSites",
    responses(
        (status = 200, description = "GeoJSON FeatureCollection with `total`, `offset`, `limit` and `next_offset` (null on the last page)", content_type = "application/geo+json"),
        super::error::ParamRefusals,
        super::error::UnavailableRefusal))]
pub async fn list(
    State(state): State<Arc<AppState>>,
    Query(pairs): Query<Vec<(String, String)>>,
) -> Result<Response, ApiError> {
    let mut q = QueryParams::of(pairs, &[LIST_PARAMS]);
    let bbox = q.list("bbox");
    let near = q.list("near");
    // A value that failed its check is replaced here; `finish` refuses the request.
    let radius_km = q.number("radius_km").unwrap_or_default();
    let limit = usize::try_from(q.integer("limit").unwrap_or_default()).unwrap_or(MAX_LIMIT);
    let offset = usize::try_from(q.integer("offset").unwrap_or_default()).unwrap_or(usize::MAX);
    let filter = SiteFilter {
        include_water: q.boolean("include_water"),
        include_closed: q.boolean("include_closed"),
    };
    let ident = q.text("ident");
    let name_query = q.text("q");
    let ways = ["bbox", "near", "ident", "q"];
    let given: Vec<&str> = ways.into_iter().filter(|w| q.raw(w).is_some()).collect();
    if given.len() != 1 {
        let why = "give exactly one of bbox=W,S,E,N, near=lat,lon, ident=CODE, q=NAME";
        for name in if given.is_empty() {
            vec!["bbox"]
        } else {
            given.clone()
        } {
            q.reject(name, why);
        }
    } else if given != ["near"] && q.raw("radius_km").is_some() {
        q.reject("radius_km", "only with near=lat,lon");
    }
    for (name, text) in [("ident", &ident), ("q", &name_query)] {
        if text
            .as_ref()
            .is_some_and(|t| t.trim().is_empty() || t.len() > MAX_SEARCH_BYTES)
        {
            q.reject(name, format!("1 ..= {MAX_SEARCH_BYTES} bytes of text"));
        }
    }
    if let Some([_, s, _, n]) = bbox {
        if s > n {
            q.reject_range("bbox", format!("south {s} is north of north {n}"));
        }
    }
    q.finish()?;
    require_ready(&state)?;
    let catalogue = state.catalogue();
    let (features, total): (Vec<Feature>, usize) = if let Some([lat, lon]) = near {
        let centre = LatLon::new(lat, lon);
        let hits = catalogue
            .index
            .within_radius(centre, radius_km * 1000.0, filter);
        page(&hits, offset, limit, |h| {
            let mut extra = Map::new();
            extra.insert(
                "distance_m".into(),
                json!((h.distance_m * 10.0).round() / 10.0),
            );
            site_feature(h.site, extra)
        })
    } else if let Some([w, s, e, n]) = bbox {
        let hits = in_bbox(&catalogue, [w, s, e, n], filter);
        page(&hits, offset, limit, |site| site_feature(site, Map::new()))
    } else {
        let hits: Vec<&Site> = match (&ident, &name_query) {
            (Some(code), _) => catalogue.with_ident(code.trim()).collect(),
            (None, Some(text)) => {
                let text = text.trim().to_lowercase();
                let mut hits: Vec<&Site> = catalogue
                    .index
                    .sites()
                    .iter()
                    .filter(|s| s.name.to_lowercase().contains(&text))
                    .collect();
                hits.sort_by(|a, b| a.id.cmp(&b.id));
                hits
            }
            (None, None) => Vec::new(),
        };
        let hits: Vec<&Site> = hits.into_iter().filter(|s| filter.accepts(s)).collect();
        if let (Some(code), true) = (&ident, hits.is_empty()) {
            return Err(ApiError::out_of_range(
                "ident",
                format!("no site of aerodrome `{code}` (ICAO or local code); try q=NAME"),
            ));
        }
        page(&hits, offset, limit, |site| site_feature(site, Map::new()))
    };
    let next = offset.saturating_add(limit);
    let mut paging = Map::new();
    paging.insert("total".into(), json!(total));
    paging.insert("offset".into(), json!(offset));
    paging.insert("limit".into(), json!(limit));
    paging.insert("next_offset".into(), json!((next < total).then_some(next)));
    let fc = feature_collection(features, paging);
    Ok(geojson(StatusCode::OK, &geojson_value(&fc)?))
}

/// The `limit` hits from index `offset` on as features, and how many hits there are in all.
fn page<T>(
    hits: &[T],
    offset: usize,
    limit: usize,
    feature: impl Fn(&T) -> Feature,
) -> (Vec<Feature>, usize) {
    let features = hits.iter().skip(offset).take(limit).map(feature).collect();
    (features, hits.len())
}

/// Sites whose aiming point is inside the box (W > E crosses the antimeridian), by id.
fn in_bbox(catalogue: &Catalogue, [w, s, e, n]: [f64; 4], filter: SiteFilter) -> Vec<&Site> {
    let span = if w <= e { e - w } else { e + 360.0 - w };
    let mut centre_lon = w + span / 2.0;
    if centre_lon > 180.0 {
        centre_lon -= 360.0;
    }
    let centre = LatLon::new((s + n) / 2.0, centre_lon);
    // The farthest point of the box from its centre is one of the corners or edge midpoints
    // (on a sphere, the parallel's midpoint can bulge beyond the corners).
    let radius_m = [s, n, (s + n) / 2.0]
        .iter()
        .flat_map(|&lat| [w, e, centre_lon].map(|lon| distance_m(centre, LatLon::new(lat, lon))))
        .fold(0.0, f64::max)
        * (1.0 + 1e-9)
        + 1.0;
    let inside_lon = |lon: f64| {
        if w <= e {
            (w..=e).contains(&lon)
        } else {
            lon >= w || lon <= e
        }
    };
    let mut hits: Vec<&Site> = catalogue
        .index
        .within_radius(centre, radius_m, filter)
        .into_iter()
        .map(|h| h.site)
        .filter(|site| {
            let p = site.aiming_point();
            (s..=n).contains(&p.lat_deg) && inside_lon(p.lon_deg)
        })
        .collect();
    hits.sort_by(|a, b| a.id.cmp(&b.id));
    hits
}

/// A GeoJSON feature or collection as JSON. Through a serde_json value, whose maps sort their
/// keys (see [`crate::catalogue::feature`]).
fn geojson_value(body: &impl Serialize) -> Result<Value, ApiError> {
    Ok(serde_json::to_value(body)?)
}

fn geojson(status: StatusCode, v: &Value) -> Response {
    (
        status,
        [(header::CONTENT_TYPE, "application/geo+json")],
        v.to_string(),
    )
        .into_response()
}

fn require_ready(state: &AppState) -> Result<(), ApiError> {
    if state.is_ready() {
        Ok(())
    } else {
        Err(ApiError::NotReady)
    }
}

/// One site as a GeoJSON Feature.
#[utoipa::path(get, path = "/v1/sites/{id}", tag = "sites", operation_id = "getSite",
    params(("id" = String, Path, description = "catalogue id, `source:source_id`")),
    responses((status = 200, description = "GeoJSON Feature", content_type = "application/geo+json"),
              super::error::NotFoundRefusal))]
pub async fn show(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    require_ready(&state)?;
    let catalogue = state.catalogue();
    let site = catalogue
        .get(&id)
        .ok_or_else(|| ApiError::NotFound(format!("no site `{id}`")))?;
    Ok(geojson(
        StatusCode::OK,
        &geojson_value(&site_feature(site, Map::new()))?,
    ))
}

/// One end (threshold) of a site being written.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SiteEndInput {
    /// Designator, e.g. `09`.
    #[serde(default)]
    pub ident: String,
    /// Latitude, degrees (−90 ..= 90).
    pub lat_deg: f64,
    /// Longitude, degrees (−180 ..= 180).
    pub lon_deg: f64,
    /// Elevation, m AMSL (−500 ..= 9000), if known.
    pub elevation_m: Option<f64>,
}

/// A site as written through the API.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SiteInput {
    /// Id within the `api` source (POST only; the catalogue id becomes `api:<source_id>`):
    /// 1–64 of `A-Z a-z 0-9 . _ -`.
    pub source_id: Option<String>,
    /// Name (1–200 characters).
    pub name: String,
    /// `runway`, `field` (default) or `water`.
    #[serde(default = "default_kind")]
    pub kind: String,
    /// The two ends a landing runs between (at least 1 m apart).
    pub ends: [SiteEndInput; 2],
    /// Usable length, m (0 ..= 10 000); default the distance between the ends.
    pub length_m: Option<f64>,
    /// Width, m (0 ..= 1000).
    pub width_m: Option<f64>,
    /// `paved`, `grass`, `water` or `unknown` (default).
    #[serde(default = "default_surface")]
    pub surface: String,
    /// Lighted runway.
    #[serde(default)]
    pub lighted: bool,
    /// Closed aerodrome.
    #[serde(default)]
    pub closed: bool,
    /// `both` (default), `first_to_second` or `second_to_first`.
    #[serde(default = "default_directions")]
    pub directions: String,
}

fn default_kind() -> String {
    "field".into()
}
fn default_surface() -> String {
    "unknown".into()
}
fn default_directions() -> String {
    "both".into()
}

fn valid_source_id(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
}

impl SiteInput {
    /// Validate and build the site with catalogue id `source:source_id`.
    fn into_site(self, source: &str, source_id: &str) -> Result<Site, ApiError> {
        let mut bad = Vec::new();
        let mut num = |name: String, v: Option<f64>, lo: f64, hi: f64| {
            if let Some(v) = v {
                if !(v.is_finite() && (lo..=hi).contains(&v)) {
                    bad.push(InvalidParam::new(
                        name,
                        format!("{v} is not a finite number in {lo} ..= {hi}"),
                    ));
                }
            }
        };
        for (i, e) in self.ends.iter().enumerate() {
            num(format!("ends/{i}/lat_deg"), Some(e.lat_deg), -90.0, 90.0);
            num(format!("ends/{i}/lon_deg"), Some(e.lon_deg), -180.0, 180.0);
            num(
                format!("ends/{i}/elevation_m"),
                e.elevation_m,
                -500.0,
                9000.0,
            );
        }
        num("length_m".into(), self.length_m, 0.0, 10_000.0);
        num("width_m".into(), self.width_m, 0.0, 1000.0);
        if self.name.trim().is_empty() || self.name.len() > 200 {
            bad.push(InvalidParam::new("name", "1-200 characters"));
        }
        let kind = SiteKind::parse(&self.kind);
        if kind.is_none() {
            bad.push(InvalidParam::new("kind", "one of runway, field, water"));
        }
        let surface = SurfaceClass::parse(&self.surface);
        if surface.is_none() {
            bad.push(InvalidParam::new(
                "surface",
                "one of paved, grass, water, unknown",
            ));
        }
        let directions = Directions::parse(&self.directions);
        if directions.is_none() {
            bad.push(InvalidParam::new(
                "directions",
                "one of both, first_to_second, second_to_first",
            ));
        }
        let ends = self.ends.map(|e| SiteEnd {
            ident: e.ident,
            position: LatLon::new(e.lat_deg, e.lon_deg),
            elevation: Elevation::catalogue(e.elevation_m),
        });
        let (Some(kind), Some(surface), Some(directions), true) =
            (kind, surface, directions, bad.is_empty())
        else {
            return Err(ApiError::Unprocessable(bad));
        };
        let site = Site {
            length_m: self.length_m,
            width_m: self.width_m,
            surface,
            lighted: self.lighted,
            closed: self.closed,
            directions,
            ..Site::new(source, source_id.to_string(), self.name, kind, ends)
        };
        if site.landing_heading_rad(0).is_none() {
            return Err(ApiError::out_of_range(
                "ends",
                "the two ends must be at least 1 m apart",
            ));
        }
        let length_m = site.length_m.or(Some(site.threshold_distance_m()));
        Ok(Site { length_m, ..site })
    }
}

/// What a write does to the catalogue.
enum Change {
    /// Add a site whose id is free (409 otherwise).
    Create(Box<Site>),
    /// Add or replace a site.
    Upsert(Box<Site>),
    /// Remove a site (404 if there is none).
    Delete(String),
}

/// Apply `change` to the database, then catch this replica up with it (`http::replica`: the
/// changed rows are read back, the index rebuilt and swapped), so the answer and every later
/// read here reflect the write. Returns whether the site existed before. Whether a create finds
/// its id taken or a delete finds nothing is decided by the database write itself, so of
/// concurrent creators (or deleters) of one id, on any replica, exactly one succeeds and the
/// rest get 409 (404).
async fn write(state: &Arc<AppState>, change: Change) -> Result<bool, ApiError> {
    let _writer = state.catalogue_writer.lock().await;
    let database = state.config.database();
    let st = state.clone();
    tokio::task::spawn_blocking(move || -> Result<bool, ApiError> {
        let mut store = database.open()?;
        let existed = match &change {
            Change::Create(site) => {
                if !store.create(site)? {
                    return Err(ApiError::Conflict(format!(
                        "site `{}` exists; PUT /v1/sites/{} replaces it",
                        site.id, site.id
                    )));
                }
                false
            }
            Change::Upsert(site) => store.upsert(site)? == Upsert::Updated,
            Change::Delete(id) => {
                if !store.delete(id)? {
                    return Err(ApiError::NotFound(format!("no site `{id}`")));
                }
                true
            }
        };
        super::replica::catch_up(&st, &mut *store)?;
        Ok(existed)
    })
    .await?
}

/// Create a site in the `api` source (bearer API key).
#[utoipa::path(post, path = "/v1/sites", tag = "sites", operation_id = "createSite",
    request_body = SiteInput,
    security(("api_key" = [])),
    responses((status = 201, description = "created: the GeoJSON Feature", content_type = "application/geo+json"),
              super::error::KeyRefusals,
              (status = 409, body = super::error::Problem, content_type = "application/problem+json"),
              super::error::RangeRefusal))]
pub async fn create(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    JsonBody(input): JsonBody<SiteInput>,
) -> Result<Response, ApiError> {
    require_ready(&state)?;
    let source_id = input.source_id.clone().unwrap_or_default();
    if !valid_source_id(&source_id) {
        return Err(ApiError::out_of_range(
            "source_id",
            "required: 1-64 characters of A-Z, a-z, 0-9, '.', '_', '-'",
        ));
    }
    let site = input.into_site(API_SOURCE, &source_id)?;
    let body = geojson_value(&site_feature(&site, Map::new()))?;
    let location = format!("/v1/sites/{}", site.id);
    write(&state, Change::Create(Box::new(site))).await?;
    let mut res = geojson(StatusCode::CREATED, &body);
    if let Ok(v) = location.parse() {
        res.headers_mut().insert(header::LOCATION, v);
    }
    Ok(res)
}

/// Create or replace the site with this id (bearer API key); 201 if new, 200 if replaced.
#[utoipa::path(put, path = "/v1/sites/{id}", tag = "sites", operation_id = "replaceSite",
    params(("id" = String, Path, description = "catalogue id, `source:source_id`")),
    request_body = SiteInput,
    security(("api_key" = [])),
    responses((status = 200, description = "replaced", content_type = "application/geo+json"),
              (status = 201, description = "created", content_type = "application/geo+json"),
              super::error::KeyRefusals,
              super::error::RangeRefusal))]
pub async fn replace(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    Path(id): Path<String>,
    JsonBody(input): JsonBody<SiteInput>,
) -> Result<Response, ApiError> {
    require_ready(&state)?;
    let Some((source, source_id)) = id
        .split_once(':')
        .filter(|(s, i)| valid_source_id(s) && valid_source_id(i))
    else {
        return Err(ApiError::out_of_range(
            "id",
            "`source:source_id`, each 1-64 characters of A-Z, a-z, 0-9, '.', '_', '-'",
        ));
    };
    if input.source_id.as_deref().is_some_and(|s| s != source_id) {
        return Err(ApiError::out_of_range(
            "source_id",
            format!("must match the path's `{source_id}` or be omitted"),
        ));
    }
    let site = input.into_site(source, source_id)?;
    let body = geojson_value(&site_feature(&site, Map::new()))?;
    let existed = write(&state, Change::Upsert(Box::new(site))).await?;
    Ok(geojson(
        if existed {
            StatusCode::OK
        } else {
            StatusCode::CREATED
        },
        &body,
    ))
}

/// Delete a site (bearer API key): 204, or 404 if there is none.
#[utoipa::path(delete, path = "/v1/sites/{id}", tag = "sites", operation_id = "deleteSite",
    params(("id" = String, Path, description = "catalogue id")),
    security(("api_key" = [])),
    responses((status = 204, description = "deleted"),
              super::error::KeyRefusals,
              super::error::NotFoundRefusal))]
pub async fn remove(
    State(state): State<Arc<AppState>>,
    _auth: WriteAccess,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    require_ready(&state)?;
    write(&state, Change::Delete(id)).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// The site routes.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/v1/sites", get(list).post(create))
        .route("/v1/sites/{id}", get(show).put(replace).delete(remove))
}
