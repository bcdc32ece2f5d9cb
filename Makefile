# `make report`: set up (venv + package + graphviz) and run the paper's ramp through the
# closed-loop diagram, writing report/, beside the same ramp with the whole-body stance layer
# (report/compare/, report/comparison.html).  `make test`: set up and run the whole test suite.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup report test lint bench fmu
setup: $(STAMP)

$(STAMP): pyproject.toml scripts/install-system-deps.sh
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test,bench]"
	bash scripts/install-system-deps.sh
	touch $(STAMP)

report: setup
	$(VENV)/bin/drake-gait run diagrams/paper_ramp.yaml --compare diagrams/paper_ramp_whole_body.yaml --out report

test: setup
	$(PY) -m pytest -q

lint: setup
	$(VENV)/bin/ruff check .

bench: setup
	$(PY) benchmarks/run_all.py

fmu: setup
	$(VENV)/bin/drake-gait build-fmu --out build/fmu
