"""Taylor-Green vortex (Re = 100, periodic box): the maximum velocity decays as
exp(-8 pi^2 t / Re), and the error shrinks when the resolution doubles.

Measured (t = 0.5, h/dx = 1.5, shifting A = 10 with the anti-clumping term, delta = 0.1):
max-velocity error 1.1 % (nx = 25) and 0.7 % (nx = 50); fitted kinetic-energy decay rate within
0.7 % and 1.2 %. With DualSPHysics' A = 2 the vortex decays 2-3x too fast at these resolutions.
"""

import numpy as np
from conftest import taylor_green

from sphlab.run import run

RE = 100.0


def _max_velocity_error(nx: int) -> float:
    ds = run(taylor_green(nx), progress=False)
    t = float(ds["snapshot_time"][-1])
    vmax = float(np.abs(ds["velocity"].isel(snapshot_time=-1)).max())
    return abs(vmax / np.exp(-8 * np.pi**2 * t / RE) - 1.0)


def test_decay_converges_with_resolution():
    coarse, fine = _max_velocity_error(25), _max_velocity_error(50)
    assert fine < coarse, (coarse, fine)
    assert fine < 0.02, fine


def test_momentum_stays_zero_in_periodic_box():
    ds = run(taylor_green(25, end_time=0.2), progress=False)
    p = np.abs(ds["momentum"].values).max()
    scale = float(ds["total_mass"][0])  # U = 1
    assert p < 1e-10 * scale, p
