"""Grid fusion: measurements (bearings heard at known poses) into a map of sound sources."""
