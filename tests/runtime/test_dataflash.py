"""The control log as a DataFlash log, read back by pymavlink's DFReader (what MAVExplorer and
MAVProxy's log tools run on): every field of the tick record, its unit, the parameters, the
mode changes with ArduPilot's ModeNum and ModeReason, the events with ArduPilot's LogEvent ids."""

from __future__ import annotations

import math
import struct
from dataclasses import fields

import pytest
from pymavlink import DFReader

from autopilot.config import PARAMS, Params
from autopilot.core.vehicle.events import Cause, Event, Kind
from autopilot.core.vehicle.failsafes import Failsafe
from autopilot.core.vehicle.modes import Mode
from autopilot.core.vehicle.record import _UNIT_OF, COLUMNS, TickRecord
from autopilot.runtime import dataflash
from autopilot.runtime.dataflash import DataFlashLog


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def distinct_record(k: int) -> TickRecord:
    """A record whose every field differs from every other's and from the next record's."""
    rec = TickRecord(100.0 + 0.02 * k)
    for i, f in enumerate(fields(TickRecord)[1:], start=1):
        if f.type == "float":
            setattr(rec, f.name, math.nan if (i + k) % 11 == 0 else (-1) ** i * (i + 0.37 * k + 0.001))
        elif f.type == "int":
            setattr(rec, f.name, (-1 if f.name == "wp_index" and k == 0 else i * 7 + k))
    rec.mode = ("HOLD", "AUTO", "GUIDED")[k % 3]
    return rec


def read_all(path):
    r = DFReader.DFReader_binary(str(path))
    out = []
    while (m := r.recv_msg()) is not None:
        out.append((m, r.flightmode))
    return r, out


def test_every_field_unit_parameter_mode_and_event_reads_back(tmp_path):
    params = Params().replace(LOS_DELTA=4.5, PILOT_CTRL="pid")
    log = DataFlashLog(tmp_path, 1 << 20, 5, lambda: (params, int(Mode.HOLD)), clock=lambda: 99.5)
    log.event(99.9, Event(Kind.MODE, False, Mode.HOLD))  # disarmed, no file yet: not logged
    log.event(100.0, Event(Kind.ARMED, True, Mode.HOLD))
    records = [distinct_record(k) for k in range(6)]
    for rec in records[:3]:
        log.write(rec)
    log.event(100.05, Event(Kind.MODE, True, Mode.AUTO))
    log.param(100.05, "WP_RADIUS", 3.0)
    for rec in records[3:]:
        log.write(rec)
    log.event(100.2, Event(Kind.MODE, True, Mode.HOLD, failsafe=Failsafe.BATTERY_LOW))
    log.event(100.3, Event(Kind.DISARMED, False, Mode.HOLD, Cause.COMMAND))
    log.close()
    (path,) = tmp_path.glob("control_*.bin")
    r, msgs = read_all(path)

    # every field of every record, in float32 where it is a float, exact otherwise
    ticks = {}
    for m, _ in msgs:
        if m.get_type().startswith("TK"):
            ticks.setdefault(m.TimeUS, {}).update({c: getattr(m, c) for c in m.get_fieldnames() if c != "TimeUS"})
    assert sorted(ticks) == [round(rec.t * 1e6) for rec in records]
    for rec in records:
        got = ticks[round(rec.t * 1e6)]
        assert sorted(got) == sorted(COLUMNS[1:])
        for f in fields(TickRecord)[1:]:
            want, have = getattr(rec, f.name), got[f.name]
            if f.type == "float" and math.isnan(want):
                assert math.isnan(have), f.name
            else:
                assert have == (f32(want) if f.type == "float" else want), f.name

    # units as FMTU/UNIT/MULT give them
    unit = {c: r.formats[r.name_to_id[fmt.name]].get_unit(c) for fmt, cols in dataflash.TICK for c in cols}
    assert (unit["xtrack"], unit["psi"], unit["r"], unit["eso_hdg_z3"]) == ("m", "rad", "rad/s", "rad/s/s")
    assert (unit["tau_r"], unit["tau_u"], unit["rpm_port"], unit["loop_late_ms"]) == ("N.m", "N", "rpm", "ms")
    assert unit["mode"] == unit["overruns"] == ""
    assert r.formats[r.name_to_id["TK1"]].get_unit("TimeUS") == "µs"

    # the parameters at the start, and a set as it happened
    parms = [m for m, _ in msgs if m.get_type() == "PARM"]
    first = {m.Name: (m.Value, m.Default) for m in parms[: len(PARAMS)]}
    assert first == {s.name: (f32(params[s.name]), f32(s.default)) for s in PARAMS}
    assert (parms[-1].Name, parms[-1].Value) == ("WP_RADIUS", 3.0) and len(parms) == len(PARAMS) + 1

    # modes by ArduPilot Rover's numbers and names, with ArduPilot's reasons
    modes = [(m.ModeNum, m.Rsn, fm) for m, fm in msgs if m.get_type() == "MODE"]
    assert modes == [(4, 0, "HOLD"), (10, 2, "AUTO"), (4, 4, "HOLD")]  # start; GCS_COMMAND; BATTERY_FAILSAFE
    assert [m.Id for m, _ in msgs if m.get_type() == "EV"] == [10, 11]  # ARMED, DISARMED
    texts = [m.Message for m, _ in msgs if m.get_type() == "MSG"]
    assert texts == [
        dataflash.SOFTWARE,
        "Armed in HOLD",
        "Mode AUTO",
        "Mode HOLD: battery low failsafe",
        "Disarmed: by command",
    ]


def test_each_rotated_file_opens_with_its_formats_and_parameters(tmp_path):
    mode = [int(Mode.AUTO)]
    log = DataFlashLog(tmp_path, 2000, 100, lambda: (Params(), mode[0]), clock=lambda: 1.0)
    for k in range(40):
        mode[0] = int(Mode.AUTO if k < 20 else Mode.LOITER)
        log.write(distinct_record(k))
    log.close()
    files = sorted(tmp_path.glob("control_*.bin"))
    assert len(files) > 2
    seen = 0
    for path in files:
        r, msgs = read_all(path)
        assert len([m for m, _ in msgs if m.get_type() == "PARM"]) == len(PARAMS)
        assert [m.get_type() for m, _ in msgs].count("MODE") == 1  # the mode when it opened
        seen += len({m.TimeUS for m, _ in msgs if m.get_type() == dataflash.TICK[-1][0].name})
    assert seen == 40
    assert read_all(files[-1])[1][-1][1] == "LOITER"  # the mode the vehicle was in when the file opened


def test_the_tick_formats_fit_dataflash_and_every_unit_names_a_column():
    assert {c for cs in _UNIT_OF.values() for c in cs} <= set(COLUMNS)
    cols = [c for _, cs in dataflash.TICK for c in cs]
    assert cols == list(COLUMNS[1:])  # every field once, in the record's order
    for fmt in dataflash.FORMATS:
        assert len(fmt.chars) <= 16 and len(",".join(fmt.columns)) <= 64 and len(fmt.name) <= 4
    assert len({f.type for f in dataflash.FORMATS}) == len(dataflash.FORMATS)


@pytest.mark.parametrize(
    "failsafe,reason", [(Failsafe.GCS, 5), (Failsafe.NAV, 6), (Failsafe.FENCE, 10), (Failsafe.ESC, 25)]
)
def test_mode_reasons_are_ardupilots(failsafe, reason):
    assert Event(Kind.MODE, True, Mode.HOLD, failsafe=failsafe).mode_reason == reason
    assert Event(Kind.MODE, True, Mode.HOLD, Cause.MISSION_COMPLETE).mode_reason == 8


def test_a_value_of_another_type_is_written_as_its_field_s_type(tmp_path):
    """A count that arrives as a float, a flag as a bool, a NaN count: the row is written, not
    lost, and the control loop never sees a struct error."""
    rec = distinct_record(1)
    rec.overruns, rec.armed, rec.fixes = 3.0, True, math.nan
    log = DataFlashLog(tmp_path, 1 << 20, 5, lambda: (Params(), 10), clock=lambda: 0.0)
    log.write(rec)
    log.close()
    got = {}
    for m, _ in read_all(next(tmp_path.glob("*.bin")))[1]:
        if m.get_type().startswith("TK"):
            got.update({c: getattr(m, c) for c in m.get_fieldnames()})
    assert (got["overruns"], got["armed"], got["fixes"]) == (3, 1, 0)
