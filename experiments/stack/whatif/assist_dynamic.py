"""What-if: assist.py's hand on the trunk over dynamic_plan.py's dynamically consistent plan.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python experiments/stack/whatif/assist_dynamic.py SCENARIO DURATION AXES HZ [KEY=VALUE ...]

If the plan is one the ground can carry, the hand should have little to do.
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent))

import assist  # noqa: E402
import dynamic_plan  # noqa: E402

from drake_gait.scenario import load_scenario  # noqa: E402

if __name__ == "__main__":
    dynamic_plan.stack_module._plan = dynamic_plan._dynamic_plan
    overrides = {"controller": {"_tag": "!Stack"}}
    for item in sys.argv[5:]:
        key, value = item.split("=", 1)
        overrides[key] = yaml.safe_load(value)
    retarget = load_scenario(sys.argv[1], overrides).scenario.controller.retarget
    dynamic_plan.REJOINT.clearance, dynamic_plan.REJOINT.clearance_shape = retarget.clearance, retarget.clearance_shape
    assist.main(sys.argv[1:])
