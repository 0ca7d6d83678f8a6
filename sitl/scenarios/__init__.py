"""What is flown: scenario files (start, path, environment, nav conditions), vehicle files (a
hull and its thrusters) and the corner polylines uuv-sim's runs use."""
