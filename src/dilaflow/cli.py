"""The ``dilaflow`` command line: run, check, plot, animate, validate, export (``--version``).

Each subcommand is one ``add_<name>(subparsers)`` function that declares its arguments and
its handler; :data:`SUBCOMMANDS` lists them. Handlers raise :class:`DilaflowError` for
anything the user can fix: :func:`main` prints it as one line ``error: ...`` and returns 2
(1 for a valid run the solver cannot finish, :class:`SolverError`).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from dilaflow import __version__
from dilaflow.errors import DilaflowError, SolverError

EXIT_RUN_FAILED = 1
EXIT_USAGE = 2


# --------------------------------------------------------------------------- run
def add_run(sub) -> None:
    p = sub.add_parser("run", help="run a case file and write a NetCDF output")
    p.add_argument("case", help="case file (TOML), see docs/case-format.md")
    p.add_argument("-o", "--output", help="output NetCDF file (default: [output] path of "
                   "the case, else <case.name>.nc in the current directory)")
    add_set_option(p)
    p.add_argument("--restart", metavar="CHECKPOINT", help="continue a 1D or 2D run from a "
                   "checkpoint file")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")
    p.set_defaults(handler=cmd_run)


def add_set_option(p) -> None:
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case value before validation (VALUE read as TOML, "
                   "else as a string); repeatable")


def cmd_run(args) -> int:
    from dilaflow import api
    from dilaflow.io.output import check_writable
    case = api.load_case(args.case, args.set)
    out = check_writable(args.output or case.output_path or f"{case.name}.nc")
    check_restart(args.restart, case.dimension)
    checkpoint = None
    if case.numerics.checkpoint_interval > 0:
        checkpoint = api.Checkpoint(str(out.with_suffix(".checkpoint.npz")),
                                    case.numerics.checkpoint_interval)
    ds = solve_reporting_failures(api.run, case, progress=not args.quiet,
                                  checkpoint=checkpoint, restart=args.restart)
    api.write(ds, out)
    if not args.quiet:
        print(f"wrote {out} ({ds.sizes.get('time', 0)} output times, "
              f"{len(ds.data_vars)} variables)")
    return 0


def check_restart(restart, dimension: int) -> None:
    if restart is None:
        return
    if dimension not in (1, 2):
        raise DilaflowError(f"--restart {restart}: checkpoints exist for 1D and 2D runs only")
    if not Path(restart).is_file():
        raise DilaflowError(f"--restart {restart}: no such checkpoint file")


def solve_reporting_failures(run, case, **kwargs):
    """A solver's RuntimeError or FloatingPointError (its deliberate "cannot go on":
    exhausted layer, positivity lost, non-finite state) becomes a SolverError; set
    DILAFLOW_DEBUG=1 to get the traceback instead."""
    try:
        return run(case, **kwargs)
    except (RuntimeError, FloatingPointError) as exc:
        if (type(exc) not in (RuntimeError, FloatingPointError)
                or os.environ.get("DILAFLOW_DEBUG")):
            raise
        raise SolverError(f"run failed: {exc} (no output written)") from exc


# ------------------------------------------------------------------------- check
def add_check(sub) -> None:
    p = sub.add_parser("check", help="validate a case file and print the resolved case")
    p.add_argument("case", help="case file (TOML)")
    add_set_option(p)
    p.set_defaults(handler=cmd_check)


def cmd_check(args) -> int:
    from dilaflow.case.load import dump_toml, load_case
    case = load_case(args.case, args.set)
    print(f"# {args.case}: valid; resolved by dilaflow {__version__} (defaults filled)")
    print(dump_toml(case.resolved), end="")
    return 0


# -------------------------------------------------------------------------- plot
def add_plot(sub) -> None:
    p = sub.add_parser("plot", help="plot a saved output (0D time series, 1D profiles, 2D "
                       "maps over a hillshade)")
    p.add_argument("output", help="NetCDF file written by dilaflow run")
    p.add_argument("-o", "--figure", help="figure file (default: OUTPUT with .png); 2D: "
                   "thickness maps there and the max maps in FIGURE_max.png")
    p.add_argument("--times", type=parse_times, help="1D, 2D: comma-separated times of the "
                   "profiles or maps (nearest saved times), e.g. 0,0.5,1")
    p.set_defaults(handler=cmd_plot)


def parse_times(text: str) -> list[float]:
    try:
        return [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected numbers separated by commas")


def cmd_plot(args) -> int:
    from dilaflow.io.output import read_dataset, spatial_dimension
    from dilaflow.plot.figures import default_figure_path, figure_for, save_figure
    ds = read_dataset(args.output)
    target = Path(args.figure or default_figure_path(args.output))
    if spatial_dimension(ds) == 2:
        from dilaflow.plot.hillshade import save_maps
        paths = save_maps(ds, target, args.times)
    else:
        paths = [save_figure(figure_for(ds, args.times), target)]
    for path in paths:
        print(f"wrote {path}")
    return 0


# ----------------------------------------------------------------------- animate
def add_animate(sub) -> None:
    p = sub.add_parser("animate", help="animate a 1D output (profiles) or a 2D output "
                       "(thickness maps) as .gif or .mp4")
    p.add_argument("output", help="NetCDF file written by dilaflow run (1D or 2D)")
    p.add_argument("-o", "--movie", required=True, help="movie file: .gif (Pillow) or "
                   ".mp4 (needs ffmpeg)")
    p.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    p.set_defaults(handler=cmd_animate)


def cmd_animate(args) -> int:
    from dilaflow.io.output import read_dataset, spatial_dimension
    from dilaflow.plot.figures import animate
    if args.fps <= 0:
        raise DilaflowError(f"--fps {args.fps}: must be a positive integer")
    ds = read_dataset(args.output)
    if spatial_dimension(ds) == 2:
        from dilaflow.plot.hillshade import animate_maps as animate
    path = animate(ds, Path(args.movie), fps=args.fps)
    print(f"wrote {path}")
    return 0


# -------------------------------------------------------------------------- main
from dilaflow.validation.cli import add_parser as add_validate  # noqa: E402  (validation/)
from dilaflow.io.export import add_parser as add_export  # noqa: E402  (io/export.py)
from dilaflow.ensemble.cli import add_ensemble, add_report  # noqa: E402  (ensemble/)
SUBCOMMANDS = [add_run, add_check, add_plot, add_animate, add_validate, add_export, add_ensemble,
               add_report]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dilaflow", description="Two-phase two-layer thin-layer flows with dilatancy "
        "(Bouchut, Fernandez-Nieto, Mangeney & Narbona-Reina, JFM 2016).")
    parser.add_argument("--version", action="version", version=f"dilaflow {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return args.handler(args)
    except SolverError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_RUN_FAILED
    except DilaflowError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("error: interrupted (no output written)", file=sys.stderr)
        return 130
