"""Issues 12's and 13's acceptance checks of the locomotion stack (``make acceptance``), kept out of ``make test``: their
runs take four to five hours on two cores, far beyond the suite's 15 minutes.

The runs are issue 12's four robustness campaigns (``campaigns/receding_robustness*.yaml``, planar base) and issue
13's four (``campaigns/receding_3d*.yaml``, the free-floating 3-D robot), recorded under
``--acceptance-out`` (default ``out/acceptance/<campaign>/``, where ``make acceptance`` runs them; a campaign
resumes what is recorded there). The tests only read what the campaigns wrote: a run that is missing fails and
names the command that makes it. The end of the output is a table of every run's numbers. (A campaign's run ids hash
the base scenario's absolute path and text: run the campaigns and these tests from the same checkout, and an edit of
``diagrams/paper_ramp_receding_stack.yaml`` or ``paper_ramp_receding_3d.yaml`` makes its campaigns' runs new.)"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from runs import CAMPAIGNS, CAMPAIGNS_3D, ROOT, campaign_runs, summary_row  # noqa: E402


def pytest_addoption(parser):
    parser.addoption("--acceptance-out", default=str(ROOT / "out" / "acceptance"),
                     help="the folder holding one folder per acceptance campaign (default: out/acceptance)")


@pytest.fixture(scope="session")
def acceptance_out(request) -> Path:
    return Path(request.config.getoption("--acceptance-out"))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    out = Path(config.getoption("--acceptance-out"))
    tr = terminalreporter
    tr.section("issue 12: every acceptance run (planar base, the stack's one configuration)")
    tr.write_line(f"{'campaign':<26} {'values':<58} {'fell':<14} {'dist m':>6} {'speed':>5} "
                  f"{'agreement LF LH RF RH':<22} {'joints':>6}")
    for name in CAMPAIGNS:
        for run in campaign_runs(name, out):
            tr.write_line(summary_row(name, run))
    tr.section("issue 13: every 3-D acceptance run (free base, the planar stack and the frontal balance)")
    for name in CAMPAIGNS_3D:
        for run in campaign_runs(name, out):
            tr.write_line(summary_row(name, run))
