"""Determinism: the same scene gives bitwise-identical results for the same thread count, and -
because every sum is gathered per particle in a fixed neighbour order and all reductions are
exact (min/max) or serial - also across thread counts: the bound stated here is zero."""

import numpy as np
import xarray as xr

from sphlab.run import run
from sphlab.studies import dambreak


def _raw(threads: int) -> xr.Dataset:
    scene = dambreak.build({**dambreak.PRESETS["smoke"], "end_T": 1.5, "snapshots_T": [1.5]})
    return run(scene, threads=threads, progress=False).drop_attrs()


def test_same_threads_bitwise_and_across_threads_bitwise():
    a, b, c = _raw(2), _raw(2), _raw(1)
    xr.testing.assert_identical(a, b)
    for name in ("position", "velocity", "density", "floor_kernel_sum", "right_wall_pressure", "kinetic_energy"):
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name
