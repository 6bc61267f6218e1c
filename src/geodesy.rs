//! The one place where latitude/longitude meets local metres: a local tangent plane (east/north)
//! around an origin, on the WGS84 ellipsoid's local radii. Every shell converts through here.
//!
//! Accuracy: the scale factors are exact at the origin; at 50 km from it the distortion is below
//! 0.05 %, far inside any glide margin.

use geo::{Coord, LineString, Polygon};

use crate::flight::Vec2;

/// WGS84 semi-major axis (m).
const A: f64 = 6_378_137.0;
/// WGS84 first eccentricity squared.
const E2: f64 = 6.694_379_990_14e-3;

/// A latitude/longitude in degrees (WGS84).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatLon {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
}

impl LatLon {
    /// A position from latitude and longitude in degrees.
    pub const fn new(lat_deg: f64, lon_deg: f64) -> Self {
        LatLon { lat_deg, lon_deg }
    }
}

/// A local east/north tangent plane centred on an origin.
#[derive(Debug, Clone, Copy)]
pub struct LocalFrame {
    origin: LatLon,
    /// Metres per radian of latitude (meridian radius of curvature).
    m_per_rad_lat: f64,
    /// Metres per radian of longitude (prime-vertical radius × cos φ).
    m_per_rad_lon: f64,
}

impl LocalFrame {
    /// A frame centred on `origin`.
    pub fn new(origin: LatLon) -> Self {
        let phi = origin.lat_deg.to_radians();
        let s2 = phi.sin().powi(2);
        let w = (1.0 - E2 * s2).sqrt();
        let n = A / w;
        let m = A * (1.0 - E2) / (w * w * w);
        LocalFrame {
            origin,
            m_per_rad_lat: m,
            m_per_rad_lon: n * phi.cos(),
        }
    }

    /// The frame's origin.
    pub fn origin(&self) -> LatLon {
        self.origin
    }

    /// Metres per degree of longitude (east, `x`) and of latitude (north, `y`) in this frame: its
    /// constant scales, so a latitude/longitude lattice is a regular lattice here.
    pub fn metres_per_degree(&self) -> Vec2 {
        let rad_per_deg = 1f64.to_radians();
        Vec2::new(
            self.m_per_rad_lon * rad_per_deg,
            self.m_per_rad_lat * rad_per_deg,
        )
    }

    /// East/north metres of `p` from the origin.
    pub fn to_local(&self, p: LatLon) -> Vec2 {
        let mut dlon = p.lon_deg - self.origin.lon_deg;
        if dlon > 180.0 {
            dlon -= 360.0;
        } else if dlon < -180.0 {
            dlon += 360.0;
        }
        Vec2::new(
            dlon.to_radians() * self.m_per_rad_lon,
            (p.lat_deg - self.origin.lat_deg).to_radians() * self.m_per_rad_lat,
        )
    }

    /// Latitude/longitude of the point `v` (east/north metres from the origin).
    pub fn to_latlon(&self, v: Vec2) -> LatLon {
        let mut lon = self.origin.lon_deg + (v.x / self.m_per_rad_lon).to_degrees();
        if lon > 180.0 {
            lon -= 360.0;
        } else if lon < -180.0 {
            lon += 360.0;
        }
        LatLon::new(
            self.origin.lat_deg + (v.y / self.m_per_rad_lat).to_degrees(),
            lon,
        )
    }

    /// The ring of east/north points `ring` as a lon/lat polygon through [`LocalFrame::to_latlon`],
    /// closed (its first point repeated at the end) as RFC 7946 requires.
    pub fn polygon(&self, ring: &[Vec2]) -> Polygon<f64> {
        let exterior: LineString<f64> = ring
            .iter()
            .map(|&v| {
                let p = self.to_latlon(v);
                Coord {
                    x: p.lon_deg,
                    y: p.lat_deg,
                }
            })
            .collect();
        Polygon::new(exterior, Vec::new())
    }
}

/// Great-circle distance in metres between two positions (haversine on the mean radius).
pub fn distance_m(a: LatLon, b: LatLon) -> f64 {
    const R: f64 = 6_371_008.8;
    let (p1, p2) = (a.lat_deg.to_radians(), b.lat_deg.to_radians());
    let dp = p2 - p1;
    let dl = (b.lon_deg - a.lon_deg).to_radians();
    let h = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * R * h.sqrt().asin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn egnx_runway_length_matches_ourairports() {
        // EGNX 09/27 thresholds (OurAirports); published length 2893 m (9491 ft).
        let f = LocalFrame::new(LatLon::new(52.830601, -1.349570));
        let v = f.to_local(LatLon::new(52.831402, -1.306670));
        assert!((v.norm() - 2893.0).abs() < 5.0, "{}", v.norm());
        let d = distance_m(
            LatLon::new(52.830601, -1.349570),
            LatLon::new(52.831402, -1.306670),
        );
        // The haversine sphere (mean radius 6371.0 km) is shorter east-west than the ellipsoid's
        // prime vertical there (N = 6391.7 km at 52.8° N): 0.33 % of 2893 m, about 9.4 m.
        let expected = v.norm() * 6_371_008.8 / 6_391_745.0;
        assert!((d - expected).abs() < 1.0, "{d} vs {expected}");
    }

    #[test]
    fn round_trip() {
        let f = LocalFrame::new(LatLon::new(36.6, -84.2));
        let p = f.to_latlon(Vec2::new(12_345.0, -6_789.0));
        let v = f.to_local(p);
        assert!((v.x - 12_345.0).abs() < 1e-6 && (v.y + 6_789.0).abs() < 1e-6);
    }

    #[test]
    fn metres_per_degree_are_the_frame_scales() {
        let f = LocalFrame::new(LatLon::new(36.6, -84.2));
        let k = f.metres_per_degree();
        let v = f.to_local(LatLon::new(36.6 + 0.01, -84.2 + 0.02));
        assert!((v.x - 0.02 * k.x).abs() < 1e-9 && (v.y - 0.01 * k.y).abs() < 1e-9);
    }

    #[test]
    fn polygon_is_the_closed_lon_lat_ring() {
        let f = LocalFrame::new(LatLon::new(52.0, -1.0));
        let ring = [
            Vec2::new(0.0, 1000.0),
            Vec2::new(1000.0, 0.0),
            Vec2::new(0.0, -1000.0),
        ];
        let coords: Vec<(f64, f64)> = f
            .polygon(&ring)
            .exterior()
            .points()
            .map(|p| p.x_y())
            .collect();
        assert_eq!(coords.len(), 4);
        assert_eq!(coords[0], coords[3]);
        for (c, v) in coords.iter().zip(ring) {
            let p = f.to_latlon(v);
            assert_eq!(*c, (p.lon_deg, p.lat_deg));
        }
        assert!(f.polygon(&[]).exterior().0.is_empty());
    }

    #[test]
    fn one_degree_of_latitude() {
        // Meridian arc of 1° at 45° latitude is 111 132 m (closed-form series).
        let f = LocalFrame::new(LatLon::new(45.0, 0.0));
        let v = f.to_local(LatLon::new(46.0, 0.0));
        assert!((v.y - 111_132.0).abs() < 60.0, "{}", v.y);
    }
}
