# Two commands for a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench-speed clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[test,sim,viewer,browser]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/garment demo --out demo-output

test: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

bench-speed: $(STAMP)
	$(BIN)/garment bench speed --points 100 --json benchmarks/speed.json

clean:
	rm -rf $(VENV) demo-output .pytest_cache
