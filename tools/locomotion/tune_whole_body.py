"""Random-search tuning of the whole-body torque mode (docs/locomotion.md, finding 18).

A hill climber over the stance layer's ``stance_*`` fields and the torque mode's ``WholeBodyGains``:
each generation mutates the best point so far (each parameter with probability 0.35, a normal step
of 0.35 in log space or 15 % of its range, sometimes twice that) and scores two candidates in
parallel. A candidate's score is the lowest per-foot contact agreement over the paper's ramp, a
constant walk (1.19 m/s) and a constant trot (2.69 m/s), each measured from the plant's contact
results (the constant runs after their first second); a fall scores ``0.5 * t_fall / duration``. Every candidate goes to
a JSON-lines file, so a run can be stopped and resumed (``--start`` takes the best line's ``kw``).

    python tools/locomotion/tune_whole_body.py out.jsonl --evaluations 200 --seed 2 [--start best.json]

``diagrams/walk_whole_body.yaml`` and ``trot_whole_body.yaml`` hold the best point of a
``--no-ramp`` search from the PlantConfig defaults (44 evaluations, 2 x 4 s runs each, agreement
measured over 1-4 s). ``--gallop SLOW_JSON`` searches the ``PlantConfig.gallop`` values over a
fixed slow set instead (score: the ramp above 2.8 m/s); ``--robust`` scores each point as a file
holds it (4 digits) through the report pipeline, ``closed_loop.simulate`` and the report pipeline at
friction 0.8 (the lowest). ``paper_ramp_whole_body.yaml``'s gallop values came from ~130 plain and
~60 two-pipeline evaluations, and a final 32 ``--robust`` ones; then every value of the file, slow
and gallop, from 196 ``--ramp`` evaluations (seed 12; the kept point the fourth best, the first that
also ran through friction 0.6, a 0.24 m gallop sweep and ``closed_loop.simulate`` without a fall:
docs/locomotion.md, finding 20; ``--ramp FILE --write YAML --pick 3`` wrote it); then, with the
stride plan's fields in the space, 160 ``--ramp`` evaluations (seed 21) from that file with plan 0.5,
whose best point passed every check (finding 21, ``--pick 0``); then the gallop values alone (``--only
gallop --band-weight 0.1``, 100 evaluations, seed 81) from that file with gallop ``stance_shift_hind``
0.75, whose best point passed every check and is the file now (finding 22, ``--pick 0``). ``--ramp FILE
--write YAML`` writes the best point of ``out`` as a scenario file; ``--band-weight W`` adds W times the
lowest per-foot agreement inside any one gait band to the ``--ramp`` score; ``--only slow|gallop``
mutates only that group of a ``--ramp`` point's values.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
from pathlib import Path

import numpy as np

from drake_gait.whole_body import WholeBodyGains

#: name -> (low, high, log scale)
SPACE = {
    "kp_swing": (1000, 8000, True), "kd_swing": (10, 100, True),
    "kp_stance": (200, 5000, True), "kd_stance": (5, 80, True),
    "kp_stance_front": (100, 3000, True), "kd_stance_front": (3, 60, True),
    "swing_moment_ff": (0, 1, False), "moment_weight": (1, 1e4, True),
    "stance_hold_height": (0, 0.5, False), "stance_hold_pitch": (0, 0.8, False),
    "stance_hold_pitch_front": (0, 0.8, False),
    "stance_catch_up": (0, 40, False), "stance_catch_up_stance": (0, 20, False),
    "stance_min_force": (10, 80, False), "stance_min_force_front": (10, 100, False),
    "stance_ramp_in": (0.02, 0.15, False), "stance_ramp_out": (0.03, 0.2, False),
    "stance_kz": (1000, 8000, True), "stance_dz": (100, 1200, True),
    "stance_kpitch": (300, 5000, True), "stance_dpitch": (50, 600, True), "stance_ipitch": (0, 15000, False),
    "stance_landing": (0, 0.4, False), "stance_landing_height": (0.01, 0.05, False),
    "stance_clearance": (0.02, 0.06, False), "stance_height": (0.42, 0.46, False),
    "stance_sweep": (0.30, 0.44, False), "stance_sweep_fast": (0.22, 0.42, False),
    "stance_damp_height": (0.5, 1.0, False), "stance_damp_pitch": (0.5, 1.0, False),
    "stance_shift": (0.0, 0.2, False),
    "vertical_impedance": (0.0, 1.0, False),
    "traction_moment": (0.0, 1.0, False), "traction_limit": (0.1, 0.6, False),
    "plan": (0.0, 1.0, False), "plan_horizon": (0.1, 0.5, False), "plan_disturbance": (0.0, 1.0, False),
    "plan_w_height": (100, 3e4, True), "plan_w_pitch": (100, 3e4, True), "plan_w_vz": (1, 1000, True),
    "plan_w_rate": (1, 1000, True), "plan_r_fz": (1e-5, 1e-2, True), "plan_r_fx": (1e-5, 1e-2, True),
    "plan_friction": (0.2, 0.6, False), "plan_w_reach": (0.0, 2e4, False), "paw_fold": (0.0, 1.0, False),
    "stance_shift_hind": (0.0, 1.0, False), "stance_pitch": (-0.08, 0.03, False),
}
SETTLE = 1.0
#: the SPACE names that are WholeBodyGains fields (the others are PlantConfig's stance_* fields)
WB_FIELDS = tuple(f.name for f in dataclasses.fields(WholeBodyGains) if f.name in SPACE)


#: gallop mode: values that stay the slow set's (the sweep's schedule is not gallop-schedulable)
NOT_SCHEDULED = ("stance_sweep", "stance_sweep_fast")


def plant_config(kw: dict, gallop: dict | None = None):
    """The torque-mode PlantConfig of a point ``kw``; with ``gallop``, those values (same keys) are
    its PlantConfig.gallop schedule and its gallop sweep."""
    from drake_gait.closed_loop import PlantConfig

    wb = {k: float(v) for k, v in kw.items() if k in WB_FIELDS}
    st = {k: float(v) for k, v in kw.items() if k not in WB_FIELDS}
    sched = {}
    if gallop:
        st["stance_sweep_fast"] = float(gallop["stance_sweep_fast"])
        sched = {(f"whole_body.{k}" if k in WB_FIELDS else k): float(v) for k, v in gallop.items()
                 if k not in NOT_SCHEDULED}
    return PlantConfig(stance_layer=True, controller="whole_body", whole_body=WholeBodyGains(**wb), gallop=sched, **st)


def defaults() -> dict:
    from drake_gait.closed_loop import PlantConfig

    cfg = PlantConfig()
    wb = dataclasses.asdict(cfg.whole_body)
    return {k: float(wb[k] if k in WB_FIELDS else getattr(cfg, k)) for k in SPACE}


def measure(kw: dict, profile, duration: float, gallop: dict | None = None, min_speed: float = 0.0) -> dict:
    from drake_gait import metrics as M
    from drake_gait.closed_loop import simulate
    from drake_gait.core.params import GaitParams

    run = simulate(profile, duration, plant_config(kw, gallop), GaitParams())
    sel = (run.t >= (0.0 if callable(profile) else SETTLE)) & (run.speed_command >= min_speed)
    agree = M.contact_agreement(run.contact[sel], run.desired_stance[sel])
    return {"fall": run.fall.fallen, "t_fall": run.fall.time, "per_foot": agree["per_foot"],
            "overall": agree["overall"], "max_pitch": float(np.abs(run.column("pitch")).max())}


def _digits4(kw: dict) -> dict:
    """The values as a scenario file holds them (4 significant digits): the ramp's gallop is chaotic
    enough that the fourth digit can decide a fall."""
    return {k: float(f"{v:.4g}") for k, v in kw.items()}


def measure_report(kw: dict, gallop: dict, min_speed: float, **plant_changes) -> dict:
    """The paper ramp through the report pipeline (drake_gait.run.simulate), as ``drake-gait run`` runs it."""
    from drake_gait import metrics as M
    from drake_gait.run import simulate as run_scenario
    from drake_gait.scenario import load_scenario

    repo = Path(__file__).resolve().parents[2]
    loaded = load_scenario(repo / "diagrams" / "paper_ramp.yaml")
    plant = dataclasses.replace(plant_config(kw, gallop), **plant_changes)
    run = run_scenario(dataclasses.replace(loaded, scenario=dataclasses.replace(loaded.scenario, plant=plant)),
                       record=False)
    agree = M.contact_agreement(run.contact, run.stance, run.command >= min_speed)
    return {"fall": run.fall.fallen, "t_fall": run.fall.time, "per_foot": agree["per_foot"], "overall": agree["overall"]}


def evaluate_gallop(kw: dict, slow: dict, robust: bool = False) -> dict:
    """Gallop mode: ``kw`` are the gallop values over the fixed slow set ``slow``; score = the lowest
    per-foot agreement of the ramp above the gallop schedule's start, 0.5 t_fall / 20 for a fall.
    ``robust``: the values rounded as a file holds them, and the lowest score of three runs (report
    pipeline, closed_loop.simulate, report pipeline at friction 0.8)."""
    from drake_gait.closed_loop import PlantConfig
    from drake_gait.core.profiles import paper_ramp

    start = PlantConfig().stance_sweep_fast_from
    if robust:
        kw, slow = _digits4(kw), _digits4(slow)
    runs = {}
    try:
        runs["simulate"] = measure(slow, paper_ramp(), 20.0, gallop=kw, min_speed=start)
        if robust:
            runs["report"] = measure_report(slow, kw, start)
            runs["report_friction_0.8"] = measure_report(slow, kw, start, friction=0.8)
    except Exception as exc:
        return {"kw": kw, "score": -1.0, "error": str(exc)}
    score = min(0.5 * r["t_fall"] / 20.0 if r["fall"] else min(r["per_foot"].values()) for r in runs.values())
    return {"kw": kw, "runs": runs, "score": score}


def evaluate(kw: dict, with_ramp: bool = True, slow: dict | None = None, robust: bool = False) -> dict:
    from drake_gait.core.profiles import paper_ramp

    if slow is not None:
        return evaluate_gallop(kw, slow, robust)
    out = {"kw": kw, "runs": {}}
    score = 1.0
    runs = (("ramp", paper_ramp(), 20.0),) if with_ramp else ()
    for name, profile, duration in runs + (("walk", 1.19, 4.0), ("trot", 2.69, 4.0)):
        try:
            r = measure(kw, profile, duration)
        except Exception as exc:  # a parameter set the layer refuses: score it out, keep searching
            return {**out, "score": -1.0, "error": str(exc)}
        out["runs"][name] = r
        score = min(score, 0.5 * r["t_fall"] / duration if r["fall"] else min(r["per_foot"].values()))
        if r["fall"]:
            break
    return {**out, "score": score}


def file_point(path: Path) -> dict:
    """A ramp scenario file's values as a point of the ``--ramp`` mode: ``name`` (slow) and
    ``gallop.name`` (its gallop value; the slow one where the file schedules none) for every SPACE name."""
    from drake_gait.scenario import load_scenario

    plant = load_scenario(path).scenario.plant
    fast = plant.gallop_config()
    out = {}
    for k in SPACE:
        out[k] = float(getattr(plant.whole_body, k) if k in WB_FIELDS else getattr(plant, k))
        if k not in NOT_SCHEDULED:
            out[f"gallop.{k}"] = float(getattr(fast.whole_body, k) if k in WB_FIELDS else getattr(fast, k))
    return out


def point_config(path: Path, kw: dict):
    """``path``'s scenario with the plant values of the ``--ramp`` point ``kw`` (4 significant digits, as a file holds them)."""
    from drake_gait.scenario import load_scenario

    kw = _digits4(kw)
    loaded = load_scenario(path)
    plant = loaded.scenario.plant
    slow = {k: v for k, v in kw.items() if not k.startswith("gallop.")}
    sched = {}
    for k, v in kw.items():
        if k.startswith("gallop."):
            name = k.split(".", 1)[1]
            sched[f"whole_body.{name}" if name in WB_FIELDS else name] = v
    plant = dataclasses.replace(plant, whole_body=dataclasses.replace(plant.whole_body, **{k: v for k, v in slow.items()
                                                                                          if k in WB_FIELDS}),
                                gallop=sched, **{k: v for k, v in slow.items() if k not in WB_FIELDS})
    return dataclasses.replace(loaded, scenario=dataclasses.replace(loaded.scenario, plant=plant))


def ramp_score(loaded, **plant_changes) -> dict:
    """The ramp through the report pipeline: the lowest per-foot agreement (0.5 t_fall / 20 for a
    fall) and the number of gait bands whose measured footfall order is Table 2's."""
    from drake_gait import metrics as M
    from drake_gait.run import simulate as run_scenario

    if plant_changes:
        plant = dataclasses.replace(loaded.scenario.plant, **plant_changes)
        loaded = dataclasses.replace(loaded, scenario=dataclasses.replace(loaded.scenario, plant=plant))
    run = run_scenario(loaded, record=False)
    agree = M.contact_agreement(run.contact, run.stance)
    bands = M.band_summary(run.t, run.command, run.trunk[:, 0], run.contact, run.stance, height=run.foot_height)
    orders = sum(1 for b in bands.values() if b is not None and b["footfall_order"] == b["expected_order"])
    band_worst = min((min(b["contact_agreement"]["per_foot"].values()) for b in bands.values() if b is not None),
                     default=0.0)
    worst = 0.5 * run.fall.time / loaded.duration if run.fall.fallen else min(agree["per_foot"].values())
    return {"fall": run.fall.fallen, "t_fall": run.fall.time, "per_foot": agree["per_foot"], "overall": agree["overall"],
            "orders": orders, "worst": worst, "band_worst": 0.0 if run.fall.fallen else band_worst}


def evaluate_file(kw: dict, path: Path, best: float, band_weight: float = 0.0) -> dict:
    """``--ramp`` mode: score = the lowest per-foot agreement over the ramp + 0.01 per band in Table 2's
    order (+ ``band_weight`` times the lowest per-foot agreement inside any one gait band), through the
    report pipeline; a point that beats ``best`` there is run again at friction 0.8
    and, if it falls there, scored by that fall (0.5 t_fall / 20), so a kept point does not fall at the
    friction the tests try."""
    try:
        loaded = point_config(path, kw)
        loaded.scenario.plant.validate()
        runs = {"report": ramp_score(loaded)}
        score = runs["report"]["worst"] + 0.01 * runs["report"]["orders"] + band_weight * runs["report"]["band_worst"]
        if score > best:
            runs["report_friction_0.8"] = ramp_score(loaded, friction=0.8)
            if runs["report_friction_0.8"]["fall"]:
                score = runs["report_friction_0.8"]["worst"]
    except Exception as exc:
        return {"kw": kw, "score": -1.0, "error": str(exc)}
    return {"kw": kw, "runs": runs, "score": score}


def write_point(path: Path, kw: dict, dest: Path) -> None:
    """Write ``path``'s scenario with the ``--ramp`` point ``kw`` (4 significant digits) to ``dest``: the
    slow values in ``plant`` / ``plant.whole_body``, a gallop value in ``plant.gallop`` where it differs
    from the slow one or the file already schedules it. The header comment is kept, to be edited."""
    import yaml

    text = path.read_text()
    header = "".join(line for line in text.splitlines(keepends=True) if line.startswith("#"))
    data = yaml.safe_load(text)
    plant = data["plant"]
    kw = _digits4(kw)
    wb = plant.setdefault("whole_body", {})
    gallop = plant.setdefault("gallop", {})
    for k, v in kw.items():
        if k.startswith("gallop."):
            continue
        (wb if k in WB_FIELDS else plant)[k] = v
    for k, v in kw.items():
        if not k.startswith("gallop."):
            continue
        name = k.split(".", 1)[1]
        key = f"whole_body.{name}" if name in WB_FIELDS else name
        if key in gallop or v != kw[name]:
            gallop[key] = v
    dest.write_text(header + yaml.safe_dump(data, sort_keys=False))


def mutate_file(rng, base: dict, scale: float, only: str | None = None) -> dict:
    """Mutate either the slow values or the gallop values of a ``--ramp`` point (``only``: always that
    group, "slow" or "gallop"), each with probability 0.2."""
    group = {"slow": "", "gallop": "gallop."}.get(only) if only else ("gallop." if rng.random() < 0.5 else "")
    out = dict(base)
    while out == base:
        for k, (lo, hi, log) in SPACE.items():
            name = group + k
            if name not in base or rng.random() >= 0.2:
                continue
            v = base[name]
            if log:
                v = float(np.exp(np.log(max(v, 1e-9)) + rng.normal(0.0, 0.35 * scale)))
            else:
                v = float(v + rng.normal(0.0, 0.15 * scale) * (hi - lo))
            out[name] = float(min(max(v, lo), hi))
    return out


def mutate(rng, base: dict, scale: float) -> dict:
    out = {}
    for k, (lo, hi, log) in SPACE.items():
        v = base.get(k)
        if v is None or rng.random() < 0.35:
            if v is None:
                v = float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) if log else float(rng.uniform(lo, hi))
            elif log:
                v = float(np.exp(np.log(max(v, 1e-9)) + rng.normal(0.0, 0.35 * scale)))
            else:
                v = float(v + rng.normal(0.0, 0.15 * scale) * (hi - lo))
        out[k] = float(min(max(v, lo), hi))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path)
    ap.add_argument("--evaluations", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--start", type=Path, help="JSON file of a starting point (default: PlantConfig defaults)")
    ap.add_argument("--no-ramp", action="store_true", help="score the constant walk and trot only")
    ap.add_argument("--gallop", type=Path, metavar="SLOW_JSON",
                    help="search gallop values (PlantConfig.gallop) over this fixed slow set, on the ramp")
    ap.add_argument("--robust", action="store_true",
                    help="with --gallop: score the values as a file holds them, through three runs (see evaluate_gallop)")
    ap.add_argument("--write", type=Path, metavar="YAML",
                    help="with --ramp: write the best point of OUT into this scenario file instead of searching")
    ap.add_argument("--band-weight", type=float, default=0.0, metavar="W",
                    help="--ramp: add W times the lowest per-foot agreement inside any gait band to the score")
    ap.add_argument("--pick", type=int, default=0, metavar="K",
                    help="with --write: the K-th best point instead (0: the best)")
    ap.add_argument("--only", choices=("slow", "gallop"), help="--ramp: mutate only the slow or only the gallop values")
    ap.add_argument("--ramp", type=Path, metavar="SCENARIO",
                    help="search every value of this ramp scenario file (slow and gallop) from the file's point, "
                         "scored through the report pipeline (see evaluate_file)")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    if args.ramp and args.write:
        rows = [json.loads(line) for line in args.out.read_text().splitlines() if line.strip()]
        rows.sort(key=lambda r: -r["score"])  # stable: of equal scores the earlier evaluation first
        write_point(args.ramp, rows[args.pick]["kw"], args.write)
        return
    if args.ramp:
        search_file(args, rng)
        return
    slow = json.loads(args.gallop.read_text()) if args.gallop else None
    best = {"kw": json.loads(args.start.read_text()) if args.start else defaults(), "score": -np.inf}
    with mp.Pool(2) as pool, args.out.open("a") as f:
        done = 0
        first = [best["kw"], mutate(rng, best["kw"], 1.0)]
        while done < args.evaluations:
            cands = first if done == 0 else [mutate(rng, best["kw"], 1.0 if rng.random() < 0.7 else 2.0)
                                             for _ in range(2)]
            for r in pool.starmap(evaluate, [(c, not args.no_ramp, slow, args.robust) for c in cands]):
                f.write(json.dumps(r) + "\n")
                f.flush()
                if r["score"] > best["score"]:
                    best = r
                    print(f"{done:4d} best {r['score']:.3f}", flush=True)
            done += len(cands)


def search_file(args, rng) -> None:
    best = {"kw": json.loads(args.start.read_text()) if args.start else file_point(args.ramp), "score": -np.inf}
    with mp.Pool(2) as pool, args.out.open("a") as f:
        done = 0
        while done < args.evaluations:
            if done == 0:
                cands = [best["kw"], mutate_file(rng, best["kw"], 1.0, args.only)]
            else:
                cands = [mutate_file(rng, best["kw"], 1.0 if rng.random() < 0.7 else 2.0, args.only) for _ in range(2)]
            for r in pool.starmap(evaluate_file, [(c, args.ramp, best["score"], args.band_weight) for c in cands]):
                f.write(json.dumps(r) + "\n")
                f.flush()
                if r["score"] > best["score"]:
                    best = r
                    print(f"{done:4d} best {r['score']:.3f} {r['runs']['report']['per_foot']}", flush=True)
            done += len(cands)


if __name__ == "__main__":
    main()
