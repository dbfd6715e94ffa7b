# railwear — two commands: `make demo` (set up + run the main job) and `make test` (set up + run the tests).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test install clean geometry

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

# the main job: a short case (S1002, laden, 2.5 km of the Rübeland line, wear loop), figures in out/
demo: $(STAMP)
	$(BIN)/railwear run railwear/examples/demo_short.toml --out out --json out/demo_summary.json

# the contact-geometry report of S1002 on 60E1 1:40 (conicity, contact points)
geometry: $(STAMP)
	$(BIN)/railwear geometry --wheel S1002 --rail 60E1 --inclination 1/40 --out out

# one pytest worker per core (pytest-xdist), whole test files per worker so that module fixtures are
# built once; TEST_WORKERS=0 runs the suite in this one process
TEST_WORKERS ?= auto
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile --durations=15

clean:
	rm -rf $(VENV) out .pytest_cache
