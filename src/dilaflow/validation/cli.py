"""``dilaflow validate [--quick] [-o DIR]``: cli.py registers it with ``add_parser(subparsers)``;
the handler is :func:`run`."""
from __future__ import annotations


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
    from dilaflow.io.output import make_folder
    out = make_folder(args.output, "output folder (-o)")
    log = (lambda *a, **k: None) if args.quiet else print
    res = validate(out, quick=args.quick, pailha_only=args.pailha_only, log=log)
    if not args.quiet:
        print(f"wrote {out / 'report.md'} ({len(res['pailha'])} Pailha, "
              f"{len(res['rondon'])} Rondon cases)")
    return 0
