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


def cmd_fit(args: argparse.Namespace) -> int:
    from .core.fitting import fit

    result = fit(args.data, _load_params(args.params), joints=args.joints, segment=args.segment, footfalls=args.footfalls)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    result.params.save(out)
    if out.suffix.lower() != ".json":  # a YAML comment records where the values came from; loaders skip it
        out.write_text(f"# drake-gait fit {args.data}\n" + "".join(f"# {line}\n" for line in result.summary().splitlines())
                       + out.read_text())
    print(result.summary())
    if args.plot:
        from .fit_plots import write_fit_figures

        for path in write_fit_figures(result, Path(args.plot)):
            print(path)
    print(f"wrote {out}", file=sys.stderr)
    return 0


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

    p = sub.add_parser("fit", help="fit the basis functions and speed scalings (eqs 2-9) to joint angles from a CSV")
    p.add_argument("data", help="CSV: t (s), speed (m/s), q_<leg>_<joint> (rad), optional stance_<leg> (0/1)")
    p.add_argument("--out", required=True, help="fitted parameter file (YAML or JSON)")
    p.add_argument("--params", default=None, help="base parameters (timing, offsets, what is not fitted); default: the paper's")
    p.add_argument("--joints", nargs="+", default=None, metavar="JOINT", help="fit only these basis joints (shoulder ... hock)")
    p.add_argument("--footfalls", default=None, metavar="CSV", help="footfall times: columns leg, touchdown, liftoff (s)")
    p.add_argument("--segment", choices=("auto", "stance", "timing"), default="auto",
                   help="place samples on the cycle by measured events (footfalls, else stance columns), by the "
                        "generator's timing, or (auto) by events where a leg has them")
    p.add_argument("--plot", default=None, metavar="DIR", help="also draw data vs fit per joint into DIR")
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser("build-fmu", help="compile the C generator into FMI 2 and FMI 3 co-simulation FMUs")
    p.add_argument("--out", default="build/fmu", help="output folder")
    p.set_defaults(func=cmd_build_fmu)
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
