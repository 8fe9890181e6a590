"""Validation against laboratory experiments (Pailha et al. 2008, Rondon et al. 2011):
docs/validation.md."""
