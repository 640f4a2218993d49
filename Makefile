# pushpose: `make demo` runs the Figure 5 comparison, `make test` the tests.
# Both create (or reuse) the virtual environment .venv with everything installed.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.pushpose-installed

.PHONY: venv demo test lint bench gate clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/pushpose run scenarios/figure5-triangle.toml --out reports/figure5

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) reports/figure5 reports/bench .pytest_cache
