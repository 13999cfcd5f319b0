"""The interaction pass's two forms hold the same equations: the half-pair loop (each pair once,
its terms added to both particles, cells colour by colour) against the gather loop (each particle
sums over all its neighbours), on the same developed state of every kind of scene the half-pair
loop covers. Each rate (acceleration, continuity plus diffusion rate, the largest viscous rate,
and with shifting the concentration gradient and position divergence) must agree to round-off:
the largest difference over the largest magnitude below 1e-11 (measured: 0 to 5e-13, the largest
for the near-zero concentration gradient of the Taylor-Green lattice). The open-boundary scenes
(inflow and outflow buffers, walls at an outlet, with and without shifting and bodies) check the
one-sided rules the half-pair loop applies to each end of a pair; the symmetry-plane scenes (2-D
and 3-D, with a moving body, with SPS, the planing hull's smoke scene) its pairs of a particle
and a neighbour's mirror image; the SPS scenes also the stress each pass builds for the next."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sphlab import geometry
from sphlab.bench import dambreak_3d_scene, still_water_layer_scene, still_water_scene
from sphlab.bench_processes import timed_scene
from sphlab.engine import build_simulation
from sphlab.scene import ArtificialViscosity, Body, LaminarViscosity, Physics, Shifting, SPSViscosity
from sphlab.scenes import hydrostatic_tank, open_channel, taylor_green
from sphlab.studies import dambreak, hull
from test_symmetry_plane import collapse_2d, collapse_3d

TOLERANCE = 1e-11


def _dambreak(**physics):
    scene = dambreak.build({**dambreak.PRESETS["smoke"], "end_T": 1.0, "snapshots_T": []})
    if physics:
        scene.physics = dataclasses.replace(scene.physics, **physics)
    return scene


def _tank_with_body():
    scene = hydrostatic_tank(dx=0.02, end_time=0.05, sound_coefficient=20.0)
    block = geometry.box((0.2, 0.14), (0.3, 0.24), 0.02)
    scene.fluids[0].points = geometry.remove_near(scene.fluids[0].points, block, 0.01)
    scene.bodies = [Body("block", block, motion=None)]
    return scene


def _collapse_3d_artificial():
    scene = collapse_3d(True)
    scene.physics = dataclasses.replace(scene.physics, viscosity=ArtificialViscosity(0.02))
    return scene


def _sps_shifting_collapse_2d():
    scene = collapse_2d(True)
    scene.physics = dataclasses.replace(scene.physics, viscosity=SPSViscosity(1e-4), shifting=Shifting())
    return scene


def _sps_open_channel():
    scene = open_channel(dx=0.02, end_time=0.05, walls=True, outlet_mode="extrapolate")
    scene.physics = dataclasses.replace(scene.physics, viscosity=SPSViscosity(1e-4))
    return scene


def _sps_taylor_green():
    scene = taylor_green(20, end_time=0.05)
    scene.physics = Physics(**{**scene.physics.__dict__, "viscosity": SPSViscosity(0.01, 0.12, 0.0066)})
    return scene


# Open-boundary scenes and the fraction of their end time compared at, where each has inflow
# buffers and (except the periodic channel) outflow particles or walls at an outlet.
OPEN_SCENES = {
    "open_channel_periodic": (lambda: open_channel(dx=0.02, end_time=0.02), 1.0),
    "open_channel_walls_extrapolated": (lambda: open_channel(dx=0.02, end_time=0.05, walls=True,
                                                             outlet_mode="extrapolate"), 1.0),
    "plane_jet_shifting": (lambda: timed_scene({"scene": "plane_jet"}), 0.15),
    "square_jet_3d": (lambda: timed_scene({"scene": "square_jet"}), 0.1),
    "cylinder_body_shifting": (lambda: timed_scene({"scene": "cylinder"}), 0.05),
    "cube_3d_body_shifting": (lambda: timed_scene({"scene": "cube"}), 0.03),
    "open_channel_walls_sps": (_sps_open_channel, 1.0),
}

HALF_PAIR_SCENES = {
    "dambreak_artificial_diffusion": (lambda: _dambreak(), 0.3),
    "dambreak_inviscid": (lambda: _dambreak(viscosity=None, density_diffusion=None), 0.3),
    "dambreak_laminar_cubic": (lambda: _dambreak(viscosity=LaminarViscosity(1e-3), kernel="cubic_spline"), 0.3),
    "dambreak_wall_diffusion": (lambda: _dambreak(wall_density_diffusion=True,
                                                  viscosity=ArtificialViscosity(0.02)), 0.3),
    "taylor_green_shifting_periodic": (lambda: taylor_green(30, end_time=0.05), 0.02),
    "tank_with_body": (_tank_with_body, 0.02),
    "dambreak_3d": (lambda: dambreak_3d_scene(8, "verlet"), 0.05),
    "still_water_3d": (lambda: still_water_scene(12, "symplectic"), 0.02),
    "still_water_layer_3d_periodic_walls": (lambda: still_water_layer_scene(10, "symplectic"), 0.02),
    "collapse_2d_symmetry_plane": (lambda: collapse_2d(True), 0.05),
    "collapse_3d_symmetry_plane_body": (_collapse_3d_artificial, 0.03),
    "hull_smoke_symmetry_plane": (lambda: hull.build(dict(hull.PRESETS["smoke"])), 0.1),
    "sps_taylor_green": (_sps_taylor_green, 0.02),
    "sps_collapse_3d_symmetry_plane_body": (lambda: collapse_3d(True), 0.03),
    "sps_shifting_collapse_2d_symmetry_plane": (_sps_shifting_collapse_2d, 0.05),
    "sps_hull_smoke_symmetry_plane": (lambda: hull.build({**hull.PRESETS["smoke"], "viscosity_model": "sps"}), 0.1),
}


def _difference(make, t: float, threads: int = 2) -> dict[str, float]:
    sim = build_simulation(make(), threads).simulation
    sim.advance(t)
    return sim.interaction_forms_difference()


@pytest.mark.parametrize("name", list(HALF_PAIR_SCENES))
def test_half_pairs_equal_the_gather_loop_to_round_off(name: str) -> None:
    make, t = HALF_PAIR_SCENES[name]
    diff = _difference(make, t)
    assert set(diff) >= {"acceleration", "density_rate", "max_viscous_rate", "max_fluid_acceleration_squared"}
    if name.startswith("sps_"):
        assert "sps_stress" in diff
    bad = {k: v for k, v in diff.items() if not v < TOLERANCE}
    assert not bad, bad
    assert any(v > 0 for v in diff.values()), "the two forms sum in different orders: some round-off is expected"


@pytest.mark.parametrize("name", list(OPEN_SCENES))
def test_half_pairs_hold_the_open_boundary_rules(name: str) -> None:
    make, fraction = OPEN_SCENES[name]
    scene = make()
    sim = build_simulation(scene, 2).simulation
    sim.advance(fraction * scene.end_time)
    kinds = np.bincount(sim.fields()["kind"], minlength=5)
    assert kinds[3] > 0, "the comparison needs inflow buffer particles"
    diff = sim.interaction_forms_difference()
    bad = {k: v for k, v in diff.items() if not v < TOLERANCE}
    assert not bad, bad
    if name != "open_channel_periodic":  # (a uniform periodic stream: both forms cancel exactly)
        assert any(v > 0 for v in diff.values()), "the two forms sum in different orders: some round-off is expected"
