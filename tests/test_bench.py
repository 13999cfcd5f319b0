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
    # the same wall time over the fluid particles alone: every benchmark tank has walls
    np.testing.assert_allclose(ds["cost_ns_fluid"] * ds["fluid_particles"], ds["cost_ns"] * ds["particles"], rtol=1e-9)
    assert (ds["fluid_particles"] < ds["particles"]).all()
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


def test_concurrent_copies_give_the_speed_up_ceiling(quick):
    """Every multi-thread throughput case has its 'concurrent' twin (that many 1-thread copies at
    once), whose throughput ratio is the ceiling the case's efficiency is measured against."""
    ds = quick[1]
    group, threads = ds["group"].values, ds["threads"].values
    for name in ("speedup_ceiling", "efficiency_vs_ceiling"):
        assert "long_name" in ds[name].attrs
    multi = (group == "throughput") & (threads == 2)
    twins = (group == "concurrent") & (threads == 2)
    assert multi.sum() == twins.sum() == 4  # the quick run: two 2-D dam breaks, two 3-D scenes
    assert np.isfinite(ds["speedup_ceiling"].values[multi]).all()
    np.testing.assert_allclose(ds["efficiency_vs_ceiling"].values[multi],
                               ds["speedup"].values[multi] / ds["speedup_ceiling"].values[multi])
    np.testing.assert_array_equal(np.sort(ds["speedup_ceiling"].values[multi]), np.sort(ds["speedup"].values[twins]))
    assert np.isnan(ds["speedup_ceiling"].values[threads == 1]).all()


def test_run_concurrently_runs_the_jobs_at_once():
    """Two jobs that each wait for the other: they finish only if they run at the same time
    (one after the other, the barrier times out and the error reaches the caller)."""
    import threading

    meet = threading.Barrier(2, timeout=5)
    assert bench.run_concurrently([meet.wait, meet.wait]) < 5
    lonely = threading.Barrier(2, timeout=0.1)
    with pytest.raises(threading.BrokenBarrierError):
        bench.run_concurrently([lonely.wait])


def test_concurrent_simulations_match_one_alone():
    """Two 1-thread simulations advanced at once (as the ceiling measurement runs them) give
    bitwise the state of one advanced alone: no scratch array is shared between them."""
    from sphlab.engine import build_simulation

    scene = bench.dambreak_scene(bench.nearest(bench.dambreak_count, 2e3), "verlet")
    alone, a, b = (build_simulation(scene, 1).simulation for _ in range(3))
    alone.advance(0.02)
    bench.run_concurrently([lambda: a.advance(0.02), lambda: b.advance(0.02)])
    for sim in (a, b):
        assert sim.step == alone.step > 20
        for field in ("position", "velocity", "density"):
            np.testing.assert_array_equal(sim.fields()[field], alone.fields()[field])


def test_copies_need_one_thread_each():
    scene = bench.dambreak_scene(4, "verlet")
    with pytest.raises(ValueError, match="threads must be 1"):
        bench.time_case(scene, 2, 2, 1, copies=2)


def test_interleaved_full_runs_take_the_steps_of_an_uninterrupted_run():
    """Runs advanced in turn, a part of the end time each (as the DualSPHysics case times its thread
    counts and the ceiling's copies), take the steps of one run straight to the end time: a part's
    last step is not cut short."""
    import dataclasses

    from sphlab.bench_timing import time_full_runs_interleaved
    from sphlab.engine import build_simulation

    scene = dataclasses.replace(bench.dambreak_scene(bench.nearest(bench.dambreak_count, 2e3), "verlet"),
                                end_time=0.02)
    alone = build_simulation(scene, 1).simulation
    alone.advance(scene.end_time)
    recs = time_full_runs_interleaved(scene, {"1": (1, 1), "2": (2, 1), "copies": (1, 2)}, rounds=7)
    assert alone.step > 20
    for key, threads in (("1", 1), ("2", 2), ("copies", 2)):
        r = recs[key]
        assert r["steps"] == alone.step, key
        assert r["threads"] == threads and r["simulated_time"] == scene.end_time
        assert r["wall_time"] > 0 and 0 < r["cpu_share"] <= 1.5
    assert recs["copies"]["copies"] == 2
    # both copies' particle-steps count in the throughput
    assert math.isclose(recs["copies"]["particle_steps_per_s"],
                        2 * recs["copies"]["particles"] * alone.step / recs["copies"]["wall_time"])
    # parts shorter than a step: a part that an earlier step already passed is empty
    fine = time_full_runs_interleaved(scene, {"1": (1, 1)}, rounds=5 * alone.step)
    assert fine["1"]["steps"] == alone.step
    with pytest.raises(ValueError, match="1-thread"):
        time_full_runs_interleaved(scene, {"bad": (2, 2)}, rounds=2)
