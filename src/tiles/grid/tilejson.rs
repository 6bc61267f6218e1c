//! TileJSON 3.0.0 documents (<https://github.com/mapbox/tilejson-spec/tree/master/3.0.0>) that
//! tell a map client where the tiles are: `tilejson` and absolute `tiles` URLs are required;
//! `bounds` is `[W, S, E, N]` in WGS84 degrees, `center` is `[lon, lat, zoom]`.

use serde::Serialize;

use super::xyz::Bounds;
use crate::situation::answer::SpeedsFlown;

/// A TileJSON 3.0.0 document.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TileJson {
    /// Spec version, always `"3.0.0"`.
    pub tilejson: &'static str,
    /// Human-readable layer name.
    pub name: String,
    /// What the values mean.
    pub description: String,
    /// Attribution shown by the client.
    pub attribution: String,
    /// Always `"xyz"` (origin top-left).
    pub scheme: &'static str,
    /// Absolute URL templates with `{z}`, `{x}`, `{y}`.
    pub tiles: Vec<String>,
    /// Lowest zoom served.
    pub minzoom: u8,
    /// Highest zoom served; clients overscale beyond it.
    pub maxzoom: u8,
    /// Area with data, `[W, S, E, N]` degrees.
    pub bounds: [f64; 4],
    /// Default view `[lon, lat, zoom]`.
    pub center: [f64; 3],
    /// Pixel size of a tile (256, or 512 for `@2x`).
    #[serde(rename = "tileSize")]
    pub tile_size: u32,
    /// `"terrarium"` or `"mapbox"` (terrain-RGB) for the numeric tiles (MapLibre `raster-dem`),
    /// absent for colour tiles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub encoding: Option<&'static str>,
    /// How the values used the terrain, on a server with a DEM (absent without one).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub terrain: Option<TileTerrain>,
    /// The configured airspeeds the values are flown at (absent: the model's own speeds).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub speeds: Option<SpeedsFlown>,
}

/// The terrain statement of a tile layer: which DEM and clearances its values keep, and what
/// they do where the DEM has no data.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TileTerrain {
    /// `checked`: each value keeps the clearances over the DEM (method §14.11, eq 90) wherever
    /// it has data; `off`: flat earth (`terrain=false`).
    pub terrain: &'static str,
    /// Height kept above the terrain en route, m.
    pub terrain_clearance_m: f64,
    /// Height kept above the terrain inside the circuit area and at its key points, m.
    pub circuit_clearance_m: f64,
    /// The DEM (when checked).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub terrain_dem: Option<String>,
    /// Its cell size at the layer's centre, m (when checked).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub terrain_cell_m: Option<f64>,
    /// The DEM's extent `[W, S, E, N]`, degrees (when checked): outside it, or on its nodata,
    /// nothing was checked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub terrain_bounds: Option<[f64; 4]>,
    /// What a value means where the glide crosses no data (when checked).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub terrain_unknown: Option<&'static str>,
}

/// [`TileTerrain::terrain_unknown`] of a checked layer.
pub const TERRAIN_UNKNOWN: &str = "where a glide crosses cells outside the DEM or on its nodata, \
     those cells are not checked: the value keeps the clearances over the known cells only, \
     and is the flat-earth value where none is known (see terrain_bounds)";

/// Who to credit: the catalogue and the elevations the sites are checked against (data/README.md).
pub const ATTRIBUTION: &str =
    "Landing sites: OurAirports (public domain) · Elevations: USGS 3″ DEM \
     (public domain), Mapzen terrain tiles (SRTM, GMTED2010, ETOPO1, 3DEP, EU-DEM) via pvlib · \
     Reachable height: reachmap";

/// Who to credit for the terrain tiles: the shipped DEMs (data/README.md), or the one configured.
pub const DEM_ATTRIBUTION: &str =
    "Terrain: the server's DEM (shipped: USGS 3\u{2033}, Mapzen terrain tiles via pvlib)";

/// Why a TileJSON document could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TileJsonError {
    /// The base URL is not absolute.
    #[error("base_url {0:?} must be absolute (http:// or https://)")]
    BaseUrl(String),
    /// `minzoom > maxzoom`.
    #[error("minzoom {min} is above maxzoom {max}")]
    Zoom {
        /// Lowest zoom.
        min: u8,
        /// Highest zoom.
        max: u8,
    },
}

/// What a tile layer is: the colour map or one of the numeric encodings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Layer {
    /// Colour PNG tiles on the documented ramp.
    Colour,
    /// Terrarium-encoded required altitude.
    Terrarium,
    /// Mapbox terrain-RGB-encoded required altitude.
    TerrainRgb,
}

impl Layer {
    /// Every layer, the colour map first.
    pub const ALL: [Layer; 3] = [Layer::Colour, Layer::Terrarium, Layer::TerrainRgb];
    /// Every layer's name, in [`Layer::ALL`] order.
    pub const NAMES: &'static [&'static str] = &[
        Layer::Colour.name(),
        Layer::Terrarium.name(),
        Layer::TerrainRgb.name(),
    ];

    /// Its name in URLs and layer ids: `colour`, `terrarium`, `terrainrgb`.
    pub const fn name(self) -> &'static str {
        match self {
            Layer::Colour => "colour",
            Layer::Terrarium => "terrarium",
            Layer::TerrainRgb => "terrainrgb",
        }
    }

    /// The tile file suffix after the row: `png`, `terrarium.png`, `terrainrgb.png`.
    pub const fn suffix(self) -> &'static str {
        match self {
            Layer::Colour => "png",
            Layer::Terrarium => "terrarium.png",
            Layer::TerrainRgb => "terrainrgb.png",
        }
    }

    /// The TileJSON / MapLibre `raster-dem` encoding, `None` for colour tiles.
    pub const fn encoding(self) -> Option<&'static str> {
        match self {
            Layer::Colour => None,
            Layer::Terrarium => Some("terrarium"),
            Layer::TerrainRgb => Some("mapbox"),
        }
    }

    /// The layer named `name`.
    pub fn named(name: &str) -> Option<Layer> {
        Layer::ALL.into_iter().find(|l| l.name() == name)
    }
}

impl TileJson {
    /// The document with `terrain`'s statement, its tile URLs carrying `query` (the terrain
    /// parameters, so a client asks for the tiles this document describes).
    pub fn with_terrain(mut self, terrain: TileTerrain, query: &str) -> Self {
        for t in &mut self.tiles {
            t.push_str(query);
        }
        self.terrain = Some(terrain);
        self
    }

    /// The document with the airspeeds its values are flown at, its tile URLs carrying `query`
    /// (the speed parameters as given, `name=value` each, after any the URLs carry already).
    pub fn with_speeds(mut self, speeds: SpeedsFlown, query: &[String]) -> Self {
        if !query.is_empty() {
            let query = query.join("&");
            for t in &mut self.tiles {
                t.push(if t.contains('?') { '&' } else { '?' });
                t.push_str(&query);
            }
        }
        self.speeds = Some(speeds);
        self
    }

    /// The TileJSON of the tiles of `aircraft` under `wind_case`, served below `base_url`
    /// (e.g. `http://127.0.0.1:8080`; a trailing `/` is ignored).
    pub fn for_layer(
        base_url: &str,
        aircraft: &str,
        wind_case: &str,
        layer: Layer,
        bounds: Bounds,
        minzoom: u8,
        maxzoom: u8,
    ) -> Result<Self, TileJsonError> {
        let base = absolute(base_url)?;
        let suffix = layer.suffix();
        Self::document(
            format!("reachmap {aircraft} {wind_case}"),
            "Reachable height: the minimum altitude AMSL (m) from which a glide on the best \
             track reaches the circuit join point of a landing site",
            ATTRIBUTION,
            format!("{base}/v1/tiles/{aircraft}/{wind_case}/{{z}}/{{x}}/{{y}}.{suffix}"),
            layer.encoding(),
            bounds,
            (minzoom, maxzoom),
        )
    }

    /// The TileJSON of the Terrarium tiles of the server's DEM (`/v1/terrain/…`), served below
    /// `base_url`, over `bounds`.
    pub fn for_dem(
        base_url: &str,
        bounds: Bounds,
        minzoom: u8,
        maxzoom: u8,
    ) -> Result<Self, TileJsonError> {
        let base = absolute(base_url)?;
        Self::document(
            "reachmap terrain".to_string(),
            "Terrain: the elevation AMSL (m) of the DEM pixel under each tile pixel's centre",
            DEM_ATTRIBUTION,
            format!("{base}/v1/terrain/{{z}}/{{x}}/{{y}}.terrarium.png"),
            Layer::Terrarium.encoding(),
            bounds,
            (minzoom, maxzoom),
        )
    }

    fn document(
        name: String,
        description: &str,
        attribution: &str,
        tiles: String,
        encoding: Option<&'static str>,
        bounds: Bounds,
        (minzoom, maxzoom): (u8, u8),
    ) -> Result<Self, TileJsonError> {
        if minzoom > maxzoom {
            return Err(TileJsonError::Zoom {
                min: minzoom,
                max: maxzoom,
            });
        }
        let c = bounds.centre();
        Ok(TileJson {
            tilejson: "3.0.0",
            name,
            description: description.to_string(),
            attribution: attribution.to_string(),
            scheme: "xyz",
            tiles: vec![tiles],
            minzoom,
            maxzoom,
            bounds: [
                bounds.west_deg,
                bounds.south_deg,
                bounds.east_deg,
                bounds.north_deg,
            ],
            center: [c.lon_deg, c.lat_deg, f64::from(minzoom.max(8).min(maxzoom))],
            tile_size: 256,
            encoding,
            terrain: None,
            speeds: None,
        })
    }
}

/// `base_url` without a trailing `/`, if it is absolute.
fn absolute(base_url: &str) -> Result<&str, TileJsonError> {
    if base_url.starts_with("http://") || base_url.starts_with("https://") {
        Ok(base_url.trim_end_matches('/'))
    } else {
        Err(TileJsonError::BaseUrl(base_url.to_string()))
    }
}

impl TileJson {
    /// The same document with its default view over `(lon_deg, lat_deg)` (the zoom kept).
    pub fn with_centre(mut self, lon_deg: f64, lat_deg: f64) -> Self {
        self.center[0] = lon_deg;
        self.center[1] = lat_deg;
        self
    }
}

/// The point of `points` (`[lon, lat]`) nearest (in degrees) to their coordinate-wise median:
/// a view centre that is on the data even when the points are spread over the world, where the
/// centre of their bounds can be open ocean. `None` for no points.
pub fn median_point(points: &[[f64; 2]]) -> Option<[f64; 2]> {
    let median = |i: usize| {
        let mut v: Vec<f64> = points.iter().map(|p| p[i]).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied()
    };
    let m = [median(0)?, median(1)?];
    let d2 = |p: &[f64; 2]| (p[0] - m[0]).powi(2) + (p[1] - m[1]).powi(2);
    points
        .iter()
        .copied()
        .min_by(|a, b| d2(a).total_cmp(&d2(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn document_has_the_required_fields_and_absolute_urls() {
        let b = Bounds::new(-2.0, 52.0, -1.0, 53.0).unwrap();
        let tj = TileJson::for_layer(
            "http://127.0.0.1:8080/",
            "c182",
            "calm",
            Layer::Colour,
            b,
            6,
            14,
        )
        .unwrap();
        let v = serde_json::to_value(&tj).unwrap();
        assert_eq!(v["tilejson"], "3.0.0");
        assert_eq!(
            v["tiles"][0],
            "http://127.0.0.1:8080/v1/tiles/c182/calm/{z}/{x}/{y}.png"
        );
        assert_eq!(v["bounds"], serde_json::json!([-2.0, 52.0, -1.0, 53.0]));
        assert_eq!(
            (v["minzoom"].as_u64(), v["maxzoom"].as_u64()),
            (Some(6), Some(14))
        );
        assert_eq!(v["center"], serde_json::json!([-1.5, 52.5, 8.0]));
        assert!(v.get("encoding").is_none());
        let t = TileJson::for_layer("https://x", "c182", "w1", Layer::Terrarium, b, 6, 14).unwrap();
        assert_eq!(
            t.tiles[0],
            "https://x/v1/tiles/c182/w1/{z}/{x}/{y}.terrarium.png"
        );
        assert_eq!(t.encoding, Some("terrarium"));
        let t =
            TileJson::for_layer("https://x", "c182", "w1", Layer::TerrainRgb, b, 6, 14).unwrap();
        assert_eq!(
            (t.tiles[0].as_str(), t.encoding),
            (
                "https://x/v1/tiles/c182/w1/{z}/{x}/{y}.terrainrgb.png",
                Some("mapbox")
            )
        );
    }

    #[test]
    fn the_centre_is_on_the_data_not_in_the_ocean_between() {
        // England and eastern Australia: the bounds' centre (74.6° E, 9.8° N) is the Indian Ocean.
        // Medians (upper of the middle two): lon −1.1, lat 52.9; the nearest point is 0.1° away.
        let pts = [[-1.3, 52.9], [-1.1, 52.8], [-2.0, 53.4], [151.2, -33.9]];
        assert_eq!(median_point(&pts), Some([-1.1, 52.8]));
        assert_eq!(median_point(&[]), None);
        let b = Bounds::new(-2.0, -33.9, 151.2, 53.4).unwrap();
        let tj = TileJson::for_layer("http://h", "a", "calm", Layer::Colour, b, 5, 14)
            .unwrap()
            .with_centre(-1.3, 52.9);
        assert_eq!(tj.center, [-1.3, 52.9, 8.0]);
        assert!(tj.attribution.contains("OurAirports") && tj.attribution.contains("DEM"));
    }

    #[test]
    fn relative_base_and_inverted_zooms_are_errors() {
        let b = Bounds::new(0.0, 0.0, 1.0, 1.0).unwrap();
        assert!(matches!(
            TileJson::for_layer("/v1", "a", "calm", Layer::Colour, b, 0, 1),
            Err(TileJsonError::BaseUrl(_))
        ));
        assert_eq!(
            TileJson::for_layer("http://h", "a", "calm", Layer::Colour, b, 5, 4),
            Err(TileJsonError::Zoom { min: 5, max: 4 })
        );
    }
}
