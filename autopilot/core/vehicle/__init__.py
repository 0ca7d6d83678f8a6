"""The vehicle's behaviour: modes, failsafes, events, arming, the tick's input and output, what
the GCS asks, the SYSID manoeuvre, battery and thruster health, the control log's record. Pure."""
