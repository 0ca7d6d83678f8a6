"""The mission: items and their meaning, the store of the accepted mission, AUTO's run through
it, mission files, the geofence. Pure."""
