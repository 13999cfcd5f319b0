"""The laminar viscosity's time-step limit dt <= C h^2 / nu depends on the integrator.

Morris et al. (1997) give C = 0.125. For a scheme as stable for a decaying mode du/dt = -lambda u
as forward Euler (lambda dt <= 2), as the symplectic one is, that covers lambda up to 16 nu / h^2.
The Verlet scheme's leapfrog amplifies such a mode between its Euler steps: with one every 10
steps it is stable only for lambda dt < 0.358, so its C is 0.125 * 0.358 / 2 for the same lambda.
At C = 0.125 the Verlet Taylor-Green vortex at nx = 1000 blew up within 70 steps, and the
viscous-dominated vortex below (nx = 32, Re = 2) before t = 0.04 (its maximum velocity 47 times
the exact one; docs/performance.md, "Session 28").
"""

import dataclasses

import numpy as np
import pytest

from sphlab import scenes
from sphlab.engine import build_simulation


def _cycle_growth(z: float, interval: int) -> float:
    """Spectral radius of one Verlet cycle (an Euler step, then interval - 1 leapfrog steps) for
    du/dt = -lambda u with z = lambda dt, from the 2x2 matrices' eigenvalues."""
    euler = np.array([[0.0, 1.0], [0.0, 1.0 - z]])  # (u^(n-1), u^n) -> (u^n, u^(n+1))
    leapfrog = np.array([[0.0, 1.0], [1.0, -2.0 * z]])
    m = euler
    for _ in range(interval - 1):
        m = leapfrog @ m
    return float(np.abs(np.linalg.eigvals(m)).max())


def _first_unstable(interval: int) -> float:
    zs = np.arange(1, 20001) * 1e-4  # up to lambda dt = 2, forward Euler's bound
    growth = np.array([_cycle_growth(z, interval) for z in zs])
    unstable = zs[growth > 1.0 + 1e-12]
    return float(unstable[0]) if len(unstable) else 2.0


def _taylor_green(nx: int, reynolds: float, integrator: str, interval: int = 10, end_time: float = 0.04):
    scene = scenes.taylor_green(nx, end_time=end_time, reynolds=reynolds)
    scene.physics = dataclasses.replace(scene.physics, integrator=integrator, verlet_correction_interval=interval)
    return scene


@pytest.mark.parametrize("interval", [1, 2, 10, 40])
def test_verlet_coefficient_is_the_cycle_stability(interval):
    scene = _taylor_green(16, 2.0, "verlet", interval)
    sim = build_simulation(scene, 1).simulation
    sim.advance(1e-6)
    nu, h = 1.0 / 2.0, scene.smoothing_length
    coefficient = sim.time_step_limit()["dt_viscous"] * nu / h**2
    expected = 0.125 * _first_unstable(interval) / 2.0
    assert coefficient == pytest.approx(expected, abs=0.125 * 1e-4 / 2 + 1e-12), (coefficient, expected)
    if interval == 10:
        assert coefficient == pytest.approx(0.0224, abs=1e-4)


def test_symplectic_keeps_morris_coefficient():
    scene = _taylor_green(16, 2.0, "symplectic")
    sim = build_simulation(scene, 1).simulation
    sim.advance(1e-6)
    assert sim.time_step_limit()["dt_viscous"] * 0.5 / scene.smoothing_length**2 == pytest.approx(0.125, rel=1e-12)


@pytest.mark.parametrize("integrator", ["verlet", "symplectic"])
def test_viscous_dominated_vortex_decays_at_the_exact_rate(integrator):
    """Re = 2, nx = 32: the viscous limit binds on both integrators (0.125 h^2 / nu is 0.59 of the
    acoustic limit), and the maximum velocity must follow exp(-8 pi^2 nu t). Largest error over
    t = 0.005 ... 0.04 (amplitude 0.21 at the end), measured: 4.3 % on either integrator (the
    resolution's error; Verlet takes 408 steps, symplectic 80); tolerance 6 %. At C = 0.125 Verlet
    gave 4680 %."""
    nu = 0.5
    scene = _taylor_green(32, 1.0 / nu, integrator)
    sim = build_simulation(scene, 1).simulation
    worst = 0.0
    for t in np.linspace(0.005, scene.end_time, 8):
        sim.advance(float(t))
        vmax = float(np.abs(np.asarray(sim.fields()["velocity"])).max())
        worst = max(worst, abs(vmax / np.exp(-8 * np.pi**2 * nu * sim.time) - 1.0))
    assert worst < 0.06, worst
