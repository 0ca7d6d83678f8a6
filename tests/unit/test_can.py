"""CAN codec against the DBC and the VESC byte layout; the driver on a python-can virtual bus
with a peer playing the two ESCs."""

import asyncio
import struct

import can
import pytest

from autopilot.config import ConfigError
from drivers.can_codec import CanProtocol, CodecError, ThrusterChannel, ThrusterCodec
from drivers.can_thrusters import CanThrusterDriver, open_bus

CODEC = ThrusterCodec()


def test_set_rpm_matches_the_vesc_layout():
    arb, data, ext = CODEC.encode_command("port", 1234.0)
    assert ext and arb == (3 << 8) | 1
    assert data == struct.pack(">i", 1234 * 7)  # ERPM = RPM x pole pairs, big-endian int32
    arb, data, _ = CODEC.encode_command("stbd", -2000.0)
    assert arb == (3 << 8) | 2 and struct.unpack(">i", data)[0] == -14000
    assert struct.unpack(">i", CODEC.encode_command("port", float("nan"))[1])[0] == 0


def test_status_round_trip_and_foreign_frames():
    st = CODEC.decode_status((9 << 8) | 2, struct.pack(">ihh", 7000, -123, 456))
    assert (st.name, st.rpm, st.current_a, st.duty) == ("stbd", 1000.0, pytest.approx(-12.3), pytest.approx(0.456))
    assert CODEC.decode_status((9 << 8) | 3, bytes(8)) is None  # another node
    assert CODEC.decode_status((3 << 8) | 1, bytes(8)) is None  # a command, not a status
    with pytest.raises(CodecError, match="bytes"):
        CODEC.decode_status((9 << 8) | 1, b"\x00\x01")


def test_mirrored_propeller_direction():
    codec = ThrusterCodec(CanProtocol(), (ThrusterChannel("port", 1, 7, 1), ThrusterChannel("stbd", 2, 7, -1)))
    assert struct.unpack(">i", codec.encode_command("stbd", 100.0)[1])[0] == -700
    assert codec.decode_status((9 << 8) | 2, struct.pack(">ihh", -700, 0, 0)).rpm == 100.0


@pytest.mark.parametrize(
    "cfg,needle",
    [
        ({"dbc": "nope.dbc"}, "cannot load"),
        ({"command": {"message": "NOPE"}}, "NOPE"),
        ({"command": {"signal": "RPMX"}}, "RPMX"),
        ({"thrusters": {"port": {"node": 1}, "stbd": {"node": 1}}}, r"can.thrusters.stbd.node: 1 is port.s node too"),
        ({"thrusters": {"port": {"node": 1}, "stbd": {"node": 2, "direction": 0}}}, "direction"),
        ({"thrusters": {"port": {"node": "a"}, "stbd": {"node": 2}}}, "node"),
        ({"speed": 3}, "can: unknown key 'speed'"),
    ],
)
def test_bad_can_config_is_named(cfg, needle):
    with pytest.raises(ConfigError, match=needle):
        ThrusterCodec.from_mapping(cfg)


class FakeEscs:
    """Two VESCs on the bus: answer each SET_RPM with a STATUS_1 of the commanded ERPM."""

    def __init__(self, channel, dead=()):
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.dead = set(dead)
        self.commands = {}

    def pump(self):
        while (m := self.bus.recv(timeout=0.0)) is not None:
            if m.arbitration_id >> 8 != 3:
                continue
            node = m.arbitration_id & 0xFF
            erpm = struct.unpack(">i", bytes(m.data[:4]))[0]
            self.commands[node] = erpm
            if node not in self.dead:
                self.bus.send(
                    can.Message(
                        arbitration_id=(9 << 8) | node, is_extended_id=True, data=struct.pack(">ihh", erpm, 10, 100)
                    )
                )


class Clock:
    t = 0.0

    def __call__(self):
        return self.t


async def _drive(driver, escs, clock, ticks, rpm=(500.0, -300.0)):
    for _ in range(ticks):
        driver.send(*rpm)
        await asyncio.sleep(0.002)
        escs.pump()
        await asyncio.sleep(0.002)
        clock.t += 0.02


def test_driver_round_trip_on_a_virtual_bus():
    async def run():
        clock = Clock()
        escs = FakeEscs("vt1")
        drv = CanThrusterDriver(CODEC, "virtual", "vt1", clock)
        await drv.start()
        assert not drv.health(clock.t).ok  # nothing heard yet
        await _drive(drv, escs, clock, 10)
        h = drv.health(clock.t)
        assert h.ok and h.rpm == {"port": 500.0, "stbd": -300.0}
        assert escs.commands == {1: 3500, 2: -2100}
        await drv.close()
        escs.pump()
        assert escs.commands == {1: 0, 2: 0}  # zeros on shutdown
        escs.bus.shutdown()

    asyncio.run(run())


def test_status_timeout_names_the_silent_esc():
    async def run():
        clock = Clock()
        escs = FakeEscs("vt2", dead={2})
        drv = CanThrusterDriver(CODEC, "virtual", "vt2", clock, status_timeout_s=0.5)
        await drv.start()
        await _drive(drv, escs, clock, 40)
        h = drv.health(clock.t)
        assert not h.ok and "stbd" in h.reason and "port" not in h.reason
        await drv.close()
        escs.bus.shutdown()

    asyncio.run(run())


def test_send_errors_are_counted_not_raised():
    class Broken(can.BusABC):
        def __init__(self):
            super().__init__(channel="broken")

        def send(self, msg, timeout=None):
            raise can.CanOperationError("bus-off")

        def _recv_internal(self, timeout):
            return None, False

    async def run():
        drv = CanThrusterDriver(CODEC, "virtual", "x", Clock(), bus=Broken())
        await drv.start()
        for _ in range(20):
            drv.send(100.0, 100.0)
        h = drv.health(0.0)
        assert drv.counters["tx_errors"] == 40 and not h.ok and not h.bus_ok and "bus" in h.reason
        await drv.close()

    asyncio.run(run())


def test_missing_interface_is_a_config_error_that_says_what_to_check():
    with pytest.raises(ConfigError, match="cannot open socketcan:nosuchcan0") as err:
        open_bus("socketcan", "nosuchcan0")
    assert "ip link show nosuchcan0" in str(err.value) and "kernel modules" in str(err.value)


def test_esc_side_round_trip_is_the_inverse_of_the_autopilot_side():
    codec = ThrusterCodec(CanProtocol(), (ThrusterChannel("port", 5, 3, 1), ThrusterChannel("stbd", 9, 7, -1)))
    for name, rpm in (("port", 1234.0), ("stbd", -567.0)):
        arb, data, _ = codec.encode_command(name, rpm)
        assert codec.decode_command(arb, data) == (name, pytest.approx(rpm, abs=0.5))
        arb, data, _ = codec.encode_status(name, rpm, 3.2, 0.25)
        st = codec.decode_status(arb, data)
        assert st.name == name and st.rpm == pytest.approx(rpm, abs=0.5) and st.current_a == pytest.approx(3.2)


def test_a_repeated_status_reuses_its_decoding_and_a_new_one_is_decoded():
    codec = ThrusterCodec()
    a = codec.decode_status((9 << 8) | 1, struct.pack(">ihh", 700, 0, 0))
    assert codec.decode_status((9 << 8) | 1, struct.pack(">ihh", 700, 0, 0)) is a
    assert codec.decode_status((9 << 8) | 1, struct.pack(">ihh", 1400, 5, 0)).rpm == 200.0
    assert codec.decode_status((9 << 8) | 2, struct.pack(">ihh", 700, 0, 0)).name == "stbd"  # per ESC


def test_health_reads_what_waits_on_the_bus_a_bounded_batch_a_tick():
    """The tick is the bus's only reader: a flood is read MAX_FRAMES_A_POLL at a time, never
    all at once inside one tick, and nothing of it is lost."""

    async def run():
        clock = Clock()
        drv = CanThrusterDriver(CODEC, "virtual", "vt-poll", clock)
        await drv.start()
        peer = can.Bus(interface="virtual", channel="vt-poll")
        n = CanThrusterDriver.MAX_FRAMES_A_POLL + 44
        for k in range(n):
            peer.send(
                can.Message(
                    arbitration_id=(9 << 8) | 1 + k % 2, is_extended_id=True, data=struct.pack(">ihh", 7 * k, 0, 0)
                )
            )
        drv.health(0.0)
        first = drv.counters["rx_status"]
        h = drv.health(0.0)
        peer.shutdown()
        await drv.close()
        return first, drv.counters["rx_status"], h

    first, total, h = asyncio.run(run())
    assert first == CanThrusterDriver.MAX_FRAMES_A_POLL and total == CanThrusterDriver.MAX_FRAMES_A_POLL + 44
    assert h.ok and h.rpm == {
        "port": (CanThrusterDriver.MAX_FRAMES_A_POLL + 42),
        "stbd": (CanThrusterDriver.MAX_FRAMES_A_POLL + 43),
    }


def test_a_receive_that_fails_is_counted_and_the_tick_goes_on():
    class Garbled(can.BusABC):
        def __init__(self):
            super().__init__(channel="garbled")

        def send(self, msg, timeout=None):
            pass

        def _recv_internal(self, timeout):
            raise can.CanOperationError("could not unpack received message")

    async def run():
        drv = CanThrusterDriver(CODEC, "virtual", "x", Clock(), bus=Garbled())
        await drv.start()
        h = [drv.health(0.0) for _ in range(3)]
        await drv.close()
        return drv.counters, h[-1]

    counters, h = asyncio.run(run())
    assert counters["rx_errors"] == 3 and not h.ok and "no ESC status" in h.reason
