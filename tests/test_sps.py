"""Sub-particle-scale turbulence closure (thesis Sec. 2.4.2, Eq. 2.47; Dalrymple and Rogers 2006).

- The stored stress tau*/rho^2 converges to the closed form for a sinusoidal shear flow, where
  the strain rate is known analytically (0.9 % at nx = 80 in 2-D, 2.5 % at nx = 30 in 3-D).
- With C_s = C_I = 0 the SPS loop gives the laminar loop's result bit for bit.
- The pairwise SPS force conserves momentum in a periodic box to round-off.
- The eddy viscosity damps a Taylor-Green vortex more than laminar viscosity alone.
- Scenes without SPS allocate no SPS arrays.
"""

import math

import numpy as np
import pytest

from sphlab import geometry
from sphlab.engine import build_simulation
from sphlab.errors import SceneError
from sphlab.run import run
from sphlab.scene import Domain, Fluid, LaminarViscosity, Output, Physics, Scene, SoundSpeed, SPSViscosity
from sphlab.scenes import taylor_green

CS, CI = 0.12, 0.0066


def shear_scene(nx: int, viscosity, dim: int = 2) -> Scene:
    """u_x = U sin(k z) in a periodic box of side 1 (no gravity)."""
    dx = 1.0 / nx
    pts = geometry.box((0.0,) * dim, (1.0,) * dim, dx)
    u = np.zeros_like(pts)
    u[:, 0] = np.sin(2 * np.pi * pts[:, -1])
    return Scene(name="shear", particle_spacing=dx, domain=Domain((0.0,) * dim, (1.0,) * dim, (True,) * dim),
                 physics=Physics(sound_speed=SoundSpeed(1.0, 10.0), gravity=(0.0,) * dim, viscosity=viscosity,
                                 density_diffusion=None),
                 end_time=1e-6, fluids=[Fluid(pts, velocity=u)], output=Output(diagnostics_interval=1.0))


def _stress_errors(nx: int, dim: int) -> tuple[float, float]:
    """Max relative error of the shear and isotropic stress components against the closed form."""
    handle = build_simulation(shear_scene(nx, SPSViscosity(0.0, CS, CI), dim), threads=2)
    sim = handle.simulation
    sim.advance(1e-7)  # one tiny step: the stored stress is that of the (unchanged) initial flow
    f = sim.fields()
    z, rho = f["position"][:, -1], f["density"]
    dx = 1.0 / nx
    s_xz = 0.5 * 2 * np.pi * np.cos(2 * np.pi * z)    # (du_x/dz) / 2
    s_norm = 2 * np.abs(s_xz)                          # |S| = sqrt(2 S:S) = |du_x/dz|
    nu_t = (CS * dx) ** 2 * s_norm
    tau_xz = 2 * nu_t * s_xz                           # kinematic tau*/rho
    tau_iso = -(2.0 / 3.0) * CI * dx**2 * s_norm**2
    t = f["sps_stress"]
    np.testing.assert_allclose(t[:, 0], t[:, dim - 1], rtol=0, atol=1e-6 * np.abs(t[:, 0]).max())  # isotropic
    if dim == 3:
        np.testing.assert_allclose(t[:, [3, 5]], 0.0, atol=1e-6 * np.abs(t[:, 4]).max())  # no xy, yz shear
    xz = 2 if dim == 2 else 4
    err_xz = np.abs(t[:, xz] * rho - tau_xz).max() / np.abs(tau_xz).max()
    err_iso = np.abs(t[:, 0] * rho - tau_iso).max() / np.abs(tau_iso).max()
    return float(err_xz), float(err_iso)


@pytest.mark.parametrize("dim,coarse,fine,tolerance", [(2, 40, 80, 0.01), (3, 20, 30, 0.03)])
def test_stress_converges_to_closed_form_in_sinusoidal_shear(dim, coarse, fine, tolerance):
    # The SPH velocity gradient converges at second order (measured 2-D: 6.7 %, 2.1 %, 0.9 % at
    # nx = 20, 40, 80; 3-D: 5.8 %, 2.5 % at nx = 20, 30); the stress goes as |G| G.
    e_coarse, e_fine = _stress_errors(coarse, dim), _stress_errors(fine, dim)
    assert e_fine[0] < tolerance and e_fine[1] < tolerance, e_fine
    assert e_coarse[0] > 1.8 * e_fine[0], (e_coarse, e_fine)


def test_zero_coefficients_reproduce_the_laminar_loop_to_round_off():
    """With zero closure coefficients the SPS build of the loop (its strain-rate sums, the stress
    read back the next pass) gives the laminar run up to summation order (measured after 200
    steps, when SPS still ran the gather loop: 8.9e-15 dx in position, 2.3e-15 U in velocity)."""
    nu = 0.01
    laminar = run(taylor_green(20, end_time=0.05, reynolds=1 / nu), progress=False, threads=1)
    scene = taylor_green(20, end_time=0.05, reynolds=1 / nu)
    scene.physics = Physics(**{**scene.physics.__dict__, "viscosity": SPSViscosity(nu, 0.0, 0.0)})
    sps = run(scene, progress=False, threads=1)
    dx = 1 / 20
    np.testing.assert_allclose(sps["position"].values, laminar["position"].values, rtol=0, atol=1e-12 * dx)
    np.testing.assert_allclose(sps["velocity"].values, laminar["velocity"].values, rtol=0, atol=1e-12)


def test_sps_force_conserves_momentum_in_periodic_box():
    scene = taylor_green(20, end_time=0.1, reynolds=1e6)
    scene.physics = Physics(**{**scene.physics.__dict__, "viscosity": SPSViscosity(0.0, 0.5, CI)})
    ds = run(scene, progress=False, threads=2)
    p = np.abs(ds["momentum"].values).max()
    assert p < 1e-10 * float(ds["total_mass"][0]), p


def test_eddy_viscosity_damps_the_vortex():
    def energy_ratio(viscosity) -> float:
        scene = taylor_green(20, end_time=0.2, reynolds=1e4)
        scene.physics = Physics(**{**scene.physics.__dict__, "viscosity": viscosity})
        ke = run(scene, progress=False, threads=2)["kinetic_energy"].values
        return float(ke[-1] / ke[0])

    laminar = energy_ratio(LaminarViscosity(1e-4))
    sps = energy_ratio(SPSViscosity(1e-4, 0.5, CI))  # a large C_s makes the effect plain at this size
    assert sps < laminar - 0.01, (sps, laminar)


def test_unused_sps_allocates_nothing():
    handle = build_simulation(shear_scene(10, LaminarViscosity(0.01)), threads=1)
    assert "sps_stress" not in handle.simulation.fields()


@pytest.mark.parametrize("field,value", [("kinematic_viscosity", -1.0), ("smagorinsky", -0.1), ("blin", math.nan)])
def test_bad_coefficients_are_refused(field, value):
    kwargs = {"kinematic_viscosity": 1e-6, "smagorinsky": CS, "blin": CI, field: value}
    with pytest.raises(SceneError, match=field):
        shear_scene(10, SPSViscosity(**kwargs)).validate()
