"""The battery (core.vehicle.battery, its failsafes, its telemetry, the VESC frames it comes in, SITL's
pack): checked against hand arithmetic, the VESC firmware's frame layout and the MAVLink spec."""

import math

import can
import pytest

from autopilot.config import Params
from autopilot.core.vehicle.battery import BatteryLevel, BatteryMonitor
from autopilot.core.vehicle.events import Kind
from autopilot.core.vehicle.failsafes import Failsafe, FailsafeInputs, Failsafes, FailsafeSettings
from autopilot.core.vehicle.modes import Mode
from autopilot.core.vehicle.vehicle_state import VehicleState
from autopilot.protocol.common import MAV
from autopilot.protocol.telemetry import Snapshot, Telemetry
from drivers.can_codec import CanProtocol, ThrusterCodec
from drivers.can_thrusters import CanThrusterDriver
from sitl.plant.battery import Pack, PackSpec

P = Params()


def test_consumed_charge_is_the_integral_of_the_current_and_remaining_follows_the_capacity():
    m = BatteryMonitor(P.replace(BATT_CAPACITY=2000.0))
    m.update(0.0, 15.0, 10.0)
    for k in range(1, 361):
        st = m.update(float(k), 15.0, 10.0)  # 10 A for 360 s = 1 Ah
    assert st.consumed_mah == pytest.approx(1000.0) and st.remaining_pct == pytest.approx(50.0)
    assert st.level is BatteryLevel.OK
    assert BatteryMonitor(P.replace(BATT_CAPACITY=0.0)).update(0.0, 15.0, 1.0).remaining_pct is None


def test_a_voltage_sag_shorter_than_the_timer_is_not_a_low_battery_a_longer_one_is_and_it_stays():
    m = BatteryMonitor(P)  # low 14.0 V, critical 13.2 V, timer 10 s
    t = 0.0
    for _ in range(9):
        t += 1.0
        assert m.update(t, 13.9, 20.0).level is BatteryLevel.OK  # 9 s under load
    m.update(t + 1.0, 14.5, 1.0)  # recovers: the timer starts again
    for k in range(11):
        st = m.update(t + 2.0 + k, 13.9, 20.0)
    assert st.level is BatteryLevel.LOW
    assert m.update(t + 20.0, 15.0, 0.0).level is BatteryLevel.LOW  # latched, as ArduPilot's failsafe
    for k in range(11):
        st = m.update(t + 30.0 + k, 13.0, 5.0)
    assert st.level is BatteryLevel.CRITICAL


def test_remaining_charge_thresholds_and_silence():
    m = BatteryMonitor(
        P.replace(BATT_CAPACITY=1000.0, BATT_LOW_MAH=300.0, BATT_CRT_MAH=100.0, BATT_LOW_VOLT=0.0, BATT_CRT_VOLT=0.0)
    )
    m.update(0.0, 15.0, 36.0)
    assert m.update(72.0, 15.0, 36.0).level is BatteryLevel.LOW  # 36 A x 72 s = 720 mAh used, 280 left
    before = m.consumed_mah
    assert m.update(100.0, None, None).voltage_v is None  # the ESCs went quiet: nothing integrated over it
    assert m.update(200.0, 15.0, 36.0).consumed_mah == before
    assert m.update(220.0, 15.0, 36.0).level is BatteryLevel.CRITICAL  # 200 more: 80 left


@pytest.mark.parametrize(
    "low_act,crt_act,level,mode",
    [
        ("none", "hold", BatteryLevel.LOW, Mode.AUTO),
        ("rtl", "hold", BatteryLevel.LOW, Mode.RTL),
        ("none", "hold", BatteryLevel.CRITICAL, Mode.HOLD),
        ("hold", "none", BatteryLevel.LOW, Mode.HOLD),
    ],
)
def test_battery_failsafe_actions(low_act, crt_act, level, mode):
    v = VehicleState(Mode.AUTO)
    v.armed = True
    s = FailsafeSettings(battery_low_action=low_act, battery_critical_action=crt_act)
    fs = Failsafes()
    battery = {Failsafe.BATTERY_LOW, Failsafe.BATTERY_CRITICAL}
    tr = fs.evaluate(v, FailsafeInputs(True, True, home_set=True, battery=level), s)
    assert v.mode is mode
    assert any(e.kind is Kind.FAILSAFE and e.failsafe in battery for e in tr)
    assert not any(
        e.kind is Kind.FAILSAFE and e.failsafe in battery
        for e in fs.evaluate(v, FailsafeInputs(True, True, home_set=True, battery=level), s)
    )  # reported once


def test_sys_status_and_battery_status_carry_it_with_the_specs_unknown_values():
    tel = Telemetry()
    s = Snapshot()
    (st,) = tel.build(MAV.MAVLINK_MSG_ID_SYS_STATUS, s)
    assert (st.voltage_battery, st.current_battery, st.battery_remaining) == (0xFFFF, -1, -1)
    assert not st.onboard_control_sensors_present & MAV.MAV_SYS_STATUS_SENSOR_BATTERY
    assert tel.build(MAV.MAVLINK_MSG_ID_BATTERY_STATUS, s) == []
    m = BatteryMonitor(P.replace(BATT_CAPACITY=1000.0))
    m.update(0.0, 14.83, 2.5)
    s.battery = m.update(36.0, 14.83, 2.5)  # 25 mAh
    (st,) = tel.build(MAV.MAVLINK_MSG_ID_SYS_STATUS, s)
    assert (st.voltage_battery, st.current_battery, st.battery_remaining) == (14830, 250, 98)
    assert st.onboard_control_sensors_health & MAV.MAV_SYS_STATUS_SENSOR_BATTERY
    (bs,) = tel.build(MAV.MAVLINK_MSG_ID_BATTERY_STATUS, s)
    assert bs.voltages[0] == 14830 and bs.voltages[1] == 0xFFFF and bs.current_consumed == 25
    assert bs.charge_state == MAV.MAV_BATTERY_CHARGE_STATE_OK
    bs.pack(MAV.MAVLink(None, 1, 1))


def test_the_vesc_supply_frames_decode_as_the_firmware_lays_them_out():
    """CAN_PACKET_STATUS_5 (27): tachometer int32, then v_in x10 int16; STATUS_4 (16): temp_fet,
    temp_motor, current_in x10, pid_pos x50, all big-endian (bldc comm_can.c)."""
    c = ThrusterCodec()
    v = c.decode_power((27 << 8) | 1, bytes([0x00, 0x00, 0x00, 0x2A, 0x01, 0xF4, 0x00, 0x00]))
    assert (v.name, v.voltage_v, v.current_a) == ("port", 50.0, None)
    i = c.decode_power((16 << 8) | 2, bytes([0xFF, 0xC9, 0xF5, 0x56, 0xFF, 0x38, 0xFF, 0xFF]))
    assert (i.name, i.current_a) == ("stbd", pytest.approx(-20.0))
    assert c.decode_power((27 << 8) | 9, bytes(8)) is None  # not our ESC
    quiet = ThrusterCodec(CanProtocol(voltage_message="", input_current_message="", battery_monitor=False))
    assert quiet.decode_power((27 << 8) | 1, bytes(8)) is None  # an ESC protocol without them


def test_the_driver_reports_the_pack_from_both_escs():
    bus_a = can.Bus(interface="virtual", channel="batt-test", receive_own_messages=False)
    bus_b = can.Bus(interface="virtual", channel="batt-test")
    try:
        codec = ThrusterCodec()
        now = [0.0]
        drv = CanThrusterDriver(codec, "virtual", "batt-test", lambda: now[0], 0.5, bus=bus_a)
        for name, volts, amps in (("port", 14.8, 3.0), ("stbd", 14.6, 2.0)):
            for arb, data, ext in codec.encode_power(name, volts, amps):
                bus_b.send(can.Message(arbitration_id=arb, data=data, is_extended_id=ext))
        h = drv.health(0.1)
        assert h.voltage_v == pytest.approx(14.7) and h.current_a == pytest.approx(5.0)
        now[0] = 1.0
        assert drv.health(1.0).voltage_v is None  # older than the status timeout
    finally:
        bus_a.shutdown()
        bus_b.shutdown()


def test_sitls_pack_sags_with_current_and_falls_with_discharge():
    pack = Pack(PackSpec(cells=4, capacity_ah=1.0, soc=1.0, r_internal_ohm=0.05))
    rest = pack.voltage_v()
    assert rest == pytest.approx(4 * 4.15)
    pack.step(20.0, 0.02)
    assert pack.voltage_v() == pytest.approx(pack.open_circuit_v() - 0.05 * 20.0)  # the sag
    for _ in range(int(1800 / 0.02)):  # 20 A for 30 min from a 1 Ah pack: empty
        pack.step(20.0, 0.02)
    assert pack.soc == 0.0 and pack.open_circuit_v() == pytest.approx(4 * 3.0)
    full = Pack(PackSpec()).esc_current_a(2000.0, 2000.0)
    assert full == pytest.approx(0.05 + 300.0 / (4 * 4.15)) and math.isfinite(full)
