"""Shared fixtures for the physics tests; the scene builders live in :mod:`sphlab.scenes`."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab.scenes import G, hydrostatic_tank, taylor_green  # noqa: F401 - re-exported for the tests


@pytest.fixture(scope="session")
def hydrostatic_result():
    """One settled hydrostatic tank with probes, shared by several tests."""
    from sphlab.scene import ElevationProbes, PointProbes
    from sphlab.run import run

    # c_s = 20 sqrt(gH): at 10 the weakly compressible column sits ~2 % above rho0 g (H - z) at the
    # bottom, independently of dx (see test_compressibility_error_falls_with_sound_speed).
    scene = hydrostatic_tank(sound_coefficient=20.0)
    scene.probes = [PointProbes("column", np.array([[0.25, z] for z in (0.05, 0.1, 0.2, 0.3, 0.4)]), interval=0.01),
                    ElevationProbes("surface", np.array([[0.1], [0.25], [0.4]]), bottom=0.0, top=0.7, interval=0.05)]
    return run(scene, progress=False)


@pytest.fixture(scope="session")
def dambreak_smoke(tmp_path_factory):
    """One dam-break smoke run with figures, shared across modules: ``(out_dir, results)``.

    ``out_dir / "dambreak"`` holds raw.nc, derived.nc, comparison.nc and the figures. Tests must
    not modify what it holds (copy it first).
    """
    from sphlab import study

    out = tmp_path_factory.mktemp("dambreak_smoke")
    return out, study.run_study("dambreak", "smoke", out, progress=False)
