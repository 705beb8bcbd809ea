"""Transports (serial, USB) and frame-buffer drivers; ``devices.sim`` holds the
simulated hardware. This package imports nothing of ``portray``."""
