"""Functions that build Drake diagrams (no global state: each call builds a new one)."""
