"""The window table re-linearised about the closed loop's own states: run the loop through a table, take the
states it visited at the window knots up to where it left the table's nominal states by more than a threshold,
re-solve those windows from them (``window_table(..., start_states=...)``), run again; repeat. Each round's table
is cached beside the first's (CACHE.pkl -> CACHE.r1.pkl, ...).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/table_iterate.py SCENARIO DURATION CACHE.pkl OUT_DIR \
        ROUNDS [key=value ...]

The threshold: a window's start more than ``TI_JOINTS`` (default 0.15) rad RMS from its nominal state in the
joints, or ``TI_PITCH`` (0.1) rad in pitch; the states before the first such window (less ``TI_BACK``, 0.5 s) are
taken, the plan's kept beyond.
"""

import os
import pickle
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import table_run  # noqa: E402

CURRENT: dict = {"states": None}


def install():
    """One stand-in for :func:`window_table` (the controller class binds it once): load the round's cache, or build
    the table about ``CURRENT["states"]`` and save it."""
    from drake_gait.control import window_table as wt

    build = wt.window_table

    def table(*args, **kwargs):
        cache = CURRENT["cache"]
        if os.path.exists(cache):
            with open(cache, "rb") as fh:
                return pickle.load(fh)
        t = build(*args, **kwargs, start_states=CURRENT["states"])
        with open(cache, "wb") as fh:
            pickle.dump(t, fh)
        print(f"table about {len(CURRENT['states'] or {})} visited states: {t.seconds:.0f} s, {t.not_solved} not "
              f"solved", flush=True)
        return t

    wt.window_table = table


def main(argv):
    path, duration, cache, out, rounds, *sets = argv
    joints_tol = float(os.environ.get("TI_JOINTS", "0.15"))
    pitch_tol = float(os.environ.get("TI_PITCH", "0.1"))
    back = float(os.environ.get("TI_BACK", "0.5"))
    install()
    table_run.log_corrections()
    states: dict = {}
    for r in range(int(rounds) + 1):
        CURRENT["cache"] = cache if r == 0 else cache.replace(".pkl", f".r{r}.pkl")
        CURRENT["states"] = dict(states) if r > 0 else None
        table_run.LOG.clear()
        print(f"--- round {r} ({CURRENT['cache']})", flush=True)
        table_run.main([path, duration, CURRENT["cache"], os.path.join(out, f"r{r}"), *sets], patch=False)
        with open(CURRENT["cache"], "rb") as fh:
            table = pickle.load(fh)
        far = None
        for k, dx, _ in table_run.LOG:
            nq = len(dx) // 2
            if np.sqrt(np.mean(dx[3:nq] ** 2)) > joints_tol or abs(dx[2]) > pitch_tol:
                far = k
                break
        last = max(k for k, _, _ in table_run.LOG)
        cut = (far - int(round(back / 0.02))) if far is not None else last + 1
        for k, dx, _ in table_run.LOG:
            i = table.entry(k)
            if k < cut and table.starts[i] == k:
                states[int(k)] = table.x0[i] + dx
        print(f"round {r}: first window far from its nominal state at knot {far}; {len(states)} states taken "
              f"(below knot {cut})", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 6:
        sys.exit(__doc__)
    main(sys.argv[1:])
