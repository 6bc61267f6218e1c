//! The one place where latitude/longitude meets local metres: a local tangent plane (east/north)
//! around an origin, on the WGS84 ellipsoid's local radii. Every shell converts through here.
//!
//! Accuracy: the scale factors are exact at the origin; at 50 km from it the distortion is below
//! 0.05 %, far inside any glide margin.
//!
//! At the edges (catalogue queries, site lengths, reported distances) distances are the WGS84
//! ellipsoidal geodesic (Karney 2013, `geo::Geodesic`); inner loops never call it: they work in
//! a [`LocalFrame`].

use geo::{Coord, Distance, Geodesic, LineString, Point, Polygon};

use crate::flight::Vec2;

/// WGS84 semi-major axis (m).
const A: f64 = 6_378_137.0;
/// WGS84 first eccentricity squared.
const E2: f64 = 6.694_379_990_14e-3;

/// The smallest radius of curvature of the WGS84 ellipsoid, the meridian radius at the equator
/// a(1 − e²) (m). Along a curve the surface normal turns at most at the largest principal
/// curvature, 1/this, so a geodesic of length s has s ≥ this × the angle between its end normals.
pub const MIN_RADIUS_OF_CURVATURE_M: f64 = A * (1.0 - E2);

/// The largest radius of curvature of the WGS84 ellipsoid, at the poles: a/√(1 − e²) (m). The
/// curve whose normals sweep the great circle between two end normals has its length at most
/// this × their angle (its radii of curvature are at most this), so a geodesic, no longer than
/// that curve, has s ≤ this × the angle between its end normals.
pub const MAX_RADIUS_OF_CURVATURE_M: f64 = 6_399_593.625_758_489;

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

/// `p` as a geo point: x longitude, y latitude.
fn point(p: LatLon) -> Point<f64> {
    Point::new(p.lon_deg, p.lat_deg)
}

/// Geodesic distance in metres between two positions on the WGS84 ellipsoid (Karney 2013).
pub fn distance_m(a: LatLon, b: LatLon) -> f64 {
    Geodesic.distance(point(a), point(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn egnx_runway_length_matches_ourairports() {
        // EGNX 09/27 thresholds (OurAirports); published length 2893 m (9491 ft).
        let (a, b) = (
            LatLon::new(52.830601, -1.349570),
            LatLon::new(52.831402, -1.306670),
        );
        let v = LocalFrame::new(a).to_local(b);
        assert!((v.norm() - 2893.0).abs() < 5.0, "{}", v.norm());
        // GeographicLib 2.1 (Python, Karney's own code): Inverse(52.830601, -1.34957, 52.831402,
        // -1.30667) gives s12 = 2892.7942 m; the tangent plane agrees to centimetres at 3 km.
        let d = distance_m(a, b);
        assert!((d - 2892.7942).abs() < 1e-3, "{d}");
        assert!((d - v.norm()).abs() < 0.05, "{d} vs {}", v.norm());
    }

    #[test]
    fn geodesics_match_geographiclib_test_data() {
        // The first case of GeographicLib's geodesic test set (test_geodesic.py, WGS84):
        // lat1, lon1 = 35.60777, -139.44815; lat2, lon2 = -11.17491, -69.95921;
        // s12 = 8935244.5604818305 m.
        let a = LatLon::new(35.60777, -139.44815);
        let b = LatLon::new(-11.17491, -69.95921);
        let d = distance_m(a, b);
        assert!((d - 8_935_244.560_481_83).abs() < 1e-6, "{d}");
    }

    #[test]
    fn the_mean_radius_sphere_is_short_east_west() {
        // Along a parallel the ellipsoid's scale is the prime-vertical radius N = a/√(1 − e² sin²φ)
        // (6391.7 km at 52.83° N); the haversine of the mean radius R = 6371.0088 km is R/N of it,
        // 0.32 % short: over 10 km east-west at 52.83° N, 32 m.
        let a = LatLon::new(52.83, -1.1);
        let b = LocalFrame::new(a).to_latlon(Vec2::new(10_000.0, 0.0));
        let (p1, dl) = (a.lat_deg.to_radians(), (b.lon_deg - a.lon_deg).to_radians());
        let h = p1.cos().powi(2) * (dl / 2.0).sin().powi(2);
        let haversine = 2.0 * 6_371_008.8 * h.sqrt().asin();
        let n = A / (1.0 - E2 * p1.sin().powi(2)).sqrt();
        let geodesic = distance_m(a, b);
        assert!((geodesic - 10_000.0).abs() < 0.01, "{geodesic}");
        assert!((haversine / geodesic - 6_371_008.8 / n).abs() < 1e-6);
        assert!(
            (geodesic - haversine - 32.4).abs() < 0.1,
            "{}",
            geodesic - haversine
        );
    }

    #[test]
    fn no_geodesic_is_shorter_than_the_normal_angle_bound() {
        // Equator north-south (the tightest case, curvature 1/MIN_RADIUS) and a high-latitude
        // east-west pair: MIN_RADIUS_OF_CURVATURE_M × the angle between the end normals ≤ s ≤
        // MAX_RADIUS_OF_CURVATURE_M × that angle.
        for (a, b) in [
            (LatLon::new(0.0, 10.0), LatLon::new(0.5, 10.0)),
            (LatLon::new(70.0, 10.0), LatLon::new(70.0, 12.0)),
            (LatLon::new(-30.0, 179.5), LatLon::new(-29.0, -179.5)),
            (LatLon::new(89.0, 0.0), LatLon::new(89.0, 180.0)),
            (LatLon::new(45.0, -3.0), LatLon::new(47.0, 4.0)),
        ] {
            let n = |p: LatLon| {
                let (la, lo) = (p.lat_deg.to_radians(), p.lon_deg.to_radians());
                [la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin()]
            };
            let (na, nb) = (n(a), n(b));
            let angle = (na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2])
                .clamp(-1.0, 1.0)
                .acos();
            let s = distance_m(a, b);
            assert!(s >= MIN_RADIUS_OF_CURVATURE_M * angle, "{a:?} {b:?}: {s}");
            assert!(s <= MAX_RADIUS_OF_CURVATURE_M * angle, "{a:?} {b:?}: {s}");
        }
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
