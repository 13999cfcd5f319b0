# Thin wrappers over pip and pytest. Every target sets up .venv itself on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.sphlab-installed
SOURCES := $(shell find engine python studies reference_data -type f -not -name '*.pyc') pyproject.toml CMakeLists.txt
PRESET ?= quick
OUT ?= results

.PHONY: install test study-% bench-engine bench-accuracy figures report clean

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

bench-accuracy: $(STAMP)
	$(PY) -m sphlab.accuracy --out $(OUT)

bench-engine: $(STAMP)
	$(PY) -m sphlab.bench --out $(OUT)

# Redraw every study's figures from the results saved in $(OUT) (studies not run yet are skipped).
figures: $(STAMP)
	@for s in $$($(VENV)/bin/sphlab list | cut -d: -f1); do \
	  if [ -f $(OUT)/$$s/derived.nc ]; then $(VENV)/bin/sphlab figures $$s --from $(OUT) || exit 1; \
	  else echo "figures: no saved results for $$s in $(OUT)/ (run: make study-$$s)"; fi; done

# $(OUT)/report.md and $(OUT)/report.html: comparison tables, run facts and figures of every saved study.
report: $(STAMP)
	$(VENV)/bin/sphlab report --from $(OUT) --out $(OUT)

clean:
	rm -rf build $(VENV) results
