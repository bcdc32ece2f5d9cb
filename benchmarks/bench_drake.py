"""What the Python GaitGenerator costs inside the closed loop, and the paper ramp's real-time factor.

The same scenario diagram (speed source -> generator -> quadruped plant, sensors, loggers; no Meshcat) is
simulated twice over the same time span:

1. with the Python :class:`~drake_gait.systems.GaitGenerator` (one Python callback per sample);
2. with the generator replaced by C++ ``TrajectorySource`` blocks playing back the identical precomputed
   samples (``core.generate``) on the same ports, so the rest of the diagram does the same work.

Playback knots sit where the plant reads the generator: at t_k when the plant steps on sample k (the
default unrestricted update with unsampled plant ports), one sample late at t_(k+1) when it steps on sample
k-1 (sampled ports, or ``GaitGenerator(update="discrete")``, timed as a second pair). Both runs of a pair see
identical references, and the benchmark checks that they end in the same state.

    .venv/bin/python benchmarks/bench_drake.py [--scenario diagrams/paper_ramp.yaml] [--duration 8] [--repeat 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from drake_gait.core.generator import generate  # noqa: E402
from drake_gait.model import QUADRUPED_JOINT_MAP  # noqa: E402
from drake_gait.run import build, posed_simulator, simulate, speed_source  # noqa: E402
from drake_gait.scenario import load_scenario  # noqa: E402
from drake_gait.systems import GaitGenerator  # noqa: E402


def playback_generator(loaded, joint_map, latency: bool):
    """A Diagram with GaitGenerator's output ports, playing the offline samples at the instants the
    plant reads them: knots at t_k when the plant steps on sample k, at t_(k+1) when it steps on
    sample k - 1 (``latency``: sampled output ports, or a discrete-update generator)."""
    _, t, v = speed_source(loaded)
    traj = generate(v, loaded.gait_params)
    knots = traj.t + (loaded.gait_params.sample_period if latency else 0.0)
    b = DiagramBuilder()
    signals = {"desired_state": (joint_map.desired_state(traj.q, traj.qdot), True),
               "q_desired": (traj.q, True), "gait_likelihoods": (traj.likelihoods, True),
               "stance": (traj.stance.astype(float), False)}
    for name, (values, smooth) in signals.items():
        make = PiecewisePolynomial.FirstOrderHold if smooth else PiecewisePolynomial.ZeroOrderHold
        src = b.AddSystem(TrajectorySource(make(knots, np.asarray(values).T)))
        src.set_name(f"playback_{name}")
        b.ExportOutput(src.get_output_port(), name)
    d = b.Build()
    d.set_name("playback_generator")
    return d


def make_variant(loaded, variant: str):
    """The generator system of a variant: "python" (GaitGenerator), "playback" (C++ sources), "fmu"."""
    if variant.startswith("playback"):
        latency = loaded.scenario.plant.sampled_output_ports or variant.endswith("discrete")
        return playback_generator(loaded, QUADRUPED_JOINT_MAP, latency)
    if variant == "python_discrete":
        return GaitGenerator(loaded.gait_params, QUADRUPED_JOINT_MAP, update="discrete")
    if variant == "fmu":
        from drake_gait.systems import FmuGaitGenerator

        return FmuGaitGenerator(loaded.gait_params, QUADRUPED_JOINT_MAP)
    return GaitGenerator(loaded.gait_params, QUADRUPED_JOINT_MAP)


def timed_run(loaded, duration: float, variant: str) -> tuple[float, np.ndarray]:
    """Wall time of AdvanceTo(duration) and the final plant state."""
    # run.simulate's build and first pose; the timed part is one AdvanceTo, without its fall monitor, and the
    # final state is the plant's whole state (the variants must end in the same one)
    built = build(loaded, None, make_variant(loaded, variant))
    sim = posed_simulator(loaded, built)
    ctx = sim.get_mutable_context()
    sim.Initialize()
    start = time.perf_counter()
    sim.AdvanceTo(duration)
    wall = time.perf_counter() - start
    plant = built.loop.plant
    return wall, plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(ctx))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "diagrams" / "paper_ramp.yaml"))
    ap.add_argument("--duration", type=float, default=8.0, help="simulated seconds per timed run")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs of each variant (the fastest counts)")
    ap.add_argument("--no-rtf", action="store_true", help="skip the full paper-ramp real-time-factor run")
    ap.add_argument("--fmu", action="store_true", help="also time FmuGaitGenerator (the C generator via fmpy)")
    args = ap.parse_args(argv)

    loaded = load_scenario(args.scenario)
    loaded = dataclasses.replace(loaded, duration=min(args.duration, loaded.duration))
    variants = ("python", "playback", "python_discrete", "playback_discrete") + (("fmu",) if args.fmu else ())
    walls = {v: [] for v in variants}
    finals = {}
    for _ in range(args.repeat):
        for variant in variants:
            wall, final = timed_run(loaded, loaded.duration, variant)
            walls[variant].append(wall)
            finals[variant] = final
    best = {k: min(v) for k, v in walls.items()}
    ratio = best["python"] / best["playback"]
    samples = int(round(loaded.duration / loaded.gait_params.sample_period))
    same = float(np.abs(finals["python"] - finals["playback"]).max())
    print(f"scenario {loaded.name}, {loaded.duration:.1f} s simulated ({samples} generator samples), "
          f"best of {args.repeat}")
    print(f"  closed loop, Python GaitGenerator : {best['python']:7.3f} s wall")
    print(f"  closed loop, C++ playback         : {best['playback']:7.3f} s wall")
    print(f"  ratio python / playback           : {ratio:7.3f}   (target <= 1.25)")
    print(f"  generator cost per sample         : {(best['python'] - best['playback']) / samples * 1e6:7.1f} us")
    print(f"  max |final state difference|      : {same:.3g}   (same references -> same motion)")
    ratio_d = best["python_discrete"] / best["playback_discrete"]
    same_d = float(np.abs(finals["python_discrete"] - finals["playback_discrete"]).max())
    print("  GaitGenerator(update='discrete'), the plant one sample behind (as any discrete controller):")
    print(f"  closed loop, Python GaitGenerator : {best['python_discrete']:7.3f} s wall")
    print(f"  closed loop, C++ playback         : {best['playback_discrete']:7.3f} s wall")
    print(f"  ratio python / playback           : {ratio_d:7.3f}   (target <= 1.25)")
    print(f"  generator cost per sample         : "
          f"{(best['python_discrete'] - best['playback_discrete']) / samples * 1e6:7.1f} us")
    print(f"  max |final state difference|      : {same_d:.3g}")
    if args.fmu:
        print(f"  closed loop, FmuGaitGenerator     : {best['fmu']:7.3f} s wall, ratio to playback "
              f"{best['fmu'] / best['playback']:.3f}, final state difference to Python "
              f"{float(np.abs(finals['fmu'] - finals['python']).max()):.3g}")
    if not args.no_rtf:
        full = load_scenario(args.scenario)
        run = simulate(full, record=False)
        end = f"fell at {run.fall.time:.2f} s" if run.fall.fallen else "no fall"
        print(f"paper-ramp scenario, full run ({full.duration:.0f} s requested, {run.sim_time:.2f} s simulated, "
              f"{end}): real-time factor {run.realtime_factor:.2f}")
    return 0 if math.isfinite(ratio) else 1


if __name__ == "__main__":
    raise SystemExit(main())
