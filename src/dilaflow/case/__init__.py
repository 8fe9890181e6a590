"""Case files: read, validate, build (docs/case-format.md); :func:`load.load_case` is the
way in."""
