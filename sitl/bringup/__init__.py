"""Bringing up a new vehicle: the SYSID manoeuvre flown in process, identification from its logs,
and gains tuned on the identified model."""
