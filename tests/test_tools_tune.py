"""The tuning tool's file round trip (tools/locomotion/tune_whole_body.py, docs/locomotion.md finding 20):
a ``--ramp`` point read from a scenario file and written back gives the same plant, and a changed point
gives exactly the plant ``point_config`` scores."""
import dataclasses
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools" / "locomotion"))

import tune_whole_body as T  # noqa: E402

from drake_gait.scenario import load_scenario  # noqa: E402

RAMP = ROOT / "diagrams" / "paper_ramp_whole_body.yaml"


def test_file_point_written_back_is_the_same_plant(tmp_path):
    out = tmp_path / "same.yaml"
    T.write_point(RAMP, T.file_point(RAMP), out)
    assert load_scenario(out).scenario.plant == load_scenario(RAMP).scenario.plant
    assert out.read_text().startswith("# paper_ramp.yaml")  # the header comment is kept


def test_a_changed_point_is_written_as_point_config_scores_it(tmp_path):
    kw = T.file_point(RAMP)
    kw.update({"traction_moment": 0.123456, "gallop.traction_moment": 0.3, "stance_kz": 2999.97,
               "gallop.stance_hold_pitch": 0.0})
    out = tmp_path / "changed.yaml"
    T.write_point(RAMP, kw, out)
    written = load_scenario(out).scenario.plant
    scored = T.point_config(RAMP, kw).scenario.plant
    # the same values at slow and at gallop speeds (the file leaves a gallop value unscheduled where it
    # equals the slow one; point_config schedules every one)
    assert dataclasses.replace(written, gallop={}) == dataclasses.replace(scored, gallop={})
    assert written.gallop_config() == scored.gallop_config()
    assert written.whole_body.traction_moment == 0.1235  # 4 significant digits, as the search scores it
    assert written.gallop_config().whole_body.traction_moment == 0.3
    assert written.stance_kz == 3000.0
