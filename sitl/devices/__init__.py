"""The hardware stand-ins uuv-sitl puts on the wires: the server (ESCs on CAN, the nav peer on
MAVLink, the scenario clock), the DVL A50, GPS and Underwater GPS at protocol level, device clocks."""
