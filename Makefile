# Set-up is part of every target: a fresh machine needs only python3 (>= 3.11) and make.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow install clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

# demo compiles the kernels every example needs (0D, 1D, 2D: a few minutes, once per
# machine and version; a short run of each), then runs and plots the 0D example.
demo: $(STAMP)
	mkdir -p out/warm
	@for case in uniform_layer_loose collapse_loose dam_break_fluid dam_break_2d dem_collapse; do \
	  echo "demo: compiling the kernels of examples/$$case.toml"; \
	  $(BIN)/dilaflow run examples/$$case.toml -q -o out/warm/$$case.nc \
	    --set numerics.t_end=0.01 --set numerics.n_output=2 || exit 1; \
	done
	rm -rf out/warm
	$(BIN)/dilaflow run examples/uniform_layer_loose.toml -o out/uniform_layer_loose.nc
	$(BIN)/dilaflow plot out/uniform_layer_loose.nc -o out/uniform_layer_loose.png
	@echo "demo: wrote out/uniform_layer_loose.nc and out/uniform_layer_loose.png"

# test: the default suite (a few minutes); test-slow: the tests marked slow (real Dask
# clusters, signal loops, the case-file fuzz). CI runs both.
test: $(STAMP)
	$(BIN)/python -m pytest -m "not slow"

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow

clean:
	rm -rf out .pytest_cache .hypothesis
