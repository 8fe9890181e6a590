"""dilaflow: two-phase two-layer thin-layer flows with dilatancy (Bouchut et al. 2016)."""
__version__ = "0.1.0"
