"""Validation against laboratory experiments (Pailha et al. 2008, Rondon et al. 2011).

Modules: ``data`` (loaders of the laboratory data), ``metrics`` (comparison metrics),
``report`` (markdown tables, figure panels), ``report_text`` (report.md), ``constants`` (the
calibrated constants, one TOML), ``pailha`` and ``rondon`` (the cases), ``calibrate`` (the
script that produced the constants), ``runner`` (runs every case and writes report.md),
``cli`` (``dilaflow validate``).
"""
