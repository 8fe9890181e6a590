"""numerics/sources/step.py's import of ``released`` (numerics/reductions.py holds it)."""
from dilaflow.numerics.reductions import released  # noqa: F401
