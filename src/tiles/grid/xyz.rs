//! XYZ tile maths on spherical Web Mercator (EPSG:3857), the "slippy map" scheme used by
//! OpenStreetMap, Leaflet, MapLibre and QGIS: origin at the top-left (north-west), `y` grows
//! southward (TMS flips it), tile `(z, x, y)` covers `1/2^z` of the projected square each way.

use crate::geodesy::LatLon;

/// Highest zoom level served (about 0.04 m per pixel at the equator: far below any glide accuracy).
pub const MAX_ZOOM: u8 = 22;

/// Latitude limit of the Web Mercator square, degrees (atan(sinh π)).
pub const MAX_LAT_DEG: f64 = 85.051_128_779_806_59;

/// Why a tile address or a bounding box is rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum XyzError {
    /// The zoom level is above [`MAX_ZOOM`].
    #[error("zoom z = {z} out of range: allowed 0..={MAX_ZOOM}")]
    Zoom {
        /// The requested zoom.
        z: u8,
    },
    /// `x` or `y` is not below `2^z`.
    #[error("tile {axis} = {value} out of range at zoom {z}: allowed 0..{limit}")]
    Index {
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// The requested index.
        value: u32,
        /// The zoom level.
        z: u8,
        /// `2^z`.
        limit: u64,
    },
    /// A bounding box edge is not finite, out of range or the box is empty.
    #[error("bbox {field} = {value} invalid: need -180 <= W < E <= 180 and -90 <= S < N <= 90")]
    Bounds {
        /// Which edge (`"west"`, `"south"`, `"east"`, `"north"`).
        field: &'static str,
        /// The offending value.
        value: f64,
    },
}

/// A WGS84 longitude/latitude box `[W, S, E, N]` in degrees (the TileJSON `bounds` order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// West edge, degrees east.
    pub west_deg: f64,
    /// South edge, degrees north.
    pub south_deg: f64,
    /// East edge, degrees east.
    pub east_deg: f64,
    /// North edge, degrees north.
    pub north_deg: f64,
}

impl Bounds {
    /// A validated box: every edge finite, `W < E`, `S < N`, inside ±180° / ±90°.
    pub fn new(
        west_deg: f64,
        south_deg: f64,
        east_deg: f64,
        north_deg: f64,
    ) -> Result<Self, XyzError> {
        let check = |field, value: f64, lim: f64| {
            if value.is_finite() && value.abs() <= lim {
                Ok(())
            } else {
                Err(XyzError::Bounds { field, value })
            }
        };
        check("west", west_deg, 180.0)?;
        check("south", south_deg, 90.0)?;
        check("east", east_deg, 180.0)?;
        check("north", north_deg, 90.0)?;
        if west_deg >= east_deg {
            return Err(XyzError::Bounds {
                field: "east",
                value: east_deg,
            });
        }
        if south_deg >= north_deg {
            return Err(XyzError::Bounds {
                field: "north",
                value: north_deg,
            });
        }
        Ok(Bounds {
            west_deg,
            south_deg,
            east_deg,
            north_deg,
        })
    }

    /// Whether the two boxes share any area (touching edges do not count).
    pub fn intersects(&self, o: &Bounds) -> bool {
        self.west_deg < o.east_deg
            && o.west_deg < self.east_deg
            && self.south_deg < o.north_deg
            && o.south_deg < self.north_deg
    }

    /// The box centre (arithmetic mean of the edges).
    pub fn centre(&self) -> LatLon {
        LatLon::new(
            0.5 * (self.south_deg + self.north_deg),
            0.5 * (self.west_deg + self.east_deg),
        )
    }

    /// The box grown by `margin_m` metres on every side (latitude-aware for longitude; the
    /// poles clamp). Used to find the sites that can influence a tile.
    pub fn expanded_m(&self, margin_m: f64) -> Bounds {
        const M_PER_DEG: f64 = 111_320.0;
        let dlat = margin_m / M_PER_DEG;
        let max_abs_lat = self.south_deg.abs().max(self.north_deg.abs()).min(89.0) + dlat;
        let coslat = max_abs_lat.min(89.0).to_radians().cos();
        let dlon = margin_m / (M_PER_DEG * coslat);
        Bounds {
            west_deg: (self.west_deg - dlon).max(-180.0),
            south_deg: (self.south_deg - dlat).max(-90.0),
            east_deg: (self.east_deg + dlon).min(180.0),
            north_deg: (self.north_deg + dlat).min(90.0),
        }
    }
}

/// One XYZ tile address.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TileId {
    /// Zoom level, 0..=[`MAX_ZOOM`].
    pub z: u8,
    /// Column, 0 at 180° W.
    pub x: u32,
    /// Row, 0 at the north edge of the Mercator square.
    pub y: u32,
}

impl TileId {
    /// A validated tile address.
    pub fn new(z: u8, x: u32, y: u32) -> Result<Self, XyzError> {
        if z > MAX_ZOOM {
            return Err(XyzError::Zoom { z });
        }
        let limit = 1u64 << z;
        for (axis, value) in [("x", x), ("y", y)] {
            if u64::from(value) >= limit {
                return Err(XyzError::Index {
                    axis,
                    value,
                    z,
                    limit,
                });
            }
        }
        Ok(TileId { z, x, y })
    }

    /// The tile containing `p` at zoom `z` (latitude clamped to the Mercator square).
    pub fn containing(p: LatLon, z: u8) -> Result<Self, XyzError> {
        if z > MAX_ZOOM {
            return Err(XyzError::Zoom { z });
        }
        let n = (1u64 << z) as f64;
        let clamp = |v: f64| (v.floor().max(0.0).min(n - 1.0)) as u32;
        Ok(TileId {
            z,
            x: clamp(lon_to_unit_x(p.lon_deg) * n),
            y: clamp(lat_to_unit_y(p.lat_deg) * n),
        })
    }

    /// The tile's WGS84 box.
    pub fn bounds(&self) -> Bounds {
        let n = (1u64 << self.z) as f64;
        Bounds {
            west_deg: unit_x_to_lon(f64::from(self.x) / n),
            south_deg: unit_y_to_lat((f64::from(self.y) + 1.0) / n),
            east_deg: unit_x_to_lon((f64::from(self.x) + 1.0) / n),
            north_deg: unit_y_to_lat(f64::from(self.y) / n),
        }
    }

    /// The position of the centre of pixel `(col, row)` of a `size`×`size` rendering of this
    /// tile (row 0 at the top).
    pub fn pixel_centre(&self, col: u32, row: u32, size: u32) -> LatLon {
        let n = (1u64 << self.z) as f64;
        let s = f64::from(size);
        let ux = (f64::from(self.x) + (f64::from(col) + 0.5) / s) / n;
        let uy = (f64::from(self.y) + (f64::from(row) + 0.5) / s) / n;
        LatLon::new(unit_y_to_lat(uy), unit_x_to_lon(ux))
    }
}

/// Longitude → Mercator x in [0, 1] (0 at 180° W).
pub fn lon_to_unit_x(lon_deg: f64) -> f64 {
    (lon_deg + 180.0) / 360.0
}

/// Latitude → Mercator y in [0, 1] (0 at the north edge), clamped to ±[`MAX_LAT_DEG`].
pub fn lat_to_unit_y(lat_deg: f64) -> f64 {
    let phi = lat_deg.clamp(-MAX_LAT_DEG, MAX_LAT_DEG).to_radians();
    0.5 - (phi.tan() + 1.0 / phi.cos()).ln() / (2.0 * std::f64::consts::PI)
}

/// Mercator x in [0, 1] → longitude, degrees.
pub fn unit_x_to_lon(ux: f64) -> f64 {
    ux * 360.0 - 180.0
}

/// Mercator y in [0, 1] → latitude, degrees (the Gudermannian function).
pub fn unit_y_to_lat(uy: f64) -> f64 {
    let m = std::f64::consts::PI * (1.0 - 2.0 * uy);
    m.sinh().atan().to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoom_zero_covers_the_mercator_square() {
        let b = TileId::new(0, 0, 0).unwrap().bounds();
        assert_eq!((b.west_deg, b.east_deg), (-180.0, 180.0));
        assert!((b.north_deg - MAX_LAT_DEG).abs() < 1e-9);
        assert!((b.south_deg + MAX_LAT_DEG).abs() < 1e-9);
    }

    #[test]
    fn london_at_zoom_ten_is_the_osm_tile() {
        // OSM wiki "Slippy map tilenames": 51.5074 N, 0.1278 W is tile 10/511/340.
        let t = TileId::containing(LatLon::new(51.5074, -0.1278), 10).unwrap();
        assert_eq!((t.x, t.y), (511, 340));
        // Tile 10/511/340 north edge: atan(sinh(π(1 − 2·340/1024))) = 51.6180 N.
        let b = t.bounds();
        assert!(
            (b.north_deg - 51.618_016_549).abs() < 1e-8,
            "{}",
            b.north_deg
        );
        assert!((b.west_deg - (-0.351_562_5)).abs() < 1e-12);
    }

    #[test]
    fn pixel_centres_sit_inside_their_tile() {
        let t = TileId::new(12, 2000, 1360).unwrap();
        let b = t.bounds();
        for (c, r) in [(0, 0), (255, 255), (128, 7)] {
            let p = t.pixel_centre(c, r, 256);
            assert!(p.lon_deg > b.west_deg && p.lon_deg < b.east_deg);
            assert!(p.lat_deg > b.south_deg && p.lat_deg < b.north_deg);
            assert_eq!(TileId::containing(p, 12).unwrap(), t);
        }
    }

    #[test]
    fn out_of_range_addresses_are_errors() {
        assert!(matches!(
            TileId::new(23, 0, 0),
            Err(XyzError::Zoom { z: 23 })
        ));
        assert!(matches!(
            TileId::new(3, 8, 0),
            Err(XyzError::Index { axis: "x", .. })
        ));
        assert!(matches!(
            TileId::new(3, 0, 8),
            Err(XyzError::Index { axis: "y", .. })
        ));
        assert!(Bounds::new(1.0, 0.0, 0.5, 1.0).is_err());
        assert!(Bounds::new(f64::NAN, 0.0, 0.5, 1.0).is_err());
    }

    #[test]
    fn expanded_box_grows_by_the_margin() {
        let b = Bounds::new(0.0, 50.0, 1.0, 51.0)
            .unwrap()
            .expanded_m(11_132.0);
        assert!((b.south_deg - 49.9).abs() < 1e-9 && (b.north_deg - 51.1).abs() < 1e-9);
        assert!(b.west_deg < -0.15 && b.east_deg > 1.15);
    }
}
