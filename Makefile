# rc2: the two commands of the README are `make demo` and `make test`.
# Both create .venv on first use (only python3 and make are needed) and are fast afterwards.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.rc2-installed
DEMO_OUT ?= out/demo
PYTEST_ARGS ?=

.PHONY: setup demo test lint typecheck unit clean help

help:
	@echo "make demo   set up .venv and run the main demo (bag + PNG plots in $(DEMO_OUT))"
	@echo "make test   set up .venv and run ruff, mypy and the whole pytest suite"
	@echo "make setup  only create/refresh .venv from pyproject.toml + constraints.txt"

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/rc2 demo --out $(DEMO_OUT)

lint: $(STAMP)
	$(BIN)/ruff check .

typecheck: $(STAMP)
	$(BIN)/mypy

test: $(STAMP) lint typecheck
	$(BIN)/python -m pytest -n 2 $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) out .mypy_cache .ruff_cache .pytest_cache
