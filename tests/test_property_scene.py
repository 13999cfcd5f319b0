"""Property-based tests (hypothesis) over the scene API.

Random scenes, valid by construction and then possibly broken by one or two *mutations* (a NaN
spacing, a block outside the domain or on top of a wall, a negative viscosity, a Courant number of
0 or above 1, an unknown kernel, ...), are built and stepped a few times. Whatever the input, the
outcome must be one of the documented ones:

* :class:`sphlab.errors.SceneError` (a ``ValueError``) before the engine runs, or
* :class:`sphlab.errors.BlowUpError` with a finite time, a step, a particle id and a cause, the
  simulation left at a finite last good state, or
* a finished run whose particle fields (and, through :func:`sphlab.run.run`, every recorded
  variable) are finite.

Never a crash, a hang or a NaN result. A mutation marked "must fail" makes the scene invalid
whatever else was drawn, so it must be refused with a SceneError; a scene without such a
mutation must pass validation (apart from the cases the documentation names). Examples are
derandomized so CI is reproducible, and sized so the file takes well under 40 s.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, event, given, note, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from sphlab import geometry  # noqa: E402
from sphlab.engine import build_simulation  # noqa: E402
from sphlab.errors import BlowUpError, SceneError  # noqa: E402
from sphlab.run import run  # noqa: E402
from sphlab.scene import (ArtificialViscosity, Domain, Fluid, LaminarViscosity, Output, Physics, Scene,  # noqa: E402
                          Shifting, SoundSpeed, Wall)

NAN, INF = float("nan"), float("inf")
MIN_STEPS = 10      # advance to a time that needs at least this many steps ...
MAX_STEPS = 400     # ... and call it a hang if it takes more than this
# The state a run continues from. "acceleration" is the derivative of the last evaluated step, so
# it is checked only after a finished run: before the first step the engine leaves it
# uninitialised (reported) and after a blow-up it holds the failing step's values.
STATE = ("position", "velocity", "density", "pressure")

COMMON = dict(deadline=None, derandomize=True, database=None, print_blob=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])


# ---------------------------------------------------------------------------------------------
# A scene valid by construction, described by plain parameters so mutations can edit them


@dataclass
class Spec:
    dim: int
    dx: float
    hf: float                       # h / dx
    cells: tuple[int, ...]          # fluid block size in particles per axis
    margin_lo: tuple[int, ...]      # free cells between the domain's lower face and the walls/fluid
    margin_hi: tuple[int, ...]
    walls: str                      # "none", "floor" or "tank"
    velocity: tuple[float, ...]
    per_particle_velocity: bool
    periodic: tuple[bool, ...]
    gravity: tuple[float, ...] | None
    physics: dict
    hydrostatic: bool
    # filled by mutations
    scene_edits: dict = field(default_factory=dict)
    physics_edits: dict = field(default_factory=dict)
    fluid_shift: tuple[float, ...] | None = None   # in units of dx
    fluid_nan: bool = False
    velocity_override: object = None
    domain_override: tuple | None = None            # ("face" | "inverted" | "dimension" | "periodic",)


def build_scene(spec: Spec) -> Scene:
    dim, dx = spec.dim, spec.dx
    h = spec.hf * dx
    layers = geometry.wall_layers(dx, h)
    size = np.array(spec.cells, float) * dx
    lo_box, hi_box = np.zeros(dim), size.copy()
    fluid = geometry.box(lo_box, hi_box, dx)
    walls = []
    pad_lo = np.zeros(dim)
    pad_hi = np.zeros(dim)
    if spec.walls == "floor":
        wlo, whi = lo_box.copy(), hi_box.copy()
        wlo[-1], whi[-1] = -layers * dx, 0.0
        walls.append(geometry.lattice(wlo, whi, dx))
        pad_lo[-1] = layers * dx
    elif spec.walls == "tank":
        walls.append(geometry.tank_walls(lo_box, hi_box + np.eye(dim)[-1] * 2 * dx, dx, layers))
        pad_lo[:] = layers * dx
        pad_hi[:-1] = layers * dx
    hi_box[-1] += 2 * dx if spec.walls == "tank" else 0.0
    lower = -pad_lo - np.array(spec.margin_lo) * dx
    upper = hi_box + pad_hi + np.array(spec.margin_hi) * dx
    if spec.fluid_shift is not None:
        fluid = fluid + np.asarray(spec.fluid_shift) * dx
    if spec.fluid_nan:
        fluid[len(fluid) // 2, -1] = NAN
    if spec.velocity_override is not None:
        velocity = spec.velocity_override
    elif spec.per_particle_velocity:
        velocity = np.tile(spec.velocity, (len(fluid), 1)) * np.linspace(0.5, 1.5, len(fluid))[:, None]
    else:
        velocity = spec.velocity
    domain = Domain(tuple(lower), tuple(upper), spec.periodic)  # materialise() applies domain_override
    physics = Physics(gravity=spec.gravity, **{**spec.physics, **spec.physics_edits})
    fields = dict(name="property", particle_spacing=dx, domain=domain, physics=physics, end_time=1.0,
                  fluids=[Fluid(fluid, velocity=velocity)], walls=[Wall(w) for w in walls],
                  smoothing_length_factor=spec.hf,
                  hydrostatic_surface=float(size[-1]) if spec.hydrostatic else None)
    fields.update(spec.scene_edits)
    return Scene(**fields)


def finite_floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


viscosities = st.one_of(
    st.none(),
    st.builds(ArtificialViscosity, finite_floats(0.0, 0.5)),
    st.builds(ArtificialViscosity, st.just(0.0)),
    st.builds(LaminarViscosity, finite_floats(1e-7, 1e-2)),
)
physics_options = st.fixed_dictionaries({
    "sound_speed": st.builds(SoundSpeed, finite_floats(0.3, 3.0), finite_floats(10.0, 40.0)),
    "kernel": st.sampled_from(["wendland", "wendland", "cubic_spline"]),  # cubic: 3 of 12 combinations run
    "integrator": st.sampled_from(["symplectic", "verlet"]),
    "viscosity": viscosities,
    "density_diffusion": st.one_of(st.none(), st.just(0.0), finite_floats(0.0, 0.5)),
    "density_diffusion_model": st.sampled_from(["fourtakas", "molteni"]),
    "shifting": st.one_of(st.none(), st.builds(Shifting, finite_floats(0.5, 10.0))),
    "courant": st.one_of(st.just(1.0), finite_floats(0.05, 1.0)),
    "verlet_correction_interval": st.integers(1, 50),
})


@st.composite
def specs(draw) -> Spec:
    dim = draw(st.sampled_from([2, 2, 2, 3]))
    n_max = 7 if dim == 2 else 3
    return Spec(
        dim=dim,
        dx=draw(st.one_of(st.sampled_from([0.01, 0.02, 0.05]), finite_floats(0.005, 0.1))),
        # a wide kernel in 3-D means thousands of wall particles with hundreds of neighbours each
        hf=draw(st.one_of(st.sampled_from([0.5, 1.0, 1.5, 2.0, 4.0] if dim == 2 else [0.5, 1.0, 1.5, 2.0]),
                          finite_floats(0.5, 3.0 if dim == 2 else 2.0))),
        cells=tuple(draw(st.integers(1, n_max)) for _ in range(dim)),
        margin_lo=tuple(draw(st.integers(0, 6)) for _ in range(dim)),
        margin_hi=tuple(draw(st.one_of(st.integers(1, 6), st.integers(10, 30))) for _ in range(dim)),
        walls=draw(st.sampled_from(["none", "floor", "tank"])),
        # up to Mach ~5 for the slowest sound speed: valid input, and it exercises blow-up detection
        velocity=tuple(draw(st.one_of(finite_floats(-2.0, 2.0), finite_floats(-15.0, 15.0))) for _ in range(dim)),
        per_particle_velocity=draw(st.booleans()),
        periodic=tuple(draw(st.sampled_from([False, False, True])) for _ in range(dim)),
        gravity=draw(st.one_of(st.none(), st.just((0.0,) * dim),
                               st.tuples(*[finite_floats(-20.0, 20.0)] * dim))),
        physics=draw(physics_options),
        hydrostatic=draw(st.booleans()),
    )


# ---------------------------------------------------------------------------------------------
# Mutations: each edits a Spec and says whether the scene is then certainly invalid


# Each entry: kind -> (target, values to draw from or None, must_fail). Two mutations of one scene
# never share a target, so a later valid edit cannot undo an earlier invalid one.
MUTATIONS = {
    "dx": ("particle_spacing", (0.0, -0.01, NAN, INF, -INF), True),
    "hf": ("smoothing_length_factor", (0.0, 0.3, 0.49, 4.01, 10.0, NAN, INF), True),
    "end_time": ("end_time", (0.0, -1.0, NAN, INF), True),
    "courant": ("courant", (0.0, -0.1, 1.0000001, 1.5, 10.0, NAN, INF), True),
    "courant-edge": ("courant", (1.0, 1e-3), False),
    "alpha": ("viscosity", (-1e-12, -0.01, -1.0, NAN, INF, -INF), True),
    "alpha-edge": ("viscosity", (0.0, 1.0, 5.0), False),
    "nu": ("viscosity", (0.0, -1e-6, NAN, INF, -INF), True),
    "viscosity-type": ("viscosity", ("artificial", 0.01, b"laminar"), True),
    "delta": ("density_diffusion", (-1e-9, -0.1, NAN, INF), True),
    "delta-edge": ("density_diffusion", (0.0, 1.0), False),
    "kernel": ("kernel", ("gaussian", "", "Wendland", None), True),
    "integrator": ("integrator", ("euler", "", "Symplectic", None), True),
    "sound-speed": ("sound_speed", (0.0, -10.0, NAN, INF, "fast", None), True),
    "sound-coefficient": ("sound_speed", ((1.0, 5.0), (0.0, 10.0), (-1.0, 10.0), (NAN, 10.0), (1.0, NAN),
                                          (1.0, -20.0)), True),
    "verlet-interval": ("verlet_correction_interval", (0, -5), True),
    "gravity-nan": ("gravity", (NAN, INF), True),
    "fluid-outside": ("fluid_shift", (-1000.0, -100.0, 100.0, 1000.0), True),
    "fluid-on-wall": ("fluid_shift", None, True),
    "fluid-nan": ("fluid_nan", None, True),
    "velocity-nan": ("velocity", (NAN, INF, -INF), True),
    "velocity-shape": ("velocity", None, True),
    "domain": ("domain", ("face", "inverted", "dimension", "periodic"), True),
}
PHYSICS_TARGETS = ("courant", "density_diffusion", "kernel", "integrator", "verlet_correction_interval")


@st.composite
def mutation(draw) -> tuple[str, str, object, bool]:
    """(kind, target, value, must_fail)."""
    kind = draw(st.sampled_from(sorted(MUTATIONS)))
    target, values, must_fail = MUTATIONS[kind]
    value = draw(st.sampled_from(values)) if values is not None else None
    if kind == "fluid-outside":
        value = (draw(st.integers(0, 2)), value)  # (axis, shift in dx)
    return kind, target, value, must_fail


def apply_mutation(spec: Spec, kind: str, target: str, value) -> None:
    if target in PHYSICS_TARGETS:
        spec.physics_edits[target] = value
    elif target in ("particle_spacing", "smoothing_length_factor", "end_time"):
        spec.scene_edits[target] = value
    elif kind in ("alpha", "alpha-edge"):
        spec.physics_edits["viscosity"] = ArtificialViscosity(value)
    elif kind == "nu":
        spec.physics_edits["viscosity"] = LaminarViscosity(value)
    elif kind == "viscosity-type":
        spec.physics_edits["viscosity"] = value
    elif kind == "sound-speed":
        spec.physics_edits["sound_speed"] = value
    elif kind == "sound-coefficient":
        spec.physics_edits["sound_speed"] = SoundSpeed(*value)
    elif kind == "gravity-nan":
        spec.gravity = (value,) * spec.dim
    elif kind == "fluid-outside":
        axis, amount = value
        shift = np.zeros(spec.dim)
        shift[axis % spec.dim] = amount
        spec.fluid_shift = tuple(shift)
    elif kind == "fluid-on-wall":
        if spec.walls == "none":
            spec.walls = "floor"
        spec.fluid_shift = (0.0,) * (spec.dim - 1) + (-1.0,)  # the bottom fluid row onto the top wall row
    elif kind == "fluid-nan":
        spec.fluid_nan = True
    elif kind == "velocity-nan":
        spec.velocity_override = (value,) * spec.dim
    elif kind == "velocity-shape":
        spec.velocity_override = (1.0,) * 5
    elif kind == "domain":
        spec.domain_override = (value,)
    else:
        raise AssertionError(kind)


def materialise(spec: Spec) -> Scene:
    """build_scene, resolving the domain overrides that need the built geometry."""
    override = spec.domain_override
    if override is None:
        return build_scene(spec)
    spec.domain_override = None
    scene = build_scene(spec)
    lower, upper = np.array(scene.domain.lower), np.array(scene.domain.upper)
    if override[0] == "face":
        pts = np.asarray(scene.fluids[0].points)
        upper[0] = pts[:, 0].max()  # the rightmost column lies on the exclusive face
        scene.domain = Domain(tuple(lower), tuple(upper), scene.domain.periodic)
    elif override[0] == "inverted":
        upper[0] = lower[0]
        scene.domain = Domain(tuple(lower), tuple(upper), scene.domain.periodic)
    elif override[0] == "dimension":
        scene.domain = Domain(tuple(lower) + (0.0,), tuple(upper) + (1.0,))
    elif override[0] == "periodic":
        scene.domain = Domain(tuple(lower), tuple(upper), (False,) * (spec.dim + 1))
    return scene


def periodic_ok(scene: Scene) -> bool:
    support = 2.0 * scene.smoothing_length
    per = scene.domain.periodic or ()
    return all(not p or u - lo >= 3.0 * support for p, lo, u in zip(per, scene.domain.lower, scene.domain.upper))


# ---------------------------------------------------------------------------------------------
# The outcome checks


def step_bound(scene: Scene) -> float:
    """A time that needs at least MIN_STEPS steps: dt <= courant h / c_s (Eq. 2.39-2.40)."""
    return MIN_STEPS * scene.physics.courant * scene.smoothing_length / scene.physics.sound_speed_value


def check_finite_state(sim, what: str, extra: tuple[str, ...] = ()) -> None:
    f = sim.fields()
    for name in STATE + extra:
        assert np.all(np.isfinite(f[name])), f"{what}: non-finite {name}"
    d = sim.diagnostics()
    for key, value in d.items():
        assert np.all(np.isfinite(value)), f"{what}: non-finite diagnostic {key}"


def check_blow_up(err: BlowUpError, sim, n: int) -> None:
    assert math.isfinite(err.time) and err.time >= 0.0, err.time
    assert isinstance(err.step, int) and err.step >= 1, err.step
    assert 0 <= err.particle_id < n, err.particle_id
    assert isinstance(err.cause, str) and err.cause.strip(), "BlowUpError without a cause"
    assert sim.time <= err.time
    check_finite_state(sim, "last good state after a blow-up")


def advance_a_few_steps(scene: Scene) -> tuple[str, str]:
    """Build and step ``scene``; returns (outcome, message) or fails the test on an undocumented
    outcome (any other exception propagates and fails it too)."""
    try:
        handle = build_simulation(scene, threads=1)
    except SceneError as err:
        assert str(err).strip()
        return "scene-error", str(err)
    sim = handle.simulation
    n = len(sim.fields()["position"])
    check_finite_state(sim, "initial state")
    t_end = step_bound(scene)
    try:
        for k in range(1, 11):  # in chunks, so a collapsing time step shows as a hang, not a stall
            sim.advance(t_end * k / 10)
            assert sim.step <= MAX_STEPS, f"{sim.step} steps to reach t = {sim.time:g} s (time step collapsed?)"
    except BlowUpError as err:
        check_blow_up(err, sim, n)
        return "blow-up", err.cause
    assert sim.time == pytest.approx(t_end, rel=1e-9)
    assert sim.step >= MIN_STEPS
    check_finite_state(sim, "finished run", ("acceleration",))
    return "finished", ""


# ---------------------------------------------------------------------------------------------
# The properties

OUTCOMES: dict[str, int] = {}


@settings(max_examples=1000, **COMMON)
@given(spec=specs(), mutations=st.one_of(st.just([]), st.lists(mutation(), min_size=1, max_size=2,
                                                                 unique_by=lambda m: m[1])))
def test_random_scene_runs_or_raises_a_documented_error(spec: Spec, mutations: list) -> None:
    must_fail = False
    for kind, target, value, fails in mutations:
        note(f"mutation: {kind} {target}={value!r}")
        apply_mutation(spec, kind, target, value)
        must_fail |= fails
    scene = materialise(spec)
    note(f"scene: dim={scene.dimension} dx={scene.particle_spacing} h/dx={scene.smoothing_length_factor} "
         f"walls={spec.walls} domain={scene.domain} physics={scene.physics}")
    if must_fail:
        with pytest.raises(SceneError) as info:
            scene.validate()
        assert str(info.value).strip()
        with pytest.raises(SceneError):  # and the engine is never reached
            build_simulation(scene, threads=1)
        outcome = "refused"
        event(f"refused: {re.split(r'[ :=]', str(info.value))[0]}")
    else:
        outcome, message = advance_a_few_steps(scene)
        if outcome == "scene-error":
            # the only refusals of a scene valid by construction: a periodic axis shorter than
            # three kernel supports, or a physics combination outside the engine's dispatch table
            expected = "domain.periodic" if not periodic_ok(scene) else "unsupported physics combination"
            assert expected in message, f"a valid scene was refused: {message}"
        note(f"outcome: {outcome} {message}")
        event(f"{outcome}: {re.split(r'[0-9=(;|]', message)[0].strip()}")
    OUTCOMES[outcome] = OUTCOMES.get(outcome, 0) + 1


def test_the_property_reached_every_outcome() -> None:
    """The strategies are not degenerate: some scenes were refused and some ran to the end."""
    if not OUTCOMES:
        pytest.skip("run together with test_random_scene_runs_or_raises_a_documented_error")
    assert OUTCOMES.get("refused", 0) > 10, OUTCOMES
    assert OUTCOMES.get("finished", 0) > 10, OUTCOMES


@settings(max_examples=150, **COMMON)
@given(spec=specs())
def test_full_run_of_a_valid_scene_records_finite_results(spec: Spec) -> None:
    """Through sphlab.run.run (recorder, diagnostics, dataset): a short valid scene either blows up
    with a partial dataset or returns a dataset whose every variable is finite."""
    scene = build_scene(spec)
    try:
        scene.validate()
    except SceneError as err:
        assert not periodic_ok(scene) and "domain.periodic" in str(err), str(err)
        return
    end = 3 * step_bound(scene)  # >= 30 steps
    scene = dataclasses.replace(scene, end_time=end, output=Output(snapshot_times=(end / 2, end)))
    try:
        ds = run(scene, threads=1, progress=False)
    except SceneError as err:
        assert "unsupported physics combination" in str(err)
        return
    except BlowUpError as err:
        assert math.isfinite(err.time) and err.cause
        ds = err.partial
    for name, var in ds.variables.items():
        if var.dtype.kind in "fc":
            assert np.all(np.isfinite(var.values)), f"non-finite values in {name}"
    assert ds.sizes["time"] >= 1
    assert float(ds.attrs["end_time"]) <= scene.end_time * (1 + 1e-9)


@pytest.mark.parametrize("value", [NAN, INF, -INF, 0.0, -1e-3, 1.0 + 1e-12])
def test_courant_boundary_values(value: float) -> None:
    """Edge values the strategies may miss by chance: exactly 1 runs, anything outside (0, 1] is refused."""
    spec = Spec(dim=2, dx=0.02, hf=1.5, cells=(4, 4), margin_lo=(2, 2), margin_hi=(2, 2), walls="tank",
                velocity=(0.0, 0.0), per_particle_velocity=False, periodic=(False, False), gravity=None,
                physics=dict(sound_speed=SoundSpeed(1.0, 10.0)), hydrostatic=True)
    spec.physics_edits["courant"] = value
    with pytest.raises(SceneError, match="physics.courant"):
        build_simulation(build_scene(spec), threads=1)
    spec.physics_edits["courant"] = 1.0
    assert advance_a_few_steps(build_scene(spec))[0] == "finished"
