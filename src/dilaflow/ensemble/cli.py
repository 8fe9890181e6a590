"""``dilaflow ensemble FILE -o DIR`` and ``dilaflow ensemble-report DIR`` (registered by
cli.py; options and exit status: docs/ensembles.md)."""
from __future__ import annotations

from dilaflow.errors import DilaflowError


def add_ensemble(sub) -> None:
    p = sub.add_parser("ensemble", help="run an ensemble file's members on Dask (resumable) "
                       "and write the report, see docs/ensembles.md")
    p.add_argument("ensemble", help="ensemble file (TOML)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="ensemble folder "
                   "(members/, manifest.json, ensemble.nc, report.md, figures/); rerunning "
                   "into the same folder resumes")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler "
                   "(tcp://host:8786); default: an embedded LocalCluster")
    p.add_argument("--workers", type=int, metavar="N", help="LocalCluster worker processes "
                   "(default: one per core)")
    p.add_argument("--serial", action="store_true", help="run the members one after "
                   "another in this process (no Dask)")
    p.add_argument("--no-retry-failed", action="store_true", help="on resume, keep failed "
                   "members as failed instead of running them again")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a value of the ensemble file (ensemble.members=64, "
                   "parameters.K.high=3); repeatable")
    p.add_argument("--check", action="store_true", help="validate and list the members, "
                   "run nothing")
    p.add_argument("--no-report", action="store_true", help="run the members only")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")
    p.set_defaults(handler=cmd_ensemble)


def add_report(sub) -> None:
    p = sub.add_parser("ensemble-report", help="gather an ensemble folder into ensemble.nc "
                       "(member dimension), probabilities, sensitivity, figures")
    p.add_argument("folder", metavar="DIR", help="folder written by dilaflow ensemble")
    p.add_argument("--no-figures", action="store_true", help="ensemble.nc and report.md "
                   "only")
    p.set_defaults(handler=cmd_report)


def cmd_ensemble(args) -> int:
    from dilaflow.ensemble.report import save_settings, write_report
    from dilaflow.ensemble.manifest import summary
    from dilaflow.ensemble.runner import run_ensemble
    from dilaflow.ensemble.spec import load_ensemble
    if args.workers is not None and args.workers < 1:
        raise DilaflowError(f"--workers {args.workers}: must be >= 1")
    if args.serial and args.scheduler:
        raise DilaflowError("--serial and --scheduler: choose one")
    ens = load_ensemble(args.ensemble, args.set)
    log = (lambda *a, **k: None) if args.quiet else print
    log(f"{args.ensemble}: {len(ens.members)} members valid ({ens.sampling}, seed "
        f"{ens.seed}, parameters {', '.join(p.name for p in ens.parameters)})")
    if args.check:
        for m in ens.members:
            print(f"{m.name}  {m.describe()}")
        return 0
    manifest = run_ensemble(ens, args.output, scheduler=args.scheduler, serial=args.serial,
                            n_workers=args.workers, retry_failed=not args.no_retry_failed,
                            progress=not args.quiet, log=log)
    save_settings(args.output, ens)
    log(summary(manifest))
    if not args.no_report:
        write_report(args.output)
        log(f"wrote {args.output}/ensemble.nc and {args.output}/report.md")
    failed = sum(e["status"] == "failed" for e in manifest["members"])
    return 1 if failed else 0


def cmd_report(args) -> int:
    from dilaflow.ensemble.report import write_report
    ds = write_report(args.folder, figures=not args.no_figures)
    print(f"wrote {args.folder}/ensemble.nc ({ds.attrs['n_done']} of "
          f"{ds.attrs['n_members']} members) and {args.folder}/report.md")
    return 0
