"""Bodies: the fluid force on a submerged fixed body against Archimedes' buoyancy, and prescribed
motions of moving boundary particles against their kinematics."""

import numpy as np
import pytest
from conftest import hydrostatic_tank

from sphlab import geometry
from sphlab.engine import build_simulation
from sphlab.run import run
from sphlab.scene import Body, ConstantVelocity, Oscillation, Rotation, TabulatedMotion

G, RHO = 9.81, 1000.0


def _tank_with_block(dx=0.02, end_time=0.8):
    scene = hydrostatic_tank(dx=dx, end_time=end_time, sound_coefficient=20.0)
    lo, hi = np.array([0.2, 0.14]), np.array([0.3, 0.24])
    block = geometry.box(lo, hi, dx)
    scene.fluids[0].points = geometry.remove_near(scene.fluids[0].points, block, 0.5 * dx)
    scene.bodies = [Body("block", block)]
    return scene, float(np.prod(hi - lo))


def test_buoyancy_on_a_submerged_block():
    scene, area = _tank_with_block()
    ds = run(scene, progress=False)
    settled = ds["body_force"].sel(body="block").where(ds["body_time"] > 0.4, drop=True).mean("body_time")
    buoyancy = RHO * G * area  # N per metre of span
    fx, fz = float(settled.sel(xyz="x")), float(settled.sel(xyz="z"))
    # Measured: F_z / (rho g A) = 0.9998 at dx = 0.02 m and 1.0041 at dx = 0.01 m.
    assert abs(fz / buoyancy - 1) < 0.02, fz / buoyancy
    assert abs(fx) < 0.02 * buoyancy, fx


def _moving_scene(motion):
    scene = hydrostatic_tank(dx=0.02, end_time=0.1)
    plate = geometry.plate((0.25, 0.3), 0.1, 0.06, 0.02)
    scene.fluids[0].points = geometry.remove_near(scene.fluids[0].points, plate, 0.03)
    scene.bodies = [Body("plate", plate, motion=motion, reference_point=(0.25, 0.3))]
    return scene, plate


@pytest.mark.parametrize("motion", [
    ConstantVelocity((0.1, 0.0)),
    Oscillation((0.0, 0.01), angular_frequency=20.0),
    Rotation(rate=2.0, centre=(0.25, 0.3)),
    TabulatedMotion(times=[0.0, 0.05, 0.1], displacements=[[0, 0], [0.002, 0.001], [0.0, 0.004]]),
], ids=["constant", "oscillation", "rotation", "tabulated"])
def test_prescribed_motion_is_followed_exactly(motion):
    scene, plate = _moving_scene(motion)
    handle = build_simulation(scene, threads=1)
    sim = handle.simulation
    t = 0.07
    sim.advance(t)
    f = sim.fields()
    assert "reference_position" in f  # kept, and permuted with every sort, for moving bodies only
    order = np.argsort(f["particle_id"])
    pos = f["position"][order][f["body_id"][order] == 0]
    c = np.array([0.25, 0.3])
    if isinstance(motion, ConstantVelocity):
        expected = plate + np.array(motion.velocity) * t
    elif isinstance(motion, Oscillation):
        expected = plate + np.array(motion.amplitude) * np.sin(motion.angular_frequency * t)
    elif isinstance(motion, Rotation):
        a = motion.rate * t
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        expected = c + (plate - c) @ rot.T
    else:
        w = (t - 0.05) / 0.05
        expected = plate + (1 - w) * np.array([0.002, 0.001]) + w * np.array([0.0, 0.004])
    np.testing.assert_allclose(pos, expected, atol=1e-12)


def test_moment_about_an_offset_reference_point():
    """Moments are about the body's reference point: offset by -0.1 m in x from the centroid, the
    buoyancy gives the counter-clockwise moment r_x F_z = 0.1 F_z."""
    scene, area = _tank_with_block(end_time=0.5)
    block = scene.bodies[0].points
    centroid = block.mean(axis=0)
    scene.bodies = [Body("block", block, reference_point=tuple(centroid - [0.1, 0]))]
    ds = run(scene, progress=False)
    late = ds.where(ds["body_time"] > 0.3, drop=True)
    fz = float(late["body_force"].sel(body="block", xyz="z").mean())
    m = float(late["body_moment"].sel(body="block").mean())
    assert m == pytest.approx(0.1 * fz, rel=0.02)


def test_moving_probe_samples_the_hydrostatic_profile():
    from sphlab.scene import PointProbes

    scene = hydrostatic_tank(end_time=0.6, sound_coefficient=20.0)
    # A probe rising at 0.5 m/s from z = 0.05 m: pressure falls as rho g (H - z(t)).
    scene.probes = [PointProbes("rising", np.array([[0.25, 0.05]]), interval=0.02, velocity=(0.0, 0.5))]
    ds = run(scene, progress=False)
    t = ds["rising_time"].values
    z = 0.05 + 0.5 * t
    sel = (t > 0.2) & (z < 0.4)
    p = ds["rising_pressure"].values[sel, 0]
    np.testing.assert_allclose(p, RHO * G * (0.5 - z[sel]), rtol=0.03)
