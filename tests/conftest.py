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


# Whether each study's shared smoke run writes its figures (the tests that need them check them).
SMOKE_FIGURES = {"hull": False}


@pytest.fixture(scope="session")
def study_smoke(tmp_path_factory):
    """Each study's smoke preset, run once per session and shared by the study's own tests and the
    regression check (tests/test_regress.py): ``study_smoke(name) -> (out_dir, results)``.

    ``out_dir / name`` holds raw.nc, derived.nc, comparison.nc and (unless ``SMOKE_FIGURES`` says
    otherwise) the figures. Tests must not modify what it holds (copy it first).
    """
    from sphlab import study

    runs: dict = {}

    def get(name: str):
        if name not in runs:
            out = tmp_path_factory.mktemp(f"{name}_smoke")
            runs[name] = out, study.run_study(name, "smoke", out, progress=False,
                                              make_figures=SMOKE_FIGURES.get(name, True))
        return runs[name]

    return get


@pytest.fixture(scope="session")
def dambreak_smoke(study_smoke):
    """The dam-break smoke run with figures: ``(out_dir, results)`` (see ``study_smoke``)."""
    return study_smoke("dambreak")


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``make test`` runs ``-n auto --dist loadgroup``), the tests that share a
    study's smoke run go to one worker, so that each smoke preset still runs once per session."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    from sphlab import study

    names = set(study.available())
    for item in items:
        fixtures = set(getattr(item, "fixturenames", ()))
        if not fixtures & {"study_smoke", "dambreak_smoke"}:
            continue
        param = getattr(getattr(item, "callspec", None), "params", {}).get("name")
        module = item.module.__name__.rsplit(".", 1)[-1].removeprefix("test_")
        group = param if param in names else module if module in names and "study_smoke" in fixtures else "dambreak"
        item.add_marker(pytest.mark.xdist_group(f"smoke-{group}"))
