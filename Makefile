# pushpose: `make demo` runs the Figure 5 comparison, `make test` the tests.
# Both create (or reuse) the virtual environment .venv with everything installed.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.pushpose-installed

.PHONY: venv demo test test-all lint bench gate gate-baseline gate-heldout clean docs-figures agreement

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,all]'
	$(BIN)/pushpose warmup
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/pushpose run scenarios/figure5-triangle.toml --backend pymunk --backend mujoco --backend bullet --backend drake --out reports/figure5

# the fast suite (CI runs it); tests marked `slow` (long engine runs, the full report, the
# every-backend fuzz) run only in `make test-all`. Two pytest-xdist workers, each taking
# whole test files (so a module's fixtures are built once); PYTEST_WORKERS=0 runs serially
PYTEST_WORKERS ?= 2
PYTEST_PAR := $(if $(filter 0,$(PYTEST_WORKERS)),,-n $(PYTEST_WORKERS) --dist loadfile)
test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow" $(PYTEST_PAR)

test-all: $(STAMP)
	$(BIN)/python -m pytest -q $(PYTEST_PAR)

lint: $(STAMP)
	$(BIN)/ruff check .

# the agreement gate: every engine against the analytic model on a fast subset, and the
# metrics against the stored baseline (`make gate-baseline` records a new one). All four
# engines are named (regress's default is the built-in ones only); the pairs listed in
# .ci/not-gated.toml run and are reported (NOT GATED lines) but held to the baseline only
GATE_ENGINES := --backend mujoco --backend pymunk --backend drake --backend bullet
gate: $(STAMP)
	$(BIN)/pushpose regress .ci/gate/*.toml $(GATE_ENGINES) --not-gated .ci/not-gated.toml --baseline .ci/gate/baseline.json --junit reports/gate-junit.xml --quiet

gate-baseline: $(STAMP)
	$(BIN)/pushpose regress .ci/gate/*.toml $(GATE_ENGINES) --not-gated .ci/not-gated.toml --baseline .ci/gate/baseline.json --update-baseline --quiet

# the held-out part of the gate: random shapes from a seed no tuning used (see the script)
gate-heldout: $(STAMP)
	$(BIN)/python .ci/gate/make_heldout.py

bench: $(STAMP)
	$(BIN)/python benchmarks/bench.py

# the measured figures in README.md and docs/*.md, rendered from the committed results files
# (reports/bench/results.json, reports/table1/table1.json, reports/agreement/summary.json)
docs-figures: $(STAMP)
	$(BIN)/python benchmarks/docs_figures.py

# each engine's agreement on the bundled sweeps -> reports/agreement/summary.json
agreement: $(STAMP)
	$(BIN)/python benchmarks/agreement.py

clean:
	rm -rf $(VENV) reports/figure5 .pytest_cache
