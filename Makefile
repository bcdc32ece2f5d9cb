# `make report`: set up (venv + package + graphviz) and run the paper's ramp through the
# closed-loop diagram, writing report/, beside the same ramp through the locomotion stack (on the kinematic and on
# the dynamic retargeting's plan with its receding window), and on the free-floating 3-D robot with the 3-D stack
# (report/compare/, report/comparison.html).
# OPENBLAS_NUM_THREADS=1 for the runs and the tests: the MPCs' small matrices are slower with OpenBLAS's threads,
# and the threads change the rounding, which the chaotic closed loops amplify (the stack's 4 s trot stays up with
# one thread and falls at 1.16 s with them): one thread makes every run the same on every run of the suite.  `make test`: set up and run the whole test suite (what
# CI runs).  `make test-fast`: the unit tests only (no test marked `slow`: no long closed-loop runs).
# bash: the pip step reads PIPESTATUS (pip's own exit status behind the filter of its output)
SHELL := /bin/bash
# The runs' numerics, the same on every x86 machine: OpenBLAS on one thread (above), and numpy's AVX2 kernels where
# the CPU has AVX-512 (numpy picks its sin, cos, exp, ... kernels at run time and its AVX-512 ones round
# differently; the chaotic closed loops amplify that: on an AVX-512 machine the kinematic stack's ramp stays up
# and the 3-D turn falls at 11.1 s, where with AVX2 the one falls at 17.8 s and the other holds; disabling a
# feature the CPU lacks is a no-op)
NUMERICS := OPENBLAS_NUM_THREADS=1 NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup report test test-fast acceptance lint bench fmu
setup: $(STAMP)

$(STAMP): pyproject.toml scripts/install-system-deps.sh
	@echo "setup: creating $(VENV) ..."
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	@echo "setup: pip install of the pinned dependencies (drake, numpy, matplotlib, ...; ~1-2 min on a fresh machine) ..."
	$(PY) -m pip install --progress-bar off -e ".[test,bench]" | grep -E '^(Collecting|Successfully|ERROR)'; \
	  test $${PIPESTATUS[0]} -eq 0
	@echo "setup: system packages ..."
	bash scripts/install-system-deps.sh
	touch $(STAMP)
	@echo "setup: done"

report: setup
	$(NUMERICS) $(VENV)/bin/drake-gait run diagrams/paper_ramp.yaml --compare diagrams/paper_ramp_stack.yaml \
	  --compare diagrams/paper_ramp_receding_stack.yaml --compare diagrams/paper_ramp_3d.yaml --out report

test: setup
	$(NUMERICS) $(PY) -m pytest -q -n 2 --dist loadfile

test-fast: setup
	$(NUMERICS) $(PY) -m pytest -q -n 2 --dist loadfile -m "not slow"

# issue 12's acceptance runs (the four receding_robustness campaigns, 19 runs, about 3 hours on 2 cores) and issue
# 13's (the four receding_3d campaigns, 9 runs on the free-floating 3-D robot, about 1.5 hours); each campaign
# resumes what out/acceptance/<campaign>/ holds; then their targets (acceptance/, not part of `make test`)
ACCEPTANCE := receding_robustness_plant receding_robustness receding_robustness_push receding_robustness_mass \
  receding_3d receding_3d_turn receding_3d_push receding_3d_profiles
acceptance: setup
	for c in $(ACCEPTANCE); do \
	  $(NUMERICS) $(VENV)/bin/drake-gait campaign campaigns/$$c.yaml --out out/acceptance/$$c --workers 2 \
	    || exit 1; \
	done
	$(NUMERICS) $(PY) -m pytest -q acceptance

lint: setup
	$(VENV)/bin/ruff check .

bench: setup
	$(PY) benchmarks/run_all.py

fmu: setup
	$(VENV)/bin/drake-gait build-fmu --out build/fmu
