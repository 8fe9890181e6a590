"""The ``dilaflow`` command line: one ``add_<name>(subparsers)`` per subcommand (declaring its
arguments and its handler), listed in :data:`SUBCOMMANDS`. :func:`main` prints a
:class:`DilaflowError` as one line ``error: ...`` and returns 2 (1 for a :class:`SolverError`).
"""
from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import tempfile
from pathlib import Path

from dilaflow import __version__
from dilaflow.errors import DilaflowError, Interrupted, OutputError, SolverError

EXIT_RUN_FAILED = 1
EXIT_USAGE = 2


def add_run(sub) -> None:
    p = sub.add_parser("run", help="run a case file and write a NetCDF output")
    p.add_argument("case", help="case file (TOML), see docs/case-format.md")
    p.add_argument("-o", "--output", help="output NetCDF file, anywhere (default: [output] "
                   "path of the case, else <case.name>.nc in the current directory); an "
                   "existing folder (or a name ending in /, which must exist) gets "
                   "<case.name>.nc inside")
    p.add_argument("--force", action="store_true", help="replace an existing file that is "
                   "not a dilaflow output (a dilaflow output is replaced without it)")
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
    from dilaflow.io.faults import OutputLock, check_replaceable, remove_stale_temporaries
    from dilaflow.io.output import check_writable
    case = api.load_case(args.case, args.set)
    if not args.quiet:
        print_notes(case)
    out = check_writable(output_path(args.output, case))
    check_restart(args.restart, case.dimension)
    check_replaceable(out, args.force)
    checkpoint = None
    if case.numerics.checkpoint_interval > 0:
        checkpoint = api.Checkpoint(str(out.with_suffix(".checkpoint.npz")),
                                    case.numerics.checkpoint_interval)
    with OutputLock(out):
        remove_stale_temporaries(out)
        if checkpoint is not None:
            remove_stale_temporaries(checkpoint.path)
        ds = solve_reporting_failures(api.run, case, progress=not args.quiet,
                                      checkpoint=checkpoint, restart=args.restart)
        write_result(ds, out, case, checkpoint)
    if not args.quiet:
        print(f"wrote {out} ({ds.sizes.get('time', 0)} output times, "
              f"{len(ds.data_vars)} variables)")
    return 0


def output_path(option: str | None, case) -> Path:
    """The output file: ``-o`` as given (a folder gets <case.name>.nc inside), else the
    case's [output] path, which must stay inside the working directory, else
    <case.name>.nc."""
    default_name = f"{case.name}.nc"
    if option is not None:
        path = Path(option)
        if option.endswith(("/", os.sep)) and not path.is_dir():
            raise OutputError(f"-o {option}: no such folder (create it first, or name a "
                              "file)")
        return path / default_name if path.is_dir() else path
    if case.output_path is None:
        return Path(default_name)
    path = Path(case.output_path)
    cwd = Path.cwd().resolve()
    if not (cwd / path).resolve().is_relative_to(cwd):
        raise OutputError(f"[output] path = {case.output_path!r}: leads outside the working "
                          f"directory {cwd} (through a link); use -o to write there")
    return path / default_name if path.is_dir() else path


def write_result(ds, out: Path, case, checkpoint) -> None:
    """Write the run's dataset; if that fails (a full disk, ...), save it in the temporary
    folder instead and say where, so that the computed result is not lost."""
    from dilaflow.io.output import write_netcdf
    try:
        write_netcdf(ds, out, isolate=True)
        return
    except OutputError as exc:
        failure = str(exc)
    note = ""
    if checkpoint is not None and Path(checkpoint.path).is_file():
        note = f"; the last checkpoint is kept at {checkpoint.path} (--restart)"
    rescue = Path(tempfile.gettempdir()) / f"{case.name}-{os.getpid()}.nc"
    if rescue.parent.resolve() == out.parent.resolve():
        raise OutputError(f"{failure}; the result could not be saved elsewhere{note}")
    try:
        write_netcdf(ds, rescue, isolate=True)
    except OutputError:
        raise OutputError(f"{failure}; the result could not be saved elsewhere either "
                          f"({rescue.parent}){note}") from None
    raise OutputError(f"{failure}; the result was saved to {rescue} instead{note}")


def print_notes(case) -> None:
    from dilaflow.case.build import case_notes
    for note in case_notes(case):
        print(f"warning: {note}", file=sys.stderr)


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


def add_check(sub) -> None:
    p = sub.add_parser("check", help="validate a case file and print the resolved case")
    p.add_argument("case", help="case file (TOML)")
    add_set_option(p)
    p.set_defaults(handler=cmd_check)


def cmd_check(args) -> int:
    from dilaflow.case.load import dump_toml, load_case
    case = load_case(args.case, args.set)
    print_notes(case)
    print(f"# {args.case}: valid; resolved by dilaflow {__version__} (defaults filled)")
    print(dump_toml(case.resolved), end="")
    return 0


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
    """``--times 0,0.5,1``: at least one finite number; else an argparse error."""
    try:
        times = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        times = None
    if not times or not all(map(math.isfinite, times)):
        raise argparse.ArgumentTypeError(f"{text!r}: expected finite numbers separated by "
                                         "commas, e.g. 0,0.5,1")
    return times


def check_figure_suffix(path: Path) -> None:
    """A figure format matplotlib can write, named by the suffix (png, pdf, svg, ...)."""
    from matplotlib.figure import Figure
    formats = Figure().canvas.get_supported_filetypes()
    fmt = path.suffix.lstrip(".").lower()
    if fmt and fmt not in formats:
        raise DilaflowError(f"-o {path}: unknown figure format {path.suffix!r}; allowed: "
                            + ", ".join("." + f for f in sorted(formats)))


def cmd_plot(args) -> int:
    from dilaflow.io.output import read_dataset
    from dilaflow.io.variables import spatial_dimension
    from dilaflow.plot.figures import figure_for, save_figure
    target = Path(args.figure or Path(args.output).with_suffix(".png"))
    check_figure_suffix(target)
    ds = read_dataset(args.output)
    if spatial_dimension(ds) == 2:
        from dilaflow.plot.maps2d import save_maps
        paths = save_maps(ds, target, args.times)
    else:
        paths = [save_figure(figure_for(ds, args.times), target)]
    for path in paths:
        print(f"wrote {path}")
    return 0


def add_animate(sub) -> None:
    p = sub.add_parser("animate", help="animate a 1D output (profiles) or a 2D output "
                       "(thickness maps) as .gif or .mp4")
    p.add_argument("output", help="NetCDF file written by dilaflow run (1D or 2D)")
    p.add_argument("-o", "--movie", required=True, help="movie file: .gif (Pillow) or "
                   ".mp4 (needs ffmpeg)")
    p.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    p.set_defaults(handler=cmd_animate)


def cmd_animate(args) -> int:
    from dilaflow.io.output import read_dataset
    from dilaflow.io.variables import spatial_dimension
    from dilaflow.plot.movie1d import animate
    if args.fps <= 0:
        raise DilaflowError(f"--fps {args.fps}: must be a positive integer")
    ds = read_dataset(args.output)
    if spatial_dimension(ds) == 2:
        from dilaflow.plot.maps2d import animate_maps as animate
    path = animate(ds, Path(args.movie), fps=args.fps)
    print(f"wrote {path}")
    return 0


def add_export(sub) -> None:
    p = sub.add_parser("export", help="write a 2D map of a saved output as GeoTIFF")
    p.add_argument("output", help="NetCDF file written by dilaflow run (2D)")
    p.add_argument("var", help="variable on (y, x), e.g. h_m_max, speed_max, arrival_time, "
                   "or a field on (time, y, x) with --time")
    p.add_argument("-o", "--tif", required=True, help="GeoTIFF file to write")
    p.add_argument("--time", type=float, help="time in s (nearest saved) for a field")
    p.set_defaults(handler=cmd_export)


def cmd_export(args) -> int:
    from dilaflow.io.export import export_geotiff
    from dilaflow.io.output import read_dataset
    ds = read_dataset(args.output)
    if args.time is not None:
        check_time("--time", args.time, ds)
    path = export_geotiff(ds, args.var, args.tif, time=args.time, source=args.output)
    print(f"wrote {path}")
    return 0


def check_time(flag: str, t: float, ds) -> None:
    """A finite time within the saved ones (as ``plot --times``)."""
    from dilaflow.plot.dataset import check_saved_time
    if not math.isfinite(t):
        raise DilaflowError(f"{flag} {t}: must be a finite number of seconds")
    if "time" in ds.dims:
        check_saved_time(ds, flag, t)


from dilaflow.validation.cli import add_parser as add_validate  # noqa: E402  (validation/)
from dilaflow.ensemble.cli import add_ensemble, add_report  # noqa: E402  (ensemble/)
SUBCOMMANDS = [add_run, add_check, add_plot, add_animate, add_validate, add_export,
               add_ensemble, add_report]


EXAMPLES = """examples (case files in examples/ of the source tree):
  uniform_layer_loose.toml  0D  loose layer on a 25 degree plane (Pailha 2008)
  uniform_layer_dense.toml  0D  dense layer: creeps, then accelerates
  subaerial_dense.toml      0D  saturated sand, no water above: dilates, water table drops
  subaerial_loose.toml      0D  the loose layer: contracts, expels water, runs away
  collapse_loose.toml       1D  loose granular column collapsing in a fluid (Rondon 2011)
  collapse_dense.toml       1D  dense column: slow, short runout
  dam_break_fluid.toml      1D  dam break of a pure fluid
  dam_break_dry_slope.toml  1D  dry granular dam break on a slope
  inflow_bump.toml          1D  prescribed discharge over a bump: a steady hydraulic jump
  inflow_hydrograph.toml    1D  debris-flow hydrograph of saturated sand into a dry channel
  dam_break_2d.toml         2D  dam break of a pure fluid in a channel
  dem_collapse.toml         2D  collapse on a real-topography DEM
  shore_runup.toml          1D  submarine mass runs up out of a lake onto its shore (h_f < 0)
  shore_runup2d.toml        2D  the same over the DEM with a lake in its valley floor
  ensemble_collapse_loose.toml   ensemble of 32 1D collapses (dilaflow ensemble FILE -o DIR)
  ensemble_dem_collapse.toml     ensemble over the DEM: probability of reach

  dilaflow check examples/collapse_loose.toml
  dilaflow run examples/collapse_loose.toml -o out/
  dilaflow plot out/collapse_loose.nc
"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dilaflow", description="Two-phase two-layer thin-layer flows with dilatancy "
        "(Bouchut, Fernandez-Nieto, Mangeney & Narbona-Reina, JFM 2016).", epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"dilaflow {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(sub)
    return parser


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


_LATE: list = []     # stop signals that landed inside signal_again itself


def on_signal(signum, frame) -> None:
    f = frame
    while f is not None:          # inside the hook a raise would be lost: it sends it again
        if f.f_code is signal_again.__code__:
            _LATE.append(signum)
            return
        f = f.f_back
    from dilaflow.io.faults import deliver_signal
    deliver_signal(Interrupted(signum))


def signal_again(unraisable) -> None:
    """sys.unraisablehook while the handlers are installed. A signal that lands while C code
    runs is handled in the first Python code that runs next; during a compile that is often
    a callback from LLVM (numba's object cache), which cannot raise: Python would print
    "Exception ignored ..." with a traceback and go on as if nothing came. Here the
    :class:`Interrupted` is dropped silently and the signal sent again from a thread, after
    the callback has returned, to be raised at the next point that can raise it (a signal
    sent from the main thread would be handled at once, inside the hook); every other
    unraisable goes to Python's own hook. A signal sent again that lands while the hook still
    runs (starting the thread can take longer than its delay on a busy machine) is queued
    by :func:`on_signal` and sent once more: the loop's backward jump is the last point
    where a handler runs, and the test after it sees the queue."""
    import threading
    exc = unraisable.exc_value
    if not isinstance(exc, Interrupted):
        sys.__unraisablehook__(unraisable)
        return
    _LATE.append(exc.signum)
    while _LATE:
        threading.Timer(0.01, os.kill, (os.getpid(), _LATE.pop())).start()


def install_signal_handlers() -> dict:
    """SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (held back during cleanups;
    sent again where they land in a callback: :func:`signal_again`); returns the previous
    handlers (none outside the main thread)."""
    import threading
    if threading.current_thread() is not threading.main_thread():
        return {}
    sys.unraisablehook = signal_again
    return {sig: signal.signal(sig, on_signal) for sig in STOP_SIGNALS}


def one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"warning: {str(message).splitlines()[0] if str(message) else category.__name__}",
          file=sys.stderr if file is None else file)


def main(argv=None) -> int:
    import warnings
    previous = install_signal_handlers()
    shown, warnings.showwarning = warnings.showwarning, one_line_warning
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        return args.handler(args)
    except DilaflowError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_RUN_FAILED if isinstance(exc, SolverError) else EXIT_USAGE
    except KeyboardInterrupt as exc:
        signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
        name = signal.Signals(signum).name
        print(f"error: interrupted ({name}); no output written, an earlier output file is "
              "kept as it was", file=sys.stderr)
        return 128 + signum
    finally:
        warnings.showwarning = shown
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if previous:
            sys.unraisablehook = sys.__unraisablehook__
