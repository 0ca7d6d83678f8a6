"""The plant: the MkII's hull dynamics, its thrusters, battery, the water around it (current,
disturbances) and how its navigation sensors see it (rate, latency, noise). Pure."""
