"""Latitude/longitude <-> local north-east (m) around a home point. Pure.

A local tangent plane with the WGS-84 radii of curvature at home (meridian radius for north,
prime-vertical radius times cos(lat) for east): error below 1 mm per 100 m within a few km of
home, which is the scale of a small vehicle's mission.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

_A = 6378137.0  # WGS-84 semi-major axis (m)
_E2 = 6.69437999014e-3  # first eccentricity squared


@dataclass(frozen=True)
class Home:
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def radii(self) -> tuple[float, float]:
        """(metres per radian north, metres per radian east) at home."""
        phi = math.radians(self.lat_deg)
        s = 1.0 - _E2 * math.sin(phi) ** 2
        r_meridian = _A * (1.0 - _E2) / s**1.5
        r_normal = _A / math.sqrt(s)
        return r_meridian, r_normal * math.cos(phi)

    def to_ne(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        rn, re = self.radii()
        dlon = math.remainder(lon_deg - self.lon_deg, 360.0)
        return math.radians(lat_deg - self.lat_deg) * rn, math.radians(dlon) * re

    def to_latlon(self, north_m: float, east_m: float) -> tuple[float, float]:
        rn, re = self.radii()
        lon = self.lon_deg + math.degrees(east_m / re)
        return self.lat_deg + math.degrees(north_m / rn), math.remainder(lon, 360.0)


# the shipped default home (Oslofjord, open water); SITL's --home and DO_SET_HOME replace it
DEFAULT_HOME = Home(59.8800, 10.6500, 0.0)
