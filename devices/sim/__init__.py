"""Simulated frame buffers and recorders that speak the real protocols."""
