"""``drake-gait tune SPEC --out DIR --trials N``: an Optuna study over a scenario's parameters, each trial a campaign.

A tune spec is a campaign spec (:mod:`drake_gait.campaign`: ``scenario``, ``duration``, ``grid``, ``random``; here
neither ``grid`` nor ``random`` is needed, a trial is then one run of the base) plus the search space, keyed by
scenario paths like the grid::

    space:
      controller.kd: {low: 1000, high: 4000, log: true}     # float; log: sample log-uniformly; step: a grid
      controller.gains.sweep: {low: 0.30, high: 0.44}       # (a key of the type the base file's tag names)
      params.swing_time: {low: 0.1, high: 0.3}
      plant.friction: {choices: [0.6, 0.8, 1.0]}
      controller.joints.kp_swing: {low: 1000, high: 8000, type: int}
    sampler: {kind: tpe, seed: 0}                      # tpe (default) or random

**Score** (maximized): each run of a trial's campaign scores the lowest per-foot contact agreement of its run
(measured contact against desired stance, in [0, 1]) if it did not fall, ``0.5 * t_fall / duration`` (in
[0, 0.5)) if it fell, and -1 if it raised; the trial scores the lowest of its runs (it must hold everywhere).
This is the score of the old ``tools/locomotion/tune_whole_body.py``.

Trials run in parallel on one Dask cluster (ask/tell: several trials in flight, their runs spread over the
workers; TPE's constant liar keeps the trials in flight apart). The study is stored (by default an Optuna journal
file ``DIR/study.log``; ``--storage`` takes an RDB URL such as ``sqlite:///DIR/study.db``) and named after the
spec file, so running the command again resumes it: ``--trials N`` is the number of complete trials the study
should hold, and only the missing ones run. The runs are stored as a campaign's (``DIR/runs/<id>/``), so a point
evaluated before is not simulated again. One ``tune`` process per study: a trial left running by a killed process
is marked failed on resume and its point queued again.
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .campaign import (
    CONNECT_TIMEOUT,
    CampaignError,
    CampaignSpec,
    Variant,
    _one_line,
    check_cluster_args,
    dask_client,
    load_spec,
    plan,
    run_variant,
    store,
    stored,
    task_of,
    worker_count,
    write_profile,
)
from .scenario import ScenarioError, apply_overrides, check_override_path, load_scenario, yaml_dump_scenario, yaml_load_scenario

SPACE_RANGE_KEYS = ("low", "high", "log", "step", "type")
SAMPLERS = ("tpe", "random")


@dataclass(frozen=True)
class TuneSpec:
    campaign: CampaignSpec
    space: dict  # name -> optuna distribution
    sampler: str
    seed: int


def _space_entry(where: str, raw: Any):
    from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

    if not isinstance(raw, Mapping):
        raise CampaignError(f"{where} = {raw!r} must be a mapping: {{low, high[, log, step, type]}} or {{choices}}")
    if "choices" in raw:
        if set(raw) != {"choices"}:
            raise CampaignError(f"{where}: 'choices' takes no other key (not {', '.join(k for k in raw if k != 'choices')})")
        choices = raw["choices"]
        if not isinstance(choices, list) or not choices:
            raise CampaignError(f"{where}.choices = {choices!r} must be a non-empty list")
        for c in choices:
            if not (c is None or isinstance(c, (bool, int, float, str))):
                raise CampaignError(f"{where}.choices: {c!r} must be a number, a string, a boolean or null")
        return CategoricalDistribution(choices), list(choices)
    for key in raw:
        if key not in SPACE_RANGE_KEYS:
            raise CampaignError(f"{where}: unknown key '{key}' (known: {', '.join(SPACE_RANGE_KEYS)}, or choices)")
    for key in ("low", "high"):
        v = raw.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise CampaignError(f"{where}.{key} = {v!r} must be a finite number")
    low, high = raw["low"], raw["high"]
    if not low < high:
        raise CampaignError(f"{where}: low = {low!r} must be < high = {high!r}")
    log = raw.get("log", False)
    if not isinstance(log, bool):
        raise CampaignError(f"{where}.log = {log!r} must be true or false")
    if log and not low > 0:
        raise CampaignError(f"{where}: log = true needs low > 0 (not {low!r})")
    kind = raw.get("type", "float")
    if kind not in ("float", "int"):
        raise CampaignError(f"{where}.type = {kind!r} must be float or int")
    step = raw.get("step")
    if step is not None:
        if isinstance(step, bool) or not isinstance(step, (int, float)) or not step > 0:
            raise CampaignError(f"{where}.step = {step!r} must be a number > 0")
        if log:
            raise CampaignError(f"{where}: step and log = true are alternatives (Optuna samples one or the other)")
    if kind == "int":
        for key in ("low", "high") + (("step",) if step is not None else ()):
            if raw[key] != int(raw[key]):
                raise CampaignError(f"{where}.{key} = {raw[key]!r} must be an integer (type: int)")
        return IntDistribution(int(low), int(high), log=log, step=int(step or 1)), [int(low), int(high)]
    return FloatDistribution(float(low), float(high), log=log, step=step), [float(low), float(high)]


def load_tune_spec(path: str | Path) -> TuneSpec:
    spec = load_spec(path, extra_keys=("space", "sampler"), require_variation=False)
    where = f"spec '{spec.path}'"
    raw_space = spec.extra.get("space")
    if not isinstance(raw_space, Mapping) or not raw_space:
        raise CampaignError(f"{where}: key 'space' = {raw_space!r} must be a non-empty mapping of scenario paths to "
                            "ranges ({low, high[, log, step, type]}) or {choices}")
    space = {}
    for key, entry in raw_space.items():
        key = str(key)
        if key in spec.grid:
            raise CampaignError(f"{where}: '{key}' is both a grid key and a space key")
        if key == "duration" or (key == "profile" and spec.random is not None):
            raise CampaignError(f"{where}: space key '{key}' is set by the campaign itself")
        check_override_path(key, spec.scenario, where=f"{where}: space key")
        dist, probes = _space_entry(f"{where}: space key '{key}'", entry)
        for value in probes:  # the bounds (every choice) must load, so no trial is wasted on a refused value
            try:
                load_scenario(spec.scenario, {key: value}, where="space")
            except ScenarioError as exc:
                raise CampaignError(f"{where}: space key '{key}' = {value!r}: {exc}") from None
        space[key] = dist
    sampler, seed = "tpe", 0
    if "sampler" in spec.extra:
        s = spec.extra["sampler"]
        if isinstance(s, str):
            s = {"kind": s}
        if not isinstance(s, Mapping):
            raise CampaignError(f"{where}: key 'sampler' = {s!r} must be tpe, random or {{kind, seed}}")
        for k in s:
            if k not in ("kind", "seed"):
                raise CampaignError(f"{where}: key 'sampler': unknown key '{k}' (known: kind, seed)")
        sampler = s.get("kind", "tpe")
        if sampler not in SAMPLERS:
            raise CampaignError(f"{where}: key 'sampler.kind' = {sampler!r} must be one of {', '.join(SAMPLERS)}")
        seed = s.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise CampaignError(f"{where}: key 'sampler.seed' = {seed!r} must be an integer >= 0")
    return TuneSpec(campaign=spec, space=space, sampler=sampler, seed=seed)


def run_score(row: Mapping) -> float:
    """One run's score (see the module docstring)."""
    if row["status"] != "ok":
        return -1.0
    if row["fell"]:
        return 0.5 * row["fall_time"] / row["duration_s"]
    feet = [row[f"contact_agreement_{leg}"] for leg in ("lf", "lh", "rf", "rh")]
    return math.nan if None in feet else float(min(feet))


def trial_score(rows: list[Mapping]) -> float:
    scores = [run_score(r) for r in rows]
    # a NaN agreement (no logged sample) is no evidence of holding: it scores as a raise
    return min(-1.0 if math.isnan(s) else s for s in scores)


def open_storage(storage: str | None, out_dir: Path):
    """(the Optuna storage, how to name it): an RDB URL as given, anything else a journal file."""
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    if storage is not None and "://" in storage:
        return storage, storage
    path = Path(storage) if storage is not None else out_dir / "study.log"
    path.parent.mkdir(parents=True, exist_ok=True)
    return JournalStorage(JournalFileBackend(str(path))), str(path)


@dataclass
class TuneResult:
    study: Any
    ran: int
    storage: str
    best: Any
    summary: str


@dataclass
class _Pending:
    trial: Any
    variants: list[Variant]
    rows: dict


def run_tune(spec_path: str | Path, out_dir: str | Path, trials: int, storage: str | None = None,
             workers: int | None = None, scheduler: str | None = None, write_best: Path | None = None,
             progress: bool = True, connect_timeout: float = CONNECT_TIMEOUT, parallel: int | None = None,
             client=None) -> TuneResult:
    """The ``drake-gait tune`` command (see the module docstring)."""
    import optuna
    from optuna.trial import TrialState

    if client is None:
        check_cluster_args(workers, scheduler, connect_timeout)
    if trials < 0:
        raise CampaignError(f"--trials = {trials} must be >= 0")
    if parallel is not None and parallel < 1:
        raise CampaignError(f"--parallel-trials = {parallel} must be >= 1")
    tspec = load_tune_spec(spec_path)
    out_dir = Path(out_dir)
    spec = tspec.campaign
    per_trial = len(plan(spec, out_dir))  # also checks the campaign's own variants before any work
    out_dir.mkdir(parents=True, exist_ok=True)
    store_obj, store_name = open_storage(storage, out_dir)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    name = spec.path.stem
    try:
        # the sampler's stream must not restart on resume (a seeded sampler would propose the first session's
        # points again): seed it with the trials already stored
        probe = optuna.create_study(study_name=name, storage=store_obj, direction="maximize", load_if_exists=True)
    except Exception as exc:  # sqlalchemy's and optuna's own errors for a URL they cannot open
        raise CampaignError(f"--storage {store_name!r}: {_one_line(exc)}") from None
    if probe.direction != optuna.study.StudyDirection.MAXIMIZE:
        raise CampaignError(f"--storage {store_name!r}: study '{name}' there is not a maximization")
    existing = len(probe.trials)
    seed = tspec.seed * 1_000_003 + existing
    sampler = (optuna.samplers.RandomSampler(seed=seed) if tspec.sampler == "random"
               else optuna.samplers.TPESampler(seed=seed, constant_liar=True))
    study = optuna.load_study(study_name=name, storage=store_obj, sampler=sampler)
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study.tell(t.number, state=TrialState.FAIL)
        study.enqueue_trial(t.params)
    complete = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    to_run = max(0, trials - complete)
    ran = 0
    if to_run:
        ctx = contextlib.nullcontext(client) if client is not None else dask_client(workers, scheduler, connect_timeout)
        with ctx as c:
            k = parallel or max(1, -(-worker_count(c) // per_trial))
            ran = _optimize(c, study, tspec, out_dir, to_run, k, progress)
    write_trials_csv(study, tspec, out_dir / "trials.csv")
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    best = max(done, key=lambda t: t.value) if done else None
    summary = (f"study '{name}' in {store_name}: {len(done)} complete trials ({ran} run now, {per_trial} runs each)"
               + (f"; best {best.value:.4f} (trial {best.number}): {best.params}" if best else ""))
    if write_best is not None:
        if best is None:
            raise CampaignError(f"--write-best: study '{name}' in {store_name} has no complete trial yet")
        write_point(tspec, best, Path(write_best), name, store_name)
        summary += f"; wrote {write_best}"
    return TuneResult(study=study, ran=ran, storage=store_name, best=best, summary=summary)


def _optimize(client, study, tspec: TuneSpec, out_dir: Path, to_run: int, in_flight: int, progress: bool) -> int:
    from distributed import as_completed
    from tqdm import tqdm

    spec = tspec.campaign
    pending: dict[int, _Pending] = {}
    waiting: dict[str, list[int]] = {}  # run id -> the trials waiting for it (two trials may share a point)
    submitted: dict[str, Variant] = {}  # future key -> its variant
    futures = as_completed()
    launched = finished = 0
    bar = tqdm(total=to_run, desc="tune", unit="trial", disable=not progress, dynamic_ncols=True)

    def finish(number: int) -> None:
        nonlocal finished
        p = pending.pop(number)
        rows = [p.rows[v.id] for v in p.variants]
        score = trial_score(rows)
        p.trial.set_user_attr("runs", [v.id for v in p.variants])
        p.trial.set_user_attr("falls", sum(1 for r in rows if r.get("fell")))
        p.trial.set_user_attr("errors", [r["error"] for r in rows if r["status"] != "ok"])
        study.tell(p.trial, score)
        finished += 1
        best = study.best_value
        bar.set_postfix_str(f"last {score:.3f}, best {best:.3f}", refresh=False)
        bar.update(1)

    def launch() -> None:
        nonlocal launched, finished
        trial = study.ask(tspec.space)
        launched += 1
        try:
            variants = plan(spec, out_dir, base_overrides=trial.params)
        except CampaignError as exc:  # a combination of in-range values the scenario refuses: the worst score
            trial.set_user_attr("errors", [str(exc)])
            study.tell(trial, -1.0)
            finished += 1
            bar.update(1)
            return
        p = _Pending(trial, variants, {})
        pending[trial.number] = p
        for v in variants:
            rec = stored(out_dir, v.id)
            if rec is not None:
                p.rows[v.id] = rec["row"]
            elif v.id in waiting:
                waiting[v.id].append(trial.number)
            else:
                waiting[v.id] = [trial.number]
                write_profile(v)
                fut = client.submit(run_variant, task_of(spec, v), key=f"drake-gait-run-{v.id}-{time.time_ns()}",
                                    pure=False)
                submitted[fut.key] = v
                futures.add(fut)
        if len(p.rows) == len(variants):
            finish(trial.number)

    try:
        while finished < to_run:
            while launched < to_run and len(pending) < in_flight:
                launch()
            if not pending:  # the trials just launched were all served from the store
                continue
            fut = next(futures)
            v = submitted.pop(fut.key)
            try:
                record = fut.result()
            except Exception as exc:  # the worker died or the task was lost
                record = {"id": v.id, "status": "error", "error": _one_line(exc), "worker": None}
            row = store(out_dir, v, record)
            for number in waiting.pop(v.id, []):
                pending[number].rows[v.id] = row
                if len(pending[number].rows) == len(pending[number].variants):
                    finish(number)
    finally:
        bar.close()
    return launched


def write_trials_csv(study, tspec: TuneSpec, path: Path) -> Path:
    names = list(tspec.space)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["number", "state", "score", *names, "falls", "errors", "runs"])
        for t in study.get_trials(deepcopy=False):
            w.writerow([t.number, t.state.name, "" if t.value is None else repr(t.value),
                        *(repr(t.params[n]) if n in t.params else "" for n in names),
                        t.user_attrs.get("falls", ""), " | ".join(t.user_attrs.get("errors", [])),
                        " ".join(t.user_attrs.get("runs", []))])
    return path


def _rebase(spec: str, src: Path, dest: Path) -> str:
    """A path of the base scenario (relative to its folder) as the written file must hold it (relative to its own)."""
    p = Path(spec).expanduser()
    if p.is_absolute():
        return spec
    return os.path.relpath((src / p).resolve(), dest.resolve())


def write_point(tspec: TuneSpec, trial, dest: Path, name: str, storage: str) -> Path:
    """Write the base scenario with ``trial``'s values set (load_scenario's overrides) to ``dest``; the base's
    header comment is kept and a line names the study and the trial. The result is loaded before returning."""
    base = tspec.campaign.scenario
    text = base.read_text()
    header = "".join(line for line in text.splitlines(keepends=True)[:50] if line.startswith("#"))
    raw = yaml_load_scenario(text) or {}
    raw = apply_overrides(raw, trial.params, where="--write-best")
    src, to = base.resolve().parent, dest.parent
    if isinstance(raw.get("profile"), str) and raw["profile"].startswith("csv:"):
        raw["profile"] = "csv:" + _rebase(raw["profile"][4:], src, to)
    for key in ("params", "fmu"):
        if isinstance(raw.get(key), str) and raw[key]:
            raw[key] = _rebase(raw[key], src, to)
    dest.parent.mkdir(parents=True, exist_ok=True)
    note = (f"# drake-gait tune: the best point of study '{name}' ({storage}), trial {trial.number}, score "
            f"{trial.value:.4f}: {', '.join(f'{k} = {v!r}' for k, v in trial.params.items())}\n")
    dest.write_text(header + note + yaml_dump_scenario(raw))
    load_scenario(dest)
    return dest
