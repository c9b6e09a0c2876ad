# Two commands do all set-up on a fresh machine with Python >= 3.11 and make:
#   make demo   -> .venv, install (with the plot extra: matplotlib), run the built-in iMoro demo into out/demo/
#   make test   -> .venv, install with test extras, run the tests
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench tuning clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[plot,test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/steerpath demo --out out/demo

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	$(BIN)/python benchmarks/run.py

tuning: $(STAMP)
	$(BIN)/python benchmarks/tuning.py

clean:
	rm -rf $(VENV) out build src/*.egg-info
