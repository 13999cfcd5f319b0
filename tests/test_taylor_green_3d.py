"""The 3-D Taylor-Green vortex (``scenes.taylor_green_3d``, the wall-free 3-D series of
``make bench-scaling``): its kinetic energy first decays as exp(-6 k^2 nu t), every mode of the
initial field having |k|^2 = 3 k^2 (k = 2 pi); the engine converges to that rate with resolution,
and conserves momentum in the periodic cube."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab import scenes
from sphlab.engine import build_simulation

END = 0.02  # short: the nonlinear transfer to smaller scales has barely begun


def _energy_and_momentum(sim) -> tuple[float, np.ndarray]:
    f = sim.fields()  # fresh arrays each time: the storage is re-sorted as the points move
    m, u = np.asarray(f["mass"]), np.asarray(f["velocity"])
    return float(0.5 * (m * (u ** 2).sum(axis=1)).sum()), (m[:, None] * u).sum(axis=0)


@pytest.fixture(scope="module")
def decay() -> dict[int, tuple[float, float]]:
    """Per nx: E(END) / E(0) and the largest momentum component at END over the initial m |u|."""
    out = {}
    for nx in (12, 24):
        sim = build_simulation(scenes.taylor_green_3d(nx, end_time=END), 2).simulation
        e0, _ = _energy_and_momentum(sim)
        scale = float(np.sum(np.asarray(sim.fields()["mass"]) * np.linalg.norm(sim.fields()["velocity"], axis=1)))
        sim.advance(END)
        e, p = _energy_and_momentum(sim)
        out[nx] = (e / e0, float(np.abs(p).max()) / scale)
    return out


def test_initial_field_is_the_vortex():
    scene = scenes.taylor_green_3d(10)
    pts, u = scene.fluids[0].points, scene.fluids[0].velocity
    assert pts.shape == (1000, 3) and scene.domain.periodic == (True, True, True) and not scene.walls
    k = 2 * np.pi
    np.testing.assert_allclose(u[:, 0], np.sin(k * pts[:, 0]) * np.cos(k * pts[:, 1]) * np.cos(k * pts[:, 2]))
    # divergence-free: du/dx + dv/dy = U k cos kx cos ky cos kz (1 - 1) = 0, w = 0
    assert np.all(u[:, 2] == 0.0)


def test_energy_decays_at_the_viscous_rate_and_converges(decay):
    """Within 0.3 % of exp(-6 k^2 nu t) at nx = 24 (measured 0.14 %; 0.46 % at nx = 12), and at
    least twice as close as at nx = 12."""
    exact = np.exp(-6 * (2 * np.pi) ** 2 * 0.01 * END)
    err = {nx: abs(r[0] / exact - 1) for nx, r in decay.items()}
    assert err[24] < 0.003 and err[24] < 0.5 * err[12]


def test_momentum_is_conserved(decay):
    for nx, (_, drift) in decay.items():
        assert drift < 1e-9, nx
