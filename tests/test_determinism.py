"""Determinism: the same scene gives bitwise-identical results for the same thread count, and
across thread counts too: the bound stated here is zero. The gather loop sums per particle in a
fixed neighbour order; the half-pair loop runs the cells colour by colour, the cells of one colour
writing to disjoint particles, so each particle receives its terms in the same order on any number
of threads; all reductions are exact (min/max) or serial."""

import copy

import numpy as np
import pytest
import xarray as xr
from conftest import hydrostatic_tank

from sphlab import geometry
from sphlab.run import run
from sphlab.scene import Body
from sphlab.scenes import taylor_green
from sphlab.studies import dambreak


def _raw(threads: int) -> xr.Dataset:
    scene = dambreak.build({**dambreak.PRESETS["smoke"], "end_T": 1.5, "snapshots_T": [1.5]})
    return run(scene, threads=threads, progress=False).drop_attrs()


def test_same_threads_bitwise_and_across_threads_bitwise():
    a, b, c = _raw(2), _raw(2), _raw(1)
    xr.testing.assert_identical(a, b)
    for name in ("position", "velocity", "density", "floor_kernel_sum", "right_wall_pressure", "kinetic_energy"):
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


def _tank_with_body():
    scene = hydrostatic_tank(dx=0.02, end_time=0.05, sound_coefficient=20.0)
    block = geometry.box((0.2, 0.14), (0.3, 0.24), 0.02)
    scene.fluids[0].points = geometry.remove_near(scene.fluids[0].points, block, 0.01)
    scene.bodies = [Body("block", block)]
    return scene


def _hull_sps_short():
    from sphlab.studies import hull

    scene = hull.build({**hull.PRESETS["smoke"], "viscosity_model": "sps"})
    scene.end_time = 0.06
    scene.output.snapshot_times = [0.06]
    return scene


@pytest.mark.parametrize("make", [lambda: taylor_green(30, end_time=0.05), _tank_with_body, _hull_sps_short],
                         ids=["taylor_green_shifting_laminar", "tank_with_body", "hull_symmetry_plane_sps"])
def test_half_pair_features_are_bitwise_across_threads(make):
    """Shifting and laminar viscosity (Taylor-Green), a body's force (tank), a symmetry plane's
    image pairs with SPS and a moving body (the hull's smoke scene): 1 and 2 threads agree bitwise."""
    scene = make()
    one, two = (run(copy.deepcopy(scene), threads=t, progress=False).drop_attrs() for t in (1, 2))
    for name, var in one.data_vars.items():
        assert np.array_equal(var.values, two[name].values, equal_nan=True), name


def test_simulations_advanced_in_turn_match_each_run_alone():
    """The half-pair loop keeps its list of candidates per calling thread, rebuilt after any sort
    (CellList::sort_id): two simulations advanced in turn on one thread, each sorting between the
    other's passes, must give what each gives alone, bitwise."""
    from sphlab import bench
    from sphlab.engine import build_simulation

    def fields(sim):
        f = sim.fields()
        order = np.argsort(f["particle_id"])
        return {k: f[k][order].copy() for k in ("position", "velocity", "density")}

    makes = [lambda: bench.dambreak_scene(20, "verlet"), lambda: taylor_green(20, end_time=0.05)]
    chunks = [0.002 * k for k in range(1, 11)]  # the same calls alone and in turn (each call sorts first)
    alone = []
    for make in makes:
        sim = build_simulation(make(), 2).simulation
        for t in chunks:
            sim.advance(t)
        alone.append(fields(sim))
    sims = [build_simulation(make(), 2).simulation for make in makes]
    for t in chunks:
        for sim in sims:
            sim.advance(t)
    for sim, ref in zip(sims, alone):
        assert sim.sort_count > 2
        got = fields(sim)
        for name in ref:
            assert np.array_equal(got[name], ref[name]), name


def test_more_threads_than_cores_is_bitwise_too():
    """Three threads on this 2-core host: the threads are put aside in turn, so the tiles of a
    colour are often taken from another thread's block (neighbours/tile_share.hpp), and an uneven
    thread count splits the blocks unevenly. Every tile must still run exactly once: results
    equal the 1-thread run's bitwise."""
    scene = taylor_green(40, end_time=0.03)
    one, three = (run(copy.deepcopy(scene), threads=t, progress=False, adapt_threads=False).drop_attrs()
                  for t in (1, 3))
    for name, var in one.data_vars.items():
        assert np.array_equal(var.values, three[name].values, equal_nan=True), name
