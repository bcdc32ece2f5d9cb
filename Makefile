# `make report`: set up (venv + package + graphviz) and run the paper's ramp through the
# closed-loop diagram, writing report/, beside the same ramp with the whole-body stance layer and on the
# free-floating 3-D robot with the 3-D stack (report/compare/, report/comparison.html; OPENBLAS_NUM_THREADS=1:
# the 3-D stack's MPC is slower with OpenBLAS's threads).  `make test`: set up and run the whole test suite (what
# CI runs).  `make test-fast`: the unit tests only (no test marked `slow`: no long closed-loop runs).
# bash: the pip step reads PIPESTATUS (pip's own exit status behind the filter of its output)
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup report test test-fast lint bench fmu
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
	OPENBLAS_NUM_THREADS=1 $(VENV)/bin/drake-gait run diagrams/paper_ramp.yaml --compare diagrams/paper_ramp_stack.yaml \
	  --compare diagrams/paper_ramp_whole_body.yaml --compare diagrams/paper_ramp_3d.yaml --out report

test: setup
	$(PY) -m pytest -q

test-fast: setup
	$(PY) -m pytest -q -m "not slow"

lint: setup
	$(VENV)/bin/ruff check .

bench: setup
	$(PY) benchmarks/run_all.py

fmu: setup
	$(VENV)/bin/drake-gait build-fmu --out build/fmu
