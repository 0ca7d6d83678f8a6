"""The command-line front ends: uuv-sitl, uuv-sim, uuv-identify, uuv-tune (argument parsing and
printing; the work is in the packages beside)."""
