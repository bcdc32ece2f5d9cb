"""``drake-gait campaign SPEC --out DIR``: every variant of a base scenario, run on Dask.

A campaign spec (YAML) names a base scenario and what to vary::

    scenario: diagrams/trot.yaml        # the base scenario, relative to the spec file
    duration: 4.0                       # optional: overrides the base's duration
    grid:                               # cartesian product; keys are scenario paths (load_scenario overrides)
      profile: ["constant:1.19", "constant:2.69"]
      plant.friction: [0.6, 1.0]
    random:                             # optional: seeded random variants on top of the grid (see plan())
      samples: 20
      seed: 1
      profile: {kind: smooth, max_speed: 4.5, max_accel: 1.5, duration: 20}
      push: {force: [-40, 40], duration: 0.2}     # a forward/backward trunk push (scenario key push)

Every variant is the base scenario with its values applied through :func:`drake_gait.scenario.load_scenario`'s
overrides, so a variant is validated exactly as ``drake-gait run`` would validate the edited file. All variants
are loaded before the first run is submitted: a bad key or value stops the campaign before any work.

Each run is ``drake_gait.run.simulate`` (no Meshcat recording) and ``drake_gait.report.compute_metrics``, the same
numbers as ``drake-gait run``'s ``metrics.json``, written to ``DIR/runs/<id>/metrics.json``. ``<id>`` is a hash
of the variant (the base scenario's text and path, the values, the random sample), so re-running a campaign
into the same ``DIR`` skips what is already recorded. A run that raises is recorded with its one-line error
(``DIR/runs/<id>/run.json``) and the campaign goes on. The campaign writes ``DIR/results.csv`` (one row per run)
and ``DIR/index.html`` (fall rates per gait and per varied value, distributions of contact agreement and speed
ratio).

Files are written by the process that runs the campaign, not by the workers; the workers read the base scenario
(and the random profiles in ``DIR/profiles/``), so on a multi-machine cluster those must be on a shared filesystem.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import hashlib
import html
import itertools
import json
import logging
import math
import os
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .core.params import GAITS, LEGS
from .scenario import ScenarioError, check_override_path, load_scenario

#: seconds to wait for a running scheduler (--scheduler) before giving up
CONNECT_TIMEOUT = 5.0
SPEC_KEYS = ("scenario", "duration", "grid", "random")
RANDOM_KEYS = ("samples", "seed", "profile", "push")
PUSH_KEYS = ("force", "duration", "start")
PROFILE_KEYS = ("kind", "max_speed", "max_accel", "duration")
PROFILE_KINDS = ("smooth",)
#: the results.csv columns after the varied values
RESULT_COLUMNS = (
    "status", "error", "fell", "fall_time", "fall_reason", "gait_at_end", "gaits", "distance_m", "speed_ratio",
    "contact_agreement", *(f"contact_agreement_{leg}" for leg in LEGS), "joint_rms_rad", "realtime_factor",
    "sim_wall_time_s", "wall_time_s", "worker",
)


class CampaignError(ValueError):
    """A campaign (or tune) spec or option that cannot be run; the message names the file, the key and the rule."""


@dataclass(frozen=True)
class RandomProfile:
    kind: str
    max_speed: float
    max_accel: float
    duration: float


@dataclass(frozen=True)
class RandomPush:
    #: forward force range, N (negative: backward)
    force: tuple[float, float]
    #: how long each push lasts, s
    duration: float
    #: when it begins, s; None: in the middle half of the run, [0.25, 0.75] x its duration
    start: tuple[float, float] | None


@dataclass(frozen=True)
class RandomSpec:
    samples: int
    seed: int
    profile: RandomProfile | None
    push: RandomPush | None = None


@dataclass(frozen=True)
class CampaignSpec:
    """A validated spec. ``extra`` holds the top-level keys a caller allowed beyond SPEC_KEYS (tune's ``space``)."""

    path: Path
    scenario: Path
    duration: float | None
    grid: dict[str, list]
    random: RandomSpec | None
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Variant:
    """One run: ``overrides`` go to load_scenario; ``values`` are the varied values results.csv shows."""

    id: str
    values: dict
    overrides: dict
    profile_csv: tuple | None = None  # (path, times, speeds) of a random profile to write before running


# ---------------------------------------------------------------------------------------------
# The spec
# ---------------------------------------------------------------------------------------------


def _number(where: str, value: Any, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise CampaignError(f"{where} = {value!r} must be a finite number")
    if positive and not value > 0:
        raise CampaignError(f"{where} = {value!r} must be > 0")
    return float(value)


def _int(where: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise CampaignError(f"{where} = {value!r} must be an integer >= {low}")
    return value


def _mapping(where: str, value: Any, known: tuple[str, ...]) -> Mapping:
    if not isinstance(value, Mapping):
        raise CampaignError(f"{where} must be a mapping, not {value!r}")
    for key in value:
        if key not in known:
            raise CampaignError(f"{where}: unknown key '{key}' (known: {', '.join(known)})")
    return value


def load_spec(path: str | Path, extra_keys: tuple[str, ...] = (), require_variation: bool = True) -> CampaignSpec:
    """Read and validate a campaign spec (every variant is checked later by :func:`plan`).

    ``extra_keys``: further top-level keys the caller parses itself (returned in ``extra``).
    ``require_variation``: a spec with neither ``grid`` nor ``random`` is refused (a campaign of one run is
    ``drake-gait run``); tune allows it (each trial is then one run of the base).
    """
    path = Path(path)
    if not path.is_file():
        raise CampaignError(f"spec file '{path}' does not exist")
    where = f"spec '{path}'"
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise CampaignError(f"{where} is not valid YAML: {' '.join(str(exc).split())}") from None
    raw = _mapping(where, raw, SPEC_KEYS + extra_keys)
    if "scenario" not in raw:
        raise CampaignError(f"{where}: key 'scenario' (the base scenario file) is required")
    if not isinstance(raw["scenario"], str) or not raw["scenario"]:
        raise CampaignError(f"{where}: key 'scenario' = {raw['scenario']!r} must be a scenario file path")
    scenario = Path(raw["scenario"]).expanduser()
    scenario = scenario if scenario.is_absolute() else path.resolve().parent / scenario
    if not scenario.is_file():
        raise CampaignError(f"{where}: key 'scenario': scenario file '{scenario}' does not exist")
    duration = raw.get("duration")
    if duration is not None:
        duration = _number(f"{where}: key 'duration'", duration)
    grid: dict[str, list] = {}
    if "grid" in raw:
        g = raw["grid"]
        if not isinstance(g, Mapping) or not g:
            raise CampaignError(f"{where}: key 'grid' = {g!r} must be a non-empty mapping of scenario paths to lists "
                                "of values")
        for key, values in g.items():
            if not isinstance(values, list) or not values:
                raise CampaignError(f"{where}: grid key '{key}' = {values!r} must be a non-empty list of values")
            if key == "duration" and duration is not None:
                raise CampaignError(f"{where}: grid key 'duration' and key 'duration' both set the duration")
            # the path alone, so a misspelt key is named as such (its values are checked per variant in plan())
            check_override_path(key, scenario, where=f"{where}: grid key")
            grid[str(key)] = list(values)
    rnd = None
    if "random" in raw:
        rnd = _random_spec(where, raw["random"])
    if require_variation and not grid and rnd is None:
        raise CampaignError(f"{where}: varies nothing: give 'grid' or 'random' (`drake-gait run` runs one scenario)")
    return CampaignSpec(path=path, scenario=scenario, duration=duration, grid=grid, random=rnd,
                        extra={k: raw[k] for k in extra_keys if k in raw})


def _random_spec(spec_where: str, raw: Any) -> RandomSpec:
    def where(sub: str = "") -> str:
        return f"{spec_where}: key 'random{'.' + sub if sub else ''}'"

    raw = _mapping(where(), raw, RANDOM_KEYS)
    if "samples" not in raw:
        raise CampaignError(f"{where('samples')} (how many random variants) is required")
    samples = _int(where('samples'), raw["samples"], 1)
    seed = _int(where('seed'), raw.get("seed", 0), 0)
    profile = None
    push = None
    if "push" in raw:
        p = _mapping(where("push"), raw["push"], PUSH_KEYS)
        force = _range(where("push.force"), p.get("force"), "N", low=None)
        start = None if p.get("start") is None else _range(where("push.start"), p["start"], "s", low=0.0)
        push = RandomPush(force=force, duration=_number(where("push.duration"), p.get("duration")), start=start)
    if "profile" in raw:
        p = _mapping(where('profile'), raw["profile"], PROFILE_KEYS)
        for key in PROFILE_KEYS:
            if key not in p:
                raise CampaignError(f"{where('profile.' + key)} is required (a smooth profile takes {', '.join(PROFILE_KEYS)})")
        if p["kind"] not in PROFILE_KINDS:
            raise CampaignError(f"{where('profile.kind')} = {p['kind']!r} must be one of {', '.join(PROFILE_KINDS)}")
        profile = RandomProfile(kind=p["kind"], max_speed=_number(where('profile.max_speed'), p["max_speed"]),
                                max_accel=_number(where('profile.max_accel'), p["max_accel"]),
                                duration=_number(where('profile.duration'), p["duration"]))
    if profile is None and push is None:
        raise CampaignError(f"{where()}: varies nothing: give 'profile' or 'push'")
    return RandomSpec(samples=samples, seed=seed, profile=profile, push=push)


def _range(where: str, value: Any, unit: str, low: float | None) -> tuple[float, float]:
    if not (isinstance(value, list) and len(value) == 2):
        raise CampaignError(f"{where} = {value!r} must be a range [low, high] in {unit}")
    lo, hi = (_number(where, v, positive=False) for v in value)
    if not lo < hi:
        raise CampaignError(f"{where} = {value!r} must have low < high")
    if low is not None and lo < low:
        raise CampaignError(f"{where} = {value!r} must lie at or above {low:g} {unit}")
    return lo, hi


def smooth_profile(rng: np.random.Generator, max_speed: float, max_accel: float,
                   duration: float) -> tuple[np.ndarray, np.ndarray]:
    """A random speed profile (knots of a piecewise-linear command, as ``csv:`` profiles interpolate): plateaus of
    0.5-3 s joined by ramps at 30-100 % of ``max_accel``; each new target is a stop (0 m/s) with probability 1/4,
    else uniform in [0, max_speed]. Between knots the command is linear, so its acceleration never exceeds
    ``max_accel`` and its speed stays in [0, max_speed]."""
    t, v = [0.0], [float(rng.uniform(0.0, max_speed))]
    while t[-1] < duration:
        t.append(t[-1] + float(rng.uniform(0.5, 3.0)))
        v.append(v[-1])
        target = 0.0 if rng.random() < 0.25 else float(rng.uniform(0.0, max_speed))
        ramp = abs(target - v[-1]) / (float(rng.uniform(0.3, 1.0)) * max_accel)
        if ramp > 0.0:
            t.append(t[-1] + ramp)
            v.append(target)
    t_arr, v_arr = np.array(t), np.array(v)
    keep = t_arr < duration
    end = float(np.interp(duration, t_arr, v_arr))
    return np.append(t_arr[keep], duration), np.append(v_arr[keep], end)


def _digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _describe(values: Mapping) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items())


def random_sets(rnd: RandomSpec) -> tuple[str, ...]:
    """The scenario keys a random variant sets itself (the grid's values of these are the grid's runs only)."""
    return (("profile",) if rnd.profile is not None else ()) + (("push.force_x", "push.start") if rnd.push else ())


def _sets(key: str, rnd: RandomSpec) -> bool:
    # a grid key under push (push.duration, push) is the random push's too
    return key in random_sets(rnd) or (rnd.push is not None and (key == "push" or key.startswith("push.")))


def _product(grid: Mapping[str, list]) -> list[dict]:
    return [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())]


def varied_keys(spec: CampaignSpec) -> list[str]:
    """The results.csv columns of the varied values."""
    keys = list(spec.grid)
    if spec.random is not None:
        keys += [k for k in random_sets(spec.random) if k not in keys] + ["random.sample"]
    return keys


def plan(spec: CampaignSpec, out_dir: Path, base_overrides: Mapping[str, Any] | None = None,
         base_where: str = "space") -> list[Variant]:
    """Every variant of ``spec``, each loaded once through load_scenario so that a bad value is refused before any
    run. ``base_overrides`` (tune's trial values) apply to every variant, under the grid's values; an error in
    one of them says it came from ``base_where``.

    The variants: every point of the grid; then, with ``random``, each random sample at every point of the grid
    of the other keys (those random_sets leaves: a random profile replaces the grid's profiles, a random push
    the grid's push keys; the frictions stay). Without a grid, the random samples alone; with neither (a tune
    spec), one run of the base."""
    base_overrides = dict(base_overrides or {})
    scenario_text = spec.scenario.read_text()
    where = f"spec '{spec.path}'"
    cells: list[tuple[dict, int | None]] = []
    if spec.grid or spec.random is None:
        cells += [(point, None) for point in _product(spec.grid)]
    if spec.random is not None:
        rest = {k: v for k, v in spec.grid.items() if not _sets(k, spec.random)}
        cells += [(point, i) for point in _product(rest) for i in range(spec.random.samples)]
    # where each override comes from, for load_scenario's messages ("key 'plant.friction' (from grid) = ...")
    sources = {k: base_where for k in base_overrides}
    sources.update({"duration": "the spec's duration", "profile": "random.profile",
                    **dict.fromkeys(("push.start", "push.duration", "push.force_x"), "random.push")})
    sources.update(dict.fromkeys(spec.grid, "grid"))
    variants = []
    for point, sample in cells:
        overrides = dict(base_overrides)
        if spec.duration is not None:
            overrides["duration"] = spec.duration
        overrides.update(point)
        values = dict(point)
        key: dict = {"scenario": str(spec.scenario.resolve()), "text": scenario_text, "set": overrides}
        profile_csv = None
        push_rng = None
        if sample is not None:
            rnd = spec.random
            key["random"] = {"seed": rnd.seed, "sample": sample,
                             "profile": rnd.profile and dataclasses.asdict(rnd.profile),
                             "push": rnd.push and dataclasses.asdict(rnd.push)}
            vid = _digest(key)
            values["random.sample"] = sample
            if rnd.profile is not None:
                rp = rnd.profile
                # the same sample drives the same command at every grid point
                t, v = smooth_profile(np.random.default_rng([rnd.seed, sample]), rp.max_speed, rp.max_accel, rp.duration)
                csv_path = (Path(out_dir) / "profiles" / f"{vid}.csv").resolve()
                profile_csv = (csv_path, t, v)
                overrides["profile"] = f"csv:{csv_path}"
                overrides.setdefault("duration", rp.duration)
                values["profile"] = f"random:{rp.kind}"
            if rnd.push is not None:  # drawn once the run's duration is known (below); a stream of its own
                push_rng = np.random.default_rng([rnd.seed, sample, 1])
        else:
            vid = _digest(key)
        variants.append(_checked(spec, Variant(id=vid, values=values, overrides=overrides, profile_csv=profile_csv),
                                 push_rng, sources))
    ids = [v.id for v in variants]
    if len(set(ids)) < len(ids):
        raise CampaignError(f"{where}: the grid repeats a variant (every combination must differ)")
    return variants


def _checked(spec: CampaignSpec, var: Variant, push_rng: np.random.Generator | None, sources: dict) -> Variant:
    """``var`` loaded through load_scenario (a refused value fails here, before any run), with its random push
    drawn: the force uniform in its range, the start uniform in its range (default: the run's middle half)."""
    where = f"spec '{spec.path}'"

    def load(overrides: dict):
        check = dict(overrides)
        if var.profile_csv is not None:
            # the random profile's file is written only when its run is submitted: a standing command in its
            # place (its top speed is checked against the generator's below)
            check["profile"] = "constant:0"
        try:
            return load_scenario(spec.scenario, check, where=sources)
        except ScenarioError as exc:
            raise CampaignError(f"{where}: variant ({_describe(var.values) or 'the base'}): {exc}") from None

    loaded = load(var.overrides)
    rp = spec.random.profile if spec.random is not None else None
    if var.profile_csv is not None and rp.max_speed > loaded.gait_params.max_speed:
        raise CampaignError(f"{where}: key 'random.profile.max_speed' = {rp.max_speed!r} must be <= the generator's "
                            f"max_speed = {loaded.gait_params.max_speed} m/s (it clamps above)")
    if push_rng is None:
        return var
    push = spec.random.push
    start = push.start or (0.25 * loaded.duration, 0.75 * loaded.duration)
    force = float(push_rng.uniform(*push.force))
    begin = float(push_rng.uniform(*start))
    overrides = {**var.overrides, "push.start": begin, "push.duration": push.duration, "push.force_x": force}
    load(overrides)
    return dataclasses.replace(var, overrides=overrides,
                               values={**var.values, "push.force_x": force, "push.start": begin})


def write_profile(variant: Variant) -> None:
    if variant.profile_csv is None:
        return
    path, t, v = variant.profile_csv
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("t", "speed"))
        w.writerows((repr(float(a)), repr(float(b))) for a, b in zip(t, v))
    tmp.replace(path)


# ---------------------------------------------------------------------------------------------
# One run (on a worker)
# ---------------------------------------------------------------------------------------------


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except ValueError:  # not on a Dask worker (called directly)
        return f"pid {os.getpid()}"


def run_variant(task: Mapping) -> dict:
    """Run one variant: ``{"id", "scenario", "overrides"}`` -> a record with the metrics (``drake-gait run``'s
    metrics.json content), or with the one-line error of whatever raised."""
    start = time.perf_counter()
    record: dict = {"id": task["id"], "worker": _worker_name()}
    try:
        from .report import compute_metrics
        from .run import simulate

        loaded = load_scenario(task["scenario"], task["overrides"], where="campaign override")
        run = simulate(loaded, record=False)
        record["metrics"] = compute_metrics(run)
        # the generator's dominant gait per sample: which gaits a run reached, and which it was in when it ended
        # (at its fall, for a run that fell)
        dominant = np.argmax(run.likelihoods, axis=1) if len(run.likelihoods) else np.array([], int)
        record["gaits"] = [GAITS[i] for i in sorted(set(dominant.tolist()))]
        record["gait_at_end"] = GAITS[int(dominant[-1])] if len(dominant) else None
        record["status"] = "ok"
    except Exception as exc:  # a run that raises is a result of the campaign, not its end
        record["status"] = "error"
        record["error"] = _one_line(exc)
    record["wall_time_s"] = time.perf_counter() - start
    return record


def task_of(spec: CampaignSpec, variant: Variant) -> dict:
    return {"id": variant.id, "scenario": str(spec.scenario.resolve()), "overrides": variant.overrides}


# ---------------------------------------------------------------------------------------------
# The run store (DIR/runs/<id>/)
# ---------------------------------------------------------------------------------------------


def run_dir(out_dir: Path, vid: str) -> Path:
    return Path(out_dir) / "runs" / vid


def stored(out_dir: Path, vid: str) -> dict | None:
    """The recorded result of run ``vid`` in ``out_dir`` (None if it has not finished there)."""
    path = run_dir(out_dir, vid) / "run.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:  # a file cut short by a killed campaign: run it again
        return None


def store(out_dir: Path, variant: Variant, record: dict) -> dict:
    """Write a worker's record into ``out_dir/runs/<id>/`` (metrics.json as ``drake-gait run`` writes it, run.json
    with the row); returns the row."""
    d = run_dir(out_dir, variant.id)
    d.mkdir(parents=True, exist_ok=True)
    m = record.get("metrics")
    if m is not None:
        (d / "metrics.json").write_text(json.dumps(m, indent=2, allow_nan=False) + "\n")
    row = result_row(variant, record)
    saved = {"id": variant.id, "values": variant.values, "overrides": variant.overrides, "row": row}
    tmp = d / "run.json.tmp"
    tmp.write_text(json.dumps(saved, indent=2, allow_nan=False, default=str) + "\n")
    tmp.replace(d / "run.json")  # atomic: a killed campaign leaves no half-written record
    return row


def result_row(variant: Variant, record: dict) -> dict:
    row: dict = {"id": variant.id, **variant.values}
    m = record.get("metrics")
    row.update({"status": record["status"], "error": record.get("error"), "worker": record.get("worker"),
                "wall_time_s": record.get("wall_time_s")})
    if m is not None:
        per_foot = m["contact_agreement"]["per_foot"]
        row.update({
            "fell": m["fell"], "fall_time": m["fall_time"], "fall_reason": m["fall_reason"],
            "gait_at_end": record.get("gait_at_end"), "gaits": " ".join(record.get("gaits", ())),
            "distance_m": m["distance_m"], "speed_ratio": m["mean_speed_mps"]["overall"]["ratio"],
            "contact_agreement": m["contact_agreement"]["overall"],
            **{f"contact_agreement_{leg}": per_foot[leg] for leg in LEGS},
            "joint_rms_rad": m["joint_rms_error_rad"]["overall"], "realtime_factor": m["realtime_factor"],
            "sim_wall_time_s": m["wall_time_s"], "duration_s": m["duration_s"],
        })
    return row


# ---------------------------------------------------------------------------------------------
# Dask
# ---------------------------------------------------------------------------------------------


def check_address(address: str) -> str:
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, loc = parse_address(address, strict=True)
        if scheme in ("tcp", "tls", "ws", "wss"):
            parse_host_port(loc)
    except ValueError as exc:
        raise CampaignError(f"--scheduler {address!r} is not a scheduler address like tcp://HOST:PORT ({exc})") from None
    return address


def probe_scheduler(address: str, timeout: float) -> None:
    """Ask ``address`` who it is, within ``timeout`` s in all. Client's own timeout bounds the TCP connect but not
    the handshake after it: a port whose listener never answers (or answers garbage) would hang it or fail deep
    inside the protocol."""
    import asyncio

    from distributed.core import rpc

    async def identity() -> dict:
        async with rpc(address, timeout=timeout) as r:
            return await r.identity()

    try:
        who = asyncio.run(asyncio.wait_for(identity(), timeout))
    except (OSError, TimeoutError) as exc:
        raise CampaignError(f"--scheduler {address!r}: no Dask scheduler answered within {timeout:g} s "
                            f"({_one_line(exc)})") from None
    except Exception as exc:  # something else listens there: its bytes are no Dask message
        raise CampaignError(f"--scheduler {address!r}: what answered there is not a Dask scheduler "
                            f"({_one_line(exc)[:200]})") from None
    if not isinstance(who, dict) or who.get("type") != "Scheduler":
        kind = who.get("type") if isinstance(who, dict) else type(who).__name__
        raise CampaignError(f"--scheduler {address!r}: what answered there is a Dask {kind}, not a scheduler")


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None,
                connect_timeout: float = CONNECT_TIMEOUT) -> Iterator:
    """A Dask client: on the running cluster at ``scheduler``, or on an embedded LocalCluster of ``workers``
    single-threaded processes (default: one per core; each simulation holds the GIL, so threads would not help)."""
    from distributed import Client, LocalCluster

    if scheduler is not None and workers is not None:
        raise CampaignError("--workers and --scheduler are alternatives (a running cluster has its own workers)")
    if scheduler is not None:
        check_address(scheduler)
        probe_scheduler(scheduler, connect_timeout)
        try:
            client = Client(scheduler, timeout=f"{connect_timeout}s")
        except (OSError, TimeoutError) as exc:
            raise CampaignError(f"--scheduler {scheduler!r}: no Dask scheduler answered within {connect_timeout:g} s "
                                f"({_one_line(exc)})") from None
        with client:
            yield client
        return
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if workers < 1:
        raise CampaignError(f"--workers = {workers} must be >= 1")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def check_cluster_args(workers: int | None, scheduler: str | None, connect_timeout: float) -> None:
    """Refuse bad cluster options before the spec is even read (dask_client would, but only once runs are due)."""
    if scheduler is not None and workers is not None:
        raise CampaignError("--workers and --scheduler are alternatives (a running cluster has its own workers)")
    if workers is not None and workers < 1:
        raise CampaignError(f"--workers = {workers} must be >= 1")
    if not connect_timeout > 0:
        raise CampaignError(f"--connect-timeout = {connect_timeout!r} must be > 0 s")
    if scheduler is not None:
        check_address(scheduler)


def worker_count(client) -> int:
    return max(1, len(client.scheduler_info().get("workers", {})))


# ---------------------------------------------------------------------------------------------
# The campaign
# ---------------------------------------------------------------------------------------------


@dataclass
class CampaignResult:
    rows: list[dict]
    ran: int
    skipped: int
    failed: int
    wall_time: float
    files: dict[str, Path]


def run_campaign(spec_path: str | Path, out_dir: str | Path, workers: int | None = None, scheduler: str | None = None,
                 progress: bool = True, retry_failed: bool = False, connect_timeout: float = CONNECT_TIMEOUT,
                 client=None) -> CampaignResult:
    """The ``drake-gait campaign`` command (see the module docstring). ``client``: an existing Dask client to use
    instead of ``workers`` / ``scheduler``. ``retry_failed``: run again the variants recorded with an error."""
    start = time.perf_counter()
    if client is None:
        check_cluster_args(workers, scheduler, connect_timeout)
    spec = load_spec(spec_path)
    out_dir = Path(out_dir)
    variants = plan(spec, out_dir)
    records = {v.id: stored(out_dir, v.id) for v in variants}
    todo = [v for v in variants if records[v.id] is None
            or (retry_failed and records[v.id]["row"]["status"] != "ok")]
    out_dir.mkdir(parents=True, exist_ok=True)
    rows: dict[str, dict] = {v.id: records[v.id]["row"] for v in variants if records[v.id] is not None}
    failed = 0
    if todo:
        ctx = contextlib.nullcontext(client) if client is not None else dask_client(workers, scheduler, connect_timeout)
        with ctx as c:
            failed = _run_all(c, spec, out_dir, todo, rows, progress)
    ordered = [rows[v.id] for v in variants]
    files = write_results(spec, out_dir, ordered)
    return CampaignResult(rows=ordered, ran=len(todo), skipped=len(variants) - len(todo), failed=failed,
                          wall_time=time.perf_counter() - start, files=files)


def _run_all(client, spec: CampaignSpec, out_dir: Path, todo: list[Variant], rows: dict, progress: bool) -> int:
    from distributed import as_completed
    from tqdm import tqdm

    by_key = {}
    for v in todo:
        write_profile(v)
        # pure=False: the same variant submitted again (--retry-failed) must run again, not be served from memory
        fut = client.submit(run_variant, task_of(spec, v), key=f"drake-gait-run-{v.id}-{time.time_ns()}", pure=False)
        by_key[fut.key] = (v, fut)
    failed = 0
    with tqdm(total=len(todo), desc="campaign", unit="run", disable=not progress, dynamic_ncols=True) as bar:
        for fut in as_completed([f for _, f in by_key.values()]):
            v, _ = by_key[fut.key]
            try:
                record = fut.result()
            except Exception as exc:  # the worker itself died (KilledWorker) or the task was lost
                record = {"id": v.id, "status": "error", "error": _one_line(exc), "worker": None}
            rows[v.id] = store(out_dir, v, record)
            failed += rows[v.id]["status"] != "ok"
            bar.set_postfix_str(f"done {bar.n + 1 - failed}, failed {failed}, remaining {bar.total - bar.n - 1}",
                                refresh=False)
            bar.update(1)
    return failed


# ---------------------------------------------------------------------------------------------
# results.csv and index.html
# ---------------------------------------------------------------------------------------------


def _csv_value(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return v


def write_results(spec: CampaignSpec, out_dir: Path, rows: list[dict]) -> dict[str, Path]:
    varied = varied_keys(spec)
    columns = ["id", *varied, *RESULT_COLUMNS]
    path = out_dir / "results.csv"
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: _csv_value(r.get(c)) for c in columns})
    files = {"results.csv": path}
    files.update(write_html(spec, out_dir, rows, varied))
    return files


def _rate(rows: list[dict]) -> str:
    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        return "n/a"
    falls = sum(1 for r in ok if r["fell"])
    return f"{falls} / {len(ok)} ({falls / len(ok):.0%})"


def _mean(rows: list[dict], key: str) -> str:
    vals = [r[key] for r in rows if r["status"] == "ok" and r.get(key) is not None]
    return f"{np.mean(vals):.3f}" if vals else "n/a"


def write_html(spec: CampaignSpec, out_dir: Path, rows: list[dict], varied: list[str]) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok"]
    errors = [r for r in rows if r["status"] != "ok"]
    files: dict[str, Path] = {}
    # a gait's fall rate: of the runs whose generator reached that gait, those that fell while in it
    gait_rows = []
    for gait in GAITS:
        reached = [r for r in ok if gait in (r.get("gaits") or "").split()]
        if not reached:
            continue
        falls = sum(1 for r in reached if r["fell"] and r.get("gait_at_end") == gait)
        gait_rows.append(f"<tr><td>{gait.replace('_', ' ')}</td><td>{len(reached)}</td><td>{falls}</td>"
                         f"<td>{falls / len(reached):.0%}</td></tr>")
    value_tables = []
    for key in varied:
        if key == "random.sample":  # an index, not a value: the runs of one sample differ in everything else
            continue
        cells = []
        # grouped by their JSON text: grid values may be lists or mappings
        groups: dict[str, list[dict]] = {}
        for r in rows:
            groups.setdefault(json.dumps(r.get(key), sort_keys=True, default=str), []).append(r)
        for text, sel in groups.items():
            value = json.loads(text)
            value = "(the base's)" if value is None else value
            cells.append(f"<tr><td><code>{html.escape(str(value))}</code></td><td>{len(sel)}</td><td>{_rate(sel)}</td>"
                         f"<td>{_mean(sel, 'contact_agreement')}</td><td>{_mean(sel, 'speed_ratio')}</td>"
                         f"<td>{sum(r['status'] != 'ok' for r in sel)}</td></tr>")
        value_tables.append(f"<h3><code>{html.escape(key)}</code></h3><table border=1 cellpadding=4><tr><th>value</th>"
                            "<th>runs</th><th>fell</th><th>mean agreement</th><th>mean speed ratio</th><th>errors</th>"
                            f"</tr>{''.join(cells)}</table>")
    if ok:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
        feet = np.array([[r[f"contact_agreement_{leg}"] for leg in LEGS] for r in ok], dtype=float)
        bins = np.linspace(0.0, 1.0, 21)
        axes[0].hist([feet[:, i] for i in range(len(LEGS))], bins=bins, label=[leg.upper() for leg in LEGS])
        axes[0].set_xlabel("contact agreement per foot")
        axes[0].set_ylabel("runs")
        axes[0].legend(fontsize=8)
        axes[1].hist(np.nanmin(feet, axis=1), bins=bins, color="C3")
        axes[1].set_xlabel("lowest per-foot contact agreement of a run")
        fig.suptitle(f"contact agreement over {len(ok)} runs")
        files["agreement.png"] = out_dir / "agreement.png"
        fig.savefig(files["agreement.png"], dpi=100)
        plt.close(fig)
        fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
        ratios = np.array([r["speed_ratio"] for r in ok if r.get("speed_ratio") is not None], dtype=float)
        ax.hist([ratios[[r["fell"] for r in ok if r.get("speed_ratio") is not None]],
                 ratios[[not r["fell"] for r in ok if r.get("speed_ratio") is not None]]],
                bins=20, stacked=True, label=["fell", "did not fall"], color=["C3", "C0"])
        ax.set_xlabel("achieved / commanded mean speed")
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
        files["speed_ratio.png"] = out_dir / "speed_ratio.png"
        fig.savefig(files["speed_ratio.png"], dpi=100)
        plt.close(fig)
    err_items = "".join(f"<li><a href='runs/{r['id']}/run.json'>{html.escape(_describe({k: r.get(k) for k in varied}))}"
                        f"</a>: <code>{html.escape(str(r['error']))}</code></li>" for r in errors)
    imgs = "".join(f'<img src="{name}" style="max-width:100%">' for name in files)
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>campaign {html.escape(spec.path.stem)}</title></head>
<body style="font-family:sans-serif;max-width:1300px;margin:auto">
<h1>Campaign {html.escape(spec.path.name)}</h1>
<p>Base scenario <code>{html.escape(str(spec.scenario))}</code>; {len(rows)} runs, {len(ok)} finished, {len(errors)}
raised; fell: {_rate(rows)}. Every number comes from <code>drake-gait run</code>'s metrics
(<code>runs/&lt;id&gt;/metrics.json</code>); one row per run in <a href="results.csv">results.csv</a>.</p>
<h2>Fall rate per gait</h2>
<p>Of the runs whose generator reached a gait (its likelihood the largest at some sample), how many fell while in
it.</p>
<table border=1 cellpadding=4><tr><th>gait</th><th>runs</th><th>fell in it</th><th>rate</th></tr>{''.join(gait_rows)}</table>
<h2>Per varied value</h2>{''.join(value_tables)}
<h2>Distributions</h2>{imgs}
{f'<h2>Runs that raised</h2><ul>{err_items}</ul>' if errors else ''}
</body></html>
"""
    files["index.html"] = out_dir / "index.html"
    files["index.html"].write_text(page)
    return files
