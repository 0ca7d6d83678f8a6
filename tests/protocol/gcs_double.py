"""A GCS-side double for driving the vehicle's protocol objects back to back, with a fake clock."""

from __future__ import annotations

from autopilot.protocol.common import MAV, Peer, Send

GCS_SYS, GCS_COMP = 255, 190


class Gcs:
    def __init__(self, link: int = 0, sysid: int = GCS_SYS, compid: int = GCS_COMP, target=(1, 1)):
        self.peer = Peer(link, sysid, compid)
        self.ts, self.tc = target

    # message builders addressed to the vehicle
    def count(self, n, mission_type=0):
        return MAV.MAVLink_mission_count_message(self.ts, self.tc, n, mission_type)

    def item_int(self, seq, lat, lon, command=16, frame=6, p=(0, 0, 0, 0), current=0, mission_type=0, z=0.0):
        return MAV.MAVLink_mission_item_int_message(
            self.ts,
            self.tc,
            seq,
            frame,
            command,
            current,
            1,
            *p,
            int(round(lat * 1e7)),
            int(round(lon * 1e7)),
            z,
            mission_type,
        )

    def item_float(self, seq, x, y, command=16, frame=3, p=(0, 0, 0, 0), current=0):
        return MAV.MAVLink_mission_item_message(self.ts, self.tc, seq, frame, command, current, 1, *p, x, y, 0.0, 0)

    def request_list(self, mission_type=0):
        return MAV.MAVLink_mission_request_list_message(self.ts, self.tc, mission_type)

    def request_int(self, seq, mission_type=0):
        return MAV.MAVLink_mission_request_int_message(self.ts, self.tc, seq, mission_type)

    def request(self, seq):
        return MAV.MAVLink_mission_request_message(self.ts, self.tc, seq, 0)

    def clear_all(self, mission_type=0):
        return MAV.MAVLink_mission_clear_all_message(self.ts, self.tc, mission_type)

    def set_current(self, seq):
        return MAV.MAVLink_mission_set_current_message(self.ts, self.tc, seq)

    def command_long(self, command, *params, confirmation=0):
        p = list(params) + [0.0] * (7 - len(params))
        return MAV.MAVLink_command_long_message(self.ts, self.tc, command, confirmation, *p)

    def command_int(self, command, frame=0, p=(0, 0, 0, 0), x=0, y=0, z=0.0):
        return MAV.MAVLink_command_int_message(self.ts, self.tc, frame, command, 0, 0, *p, x, y, z)


def sends(out):
    assert all(isinstance(o, Send) for o in out.sends)
    return out.sends


def events(out, kind=None):
    assert not any(isinstance(e, Send) for e in out.events)
    return [e for e in out.events if kind is None or isinstance(e, kind)]


def of_type(out, name):
    return [s.msg for s in sends(out) if s.msg.get_type() == name]


def texts(out):
    return [m.text for m in of_type(out, "STATUSTEXT")]
