# Thin wrappers over pip and pytest. Every target sets up .venv itself on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.sphlab-installed
SOURCES := $(shell find engine python studies reference_data -type f -not -name '*.pyc') pyproject.toml CMakeLists.txt
PRESET ?= quick
OUT ?= results

.PHONY: install test study-% study-jet-3d study-lamina-domain bench bench-engine bench-scaling bench-policies bench-open bench-peers bench-dualsphysics bench-dualsphysics-busy bench-levers bench-accuracy stress figures report sanitize clean

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

# Rebuilds only when sources changed; the CMake build tree in build/ keeps rebuilds incremental.
$(STAMP): $(VENV)/bin/python $(SOURCES)
	$(PIP) install -q "scikit-build-core>=0.10" "pybind11>=2.12" "cmeel-eigen>=3.4" cmake ninja
	$(PIP) install -q --no-build-isolation ".[test]"
	touch $(STAMP)

install: $(STAMP)

# One pytest worker per CPU (pytest-xdist), each engine run on one thread (OMP_NUM_THREADS, see
# sphlab.engine.default_threads): the test scenes are small, and run faster on one thread than on
# two; the workers also overlap the single-threaded analysis and I/O. The tests sharing a study's
# smoke run stay on one worker (tests/conftest.py). Tests that need threads ask for them.
TEST_WORKERS ?= auto
test: $(STAMP)
	OMP_NUM_THREADS=1 $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadgroup

study-%: $(STAMP)
	$(VENV)/bin/sphlab study $* --preset $(PRESET) --out $(OUT)

# The 3-D square jets of Sec. 6.3.1, each in its own results folder (make study-jet is the 2-D sweep);
# 16 d/U instead of the preset's 12 leaves a longer steady window once the film has filled the plate.
JET3D_SET ?= --set end_T_3d=16
study-jet-3d: $(STAMP)
	$(VENV)/bin/sphlab study jet --case square-flat --preset $(PRESET) $(JET3D_SET) --out $(OUT)/jet-square-flat
	$(VENV)/bin/sphlab study jet --case square-45 --preset $(PRESET) $(JET3D_SET) --out $(OUT)/jet-square-45

# Fig. 4.7: the lamina's force over growing boxes at beta = 1952, KC = pi/25 and 3 pi/5, each its own sweep.
study-lamina-domain: $(STAMP)
	$(VENV)/bin/sphlab study lamina --case domain-small-kc --preset $(PRESET) --out $(OUT)/lamina-domain-small-kc
	$(VENV)/bin/sphlab study lamina --case domain-large-kc --preset $(PRESET) --out $(OUT)/lamina-domain-large-kc

bench-accuracy: $(STAMP)
	$(PY) -m sphlab.accuracy --out $(OUT)

bench-engine: $(STAMP)
	$(PY) -m sphlab.bench --out $(OUT)

# The matched DualSPHysics case (CaseDambreakVal2D, dp = 0.005 m, 0.03 s) at 1 and 2 threads against the
# issue's DualSPHysics anchors ($(OUT)/bench/dualsphysics.{json,md}).
bench-dualsphysics: $(STAMP)
	$(PY) -m sphlab.bench --case dualsphysics --out $(OUT)

# The same beside a process that burns a core 5 ms of every 10 ms, as another job on a shared host
# ($(OUT)/bench/dualsphysics_intermittent.{json,md}): the 2-thread efficiency against the ceiling
# of two 1-thread copies under the same load.
BUSY_DUTY ?= 5,5
bench-dualsphysics-busy: $(STAMP)
	$(PY) -m sphlab.bench --case dualsphysics --intermittent-load $(BUSY_DUTY) --out $(OUT)

# Engine levers one by one: build variants in /tmp/sphlab_levers (~1 min each, reused while the engine
# is unchanged), then variant/default time ratios from one run ($(OUT)/bench/levers.{json,md}).
bench-levers: $(STAMP)
	$(PY) -m sphlab.bench_levers --vec-report --out $(OUT)

# Cost per particle-step against N and threads, and the wait-policy check on a loaded machine.
bench-scaling: $(STAMP)
	$(PY) -m sphlab.bench_scaling --out $(OUT)

# The matched DualSPHysics case's 2-thread speed-up under every OpenMP wait policy, side by side, in
# POLICY_ROUNDS rounds: how each holds as the shared host's state changes ($(OUT)/bench/policy_rounds.{json,md}).
POLICY_ROUNDS ?= 5
bench-policies: $(STAMP)
	$(PY) -m sphlab.bench_scaling --policy-rounds $(POLICY_ROUNDS) --out $(OUT)

# Open-boundary bookkeeping share of the step time at 1e4 and 1e5 particles, against a periodic box
# of the same particles ($(OUT)/bench/open_boundaries.{json,md}; thesis Table 6.2).
bench-open: $(STAMP)
	$(PY) -m sphlab.bench_open --out $(OUT)

# PySPH lives in its own environment (.venv-peers, git-ignored), never a dependency of sphlab.
PEER_VENV := .venv-peers
$(PEER_VENV)/.pysph-installed:
	$(PYTHON) -m venv $(PEER_VENV)
	$(PEER_VENV)/bin/pip install -q "pysph==1.0b2" matplotlib setuptools
	touch $@

# sphlab against PySPH on its dam-break and Taylor-Green examples ($(OUT)/bench_peers.{nc,md}).
bench-peers: $(STAMP) $(PEER_VENV)/.pysph-installed
	$(PY) -m sphlab.bench_peers --out $(OUT) --peer-venv $(PEER_VENV)

bench: bench-engine bench-dualsphysics bench-dualsphysics-busy bench-scaling bench-policies bench-open bench-peers bench-levers

# Stability suite: Courant sweeps, long runs, tension, high Re / impact, parameter extremes
# ($(OUT)/stress/stress.nc and summary.md).
stress: $(STAMP)
	$(PY) -m sphlab.stress --out $(OUT)/stress

# Redraw every study's figures from the results saved in $(OUT) (studies not run yet are skipped).
figures: $(STAMP)
	@for s in $$($(VENV)/bin/sphlab list | cut -d: -f1); do \
	  if [ -f $(OUT)/$$s/derived.nc ]; then $(VENV)/bin/sphlab figures $$s --from $(OUT) || exit 1; \
	  else echo "figures: no saved results for $$s in $(OUT)/ (run: make study-$$s)"; fi; done

# $(OUT)/report.md and $(OUT)/report.html: comparison tables, run facts and figures of every saved study.
report: $(STAMP)
	$(VENV)/bin/sphlab report --from $(OUT) --out $(OUT)

# ASan + UBSan build of the engine in build/sanitize and .venv-sanitize (the normal build is left
# alone), then the engine tests and the dambreak and lamina smoke studies under the sanitizers.
# Not part of CI: ~20 min on 2 shared cores (5 min build, 9 min engine tests, 5 min studies);
# any sanitizer report fails it. SANITIZE_SKIP_BUILD=1 reuses the build. See tools/sanitize.sh.
sanitize:
	PYTHON=$(PYTHON) bash tools/sanitize.sh

clean:
	rm -rf build $(VENV) results
