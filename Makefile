# Thin wrappers over pip and pytest. Every target sets up .venv itself on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.sphlab-installed
SOURCES := $(shell find engine python studies reference_data -type f -not -name '*.pyc') pyproject.toml CMakeLists.txt
PRESET ?= quick
OUT ?= results

.PHONY: install test study-% bench-engine clean

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

# Rebuilds only when sources changed; the CMake build tree in build/ keeps rebuilds incremental.
$(STAMP): $(VENV)/bin/python $(SOURCES)
	$(PIP) install -q "scikit-build-core>=0.10" "pybind11>=2.12" "cmeel-eigen>=3.4" cmake ninja
	$(PIP) install -q --no-build-isolation ".[test]"
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

study-%: $(STAMP)
	$(VENV)/bin/sphlab study $* --preset $(PRESET) --out $(OUT)

bench-engine: $(STAMP)
	$(PY) -m sphlab.bench --out $(OUT)

clean:
	rm -rf build $(VENV) results
