"""Where to steer: LOS guidance along the mission's legs (paper eq. 3-5), the corner paths
between them and station keeping. Pure."""
