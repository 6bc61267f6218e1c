//! TileJSON 3.0.0 documents (<https://github.com/mapbox/tilejson-spec/tree/master/3.0.0>) that
//! tell a map client where the tiles are: `tilejson` and absolute `tiles` URLs are required;
//! `bounds` is `[W, S, E, N]` in WGS84 degrees, `center` is `[lon, lat, zoom]`.

use serde::Serialize;

use super::xyz::Bounds;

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
    /// `"terrarium"` for the numeric tiles (MapLibre `raster-dem`), absent for colour tiles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub encoding: Option<&'static str>,
}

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

/// What a TileJSON describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// Colour PNG tiles on the documented ramp.
    Colour,
    /// Terrarium-encoded required altitude.
    Terrarium,
}

impl TileJson {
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
        if !(base_url.starts_with("http://") || base_url.starts_with("https://")) {
            return Err(TileJsonError::BaseUrl(base_url.to_string()));
        }
        if minzoom > maxzoom {
            return Err(TileJsonError::Zoom {
                min: minzoom,
                max: maxzoom,
            });
        }
        let base = base_url.trim_end_matches('/');
        let (suffix, encoding) = match layer {
            Layer::Colour => ("png", None),
            Layer::Terrarium => ("terrarium.png", Some("terrarium")),
        };
        let c = bounds.centre();
        Ok(TileJson {
            tilejson: "3.0.0",
            name: format!("reachmap {aircraft} {wind_case}"),
            description:
                "Reachable height: the minimum altitude AMSL (m) from which a glide on the best \
                          track reaches the circuit join point of a landing site"
                    .to_string(),
            attribution: "reachmap".to_string(),
            scheme: "xyz",
            tiles: vec![format!(
                "{base}/v1/tiles/{aircraft}/{wind_case}/{{z}}/{{x}}/{{y}}.{suffix}"
            )],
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
        })
    }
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
