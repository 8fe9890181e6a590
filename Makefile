# Set-up is part of every target: a fresh machine needs only python3 (>= 3.11) and make.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/dilaflow run examples/uniform_layer_loose.toml -o out/uniform_layer_loose.nc
	$(BIN)/dilaflow plot out/uniform_layer_loose.nc -o out/uniform_layer_loose.png
	@echo "demo: wrote out/uniform_layer_loose.nc and out/uniform_layer_loose.png"

test: $(STAMP)
	$(BIN)/python -m pytest

clean:
	rm -rf out .pytest_cache .hypothesis
