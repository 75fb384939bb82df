# rc2: the two commands of the README are `make demo` and `make test`.
# Both create .venv on first use (only python3 and make are needed) and are fast afterwards.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.rc2-installed
DEMO_OUT ?= out/demo
PYTEST_ARGS ?=

.PHONY: setup browser demo test lint typecheck unit clean help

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

# Debian's chromium for the live-view test (tests/integration/test_view.py drives it headless); as root
# with apt-get it is installed once, elsewhere the note says what to do and that test is skipped
browser:
	@if ! command -v chromium >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing Debian's chromium (for the live-view test)"; \
	    DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null && \
	    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "note: no chromium here (sudo apt-get install chromium): the live-view browser test is skipped"; fi; \
	fi

test: $(STAMP) browser lint typecheck
	$(BIN)/python -m pytest -n 2 --dist worksteal $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) out .mypy_cache .ruff_cache .pytest_cache
