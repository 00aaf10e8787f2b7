"""Simulation: synthetic sound sources and the microphone signals they produce."""
