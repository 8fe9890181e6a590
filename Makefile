# Set-up is part of every target: a fresh machine needs only python3 (>= 3.11) and make.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: warm demo test test-slow install clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# --no-compile: pip leaves the libraries' bytecode (.pyc) to their first import, which
# writes it for the modules used only (half the install's time; docs/performance.md,
# "First run"). The targets write it whatever the environment says (an empty
# PYTHONDONTWRITEBYTECODE): each process of the suite would parse the sources again.
export PYTHONDONTWRITEBYTECODE =
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --no-compile -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

# warm compiles the kernels every example needs (0D, 1D, 2D: once per machine and version;
# a short run of each) and the 1D kernels Python calls one by one (dilaflow.solvers.warm1d:
# the 1D loop in Python, one transport stage; the test suite calls them) in two processes
# at once, under the kernels' compile locks (dilaflow/jit.py), so that both end together:
# in one the 1D runs and then the 0D one (the 1D run compiles its source step first, then
# its time loop, whose transport and reductions warm1d has compiled by then: the longest
# chain of compiles, one kernel after another), in the other warm1d and then the 2D runs
# (a first 2D run adds a helper process of its own; docs/performance.md, "First run").
# Nothing to do where a run of each dimension has compiled for these sources (the
# markers of dilaflow/progress.py).
warm: $(STAMP)
	@if $(BIN)/python -c "from dilaflow.progress import kernels_compiled as k; \
	  raise SystemExit(not all(k(d) for d in (0, 1, 2)))"; then exit 0; fi; \
	mkdir -p out/warm; \
	export DILAFLOW_COMPILE_LOCKS=1; warm() { for case in "$$@"; do \
	    echo "warm: compiling the kernels of examples/$$case.toml"; \
	    $(BIN)/dilaflow run examples/$$case.toml -q -o out/warm/$$case.nc \
	      --set numerics.t_end=0.01 --set numerics.n_output=2 || return 1; \
	  done; }; \
	{ $(BIN)/python -m dilaflow.solvers.warm1d && warm dem_collapse dam_break_2d; } & \
	two=$$!; warm collapse_loose dam_break_fluid uniform_layer_loose; one=$$?; \
	wait $$two && test $$one = 0 && rm -rf out/warm

# demo compiles the kernels (warm), then runs and plots the 0D example.
demo: warm
	$(BIN)/dilaflow run examples/uniform_layer_loose.toml -o out/uniform_layer_loose.nc
	$(BIN)/dilaflow plot out/uniform_layer_loose.nc -o out/uniform_layer_loose.png
	@echo "demo: wrote out/uniform_layer_loose.nc and out/uniform_layer_loose.png"

# test: the default suite (a few minutes); test-slow: the tests marked slow (real Dask
# clusters, signal loops, the case-file fuzz). CI runs both.
# (warm first: the kernels of 1D and 2D compile side by side, not one test after another)
# The default suite runs in two pytest-xdist workers, each taking whole test files
# (--dist loadfile: a file's module fixtures run once), the longest files first, numba on
# one thread in each (tests/conftest.py); `make test TEST_PROCESSES=0`: one process.
TEST_PROCESSES ?= 2
test: warm
	$(BIN)/python -m pytest -m "not slow" -n $(TEST_PROCESSES) --dist loadfile

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow

clean:
	rm -rf out .pytest_cache .hypothesis
