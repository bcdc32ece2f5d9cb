"""Test selection: the modules whose tests run whole closed-loop simulations (seconds to minutes each)
are marked ``slow``; ``make test-fast`` (``pytest -m "not slow"``) leaves them out, ``make test`` (CI)
runs everything."""

import pytest

#: modules that simulate the robot over whole profiles (their module fixtures run the ramp, the gaits)
SLOW_MODULES = frozenset({
    "test_locomotion_closed_loop",
    "test_locomotion_balanced",
    "test_locomotion_whole_body",
    "test_report_command",
    "test_locomotion_stack",
    "test_3d_runs",
})


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.module is not None and item.module.__name__.rpartition(".")[2] in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)
