"""Figures and movies from saved outputs only (docs/plots.md)."""
