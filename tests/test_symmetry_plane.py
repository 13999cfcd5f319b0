"""Symmetry plane (free-slip mirror boundary): a scene symmetric about a plane, run whole and run
as one half with the plane as a domain face, gives the same flow.

2-D: a water column of width 2a and height a in the middle of a tank 6a long collapses both
ways. Measured at T = t sqrt(g/a) = 1.6 (a/dx = 20): the half reproduces the whole to round-off
(front 1e-13 dx, probe pressures 3e-13 of the peak, kinetic energy 4e-15), because the images
are exactly the particles the whole run has on the other side.
3-D: a block of water collapsing in a box, symmetric in y, with SPS viscosity and a body (a
submerged plate moving along x) across the plane: to t = 0.1 s the half's body force x and z are
half the whole's within 1e-14 of the largest, and the kinetic energy ratio 1 within 5e-15
(measured). Round-off here too, since the half-pair loop runs both: the images are listed from
the cells the particles were sorted into, as the whole run's pairs are, and an image carries the
reflected SPS stress R tau R (the gather loop once took the neighbour's own, 1e-5 off at 0.25 s).
"""

import math

import numpy as np
import pytest

from sphlab import geometry
from sphlab.errors import SceneError
from sphlab.run import run
from sphlab.scene import (Body, ConstantVelocity, Domain, Fluid, Output, Physics, PointProbes, Scene, SoundSpeed,
                          SPSViscosity, Wall)
from sphlab.scenes import open_channel

G = 9.81


def collapse_2d(half: bool, a: float = 0.1, resolution: int = 20, end_t: float = 1.6) -> Scene:
    dx = a / resolution
    h = 1.5 * dx
    layers = geometry.wall_layers(dx, h)
    length, height = 6 * a, 2 * a
    fluid = geometry.box((-a, 0.0), (a, a), dx)
    walls = geometry.tank_walls((-length / 2, 0.0), (length / 2, height), dx, layers, open_top=True)
    pad = (layers + 1) * dx
    lower = -length / 2 - pad
    probes = np.array([[0.25 * length, 0.5 * dx], [length / 2 - h, 0.1 * a], [0.5 * a, 0.5 * a]])
    if half:
        fluid, walls, lower = fluid[fluid[:, 0] > 0], walls[walls[:, 0] > 0], 0.0
    t_end = end_t / math.sqrt(G / a)
    return Scene(name="collapse", particle_spacing=dx,
                 domain=Domain((lower, -pad), (length / 2 + pad, height + pad)),
                 physics=Physics(sound_speed=SoundSpeed(math.sqrt(2 * G * a), 10.0)),
                 end_time=t_end, fluids=[Fluid(fluid)], walls=[Wall(walls)],
                 probes=[PointProbes("probe", probes, t_end / 40)],
                 output=Output(diagnostics_interval=t_end / 40, snapshot_times=[t_end]),
                 hydrostatic_surface=a, symmetry_plane="-x" if half else None)


def _front(ds) -> float:
    x = ds["position"].isel(snapshot_time=-1).values
    kind = ds["kind"].isel(snapshot_time=-1).values
    return float(x[kind == 0, 0].max())


def test_half_domain_reproduces_the_whole_2d():
    whole = run(collapse_2d(False), progress=False, threads=2)
    half = run(collapse_2d(True), progress=False, threads=2)
    dx = 0.1 / 20
    assert abs(_front(whole) - _front(half)) < 1e-6 * dx, (_front(whole), _front(half))
    ke_ratio = whole["kinetic_energy"].values[1:] / (2 * half["kinetic_energy"].values[1:])
    assert np.abs(ke_ratio - 1).max() < 1e-9, ke_ratio
    mass_ratio = float(whole["total_mass"][0] / (2 * half["total_mass"][0]))
    assert abs(mass_ratio - 1) < 1e-12
    p_whole, p_half = whole["probe_pressure"].values, half["probe_pressure"].values
    scale = np.nanmax(np.abs(p_whole))
    assert np.nanmax(np.abs(p_whole - p_half)) < 1e-9 * scale, np.nanmax(np.abs(p_whole - p_half)) / scale
    # No fluid particle ever left the half domain through the plane (the engine would have raised).
    assert float(half["position"].isel(snapshot_time=-1).values[:, 0].min()) >= 0.0


def collapse_3d(half: bool, dx: float = 0.02) -> Scene:
    """A block 0.2 x 0.2 x 0.1 m collapsing in a 0.6 x 0.4 m box, a moving plate across y = 0."""
    h = 1.5 * dx
    layers = geometry.wall_layers(dx, h)
    lx, ly, lz = 0.6, 0.4, 0.2
    fluid = geometry.box((0.0, -0.1, 0.0), (0.2, 0.1, 0.1), dx)
    walls = geometry.tank_walls((0.0, -ly / 2, 0.0), (lx, ly / 2, lz), dx, layers, open_top=True)
    plate = geometry.box((0.3, -0.06, 0.02), (0.3 + 2 * dx, 0.06, 0.06), dx)
    fluid2 = geometry.box((0.25, -ly / 2, 0.0), (lx, ly / 2, 0.08), dx)
    keep = np.min(np.linalg.norm(fluid2[:, None, :] - plate[None, :, :], axis=2), axis=1) > 0.5 * dx
    fluid = np.concatenate([fluid, fluid2[keep]])
    pad = (layers + 1) * dx
    lower_y = -ly / 2 - pad
    if half:
        fluid, walls, plate, lower_y = fluid[fluid[:, 1] > 0], walls[walls[:, 1] > 0], plate[plate[:, 1] > 0], 0.0
    t_end = 0.1
    return Scene(name="collapse3d", particle_spacing=dx,
                 domain=Domain((-pad, lower_y, -pad), (lx + pad, ly / 2 + pad, lz + pad)),
                 physics=Physics(sound_speed=SoundSpeed(math.sqrt(2 * G * 0.1), 10.0),
                                 viscosity=SPSViscosity()),
                 end_time=t_end, fluids=[Fluid(fluid)], walls=[Wall(walls)],
                 bodies=[Body("plate", plate, ConstantVelocity((0.3, 0.0, 0.0)), reference_point=(0.31, 0.0, 0.04))],
                 output=Output(diagnostics_interval=t_end / 20, snapshot_times=[t_end]),
                 hydrostatic_surface=0.1, symmetry_plane="-y" if half else None)


def test_half_domain_reproduces_the_whole_3d_with_a_body_and_sps():
    whole = run(collapse_3d(False), progress=False, threads=2)
    half = run(collapse_3d(True), progress=False, threads=2)
    f_whole = whole["body_force"].sel(body="plate").values
    f_half = half["body_force"].sel(body="plate").values
    scale = np.abs(f_whole[:, [0, 2]]).max()
    for axis in (0, 2):  # x and z: half of the whole's
        err = np.abs(f_whole[:, axis] - 2 * f_half[:, axis]).max() / scale
        assert err < 1e-11, (axis, err)
    assert np.abs(f_whole[:, 1]).max() < 1e-11 * scale  # the whole is symmetric: no side force
    ke_ratio = whole["kinetic_energy"].values[1:] / (2 * half["kinetic_energy"].values[1:])
    assert np.abs(ke_ratio - 1).max() < 1e-11, ke_ratio


def test_bad_symmetry_planes_are_refused():
    scene = collapse_2d(True)
    scene.symmetry_plane = "-q"
    with pytest.raises(SceneError, match="face"):
        scene.validate()
    scene.symmetry_plane = ("-x", "+x")
    with pytest.raises(SceneError, match="symmetry_plane"):
        scene.validate()
    channel = open_channel()
    channel.symmetry_plane = "-z"
    with pytest.raises(SceneError, match="periodic|open boundaries"):
        channel.validate()
