"""Two closed loops timed side by side in one process (the shared part of bench_stack.py and bench_3d.py).

Each scenario is simulated over the same first span of its profile through drake_gait.run.simulate (no Meshcat),
alternately, so both see the same machine load. A run that falls ends early: its AdvanceTo wall time is then
scaled to the common span by its own real-time factor, and that is said.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

from drake_gait.run import simulate
from drake_gait.scenario import load_scenario


def arguments(description: str, default_duration: float, argv=None, switches=()) -> argparse.Namespace:
    """``--duration`` (s, in (0, 20]) and ``--repeat`` (>= 1), checked; each ``(flag, help)`` of ``switches`` an
    on/off flag."""
    ap = argparse.ArgumentParser(description=description)
    for flag, text in switches:
        ap.add_argument(flag, action="store_true", help=text)
    ap.add_argument("--duration", type=float, default=default_duration,
                    help="simulated span of the 20 s ramp, s (its first part)")
    ap.add_argument("--repeat", type=int, default=1, help="alternate the pair this many times (the median is printed)")
    args = ap.parse_args(argv)
    if not (0.0 < args.duration <= 20.0) or args.repeat < 1:
        ap.error(f"--duration {args.duration} must be in (0, 20] s and --repeat {args.repeat} >= 1")
    return args


def alternate(runs, duration: float, repeat: int) -> tuple[dict[str, float], dict[str, float]]:
    """Simulate each ``(name, scenario path)`` or ``(name, scenario path, overrides)`` of ``runs`` (overrides: dotted
    scenario keys, as ``drake-gait run --set``) over ``duration`` s, in turn, ``repeat`` times; print a line per run.
    Returns the medians per name of the AdvanceTo wall time over the span (s; a fall's scaled) and
    of the time outside AdvanceTo (building the diagram, the stack's plan, posing the robot; s)."""
    loop: dict[str, list[float]] = {run[0]: [] for run in runs}
    outside: dict[str, list[float]] = {run[0]: [] for run in runs}
    for k in range(repeat):
        for name, path, *rest in runs:
            loaded = dataclasses.replace(load_scenario(path, rest[0] if rest else None), duration=duration)
            start = time.perf_counter()
            run = simulate(loaded, record=False)
            total = time.perf_counter() - start
            rtf = run.realtime_factor
            # a fall ends the run early: the wall time the span would take at this run's real-time factor
            note = f", fell at {run.fall.time:.2f} s: wall scaled to {duration:g} s" if run.fall.fallen else ""
            print(f"[{k + 1}/{repeat}] {name:24s} ({path.name}): simulated {run.sim_time:6.2f} s in "
                  f"{run.wall_time:6.1f} s wall in AdvanceTo, {rtf:5.2f}x real time; outside AdvanceTo (build, "
                  f"plan, pose) {total - run.wall_time:5.1f} s{note}", flush=True)
            loop[name].append(duration / rtf)
            outside[name].append(total - run.wall_time)
    return ({n: statistics.median(v) for n, v in loop.items()}, {n: statistics.median(v) for n, v in outside.items()})
