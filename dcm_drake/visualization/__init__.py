"""Visualisation helpers (Meshcat recordings)."""
