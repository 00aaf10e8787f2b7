"""Audio in: every producer of samples yields `Block`s the same way."""
