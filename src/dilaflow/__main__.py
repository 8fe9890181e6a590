"""``python -m dilaflow``: the same as the ``dilaflow`` command."""
from .cli import main

raise SystemExit(main())
