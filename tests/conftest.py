"""Shared small scenes for the physics tests (coarse on purpose: each runs in seconds)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphlab import geometry
from sphlab.scene import (Domain, Fluid, LaminarViscosity, Output, Physics, Scene, Shifting, SoundSpeed, Wall)

G = 9.81


def hydrostatic_tank(dx: float = 0.02, depth: float = 0.5, width: float = 0.5, end_time: float = 1.5,
                     sound_coefficient: float = 10.0, **physics) -> Scene:
    """Still water of ``depth`` in an open tank, initialised hydrostatically."""
    h = 1.5 * dx
    layers = geometry.wall_layers(dx, h)
    pad = (layers + 1) * dx
    return Scene(
        name="hydrostatic", particle_spacing=dx,
        domain=Domain((-pad, -pad), (width + pad, depth + 0.2 + pad)),
        physics=Physics(sound_speed=SoundSpeed(math.sqrt(G * depth), sound_coefficient), **physics),
        end_time=end_time,
        fluids=[Fluid(geometry.box((0, 0), (width, depth), dx))],
        walls=[Wall(geometry.tank_walls((0, 0), (width, depth + 0.2), dx, layers))],
        hydrostatic_surface=depth,
        output=Output(diagnostics_interval=0.01),
    )


def taylor_green(nx: int, end_time: float = 0.5, reynolds: float = 100.0, shifting: float = 10.0) -> Scene:
    """Taylor-Green vortex in the periodic unit box, U = 1, laminar viscosity nu = 1/Re."""
    dx = 1.0 / nx
    pts = geometry.box((0, 0), (1, 1), dx)
    x, z = pts[:, 0], pts[:, 1]
    u = np.column_stack([-np.cos(2 * np.pi * x) * np.sin(2 * np.pi * z), np.sin(2 * np.pi * x) * np.cos(2 * np.pi * z)])
    p = -1000.0 / 4 * (np.cos(4 * np.pi * x) + np.cos(4 * np.pi * z))
    return Scene(
        name="taylor_green", particle_spacing=dx, domain=Domain((0, 0), (1, 1), (True, True)),
        physics=Physics(sound_speed=SoundSpeed(1.0, 10.0), gravity=(0.0, 0.0),
                        viscosity=LaminarViscosity(1.0 / reynolds), density_diffusion=0.1,
                        shifting=Shifting(coefficient=shifting)),
        end_time=end_time, fluids=[Fluid(pts, velocity=u, pressure=p)],
        output=Output(diagnostics_interval=0.01, snapshot_times=[end_time]),
    )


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
