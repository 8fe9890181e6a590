"""``python -m dilaflow``: the same as the ``dilaflow`` command."""
from dilaflow.cli import main

raise SystemExit(main())
