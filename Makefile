# make test  -- set up .venv (once), lint (ruff), type-check (mypy) and run the tests
# make demo  -- set up .venv (once) and run the whole pipeline on the simulated TurtleBot3
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.powerfit-installed
DEMO   ?= demo-out

.PHONY: test test-serial demo setup cli-doc bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[test,ros2]' || { \
	    echo "setup: ROS 2 Jazzy's wheels (the ros2 extra) did not install here; the ROS 2 tests will skip"; \
	    $(PY) -m pip install -q -c constraints.txt -e '.[test]'; }
	touch $(STAMP)

# the tests run on both cores (pytest-xdist), each file on one worker so that its module fixtures
# are built once; the last line states the suite's time
test: $(STAMP)
	@start=$$(date +%s); \
	$(PY) -m ruff check powerfit tests benchmarks models && \
	$(PY) -m mypy powerfit && \
	$(PY) -m pytest -q -n 2 --dist loadfile --durations=15; rc=$$?; \
	echo "make test: $$(( $$(date +%s) - start )) s (exit $$rc)"; exit $$rc

# one process, for a debugger or a single test: make test-serial ARGS=tests/nav
test-serial: $(STAMP)
	$(PY) -m pytest -q $(ARGS)

demo: $(STAMP)
	$(VENV)/bin/powerfit demo -o $(DEMO) --force

cli-doc: $(STAMP)
	$(PY) -m powerfit.cli.clidoc > cli.md

bench: $(STAMP)
	for b in benchmarks/*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
