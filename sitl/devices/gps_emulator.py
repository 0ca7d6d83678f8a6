"""A GPS for SITL at protocol level: NMEA 0183 GGA and RMC sentences (pynmea2) as UDP datagrams.

What a GPS receiver (or a gpsd / a GNSS bridge) writes: position in degrees and minutes, the fix
quality and HDOP; the autopilot's drivers.nmea reads it. The simulator decides when the
vehicle is at the surface and what the fix measures (sitl.plant.sensors' ``surfaced`` windows and
``gps_sigma_m``); underwater the GPS sends GGA with no fix, as a real one does.
"""

from __future__ import annotations

import socket

import pynmea2

UERE_M = 2.5  # HDOP x this = the fix's sigma the autopilot assumes (drivers.sensor_nav's gps_uere_m default)


def _dm(value: float, lat: bool) -> tuple[str, str]:
    hemi = ("N" if value >= 0 else "S") if lat else ("E" if value >= 0 else "W")
    a = abs(value)
    deg = int(a)
    minutes = (a - deg) * 60.0
    return (f"{deg:02d}{minutes:09.6f}" if lat else f"{deg:03d}{minutes:09.6f}"), hemi


def _hms(utc_s: float) -> str:
    s = utc_s % 86400.0
    return f"{int(s // 3600):02d}{int(s % 3600 // 60):02d}{s % 60:06.3f}"


def gga(utc_s: float, lat_deg: float | None, lon_deg: float | None, hdop: float, satellites: int = 10) -> str:
    """A GGA sentence; ``lat_deg`` None: no fix (quality 0, empty position)."""
    if lat_deg is None or lon_deg is None:
        fields = (_hms(utc_s), "", "", "", "", "0", "00", "99.99", "", "M", "", "M", "", "")
    else:
        la, ns = _dm(lat_deg, True)
        lo, ew = _dm(lon_deg, False)
        fields = (_hms(utc_s), la, ns, lo, ew, "1", f"{satellites:02d}", f"{hdop:.2f}", "0.0", "M", "0.0", "M", "", "")
    return str(pynmea2.GGA("GP", "GGA", fields))


class GpsEmulator:
    """Sends sentences to ``host:port`` over UDP (the autopilot's ``navigation.gps.link: udp:...``)."""

    def __init__(self, host: str, port: int):
        self.addr = (host, port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sent = 0

    def send(self, sentence: str) -> None:
        try:
            self.sock.sendto((sentence + "\r\n").encode(), self.addr)
            self.sent += 1
        except OSError:
            pass  # nobody listening yet: a GPS does not care either

    def close(self) -> None:
        self.sock.close()
