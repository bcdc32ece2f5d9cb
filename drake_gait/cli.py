"""The ``drake-gait`` command line: a thin layer over the core, the plots, the report and the FMU build.

Each subcommand imports its module lazily so that ``drake-gait params`` does not pay for Drake.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from .core import GaitParams, ParameterError, ProfileError, SpeedInputError


def _load_params(path: str | None) -> GaitParams:
    return GaitParams.load(path) if path else GaitParams()


def _add_profile_args(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--profile", default="paper-ramp",
                    help="paper-ramp | constant:V | step:V0:V1:T | ramp:V0:V1:T | csv:PATH (m/s, s)")
    ap.add_argument("--duration", type=float, default=None, help="run time in s (paper-ramp: its length)")
    ap.add_argument("--dt", type=float, default=None, help="sample period in s (default: the parameters')")
    ap.add_argument("--params", default=None, help="parameter file (YAML or JSON); default: the paper's")


def profile_commands(args: argparse.Namespace, params: GaitParams):
    """The sampled speed commands an offline subcommand asks for: ``(params, t, speeds)``."""
    from .core.profiles import parse_profile

    if args.dt is not None:
        params = params.replace(sample_period=args.dt)
    prof = parse_profile(args.profile, args.duration, params.body_length)
    t, v = prof.sample(params.sample_period, args.duration if args.duration is not None else prof.duration)
    return params, t, v


def cmd_params(args: argparse.Namespace) -> int:
    p = _load_params(args.params)
    sys.stdout.write(p.to_json() + "\n" if args.format == "json" else p.to_yaml())
    return 0


def cmd_trajectory(args: argparse.Namespace) -> int:
    from .core.export import write_trajectory_csv
    from .core.generator import generate

    params, _, v = profile_commands(args, _load_params(args.params))
    print(f"generating {len(v)} samples ({len(v) * params.sample_period:.3f} s) ...", file=sys.stderr)
    traj = generate(v, params)
    write_trajectory_csv(traj, args.csv)
    print(f"wrote {args.csv}", file=sys.stderr)
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from .plots import write_figures

    params, t, v = profile_commands(args, _load_params(args.params))
    paths = write_figures(params, v, Path(args.out), progress=lambda msg: print(msg, file=sys.stderr))
    for p in paths:
        print(p)
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from .report import run_scenario_file

    run_scenario_file(Path(args.scenario), Path(args.out), progress=not args.quiet, compare=args.compare or ())
    return 0


def cmd_build_fmu(args: argparse.Namespace) -> int:
    from .fmu_build import build_fmus

    for path in build_fmus(Path(args.out)):
        print(path)
    return 0


# --- campaign / tune (drake_gait/campaign.py, drake_gait/tune.py) ---------------------------------


def cmd_campaign(args: argparse.Namespace) -> int:
    from .campaign import run_campaign

    res = run_campaign(Path(args.spec), Path(args.out), workers=args.workers, scheduler=args.scheduler,
                       progress=not args.quiet, retry_failed=args.retry_failed, connect_timeout=args.connect_timeout)
    print(f"{len(res.rows)} runs ({res.ran} run now, {res.skipped} already in {args.out}), {res.failed} raised; "
          f"wrote {', '.join(str(p) for p in res.files.values())}", file=sys.stderr)
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    from .tune import run_tune

    res = run_tune(Path(args.spec), Path(args.out), trials=args.trials, storage=args.storage, workers=args.workers,
                   scheduler=args.scheduler, write_best=Path(args.write_best) if args.write_best else None,
                   progress=not args.quiet, connect_timeout=args.connect_timeout, parallel=args.parallel_trials)
    print(res.summary, file=sys.stderr)
    return 0


def _add_cluster_args(p: argparse.ArgumentParser) -> None:
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="worker processes of the embedded Dask LocalCluster (default: one per core)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="use the running Dask cluster at this scheduler address (tcp://HOST:PORT) instead")
    p.add_argument("--connect-timeout", type=float, default=5.0, metavar="S",
                   help="seconds to wait for --scheduler to answer (default 5)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_campaign_parsers(sub) -> None:
    p = sub.add_parser("campaign", help="run every variant of a scenario (a grid, seeded random profiles) on Dask")
    p.add_argument("spec", help="campaign spec YAML (scenario, duration, grid, random)")
    p.add_argument("--out", required=True, help="campaign folder (results.csv, index.html, runs/); re-running "
                                                "into it skips the runs already recorded")
    p.add_argument("--retry-failed", action="store_true", help="run again the variants recorded with an error")
    _add_cluster_args(p)
    p.set_defaults(func=cmd_campaign)

    p = sub.add_parser("tune", help="an Optuna study over a scenario's parameters, each trial scored by a campaign")
    p.add_argument("spec", help="tune spec YAML: a campaign spec plus 'space' (and optionally 'sampler')")
    p.add_argument("--out", required=True, help="study folder (study.log journal, trials.csv, runs/)")
    p.add_argument("--trials", type=int, required=True, metavar="N",
                   help="complete trials the study should hold (a stored study resumes: only the missing ones run)")
    p.add_argument("--storage", default=None, metavar="URL",
                   help="Optuna storage: an RDB URL (sqlite:///study.db) or a journal file path "
                        "(default: OUT/study.log)")
    p.add_argument("--write-best", default=None, metavar="FILE",
                   help="write the best trial's point as a scenario file (the base scenario with its values set)")
    p.add_argument("--parallel-trials", type=int, default=None, metavar="K",
                   help="trials in flight at once (default: enough to keep every worker busy)")
    _add_cluster_args(p)
    p.set_defaults(func=cmd_tune)


# --- end campaign / tune ----------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="drake-gait", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("params", help="print the full parameter set (defaults: the paper's)")
    p.add_argument("--format", choices=("yaml", "json"), default="yaml")
    p.add_argument("--params", default=None, help="load this file first (to check or convert it)")
    p.set_defaults(func=cmd_params)

    p = sub.add_parser("trajectory", help="write the generated trajectory of a speed profile as CSV")
    _add_profile_args(p)
    p.add_argument("--csv", required=True, help="output CSV path")
    p.set_defaults(func=cmd_trajectory)

    p = sub.add_parser("plot", help="write PNGs reproducing the paper's figures")
    _add_profile_args(p)
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("run", help="simulate a scenario file from diagrams/ and write its report")
    p.add_argument("scenario", help="a scenario YAML, e.g. diagrams/paper_ramp.yaml")
    p.add_argument("--out", required=True, help="report folder")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--compare", action="append", metavar="SCENARIO",
                   help="also run this scenario (repeatable): its report in OUT/compare/<name>/, the runs side by "
                        "side in OUT/comparison.html and comparison.json")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("build-fmu", help="compile the C generator into FMI 2 and FMI 3 co-simulation FMUs")
    p.add_argument("--out", default="build/fmu", help="output folder")
    p.set_defaults(func=cmd_build_fmu)
    _add_campaign_parsers(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    warnings.simplefilter("default")
    try:
        return args.func(args)
    except (ParameterError, ProfileError, SpeedInputError, FileNotFoundError, ValueError) as exc:
        print(f"drake-gait {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
