"""Simulated photography for calibration: a camera that photographs slides
and charts (geometry and optics here; see docs/calibration.md)."""
