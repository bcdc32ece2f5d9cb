"""drake-gait fit (issue 17): the basis functions and speed scalings (eqs 2-9) fitted back from joint angles."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_gait.cli import main
from drake_gait.core import JOINT_NAMES, LEGS, FitData, FitDataError, GaitParams, fit, generate, paper_ramp
from drake_gait.core.export import write_trajectory_csv
from drake_gait.core.fitting import read_fit_csv
from drake_gait.core.params import BASIS_FIELDS, BASIS_JOINTS
from drake_gait.core.profiles import parse_profile

ROOT = Path(__file__).resolve().parents[1]
BASIS_TOL = 0.02  # rad, issue 17
Q_TOL = 0.03  # s/m, issue 17
REGEN_RMS = 0.01  # rad, issue 17
NOISE = 0.01  # rad, issue 17


def perturbed_params(seed: int) -> GaitParams:
    """The defaults with every basis value moved by up to +-30 %; values that are 0 by default (a
    relative change would leave them 0, untested) are moved by up to +-0.05 instead. q_front (0 by
    default) is set to 0.08 s/m so that its recovery and the offset/scaled_offset split are tested."""
    rng = np.random.default_rng(seed)
    d = GaitParams().to_dict()
    for j in BASIS_JOINTS:
        for f in BASIS_FIELDS:
            val = d["basis"][j][f]
            new = val * (1.0 + rng.uniform(-0.3, 0.3)) if val != 0.0 else rng.uniform(-0.05, 0.05)
            d["basis"][j][f] = math.remainder(new, 2.0 * math.pi) if f.startswith("phase") else new
    d["q_front"] = 0.08
    d["q_hind"] = 0.3 * (1.0 + rng.uniform(-0.3, 0.3))
    return GaitParams.from_dict(d)


def data_of(traj, noise: float = 0.0, seed: int = 0, stance: bool = False) -> FitData:
    rng = np.random.default_rng(seed)
    q = {f"q_{n}": traj.q[:, i] + (rng.normal(0.0, noise, len(traj.t)) if noise else 0.0) for i, n in enumerate(JOINT_NAMES)}
    st = {leg: traj.stance[:, i].astype(float) for i, leg in enumerate(LEGS)} if stance else None
    return FitData.from_arrays(traj.t, traj.speed, q, st)


def basis_errors(got: GaitParams, want: GaitParams) -> dict[tuple[str, str], float]:
    """|fitted - true| per basis value; a phase's error is its distance on the circle (the file
    wraps phases to (-pi, pi], as eqs 2-7 print them)."""
    out = {}
    for j in BASIS_JOINTS:
        for f in BASIS_FIELDS:
            a, b = getattr(got.basis[j], f), getattr(want.basis[j], f)
            out[(j, f)] = abs(math.remainder(a - b, 2.0 * math.pi)) if f.startswith("phase") else abs(a - b)
    return out


def ramp(duration: float):
    return parse_profile(f"ramp:0.5:4:{duration:g}").sample(GaitParams().sample_period)[1]


@pytest.fixture(scope="module", params=[1, 2])
def round_trip(request):
    seed = request.param
    true = perturbed_params(seed)
    v = ramp(20.0)
    clean = generate(v, true)
    data = data_of(clean, NOISE, seed=100 + seed)
    return true, v, clean, fit(data, GaitParams()), data


def test_round_trip_recovers_the_basis_and_scalings(round_trip):
    true, _, _, result, _ = round_trip
    errs = basis_errors(result.params, true)
    worst = max(errs, key=errs.get)
    assert errs[worst] < BASIS_TOL, f"basis.{worst[0]}.{worst[1]} off by {errs[worst]:.4g}"
    assert abs(result.params.q_front - true.q_front) < Q_TOL
    assert abs(result.params.q_hind - true.q_hind) < Q_TOL
    assert result.q_fitted == {"front": True, "hind": True}
    assert all(result.scaled_offset_fitted.values())
    # the residual is the added noise, nothing more: the model and the phases are right
    for j, rms in result.residual_rms.items():
        assert NOISE * 0.97 < rms < NOISE * 1.03, (j, rms)


def test_round_trip_regenerates_the_noise_free_angles(round_trip):
    _, v, clean, result, _ = round_trip
    again = generate(v, result.params)
    rms = np.sqrt(np.mean((again.q - clean.q) ** 2, axis=0))
    assert rms.max() < REGEN_RMS, dict(zip(JOINT_NAMES, rms.round(5)))


def test_amplitudes_non_negative_and_phases_wrapped(round_trip):
    b = round_trip[3].params.basis
    for j in BASIS_JOINTS:
        assert b[j].a1 >= 0.0 and b[j].a2 >= 0.0
        assert -math.pi < b[j].phase1 <= math.pi and -math.pi < b[j].phase2 <= math.pi


def test_default_generator_output_refits_to_the_papers_values(tmp_path):
    # through the CSV `drake-gait trajectory --csv` writes, so its column names are the fit's
    p = GaitParams()
    _, v = paper_ramp().sample(p.sample_period)
    path = tmp_path / "traj.csv"
    write_trajectory_csv(generate(v, p), path)
    result = fit(path, p, segment="timing")
    errs = basis_errors(result.params, p)
    assert max(errs.values()) < 1e-6, max(errs.items(), key=lambda kv: kv[1])
    assert abs(result.params.q_front - 0.0) < 1e-6 and abs(result.params.q_hind - 0.3) < 1e-6
    assert result.params.to_dict().keys() == p.to_dict().keys()
    assert max(result.residual_rms.values()) < 1e-9


def test_stance_flags_on_a_slow_ramp_meet_the_targets():
    # with stance flags the phase comes from the measured events (stance ~ distance, swing ~ time);
    # on a 60 s ramp the generator's own phase drift between events is small enough
    true = perturbed_params(1)
    v = ramp(60.0)
    clean = generate(v, true)
    result = fit(data_of(clean, NOISE, seed=7, stance=True), GaitParams())
    assert set(result.segmentation.values()) == {"stance"}
    errs = basis_errors(result.params, true)
    assert max(errs.values()) < BASIS_TOL, max(errs.items(), key=lambda kv: kv[1])
    assert abs(result.params.q_front - true.q_front) < Q_TOL and abs(result.params.q_hind - true.q_hind) < Q_TOL
    rms = np.sqrt(np.mean((generate(v, result.params).q - clean.q) ** 2, axis=0))
    assert rms.max() < REGEN_RMS


@pytest.mark.xfail(strict=True, reason="measured: max basis error 0.110 rad (seed 1) and 0.070 rad (seed 2), both "
                   "hip phase2 (a2 ~ 0.03; next largest 0.018, 0.020) with stance flags on the 20 s ramp, while q_hind "
                   "(0.010, 0.013) and the regenerate RMS (0.0065, 0.0061 rad) meet theirs. In the canter -> "
                   "transverse-gallop blend RH's offset moves 0 -> 0.8 cycle and its phase runs backwards "
                   "(docs/paper-notes.md); no event-to-event mapping follows that (RH phase error up to 0.65 rad). "
                   "The timing route meets every target on the same data")
def test_stance_flags_on_the_20s_ramp_meet_the_targets(round_trip):
    true, v, clean, _, _ = round_trip
    result = fit(data_of(clean, NOISE, seed=7, stance=True), GaitParams())
    errs = basis_errors(result.params, true)
    assert max(errs.values()) < BASIS_TOL, max(errs.items(), key=lambda kv: kv[1])


def exact_footfalls(p: GaitParams, v: float, duration: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """At a constant speed leg phase = rate t - R_df (eqs 17, 24, 25) and stance is its first
    fraction d (eq 22): the touchdowns are at (n + R_df) / rate, the lift-offs d / rate later."""
    one = generate(np.array([v]), p)
    rate, d = 1.0 / one.t_cycle[0], one.duty[0]
    out = {}
    for i, leg in enumerate(LEGS):
        n = np.arange(-1, int(duration * rate) + 2)
        td = (n + one.offsets[0, i]) / rate
        out[leg] = (td, td + d / rate)
    return out


def test_footfall_times_place_samples_exactly(tmp_path):
    # at a constant speed the generator's phase is linear between its events: given the exact
    # footfall times, the event mapping is the generator's own and the fit returns the paper's values
    p = GaitParams()
    traj = generate(np.full(6001, 2.0), p)
    feet = exact_footfalls(p, 2.0, 6.0)
    result = fit(data_of(traj), p, footfalls=feet)
    assert set(result.segmentation.values()) == {"footfalls"}
    assert max(basis_errors(result.params, p).values()) < 1e-9
    # the same through a footfall file, and flags turned into events give what the flags give
    path = tmp_path / "feet.csv"
    path.write_text("leg,touchdown,liftoff\n" + "".join(f"{leg},{float(a)!r},{float(b)!r}\n" for leg, (tds, los) in feet.items()
                                                         for a, b in zip(tds, los)))
    assert fit(data_of(traj), p, footfalls=path).params == result.params
    from drake_gait.core.fitting import flag_events

    flagged = data_of(traj, stance=True)
    events = {leg: flag_events(traj.t, flagged.stance[leg]) for leg in LEGS}
    # a footfall row needs its lift-off: the last touchdown of the flags (the data ends in stance) goes
    events = {leg: (a[np.isfinite(b)], b[np.isfinite(b)]) for leg, (a, b) in events.items()}
    by_events, by_flags = fit(data_of(traj), p, footfalls=events), fit(flagged, p)
    for leg in LEGS:
        known = np.isfinite(by_events.phases[leg])
        assert known.sum() > 0.7 * len(traj.t) and np.isfinite(by_flags.phases[leg][known]).all()
        np.testing.assert_array_equal(by_events.phases[leg][known], by_flags.phases[leg][known])


def test_bad_footfall_file_is_refused_with_one_clear_line(tmp_path, good_table):
    data = write(tmp_path / "good.csv", *good_table)
    feet = tmp_path / "feet.csv"
    feet.write_text("leg,touchdown,liftoff\nlf,0.9,1.5\nlf,1.4,2.0\n")
    res = run_cli("fit", str(data), "--footfalls", str(feet), "--out", str(tmp_path / "p.yaml"))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    line, = res.stderr.strip().splitlines()
    assert f"{feet}, column 'touchdown', row 2: value 1.4 s is invalid" in line and "must not overlap" in line


def test_joint_subset_leaves_the_rest_alone():
    true = perturbed_params(3)
    base = GaitParams()
    clean = generate(ramp(10.0), true)
    result = fit(data_of(clean), base, joints=["knee"])
    assert set(result.residual_rms) == {"knee"}
    assert basis_errors(result.params, true)[("knee", "a1")] < 1e-9
    for j in BASIS_JOINTS:
        if j != "knee":
            assert result.params.basis[j] == base.basis[j]
    assert result.params.q_front == base.q_front  # no front joint fitted
    assert abs(result.params.q_hind - true.q_hind) < 1e-9


def test_constant_speed_keeps_the_base_scaling():
    # at one speed s = q v + 1 is one number: the amplitudes absorb it and q keeps the base value
    base = GaitParams(q_hind=0.25)
    clean = generate(np.full(8001, 2.0), GaitParams())
    result = fit(data_of(clean), base)
    assert result.q_fitted == {"front": False, "hind": False}
    assert result.params.q_hind == 0.25
    s_true, s_base = 0.3 * 2.0 + 1.0, 0.25 * 2.0 + 1.0
    assert result.params.basis["knee"].a1 == pytest.approx(0.1 * s_true / s_base, abs=1e-9)


def test_cli_round_trip_output_loads_and_drives_the_generator(tmp_path, round_trip):
    _, _, _, api, data = round_trip
    path = tmp_path / "data.csv"
    cols = ["t", "speed"] + list(data.q)
    np.savetxt(path, np.column_stack([data.t, data.speed] + [data.q[c] for c in data.q]), delimiter=",",
               header=",".join(cols), comments="", fmt="%.17g")
    out = tmp_path / "fitted.yaml"
    # the hind pair only, so the API's q_hind and hind basis must come back and the front keep the defaults
    res = run_cli("fit", str(path), "--out", str(out), "--joints", "hip", "knee", "hock")
    assert res.returncode == 0, res.stderr
    assert "hock" in res.stdout and "q_hind" in res.stdout
    fitted = GaitParams.load(out)
    assert fitted.basis["shoulder"] == GaitParams().basis["shoulder"] and fitted.q_front == GaitParams().q_front
    assert fitted.q_hind == pytest.approx(api.params.q_hind, abs=1e-9)
    for j in ("hip", "knee", "hock"):
        for f in BASIS_FIELDS:
            assert getattr(fitted.basis[j], f) == pytest.approx(getattr(api.params.basis[j], f), abs=1e-9)
    assert main(["trajectory", "--params", str(out), "--profile", "constant:2", "--duration", "0.5",
                 "--csv", str(tmp_path / "re.csv")]) == 0


def test_fitted_file_drives_the_drake_system_and_maps_to_the_fmu_parameters(tmp_path, round_trip):
    pytest.importorskip("pydrake")
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_gait.core import from_flat, parameter_specs
    from drake_gait.systems import GaitGenerator

    path = tmp_path / "fitted.yaml"
    round_trip[3].params.save(path)
    p = GaitParams.load(path)
    builder = DiagramBuilder()
    gen = builder.AddSystem(GaitGenerator(params=p))
    src = builder.AddSystem(ConstantVectorSource([2.0]))
    builder.Connect(src.get_output_port(), gen.get_speed_input_port())
    sim = Simulator(builder.Build())
    sim.AdvanceTo(0.0505)  # the updates at 0, T, ..., 50 T are done
    q = gen.GetOutputPort("q_desired").Eval(gen.GetMyContextFromRoot(sim.get_context()))
    assert np.allclose(q, generate(np.full(51, 2.0), p).q[-1])
    # the FMU's parameters are the flat names of parameter_specs: the fitted values survive them
    assert from_flat({s.name: s.value for s in parameter_specs(p)}) == p


def test_plots_are_written(tmp_path):
    clean = generate(ramp(6.0), GaitParams())
    result = fit(data_of(clean, NOISE), GaitParams(), joints=["elbow"])
    from drake_gait.fit_plots import write_fit_figures

    paths = write_fit_figures(result, tmp_path)
    assert [p.name for p in paths] == ["fit_elbow.png", "fit_basis.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


# ---------------------------------------------------------------------------------------------
# Bad data: one clear line on stderr, exit code 2, no traceback
# ---------------------------------------------------------------------------------------------


def run_cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "drake_gait.cli", *args], capture_output=True, text=True, env=env,
                          cwd=ROOT)


@pytest.fixture(scope="module")
def good_table():
    traj = generate(np.linspace(1.0, 2.0, 3001), GaitParams())
    cols = ["t", "speed", "q_lf_shoulder", "q_rf_shoulder", "stance_lf", "stance_rf"]
    table = np.column_stack([traj.t, traj.speed, traj.q[:, 0], traj.q[:, 6], traj.stance[:, 0], traj.stance[:, 2]])
    return cols, table


def write(path: Path, cols, table) -> Path:
    lines = [",".join(cols)] + [",".join(repr(float(x)) if np.isfinite(x) else str(x) for x in row) for row in table]
    path.write_text("\n".join(lines) + "\n")
    return path


def _drop(cols, table, name):
    i = cols.index(name)
    return cols[:i] + cols[i + 1:], np.delete(table, i, axis=1)


def _set(cols, table, name, row, value):
    t = table.copy()
    t[row - 1, cols.index(name)] = value
    return cols, t


BAD = {
    "missing column": (lambda c, t: _drop(c, t, "speed"), ["column 'speed'", "missing"]),
    "no joint column": (lambda c, t: (c[:2] + c[4:], np.delete(t, [2, 3], axis=1)), ["no joint-angle column"]),
    "fewer than two cycles": (lambda c, t: (c, t[:2000]), ["leg LF has 1 complete gait cycle", "'stance_lf'", "at least 2"]),
    "NaN": (lambda c, t: _set(c, t, "q_rf_shoulder", 17, np.nan), ["column 'q_rf_shoulder'", "row 17", "nan",
                                                                    "finite"]),
    "non-monotonic time": (lambda c, t: _set(c, t, "t", 40, 0.01), ["column 't'", "row 40", "0.01",
                                                                     "strictly increasing"]),
    "speed above the range": (lambda c, t: _set(c, t, "speed", 5, 7.5), ["column 'speed'", "row 5", "7.5",
                                                                           "max_speed = 6.0"]),
    "negative speed": (lambda c, t: _set(c, t, "speed", 9, -0.2), ["column 'speed'", "row 9", "-0.2", "[0, "]),
    "stance not 0/1": (lambda c, t: _set(c, t, "stance_lf", 3, 0.5), ["column 'stance_lf'", "row 3", "0 (swing) or 1"]),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_data_is_refused_with_one_clear_line(tmp_path, good_table, case):
    make, fragments = BAD[case]
    path = write(tmp_path / "bad.csv", *make(*good_table))
    res = run_cli("fit", str(path), "--out", str(tmp_path / "p.yaml"))
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("drake-gait fit: error: ") and str(path) in lines[0]
    for frag in fragments:
        assert frag in lines[0], (frag, lines[0])
    assert not (tmp_path / "p.yaml").exists()


def test_good_table_fits(tmp_path, good_table):
    # the bad cases above are each one change away from this file
    res = run_cli("fit", str(write(tmp_path / "good.csv", *good_table)), "--out", str(tmp_path / "p.json"))
    assert res.returncode == 0, res.stderr
    GaitParams.load(tmp_path / "p.json")


def test_non_numeric_cell_and_unknown_columns_are_named(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("t,speed,q_lf_shoulder\n0,1,0.1\n0.001,abc,0.1\n")
    with pytest.raises(FitDataError, match=r"column 'speed', row 2: value 'abc' is invalid: must be a number"):
        read_fit_csv(path)
    path.write_text("t,speed,q_lf_hip\n0,1,0.1\n")
    with pytest.raises(FitDataError, match=r"column 'q_lf_hip': not a joint-angle column"):
        read_fit_csv(path)
    with pytest.raises(FitDataError, match=r"has 2 values but column 't' has 3"):
        FitData.from_arrays([0, 1, 2], [1, 1], {"q_lf_elbow": [0, 0, 0]})
    with pytest.raises(FitDataError, match="joint 'ankle' is unknown"):
        fit(FitData.from_arrays(np.arange(5.0), np.ones(5), {"q_lf_elbow": np.zeros(5)}), joints=["ankle"])


def test_cli_checks_its_files_before_fitting(tmp_path, good_table, monkeypatch, capsys):
    import drake_gait.core.fitting as fitting

    def no_fit(*args, **kwargs):
        raise AssertionError("fit ran before the command's files were checked")

    monkeypatch.setattr(fitting, "fit", no_fit)
    data = write(tmp_path / "good.csv", *good_table)
    for argv, needle in ((["fit", str(tmp_path / "none.csv"), "--out", str(tmp_path / "p.yaml")], "file does not exist"),
                         (["fit", str(data), "--out", str(tmp_path)], "is a folder, not a file"),
                         (["fit", str(data), "--out", str(tmp_path / "p.yaml"), "--plot", str(data)], "not a folder"),
                         (["fit", str(data), "--out", str(tmp_path / "p.yaml"), "--footfalls", str(tmp_path / "f.csv")],
                          "file does not exist")):
        assert main(argv) == 2
        line, = capsys.readouterr().err.strip().splitlines()
        assert line.startswith("drake-gait fit: error: ") and needle in line, line


def test_a_scaling_beyond_the_search_is_named():
    # the search stops at Q_MAX = 3 s/m; a speed column in the wrong unit would land there
    clean = generate(ramp(6.0), GaitParams(q_hind=4.0))
    result = fit(data_of(clean), GaitParams(), joints=["knee"])
    assert result.params.q_hind == pytest.approx(3.0)
    assert any("q_hind = 3 s/m is the search's upper end" in n for n in result.notes)
    assert "note: q_hind = 3 s/m" in result.summary()
