"""Scene validation (SceneError naming the field), engine argument errors (ValueError), and
blow-up reporting (BlowUpError with the last good state kept)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import xarray as xr

from sphlab import _engine, geometry
from sphlab.engine import build_simulation
from sphlab.errors import BlowUpError, SceneError
from sphlab.run import run
from sphlab.scene import (ArtificialViscosity, Domain, Fluid, LaminarViscosity, Output, Physics, Scene, SoundSpeed,
                          Wall)

DX = 0.01


def base_scene() -> Scene:
    """A valid small 2-D tank: a 0.2 x 0.1 m block in a closed 0.3 x 0.2 m tank of 3 wall layers."""
    layers = geometry.wall_layers(DX, Scene.smoothing_length_factor * DX)  # the default h/dx
    fluid = geometry.box((0.0, 0.0), (0.2, 0.1), DX)
    walls = geometry.tank_walls((0.0, 0.0), (0.3, 0.2), DX, layers, open_top=False)
    return Scene("tank", DX, Domain((-0.05, -0.05), (0.35, 0.25)),
                 Physics(sound_speed=SoundSpeed(reference_velocity=math.sqrt(9.81 * 0.1) * 2, coefficient=10.0)),
                 end_time=0.05, fluids=[Fluid(fluid)], walls=[Wall(walls)])


def with_physics(scene: Scene, **changes) -> Scene:
    return dataclasses.replace(scene, physics=dataclasses.replace(scene.physics, **changes))


def test_base_scene_is_valid() -> None:
    """Every case below changes one thing in this scene, so each error is due to that change."""
    base_scene().validate()


def bad_fluid(points: np.ndarray) -> Scene:
    s = base_scene()
    return dataclasses.replace(s, fluids=[Fluid(points)])


def nan_points() -> np.ndarray:
    pts = geometry.box((0.0, 0.0), (0.2, 0.1), DX)
    pts[17, 1] = np.nan
    return pts


def outside_points() -> np.ndarray:
    pts = geometry.box((0.0, 0.0), (0.2, 0.1), DX)
    pts[5] = (0.0, 0.3)  # above the domain's upper z = 0.25
    return pts


def short_periodic(supports: float = 2.9) -> Scene:
    """x periodic over ``supports`` kernel supports (2h each), a 0.07 m wide block on a floor."""
    s = base_scene()
    length = supports * 2.0 * s.smoothing_length
    assert length > 0.07
    pts = geometry.box((0.0, 0.0), (0.07, 0.1), DX)
    return dataclasses.replace(s, domain=Domain((0.0, -0.05), (length, 0.25), (True, False)), fluids=[Fluid(pts)],
                               walls=[Wall(geometry.lattice((0.0, -0.03), (0.07, 0.0), DX))])


BAD_SCENES = {
    # case: (scene factory, text the message must contain)
    "spacing-zero": (lambda: dataclasses.replace(base_scene(), particle_spacing=0.0), "particle_spacing"),
    "spacing-negative": (lambda: dataclasses.replace(base_scene(), particle_spacing=-0.01), "particle_spacing"),
    "spacing-nan": (lambda: dataclasses.replace(base_scene(), particle_spacing=float("nan")), "particle_spacing"),
    "fluid-nan": (lambda: bad_fluid(nan_points()), "fluids[0].points"),
    "fluid-outside-domain": (lambda: bad_fluid(outside_points()), "fluids[0].points"),
    "fluid-wrong-shape": (lambda: bad_fluid(np.zeros((10, 3))), "fluids[0].points"),
    "no-fluid": (lambda: dataclasses.replace(base_scene(), fluids=[]), "fluids"),
    "empty-fluid": (lambda: bad_fluid(np.empty((0, 2))), "fluids"),
    "courant-zero": (lambda: with_physics(base_scene(), courant=0.0), "physics.courant"),
    "courant-1.5": (lambda: with_physics(base_scene(), courant=1.5), "physics.courant"),
    "courant-negative": (lambda: with_physics(base_scene(), courant=-0.2), "physics.courant"),
    "high-mach": (lambda: with_physics(base_scene(), sound_speed=SoundSpeed(1.4, 5.0)),
                  "physics.sound_speed.coefficient"),
    "sound-speed-zero": (lambda: with_physics(base_scene(), sound_speed=0.0), "physics.sound_speed"),
    "unknown-kernel": (lambda: with_physics(base_scene(), kernel="gaussian"), "physics.kernel"),
    "unknown-integrator": (lambda: with_physics(base_scene(), integrator="euler"), "physics.integrator"),
    "alpha-negative": (lambda: with_physics(base_scene(), viscosity=ArtificialViscosity(alpha=-0.01)),
                       "physics.viscosity.alpha"),
    "laminar-zero": (lambda: with_physics(base_scene(), viscosity=LaminarViscosity(0.0)),
                     "physics.viscosity.kinematic_viscosity"),
    "laminar-negative": (lambda: with_physics(base_scene(), viscosity=LaminarViscosity(-1e-6)),
                         "physics.viscosity.kinematic_viscosity"),
    "periodic-too-short": (short_periodic, "domain.periodic"),
    "snapshot-after-end": (lambda: dataclasses.replace(base_scene(), output=Output(snapshot_times=(0.01, 0.06))),
                           "output.snapshot_times"),
    "snapshot-negative": (lambda: dataclasses.replace(base_scene(), output=Output(snapshot_times=(-0.01,))),
                          "output.snapshot_times"),
    "end-time-zero": (lambda: dataclasses.replace(base_scene(), end_time=0.0), "end_time"),
}


@pytest.mark.parametrize("case", list(BAD_SCENES))
def test_bad_scene_raises_scene_error_naming_the_field(case: str) -> None:
    factory, field = BAD_SCENES[case]
    scene = factory()
    with pytest.raises(SceneError) as info:
        scene.validate()
    assert field in str(info.value), f"message does not name {field!r}: {info.value}"


@pytest.mark.parametrize("case", ["fluid-nan", "courant-1.5", "snapshot-after-end"])
def test_run_and_build_validate_before_the_engine(case: str) -> None:
    factory, field = BAD_SCENES[case]
    with pytest.raises(SceneError, match=field.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        build_simulation(factory(), threads=1)
    with pytest.raises(SceneError):
        run(factory(), threads=1, progress=False)


def test_scene_error_is_a_value_error() -> None:
    assert issubclass(SceneError, ValueError)


def test_high_mach_is_accepted_with_allow_high_mach() -> None:
    with_physics(base_scene(), sound_speed=SoundSpeed(1.4, 5.0), allow_high_mach=True).validate()
    with_physics(base_scene(), sound_speed=SoundSpeed(1.4, 10.0)).validate()  # Mach 0.1 exactly is fine


def test_mach_message_gives_the_mach_number() -> None:
    with pytest.raises(SceneError, match=r"Mach number 0\.20 > 0\.1") as info:
        with_physics(base_scene(), sound_speed=SoundSpeed(1.4, 5.0)).validate()
    assert "allow_high_mach" in str(info.value)


def fluid_near_wall(gap: float) -> Scene:
    """The base scene with one wall particle ``gap`` from the nearest fluid particle."""
    s = base_scene()
    fluid = s.fluids[0].points
    target = fluid[np.argmax(fluid[:, 0] + fluid[:, 1])]  # the fluid's top-right particle (0.195, 0.095)
    extra = target + np.array([gap, 0.0])
    return dataclasses.replace(s, walls=[Wall(np.concatenate([s.walls[0].points, extra[None, :]]))])


def test_fluid_overlapping_a_wall_raises() -> None:
    with pytest.raises(SceneError, match="overlaps a wall") as info:
        fluid_near_wall(0.49 * DX).validate()
    assert str(info.value).startswith("fluids")
    with pytest.raises(SceneError, match="overlaps"):
        fluid_near_wall(0.0).validate()
    fluid_near_wall(0.51 * DX).validate()  # just outside dx/2 is accepted


def test_periodic_axis_of_three_supports_is_accepted() -> None:
    short_periodic(3.0 + 1e-9).validate()
    build_simulation(short_periodic(3.0 + 1e-9), threads=1)  # the engine agrees


# ---------------------------------------------------------------------------------------------
# The engine's own argument checks surface as ValueError naming the argument.


def engine_args(n: int = 4, dim: int = 2) -> dict:
    cfg = _engine.SimConfig2D() if dim == 2 else _engine.SimConfig3D()
    cfg.domain_lower, cfg.domain_upper = np.zeros(dim), np.ones(dim)
    cfg.smoothing_length, cfg.sound_speed, cfg.threads = 0.013, 10.0, 1
    pos = 0.3 + 0.01 * np.arange(n * dim, dtype=float).reshape(n, dim)
    return dict(config=cfg, position=pos, velocity=np.zeros((n, dim)), density=np.full(n, 1000.0),
                mass=np.full(n, 0.1), kind=np.zeros(n, np.uint8), body_id=np.full(n, -1, np.int32), bodies=[])


def make(args: dict, dim: int = 2):
    return (_engine.Simulation2D if dim == 2 else _engine.Simulation3D)(**args)


def test_engine_accepts_the_base_arguments() -> None:
    make(engine_args())
    make(engine_args(dim=3), dim=3)


ENGINE_ERRORS = {
    "velocity-rows": (lambda a: a.update(velocity=np.zeros((3, 2))), "velocity"),
    "velocity-columns": (lambda a: a.update(velocity=np.zeros((4, 3))), "velocity"),
    "position-shape": (lambda a: a.update(position=np.zeros((4, 3))), "position"),
    "density-length": (lambda a: a.update(density=np.full(5, 1000.0)), "density"),
    "mass-length": (lambda a: a.update(mass=np.full(3, 0.1)), "mass"),
    "kind-length": (lambda a: a.update(kind=np.zeros(2, np.uint8)), "kind"),
    "body-id-length": (lambda a: a.update(body_id=np.full(6, -1, np.int32)), "body_id"),
    "body-id-missing-body": (lambda a: a.update(body_id=np.array([-1, 0, -1, -1], np.int32)), "body_id"),
    "kind-invalid": (lambda a: a.update(kind=np.array([0, 7, 0, 0], np.uint8)), "kind"),
    "negative-mass": (lambda a: a.update(mass=np.array([0.1, -0.1, 0.1, 0.1])), "mass"),
    "outside-domain": (lambda a: a["position"].__setitem__((2, 1), 1.5), "position"),
    "nan-position": (lambda a: a["position"].__setitem__((1, 0), np.nan), "position"),
    "no-particles": (lambda a: a.update(position=np.zeros((0, 2)), velocity=np.zeros((0, 2)), density=np.zeros(0),
                                        mass=np.zeros(0), kind=np.zeros(0, np.uint8),
                                        body_id=np.zeros(0, np.int32)), "particles"),
    "courant-zero": (lambda a: setattr(a["config"], "courant", 0.0), "courant"),
    "courant-1.5": (lambda a: setattr(a["config"], "courant", 1.5), "courant"),
    "smoothing-length": (lambda a: setattr(a["config"], "smoothing_length", 0.0), "smoothing_length"),
    "sound-speed": (lambda a: setattr(a["config"], "sound_speed", float("inf")), "sound_speed"),
    "laminar-without-nu": (lambda a: setattr(a["config"], "viscosity", _engine.ViscosityType.laminar),
                           "kinematic_viscosity"),
    "short-periodic-axis": (lambda a: setattr(a["config"], "periodic", [True, False]) or
                            setattr(a["config"], "smoothing_length", 0.2), "periodic axis 0"),
}


@pytest.mark.parametrize("case", list(ENGINE_ERRORS))
def test_engine_argument_errors_are_value_errors(case: str) -> None:
    edit, name = ENGINE_ERRORS[case]
    args = engine_args()
    edit(args)
    with pytest.raises(ValueError) as info:
        make(args)
    assert not isinstance(info.value, SceneError)
    assert name in str(info.value), f"message does not name {name!r}: {info.value}"


def test_unsupported_physics_combination_is_a_value_error() -> None:
    """The dispatch table has no cubic spline without viscosity; the engine says so and lists what is."""
    scene = with_physics(base_scene(), kernel="cubic_spline", viscosity=None)
    with pytest.raises(ValueError, match=r"unsupported physics combination \(kernel=cubic_spline, viscosity=none"):
        build_simulation(scene, threads=1)


def test_advance_to_an_earlier_time_is_a_value_error() -> None:
    sim = make(engine_args())
    sim.advance(1e-4)
    with pytest.raises(ValueError, match="t_end"):
        sim.advance(0.5e-4)
    with pytest.raises(ValueError, match="t_end"):
        sim.advance(float("nan"))


# ---------------------------------------------------------------------------------------------
# Blow-ups


def colliding_blocks(integrator: str = "symplectic") -> Scene:
    """Two 10 x 10 blocks meeting head-on at 10 m/s relative speed with c_s = 10 m/s (Mach 0.5 per
    block, allowed for the stress test), no viscosity, no diffusion, doubly periodic: the impact
    compresses the fluid beyond the 30 % density limit within ~25 steps."""
    a = geometry.box((0.02, 0.0), (0.12, 0.1), DX)
    b = geometry.box((0.18, 0.0), (0.28, 0.1), DX)
    physics = Physics(sound_speed=SoundSpeed(5.0, 2.0), allow_high_mach=True, gravity=(0.0, 0.0), viscosity=None,
                      density_diffusion=None, integrator=integrator)
    return Scene("collision", DX, Domain((0.0, 0.0), (0.3, 0.1), (True, True)), physics, end_time=0.1,
                 fluids=[Fluid(a, (5.0, 0.0)), Fluid(b, (-5.0, 0.0))])


def escaping_block() -> Scene:
    """A block flying upwards out of an open, non-periodic domain (no walls, no gravity)."""
    pts = geometry.box((0.1, 0.1), (0.2, 0.2), DX)
    return Scene("escape", DX, Domain((0.0, 0.0), (0.3, 0.25)),
                 Physics(sound_speed=SoundSpeed(1.0, 10.0), gravity=(0.0, 0.0)), end_time=0.2,
                 fluids=[Fluid(pts, (0.0, 1.0))])


def check_blow_up(err: BlowUpError, n_particles: int, cause: str) -> None:
    assert math.isfinite(err.time) and err.time > 0.0
    assert isinstance(err.step, int) and err.step >= 0
    assert 0 <= err.particle_id < n_particles
    assert err.cause and cause in err.cause
    assert cause in str(err) and f"particle id {err.particle_id}" in str(err)


def check_last_good_state(sim, max_density_deviation: float) -> None:
    f = sim.fields()
    for name in ("position", "velocity", "density", "pressure"):
        assert np.all(np.isfinite(f[name])), name
    fluid = f["kind"] == 0
    assert np.abs(f["density"][fluid] / 1000.0 - 1.0).max() <= max_density_deviation


@pytest.mark.parametrize("integrator", ["symplectic", "verlet"])
def test_colliding_blocks_blow_up_with_a_report(integrator: str) -> None:
    scene = colliding_blocks(integrator)
    n = sum(len(f.points) for f in scene.fluids)
    with pytest.raises(BlowUpError) as info:
        run(scene, threads=1, progress=False)
    err = info.value
    check_blow_up(err, n, "density deviation")
    assert err.time < scene.end_time
    partial = err.partial
    assert isinstance(partial, xr.Dataset)
    assert partial.sizes["time"] >= 2
    assert partial.time.values[-1] <= err.time
    assert np.all(np.isfinite(partial.max_density_deviation.values))
    assert partial.max_density_deviation.values.max() <= scene.physics.max_density_deviation
    assert np.all(partial.total_mass.values == partial.total_mass.values[0])
    assert partial.attrs["steps"] == err.step - 1  # the failed step is not counted


def test_blow_up_leaves_the_last_good_state() -> None:
    """After a BlowUpError the simulation holds the state before the failing step: finite, within
    the density limit, at time < err.time, and equal to a fresh run stopped at that time."""
    scene = colliding_blocks()
    handle = build_simulation(scene, threads=1)
    sim = handle.simulation
    with pytest.raises(BlowUpError) as info:
        sim.advance(scene.end_time)
    err = info.value
    check_blow_up(err, len(sim.fields()["position"]), "density deviation")
    assert sim.time < err.time and sim.step == err.step - 1
    check_last_good_state(sim, scene.physics.max_density_deviation)

    replay = build_simulation(scene, threads=1).simulation
    replay.advance(sim.time)
    assert replay.step == sim.step
    a, b = sim.fields(), replay.fields()
    oa, ob = np.argsort(a["particle_id"]), np.argsort(b["particle_id"])
    for name in ("position", "velocity", "density", "pressure"):
        np.testing.assert_allclose(a[name][oa], b[name][ob], rtol=1e-9, atol=1e-12, err_msg=name)


def test_fluid_leaving_the_domain_blows_up() -> None:
    scene = escaping_block()
    handle = build_simulation(scene, threads=1)
    sim = handle.simulation
    with pytest.raises(BlowUpError) as info:
        sim.advance(scene.end_time)
    err = info.value
    check_blow_up(err, len(sim.fields()["position"]), "left the domain")
    # the block's top row starts at z = 0.195 and moves at ~1 m/s: it crosses z = 0.25 at ~0.055 s
    assert 0.04 < err.time < 0.07
    check_last_good_state(sim, scene.physics.max_density_deviation)
    f = sim.fields()
    assert np.all(f["position"] < np.array(scene.domain.upper)) and np.all(f["position"] >= 0.0)


def test_time_step_below_dt_min_blows_up() -> None:
    """dt_min above the CFL step stops the run before the first step, state untouched."""
    scene = with_physics(escaping_block(), dt_min=1e-2)
    handle = build_simulation(scene, threads=1)
    sim = handle.simulation
    before = {k: np.array(v) for k, v in sim.fields().items()}
    with pytest.raises(BlowUpError) as info:
        sim.advance(scene.end_time)
    err = info.value
    assert err.step == 1 and err.time == 0.0 and sim.step == 0  # step 1 failed; time of the last good state
    assert "dt_min" in err.cause and 0 <= err.particle_id < len(before["position"])
    after = sim.fields()
    for name in ("position", "velocity", "density"):
        np.testing.assert_array_equal(after[name], before[name])
