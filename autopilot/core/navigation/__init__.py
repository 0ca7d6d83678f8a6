"""The nav state the pilot uses: the onboard estimator (dead reckoning with fixes and the
current), samples carried to the control instant, each channel's measured rate and noise. Pure."""
