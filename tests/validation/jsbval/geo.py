"""Latitude/longitude to local east/north metres, exactly as `src/geodesy.rs` (method §0).

The frame is a local tangent plane at an origin with the WGS84 meridian radius (north) and
prime-vertical radius times cos(latitude) (east), so the harness and the CLI agree to the millimetre.
"""

import math

A_M = 6_378_137.0
E2 = 6.694_379_990_14e-3


class LocalFrame:
    """East/north metres around an origin (lat0_deg, lon0_deg), x east, y north."""

    def __init__(self, lat0_deg: float, lon0_deg: float):
        self.lat0_deg = lat0_deg
        self.lon0_deg = lon0_deg
        phi = math.radians(lat0_deg)
        w = math.sqrt(1.0 - E2 * math.sin(phi) ** 2)
        self.m_per_rad_lat = A_M * (1.0 - E2) / w**3
        self.m_per_rad_lon = A_M / w * math.cos(phi)

    def to_local(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(x east, y north) metres of a point from the origin."""
        dlon = lon_deg - self.lon0_deg
        if dlon > 180.0:
            dlon -= 360.0
        elif dlon < -180.0:
            dlon += 360.0
        return (
            math.radians(dlon) * self.m_per_rad_lon,
            math.radians(lat_deg - self.lat0_deg) * self.m_per_rad_lat,
        )

    def to_latlon(self, x_m: float, y_m: float) -> tuple[float, float]:
        """(lat, lon) degrees of the point x east, y north metres from the origin."""
        return (
            self.lat0_deg + math.degrees(y_m / self.m_per_rad_lat),
            self.lon0_deg + math.degrees(x_m / self.m_per_rad_lon),
        )
