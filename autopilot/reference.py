"""Prints the generated sections of the documentation: ``python -m autopilot.reference failsafes|modes``.

docs/vehicle.md carries both tables as printed here (a test keeps them equal); docs/parameters.md
is printed by ``python -m autopilot.config``.
"""

import sys

from autopilot.core.vehicle.failsafes import failsafe_table
from autopilot.core.vehicle.modes import mode_table

TABLES = {"failsafes": failsafe_table, "modes": mode_table}

if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] not in TABLES:
        sys.exit(f"usage: python -m autopilot.reference {'|'.join(TABLES)}")
    print(TABLES[sys.argv[1]](), end="")
