"""Delay estimation: from two channels to the lags, angles and sectors of sound sources."""
