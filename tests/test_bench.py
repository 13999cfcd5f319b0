"""The engine benchmark's code path (``python -m sphlab.bench --quick``), not its timings.

A benchmark is never a timed test: this only checks that the quick run writes a complete,
self-consistent result file in seconds.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import pytest

from sphlab import bench
from sphlab.io import read_dataset


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="1-minute load")  # a busy shared machine is expected
        assert bench.main(["--out", str(out), "--quick"]) == 0
    return out, read_dataset(out / "bench_engine.nc"), time.perf_counter() - start


def test_quick_run_is_fast(quick):
    assert quick[2] < 20.0


def test_files_and_variables(quick):
    out, ds, _ = quick
    assert (out / "bench_engine.png").stat().st_size > 0
    for name in ("particles", "threads", "steps", "wall_time", "particle_steps_per_s", "interactions_per_s",
                 "mean_neighbours", "mean_neighbours_all", "phase_time", "cost_ns", "peak_rss_per_particle",
                 "speedup", "scene", "physics", "integrator", "cost_ratio_largest_vs_smallest",
                 "physics_time_ratio"):
        assert name in ds.variables, name
        assert "long_name" in ds[name].attrs
    for name in ("cpu_model", "cpu_count", "compiler_flags", "load_average_start", "git_commit"):
        assert name in ds.attrs, name
    assert set(ds["scene"].values) == {"dambreak_2d", "still_water_3d", "dambreak_3d"}
    assert set(ds["physics"].values) == {"full", "inviscid"}
    assert set(ds["integrator"].values) == {"verlet"}
    assert set(ds["threads"].values.tolist()) == {1, 2}


def test_throughput_positive(quick):
    ds = quick[1]
    assert (ds["particle_steps_per_s"] > 0).all()
    assert (ds["interactions_per_s"] > 0).all()
    assert (ds["steps"] >= 10).all()
    assert np.isfinite(float(ds["cost_ratio_largest_vs_smallest"]))
    assert float(ds["physics_time_ratio"]) > 0


def test_mean_neighbours_2d(quick):
    """h/dx = 1.3: a full 2-D support holds about pi (2.6)^2 ~ 21 particles (self included)."""
    ds = quick[1]
    expected = math.pi * 2.6 ** 2
    two_d = ds["mean_neighbours"].where(ds["scene"] == "dambreak_2d", drop=True)
    assert two_d.size > 0
    np.testing.assert_allclose(two_d.values, expected, rtol=0.10)


def test_phase_split_within_wall_time(quick):
    ds = quick[1]
    total = ds["phase_time"].sum("phase")
    assert (ds["phase_time"] >= 0).all()
    assert (total <= ds["wall_time"] * (1 + 1e-9)).all()
