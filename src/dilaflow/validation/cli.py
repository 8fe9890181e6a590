"""``dilaflow validate [--quick] [-o DIR]``: registration helpers for the main CLI.

cli.py registers it with one call, ``add_parser(subparsers)``; the handler is :func:`run`.
"""
from __future__ import annotations

from pathlib import Path

from dilaflow.errors import DilaflowError


def add_parser(sub) -> None:
    p = sub.add_parser("validate", help="run the laboratory validation cases and write "
                       "DIR/report.md with tables, figures and NetCDF outputs")
    p.add_argument("-o", "--output", default="validation-report", metavar="DIR",
                   help="output folder (default: ./validation-report)")
    p.add_argument("--quick", action="store_true",
                   help="coarse grids and shorter 1D runs (minutes, for tests)")
    p.add_argument("--pailha-only", action="store_true", help="only the 0D Pailha cases")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    p.set_defaults(handler=run)


def run(args) -> int:
    from dilaflow.validation.runner import validate
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise DilaflowError(f"{out}: -o must be a folder, not a file")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DilaflowError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    log = (lambda *a, **k: None) if args.quiet else print
    res = validate(out, quick=args.quick, pailha_only=args.pailha_only, log=log)
    if not args.quiet:
        print(f"wrote {out / 'report.md'} ({len(res['pailha'])} Pailha, "
              f"{len(res['rondon'])} Rondon cases)")
    return 0


def main(argv=None) -> int:
    """Standalone entry: ``python -m dilaflow.validation.cli``."""
    import argparse
    import sys
    ap = argparse.ArgumentParser(prog="dilaflow")
    sub = ap.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = ap.parse_args(["validate", *(argv if argv is not None else sys.argv[1:])])
    try:
        return args.handler(args)
    except DilaflowError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
