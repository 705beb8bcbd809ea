"""Calibration targets, photograph measurement, fitting and profiles."""
