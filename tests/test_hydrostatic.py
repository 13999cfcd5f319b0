"""Hydrostatic tank: pressure at interior probes against rho g (H - z), decaying kinetic energy,
the free-surface elevation probe, and exact mass conservation."""

import numpy as np

G, H, RHO = 9.81, 0.5, 1000.0


def test_pressure_matches_hydrostatics_within_2_percent(hydrostatic_result):
    ds = hydrostatic_result
    settled = ds["column_pressure"].where(ds["column_time"] > 1.0, drop=True).mean("column_time")
    z = ds["column_position"].values[:, 1]
    exact = RHO * G * (H - z)
    rel = np.abs(settled.values - exact) / exact
    assert rel.max() < 0.02, f"pressure errors {rel}"


def test_compressibility_error_falls_with_sound_speed():
    """The residual over-pressure at depth is a weak-compressibility effect: it shrinks as the
    speed of sound rises (measured at the bottom probe: 2.2 % at c = 10 sqrt(gH), 0.8 % at 20)."""
    from conftest import hydrostatic_tank

    from sphlab.run import run
    from sphlab.scene import PointProbes

    errors = []
    for coefficient in (10.0, 20.0):
        scene = hydrostatic_tank(sound_coefficient=coefficient, end_time=0.8)
        scene.probes = [PointProbes("bottom", np.array([[0.25, 0.1]]), interval=0.01)]
        ds = run(scene, progress=False)
        p = float(ds["bottom_pressure"].where(ds["bottom_time"] > 0.4, drop=True).mean())
        errors.append(abs(p / (RHO * G * (H - 0.1)) - 1))
    assert errors[1] < 0.6 * errors[0], errors


def test_kinetic_energy_decays_instead_of_growing(hydrostatic_result):
    ke = hydrostatic_result["kinetic_energy"].values
    t = hydrostatic_result["time"].values
    late = ke[t > 1.125].mean()
    assert late < 0.5 * ke.max(), (late, ke.max())
    # The still tank stays still: kinetic energy per unit mass far below g H.
    mass = hydrostatic_result["total_mass"].values[0]
    assert late / mass < 1e-3 * G * H


def test_mass_exactly_conserved_and_no_particle_lost(hydrostatic_result):
    ds = hydrostatic_result
    assert np.all(ds["total_mass"].values == ds["total_mass"].values[0])
    assert np.all(ds["fluid_count"].values == ds["fluid_count"].values[0])


def test_elevation_probe_finds_the_free_surface(hydrostatic_result):
    ds = hydrostatic_result
    eta = ds["surface_elevation"].where(ds["surface_time"] > 1.0, drop=True).mean("surface_time").values
    # The surface lies within half a particle spacing (0.01 m) of H.
    assert np.all(np.abs(eta - H) < 0.01), eta


def test_verlet_still_tank_stays_stable():
    """Verlet's leapfrog density update with density diffusion was unstable with an Euler step
    only every 40 steps (blow-up at t = 0.1 s); the default interval of 10 keeps it still."""
    from dataclasses import replace

    from conftest import hydrostatic_tank

    from sphlab.run import run

    scene = hydrostatic_tank(end_time=0.4)
    scene.physics = replace(scene.physics, integrator="verlet")
    ds = run(scene, progress=False)
    assert float(ds["max_density_deviation"].max()) < 0.02
