"""``uuv-autopilot --check``: every configured device opened, listened to, and judged, before a mission.

The application runs as it does on the vehicle, disarmed (zero RPM to the ESCs every tick, no
arming, nothing else commanded), for the seconds asked; then one row a device: its link, what
arrived in that window (message kinds, rates, last values, the clock's offset), the verdict,
and for what failed the fix to try. The pre-arm checks' verdict closes the table, and the exit
status is 1 when the vehicle would refuse to arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Row:
    device: str
    link: str
    arrived: str  # what came in the window
    ok: bool
    fix: str = ""  # what to try, when not ok


def _rate(n: int, window_s: float) -> str:
    return f"{n / window_s:.1f} Hz" if window_s > 0 else f"{n}"


# what an OS or driver error usually means, and what to try (the first match of the reason)
HINTS = (
    ("No route to host", "no route to the address: give this computer an address on the device's subnet (ip addr)"),
    ("Network is unreachable", "no network to the address: is the interface up, on the device's subnet?"),
    ("Connection refused", "the address answers but nothing listens on that port: check the port in the config"),
    ("timed out", "nothing answers at the address: check the device's IP address and power"),
    (
        "Permission denied",
        "add the service user to the dialout group (sudo usermod -aG dialout uuv), then log in again",
    ),
    ("No such file", "no such serial device: ls /dev/serial/by-id and use that path"),
    ("404", "the host answers but not with the device's API: check the URL (http://HOST of the topside)"),
    ("no answer within", "the host accepts the connection but does not answer: check the URL and the topside's state"),
)


def hint(reason: str) -> str:
    return next((fix for needle, fix in HINTS if needle in reason), "")


class BringUp:
    """The counts at the start of the window, and the rows at its end (``rows(app)``)."""

    def __init__(self, app):
        self.t0 = app.clock.now()
        self.frames0 = dict(getattr(app.thrusters, "frames", {}))
        self.kinds0 = dict(app.nav.kinds)
        self.counters0 = dict(getattr(app.nav.source, "counters", {}))
        self.ahrs0 = dict(app.nav.source.ahrs.counters) if hasattr(app.nav.source, "ahrs") else {}

    def rows(self, app) -> list[Row]:
        now = app.clock.now()
        window = now - self.t0
        return [
            *self._escs(app, now, window),
            *self._navigation(app, now, window),
            *self._depth(app, now, window),
            *self._clock(app),
            *self._battery(app),
            self._logging(app),
        ]

    def _delta(self, counts: dict, start: dict, key) -> int:
        return counts.get(key, 0) - start.get(key, 0)

    def _escs(self, app, now: float, window: float) -> list[Row]:
        th = app.thrusters
        codec = getattr(th, "codec", None)
        if codec is None:
            return []
        frames, out = getattr(th, "frames", {}), []
        link = f"CAN {app.cfg.can_interface}:{app.cfg.can_channel}"
        timeout = app.pilot.params["FS_ESC_TOUT"]
        for name, ch in codec.channels.items():
            n_st = self._delta(frames, self.frames0, (name, "status"))
            n_v = self._delta(frames, self.frames0, (name, "voltage_v"))
            n_i = self._delta(frames, self.frames0, (name, "current_a"))
            st = th.last_status.get(name)
            volts = th.power.get((name, "voltage_v"), (math.nan, 0.0))[0]
            arrived = f"status {_rate(n_st, window)}, voltage {_rate(n_v, window)}, current {_rate(n_i, window)}"
            arrived += f"; {st.rpm:.0f} rpm" if st is not None else ""
            arrived += f", {volts:.2f} V" if math.isfinite(volts) else ""
            fresh = now - th.last_seen.get(name, -math.inf) <= timeout
            if not fresh:
                fix = (
                    f"ESC {name} (node {ch.node}) sends no status: check its CAN ID is {ch.node} (VESC Tool), its "
                    f"wiring and termination, the bus's bitrate; `candump {app.cfg.can_channel}` shows what arrives"
                )
            elif n_st < window / timeout:
                fix = f"status every {window / max(n_st, 1):.2f} s, FS_ESC_TOUT is {timeout:g} s: send it at 50 Hz"
            elif app.battery_monitored and n_v == 0:
                fix = (
                    "no supply voltage frame (VESC STATUS_5): set 'CAN Status Message Mode' to "
                    "CAN_STATUS_1_2_3_4_5, or can.power.battery: false if this ESC cannot report it"
                )
            else:
                fix = ""
            out.append(Row(f"ESC {name} (node {ch.node})", link, arrived, not fix, fix))
        return out

    def _navigation(self, app, now: float, window: float) -> list[Row]:
        cfg, nav = app.cfg, app.nav
        kinds = {k: self._delta(nav.kinds, self.kinds0, k) for k in ("ODOMETRY", "ATTITUDE", "ATTITUDE_QUATERNION")}
        sample = nav.latest(now)
        if cfg.nav_source != "sensors":
            arrived = f"ODOMETRY {_rate(kinds['ODOMETRY'], window)}, ATTITUDE {_rate(kinds['ATTITUDE'], window)}"
            fix = (
                ""
                if sample.fresh
                else f"no fresh ODOMETRY on {cfg.nav}: is the INS bridge sending to this address and port?"
            )
            stray = self._delta(nav.source.counters, self.counters0, "other_sender")
            if stray:
                last = max(nav.source.senders.values(), key=lambda s: s.refused).last_refusal
                fix = f"{stray} messages from another sender ({last}): what else sends to this port?"
            return [Row("Navigation (ODOMETRY)", cfg.nav, arrived, sample.fresh and not stray, fix)]
        att = kinds["ATTITUDE"] + kinds["ATTITUDE_QUATERNION"]
        ahrs = nav.source.ahrs
        stray = self._delta(ahrs.counters, self.ahrs0, "other_system")
        fix = "" if att else f"no ATTITUDE on {cfg.nav}: the flight controller's stream to this port (its SRn rates)"
        if stray:
            fix = f"{stray} from another sender ({ahrs.last_error}): navigation.ahrs.sysid names the flight controller"
        rows = [Row("AHRS", cfg.nav, f"ATTITUDE {_rate(att, window)}", att > 0 and not stray, fix)]
        c, c0 = nav.source.counters, self.counters0
        used, refused = c["dvl_used"] - c0.get("dvl_used", 0), c["dvl_refused"] - c0.get("dvl_refused", 0)
        alt = nav.altitude(now, math.inf)
        n = {k: c[k] - c0.get(k, 0) for k in ("fixes", "no_fix", "acoustic", "acoustic_refused")}
        topside = nav.source.ugps.last_refusal if nav.source.ugps is not None else ""
        lock = 100.0 * used / max(used + refused, 1)
        details = {
            "DVL": f"velocity {_rate(used + refused, window)}, bottom lock {lock:.0f} %"
            + (f", altitude {alt:.1f} m" if math.isfinite(alt) else ""),
            "GPS 1": f"fixes {_rate(n['fixes'], window)}, without fix {n['no_fix']}",
            "Underwater GPS": f"fixes {n['acoustic']} taken, {n['acoustic_refused']} refused"
            + (f"; the topside's last refused: {topside}" if topside else ""),
            "USBL": f"fixes {n['acoustic']}",
        }
        links = {
            "DVL": f"tcp:{cfg.sensors.dvl_host}:{cfg.sensors.dvl_port}",
            "GPS 1": cfg.sensors.gps_link or "",
            "Underwater GPS": cfg.sensors.ugps_url or "",
            "USBL": cfg.sensors.usbl_link or "",
        }
        for d in nav.source.devices(now):
            fix = "" if d.healthy else (d.why + (f"; {hint(d.why)}" if hint(d.why) else ""))
            if d.name == "DVL" and d.healthy and used == 0:
                fix = "no bottom lock: out of the water this is expected; in it, check the altitude is in range"
            rows.append(Row(d.name, links.get(d.name, ""), details.get(d.name, ""), d.healthy, fix))
        return rows

    def _depth(self, app, now: float, window: float) -> list[Row]:
        d = app.nav.depth
        if d.settings.source == "none":
            return []
        st = d.state(now)
        kind = f"SCALED_PRESSURE{d.settings.instance}" if d.settings.source == "mavlink" else "Bar30"
        if d.settings.source == "mavlink" and not d.heard:  # listened for, not required (the pre-arm checks' rule)
            return [Row("Depth sensor", app.cfg.nav, f"no {kind}: needed by depth missions and ALT_HOLD only", True)]
        n = self._delta(app.nav.kinds, self.kinds0, kind) if d.settings.source == "mavlink" else None
        link = app.cfg.nav if d.settings.source == "mavlink" else f"I2C bus {d.settings.i2c_bus}"
        arrived = (f"{kind} {_rate(n, window)}" if n is not None else kind) + (
            f", {st.depth_m:.2f} m" if math.isfinite(st.depth_m) else ""
        )
        fix = ""
        if not st.fresh:
            fix = st.why_not
            if st.why_not == "no pressure received" and n is not None:
                fix = f"no {kind} on {link}: ArduSub sends its Bar30 there; or navigation.depth.source: bar30 or none"
        return [Row("Depth sensor", link, arrived, st.fresh, fix)]

    def _clock(self, app) -> list[Row]:
        clock = app.nav.nav_clock
        if clock.mode != "timesync":
            return []
        peers = [(k, p) for k, p in clock.peers.items() if p.converged]
        arrived = "; ".join(
            f"system {k[0]} component {k[1]}: offset {p.offset_at(app.clock.now()) * 1e3:+.1f} ms, "
            f"rtt {p.last_rtt_s * 1e3:.1f} ms"
            for k, p in peers
        )
        fix = "" if peers else "no TIMESYNC answer on the nav link: navigation.time synced (NTP/PTP) or jitter"
        return [Row("Clock (TIMESYNC)", app.cfg.nav, arrived or "no answer", bool(peers), fix)]

    def _battery(self, app) -> list[Row]:
        if not app.battery_monitored:
            return []
        b = app.vehicle.battery.state
        arrived = (
            "nothing"
            if b.voltage_v is None
            else f"{b.voltage_v:.2f} V" + (f", {b.current_a:.2f} A" if b.current_a is not None else ", no current")
        )
        why = app.vehicle.health.battery
        fix = why or ""
        if why == "Battery 1 unhealthy":
            fix = (
                "no supply voltage from any ESC: enable their STATUS_5 (see the ESC rows), or can.power.battery: false"
            )
        return [Row("Battery (the ESCs' supply)", "CAN", arrived, why is None, fix)]

    def _logging(self, app) -> Row:
        why = app.control_log.problem()
        return Row("Logging", str(app.cfg.log_dir), "writable" if not why else why, not why, why)


def table(rows: list[Row], failures) -> str:
    """The rows as a fixed-width table, then the pre-arm verdict."""
    heads = ("device", "link", "arrived", "verdict")
    cells = [(r.device, r.link, r.arrived, "ok" if r.ok else "FAIL") for r in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h) for i, h in enumerate(heads)]
    line = lambda c: "  ".join(x.ljust(w) for x, w in zip(c, widths)).rstrip()  # noqa: E731
    out = [line(heads), line(["-" * w for w in widths]), *(line(c) for c in cells)]
    fixes = [f"  {r.device}: {r.fix}" for r in rows if r.fix]
    if fixes:
        out += ["", "to fix:", *fixes]
    if failures:
        out += ["", "the vehicle would refuse to arm:", *(f"  PreArm: {f.reason}" for f in failures)]
    else:
        out += ["", "every pre-arm check passes: the vehicle would arm"]
    return "\n".join(out)
