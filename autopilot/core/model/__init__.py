"""The vehicle's physics as the autopilot knows it: the hull (paper Table 1, eq. 1-2), the
skid-steer mixer and thrust curve, the motors' lag. Pure."""
