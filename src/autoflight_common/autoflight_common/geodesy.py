"""Local NED <-> WGS84 geodetic conversion about an origin (pymap3d)."""
import pymap3d


class LocalFrame:
    """A local tangent-plane NED frame at a geodetic origin (lat/lon in degrees, alt in m MSL)."""

    def __init__(self, lat_deg, lon_deg, alt_m):
        self.lat_deg = float(lat_deg)
        self.lon_deg = float(lon_deg)
        self.alt_m = float(alt_m)

    def to_geodetic(self, north_m, east_m, down_m):
        """(lat_deg, lon_deg, alt_m) of a NED point."""
        return pymap3d.ned2geodetic(north_m, east_m, down_m,
                                    self.lat_deg, self.lon_deg, self.alt_m)

    def to_ned(self, lat_deg, lon_deg, alt_m):
        """(north_m, east_m, down_m) of a geodetic point."""
        return pymap3d.geodetic2ned(lat_deg, lon_deg, alt_m,
                                    self.lat_deg, self.lon_deg, self.alt_m)

    def horizontal_to_geodetic(self, north_m, east_m, alt_m=0.0, iterations=5):
        """(lat_deg, lon_deg) whose horizontal NED position at altitude ``alt_m`` (the down
        component discarded) is (north_m, east_m): the inverse of a flight plan's lat/lon
        waypoints (``to_ned(lat, lon, alt_m)[:2]``), by fixed-point iteration (sub-micrometre
        within 1000 km)."""
        n, e = float(north_m), float(east_m)
        tn, te = n, e
        for _ in range(iterations):
            lat, lon, _ = self.to_geodetic(tn, te, 0.0)
            n1, e1, _ = self.to_ned(lat, lon, alt_m)
            tn, te = tn + (n - n1), te + (e - e1)
        lat, lon, _ = self.to_geodetic(tn, te, 0.0)
        return float(lat), float(lon)
