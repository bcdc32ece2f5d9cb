"""The ``drake-gait`` command line: a thin layer over the core, the plots, the report and the FMU build.

Each subcommand imports its module lazily so that ``drake-gait params`` does not pay for Drake.

Every command checks its inputs and its output location before any work. A user error (a bad value, an
unreadable file, an output place that cannot be written) is one line on stderr naming the value, the rule
and where it came from, with exit status 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Any

from .core import GaitParams, ParameterError, ProfileError, SpeedInputError
from .core.params import yaml_error_line

#: exit status of a user error (argparse's own, for bad options)
USAGE = 2


class CliError(ValueError):
    """A user error found by the command line itself (an option's value, an output place)."""


class _Parser(argparse.ArgumentParser):
    # argparse prints its usage block and then the error: keep it to one line, as every other error
    def error(self, message: str):
        self.exit(USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("drake-gait")
    except PackageNotFoundError:  # a source tree that was never installed
        from . import __version__

        return __version__


# ---------------------------------------------------------------------------------------------
# Checks that run before any work
# ---------------------------------------------------------------------------------------------


def _probe(folder: Path) -> str | None:
    """None when a file can be created in ``folder`` (tried, not guessed from permission bits: root
    ignores them, read-only mounts do not), else why not."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".drake-gait-probe-")
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    os.close(fd)
    os.unlink(name)
    return None


def check_out_dir(value: str, flag: str) -> Path:
    """The output folder ``value`` of option ``flag``, checked: a folder (or nothing yet) whose nearest
    existing ancestor is a writable folder. Nothing is created here."""
    path = Path(value).expanduser()
    try:
        if path.exists() and not path.is_dir():
            raise CliError(f"{flag} '{value}': exists and is a file, not a folder")
        anchor = path
        while not anchor.exists():
            anchor = anchor.parent
    except OSError as exc:
        raise CliError(f"{flag} '{value}': cannot be inspected ({exc.strerror or exc})") from None
    if not anchor.is_dir():
        raise CliError(f"{flag} '{value}': '{anchor}' is a file, so the folder cannot be created there")
    why = _probe(anchor)
    if why is not None:
        what = "the folder" if anchor == path else f"'{anchor}', where the folder would be created,"
        raise CliError(f"{flag} '{value}': {what} is not writable ({why})")
    return path


def check_out_file(value: str, flag: str) -> Path:
    """The output file ``value`` of option ``flag``, checked: not a folder, and its folder writable or
    creatable. Nothing is created here."""
    path = Path(value).expanduser()
    if value.endswith(("/", os.sep)) or path.is_dir():
        raise CliError(f"{flag} '{value}': is a folder, not a file")
    if path.exists() and not os.access(path, os.W_OK):
        raise CliError(f"{flag} '{value}': exists and is not writable")
    try:
        check_out_dir(str(path.parent), flag)
    except CliError as exc:
        raise CliError(str(exc).replace(f"{flag} '{path.parent}'", f"{flag} '{value}': its folder '{path.parent}'", 1)) from None
    return path


def check_in_file(value: str, flag: str) -> Path:
    path = Path(value).expanduser()
    if not path.exists():
        raise CliError(f"{flag} '{value}': file does not exist")
    if path.is_dir():
        raise CliError(f"{flag} '{value}': is a folder, not a file")
    if not os.access(path, os.R_OK):
        raise CliError(f"{flag} '{value}': file is not readable")
    return path


def _load_params(path: str | None, flag: str = "--params") -> GaitParams:
    if not path:
        return GaitParams()
    import yaml

    file = check_in_file(path, flag)
    kind = "JSON" if file.suffix.lower() == ".json" else "YAML"
    try:
        return GaitParams.load(file)
    except (yaml.YAMLError, json.JSONDecodeError) as exc:
        raise CliError(f"{flag} '{path}': not valid {kind} ({yaml_error_line(exc)})") from None
    except UnicodeDecodeError:
        raise CliError(f"{flag} '{path}': not a text file ({kind} expected)") from None
    except ParameterError as exc:
        raise CliError(f"{flag} '{path}': {exc}") from None


def _add_profile_args(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--profile", default="paper-ramp",
                    help="paper-ramp | constant:V | step:V0:V1:T | ramp:V0:V1:T | csv:PATH (m/s, s); speeds in "
                         "[0, max_speed], times >= 0")
    ap.add_argument("--duration", type=float, default=None, help="run time in s (paper-ramp: its length)")
    ap.add_argument("--dt", type=float, default=None, help="sample period in s (default: the parameters')")
    ap.add_argument("--params", default=None, help="parameter file (YAML or JSON); default: the paper's")


def profile_commands(args: argparse.Namespace, params: GaitParams):
    """The sampled speed commands an offline subcommand asks for: ``(params, t, speeds)``; every value
    checked (against the parameters' max_speed and the sample limit) before anything is computed."""
    from .core.profiles import parse_profile

    if args.dt is not None:
        try:
            params = params.replace(sample_period=args.dt)
        except ParameterError as exc:
            raise CliError(f"--dt {args.dt:g}: {exc}") from None
    prof = parse_profile(args.profile, args.duration, params.body_length, max_speed=params.max_speed,
                         sample_period=params.sample_period, where="--profile")
    t, v = prof.sample(params.sample_period, args.duration if args.duration is not None else prof.duration)
    return params, t, v


def _say(args: argparse.Namespace, msg: str) -> None:
    if not getattr(args, "quiet", False):
        print(msg, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------
# Commands
# ---------------------------------------------------------------------------------------------


def cmd_params(args: argparse.Namespace) -> int:
    p = _load_params(args.params)
    sys.stdout.write(p.to_json() + "\n" if args.format == "json" else p.to_yaml())
    return 0


def cmd_trajectory(args: argparse.Namespace) -> int:
    from .core.export import write_trajectory_csv
    from .core.generator import generate

    out = check_out_file(args.csv, "--csv")
    params, _, v = profile_commands(args, _load_params(args.params))
    _say(args, f"generating {len(v)} samples ({len(v) * params.sample_period:.3f} s) ...")
    traj = generate(v, params)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_trajectory_csv(traj, out)
    _say(args, f"wrote {out}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from .plots import write_figures

    out = check_out_dir(args.out, "--out")
    params, t, v = profile_commands(args, _load_params(args.params))
    paths = write_figures(params, v, out, progress=lambda msg: _say(args, msg))
    for p in paths:
        print(p)
    return 0


def _parse_sets(items: list[str]) -> dict[str, Any]:
    """``--set KEY=VALUE`` (repeatable): VALUE read as YAML (so 0.8, true, 1e9, [1, 2] are what they look
    like)."""
    import yaml

    from .core.params import yaml_load

    out: dict[str, Any] = {}
    for item in items:
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise CliError(f"--set '{item}': must be KEY=VALUE, e.g. --set plant.friction=0.8")
        if key in out:
            raise CliError(f"--set '{item}': key '{key}' is set twice on the command line")
        try:
            out[key] = yaml_load(text) if text.strip() else None
        except yaml.YAMLError as exc:
            raise CliError(f"--set '{item}': the value is not valid YAML ({yaml_error_line(exc)})") from None
    return out


def _absolute_profile(spec: str) -> str:
    # a csv: path on the command line is relative to the working folder, not to the scenario file
    if spec.startswith("csv:") and spec[4:]:
        return "csv:" + str(Path(spec[4:]).expanduser().resolve())
    return spec


def run_overrides(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, str]]:
    """The scenario overrides of ``run``'s options (``scenario.apply_overrides``) and where each came from."""
    overrides: dict[str, Any] = {}
    where: dict[str, str] = {}
    if args.profile is not None:
        overrides["profile"], where["profile"] = _absolute_profile(args.profile), "--profile"
    if args.duration is not None:
        overrides["duration"], where["duration"] = args.duration, "--duration"
    if args.params is not None:
        file = check_in_file(args.params, "--params")
        overrides["params"], where["params"] = str(file.resolve()), "--params"
    for key, value in _parse_sets(args.set or []).items():
        if key in overrides:
            raise CliError(f"--set '{key}={value}': '{key}' is already given by {where[key]}")
        # paths on the command line are relative to the working folder, not to the scenario file
        if key == "profile" and isinstance(value, str):
            value = _absolute_profile(value)
        elif key in ("params", "fmu") and isinstance(value, str) and value:
            value = str(Path(value).expanduser().resolve())
        overrides[key], where[key] = value, "--set"
    return overrides, where


def cmd_run(args: argparse.Namespace) -> int:
    if args.help_keys:
        from .scenario import scenario_keys

        for key, tp, default in scenario_keys():
            print(f"{key:40s} {tp:14s} default {default!r}")
        return 0
    if args.scenario is None:
        raise CliError("a scenario file is needed, e.g. drake-gait run diagrams/paper_ramp.yaml --out report")
    if args.out is None:
        raise CliError("--out DIR is needed (the report folder)")
    from .report import run_scenario_file

    out = check_out_dir(args.out, "--out")
    for c in args.compare or ():
        check_out_dir(str(out / "compare" / Path(c).stem), "--out")
    overrides, where = run_overrides(args)
    run_scenario_file(Path(args.scenario), out, progress=not args.quiet, compare=args.compare or (),
                      overrides=overrides, where=where, live=args.meshcat)
    return 0


def cmd_build_fmu(args: argparse.Namespace) -> int:
    out = check_out_dir(args.out, "--out")
    from .fmu_build import build_fmus

    for path in build_fmus(out):
        print(path)
    return 0


def cmd_fit(args: argparse.Namespace) -> int:
    data = check_in_file(args.data, "DATA")
    out = check_out_file(args.out, "--out")
    plot_dir = check_out_dir(args.plot, "--plot") if args.plot else None
    footfalls = check_in_file(args.footfalls, "--footfalls") if args.footfalls else None
    base = _load_params(args.params)
    from .core.fitting import fit

    result = fit(data, base, joints=args.joints, segment=args.segment, footfalls=footfalls)
    out.parent.mkdir(parents=True, exist_ok=True)
    result.params.save(out)
    if out.suffix.lower() != ".json":  # a YAML comment records where the values came from; loaders skip it
        out.write_text(f"# drake-gait fit {args.data}\n" + "".join(f"# {line}\n" for line in result.summary().splitlines())
                       + out.read_text())
    print(result.summary())
    if plot_dir is not None:
        from .fit_plots import write_fit_figures

        for path in write_fit_figures(result, plot_dir):
            print(path)
    _say(args, f"wrote {out}")
    return 0


# --- campaign / tune (drake_gait/campaign.py, drake_gait/tune.py) ---------------------------------


def cmd_campaign(args: argparse.Namespace) -> int:
    out = check_out_dir(args.out, "--out")
    from .campaign import run_campaign

    res = run_campaign(Path(args.spec), out, workers=args.workers, scheduler=args.scheduler,
                       progress=not args.quiet, retry_failed=args.retry_failed, connect_timeout=args.connect_timeout)
    print(f"{len(res.rows)} runs ({res.ran} run now, {res.skipped} already in {args.out}), {res.failed} raised; "
          f"wrote {', '.join(str(p) for p in res.files.values())}", file=sys.stderr)
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    out = check_out_dir(args.out, "--out")
    best = check_out_file(args.write_best, "--write-best") if args.write_best else None
    from .tune import run_tune

    res = run_tune(Path(args.spec), out, trials=args.trials, storage=args.storage, workers=args.workers,
                   scheduler=args.scheduler, write_best=best,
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


def _add_campaign_parsers(sub, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("campaign", parents=[common], help="run every variant of a scenario (a grid, seeded random profiles) on Dask")
    p.add_argument("spec", help="campaign spec YAML (scenario, duration, grid, random)")
    p.add_argument("--out", required=True, help="campaign folder (results.csv, index.html, runs/); re-running "
                                                "into it skips the runs already recorded")
    p.add_argument("--retry-failed", action="store_true", help="run again the variants recorded with an error")
    _add_cluster_args(p)
    p.set_defaults(func=cmd_campaign)

    p = sub.add_parser("tune", parents=[common], help="an Optuna study over a scenario's parameters, each trial scored by a campaign")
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
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of an error (for reporting a bug)")
    ap = _Parser(prog="drake-gait", description=__doc__.splitlines()[0], parents=[common])
    ap.add_argument("--version", action="version", version=f"drake-gait {_version()}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("params", parents=[common], help="print the full parameter set (defaults: the paper's)")
    p.add_argument("--format", choices=("yaml", "json"), default="yaml")
    p.add_argument("--params", default=None, help="load this file first (to check or convert it)")
    p.set_defaults(func=cmd_params)

    p = sub.add_parser("trajectory", parents=[common], help="write the generated trajectory of a speed profile as CSV")
    _add_profile_args(p)
    p.add_argument("--csv", required=True, help="output CSV path (its folder is created if need be)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=cmd_trajectory)

    p = sub.add_parser("plot", parents=[common], help="write PNGs reproducing the paper's figures")
    _add_profile_args(p)
    p.add_argument("--out", required=True, help="output folder (created if need be)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("run", parents=[common], help="simulate a scenario file from diagrams/ and write its report",
                       description="Simulate a scenario file and write its report. --profile, --duration, --params "
                                   "and --set override the file's keys (validated like the file) for this run and "
                                   "every --compare run.")
    p.add_argument("scenario", nargs="?", help="a scenario YAML, e.g. diagrams/paper_ramp.yaml")
    p.add_argument("--out", help="report folder (created after the simulation; checked before it)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--compare", action="append", metavar="SCENARIO",
                   help="also run this scenario (repeatable): its report in OUT/compare/<name>/, the runs side by "
                        "side in OUT/comparison.html and comparison.json")
    p.add_argument("--profile", default=None, help="override the scenario's profile (syntax as for trajectory)")
    p.add_argument("--duration", type=float, default=None, help="override the scenario's duration, s")
    p.add_argument("--params", default=None, help="override the scenario's parameters with this file (YAML/JSON)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override one scenario key (repeatable), e.g. --set plant.friction=0.8; VALUE is read as "
                        "YAML; --help-keys lists the keys")
    p.add_argument("--meshcat", action="store_true",
                   help="watch the run live in a browser (prints Meshcat's address; paced at real time)")
    p.add_argument("--help-keys", action="store_true", help="list every scenario key (for --set), its type and default")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("fit", parents=[common],
                       help="fit the basis functions and speed scalings (eqs 2-9) to joint angles from a CSV")
    p.add_argument("data", help="CSV: t (s), speed (m/s), q_<leg>_<joint> (rad), optional stance_<leg> (0/1)")
    p.add_argument("--out", required=True, help="fitted parameter file, YAML or JSON (its folder is created if need be)")
    p.add_argument("--params", default=None, help="base parameters (timing, offsets, what is not fitted); default: the paper's")
    p.add_argument("--joints", nargs="+", default=None, metavar="JOINT", help="fit only these basis joints (shoulder ... hock)")
    p.add_argument("--footfalls", default=None, metavar="CSV", help="footfall times: columns leg, touchdown, liftoff (s)")
    p.add_argument("--segment", choices=("auto", "stance", "timing"), default="auto",
                   help="place samples on the cycle by measured events (footfalls, else stance columns), by the "
                        "generator's timing, or (auto) by events where a leg has them")
    p.add_argument("--plot", default=None, metavar="DIR", help="also draw data vs fit per joint into DIR")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser("build-fmu", parents=[common],
                       help="compile the C generator into FMI 2 and FMI 3 co-simulation FMUs (default folder: build/fmu)")
    p.add_argument("--out", default="build/fmu", help="output folder (default: build/fmu, relative to the working folder)")
    p.set_defaults(func=cmd_build_fmu)
    _add_campaign_parsers(sub, common)
    return ap


def _one_line(msg: str) -> str:
    return re.sub(r"\s*\n\s*", " ", str(msg)).strip()


def _show_warning(message, category, filename, lineno, file=None, line=None):
    # a warning for the user, not for a developer: one line, no source line
    print(f"drake-gait: warning: {_one_line(message)}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a bad option (its one line is already on stderr)
        return exc.code if isinstance(exc.code, int) else USAGE
    debug = getattr(args, "debug", False)
    # scenario.ScenarioError is a ValueError (importing it here would load Drake for `params`)
    user_errors = (CliError, ParameterError, ProfileError, SpeedInputError, OSError, ValueError)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        if not debug:
            warnings.showwarning = _show_warning
        try:
            return args.func(args)
        except KeyboardInterrupt:
            if debug:
                raise
            print(f"drake-gait {args.command}: interrupted", file=sys.stderr)
            return 130
        except user_errors as exc:
            if debug:
                raise
            print(f"drake-gait {args.command}: error: {_one_line(exc)}", file=sys.stderr)
            return USAGE
        except Exception as exc:  # a bug, not the user's doing: still no traceback unless asked
            if debug:
                raise
            print(f"drake-gait {args.command}: internal error: {type(exc).__name__}: {_one_line(exc)} "
                  "(rerun with --debug for the traceback)", file=sys.stderr)
            return 1


if __name__ == "__main__":
    raise SystemExit(main())
