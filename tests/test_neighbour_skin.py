"""Cells with a skin (Physics.neighbour_skin): the engine sorts the particles by cell only once one
may have moved half the skin since the last sort, and searches around the cell each was sorted
into. The search must then still find exactly the pairs within the support (brute force on the
moved points), as must the half-pair loop's list of candidates built at the sort; beyond half the
skin the cells can miss pairs (so the bound matters); so must the list of a point and the mirror
images of its neighbours across a symmetry plane; a run that sorts lazily matches one that
sorts every step to round-off, sorting far less often, with open boundaries too."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_neighbours import AMBIGUOUS, NONINT, NONINT_SUPPORT, brute_pairs, case_ids, periodic_cases, uniform_points

from sphlab import _engine, bench, scenes
from sphlab.engine import build_simulation
from sphlab.errors import SceneError


def skin_of(lower, upper, periodic, support: float, skin: float, cells: bool = False) -> float:
    fn = _engine.neighbour_grid_skin_2d if len(lower) == 2 else _engine.neighbour_grid_skin_3d
    return fn(np.asarray(lower, float), np.asarray(upper, float), list(periodic), float(support), float(skin), cells)


# probes; the gather loop; the half stencil of the cells; the half-pair loop (its list of candidates)
SEARCHES = ("position", "stored_cell", "half", "listed")


def moved_pairs(points, moved, lower, upper, periodic, support: float, skin: float, search: str) -> set:
    """The pairs within the support at the ``moved`` positions, found in the cells ``points`` were
    sorted into, by one of the engine's three searches."""
    fn = _engine.neighbour_pairs_2d if points.shape[1] == 2 else _engine.neighbour_pairs_3d
    i, j = fn(points, np.asarray(lower, float), np.asarray(upper, float), list(periodic), support,
              search == "half", skin, moved, search == "stored_cell", listed=search == "listed")
    pairs = set(zip(np.asarray(i).tolist(), np.asarray(j).tolist()))
    assert len(pairs) == len(i), "a pair was reported more than once"
    return pairs


def displaced(rng: np.random.Generator, points: np.ndarray, lower, upper, periodic, length: float) -> np.ndarray:
    """Each point moved by exactly ``length`` in a random direction; off a periodic face the point
    is not wrapped back (as between two sorts), on the other axes it stays inside the domain."""
    d = rng.normal(size=points.shape)
    d *= length / np.linalg.norm(d, axis=1, keepdims=True)
    moved = points + d
    for a, p in enumerate(periodic):
        if not p:
            moved[:, a] = np.clip(moved[:, a], lower[a], np.nextafter(upper[a], -np.inf))
    return moved


@pytest.mark.parametrize("dim,periodic", [(d, p) for d in (2, 3) for p in periodic_cases(d)],
                         ids=[f"{d}d-{i}" for d in (2, 3) for i in case_ids(d)])
def test_every_pair_found_after_moves_within_half_the_skin(dim: int, periodic: tuple[bool, ...]) -> None:
    rng = np.random.default_rng(900 + dim + 7 * sum(periodic))
    lower, upper = (np.asarray(b, float) for b in NONINT[dim])
    support, requested = NONINT_SUPPORT, 0.2 * NONINT_SUPPORT
    skin = skin_of(lower, upper, periodic, support, requested)
    assert skin >= requested * (1 - 1e-6), "the grid must give at least the skin asked for"
    points = uniform_points(rng, 900 if dim == 2 else 1500, lower, upper)
    for fraction in (0.5 * (1 - 1e-9), 0.3):
        moved = displaced(rng, points, lower, upper, periodic, fraction * skin)
        expected, ambiguous = brute_pairs(moved, lower, upper, periodic, support)
        assert len(expected) > len(points)
        for search in SEARCHES:
            got = moved_pairs(points, moved, lower, upper, periodic, support, requested, search)
            assert not (expected - got - ambiguous) and not (got - expected - ambiguous), search


def brute_mirror_pairs(points: np.ndarray, lower, upper, periodic, support: float, axis: int,
                       side: int) -> tuple[set, set]:
    """All (k, j), j == k included, with point k closer than support to the image of point j
    across the plane on face ``side`` of ``axis`` (minimum image elsewhere); and the ambiguous ones."""
    extent = np.asarray(upper, float) - np.asarray(lower, float)
    plane = lower[axis] if side < 0 else upper[axis]
    images = points.copy()
    images[:, axis] = 2 * plane - images[:, axis]
    r2 = np.zeros((len(points), len(points)))
    for a in range(points.shape[1]):
        d = points[:, None, a] - images[None, :, a]
        if periodic[a]:
            d -= extent[a] * np.round(d / extent[a])
        r2 += d * d
    k, j = np.nonzero(r2 < support * support)
    ak, aj = np.nonzero(np.abs(np.sqrt(r2) - support) < AMBIGUOUS * support)
    return set(zip(k.tolist(), j.tolist())), set(zip(ak.tolist(), aj.tolist()))


# (dim, mirror axis, face side, periodic axes): every axis and face, with another axis periodic.
MIRROR_CASES = [(2, 0, -1, (False, True)), (2, 1, 1, (True, False)), (2, 1, -1, (False, False)),
                (3, 0, 1, (False, False, True)), (3, 1, -1, (True, False, False)), (3, 2, 1, (True, True, False)),
                (3, 2, -1, (False, False, False))]


@pytest.mark.parametrize("dim,axis,side,periodic", MIRROR_CASES,
                         ids=[f"{d}d-axis{a}{'+' if s > 0 else '-'}" for d, a, s, _ in MIRROR_CASES])
def test_mirror_pairs_found_after_moves_within_half_the_skin(dim: int, axis: int, side: int,
                                                             periodic: tuple[bool, ...]) -> None:
    """The symmetry plane's list (mirror_pair_list.hpp), built at the sort, searched after moves
    of up to half the skin, gives exactly the pairs of a point and a neighbour's image (brute
    force), each once, a point's own image included."""
    rng = np.random.default_rng(40 + 10 * dim + 3 * axis + side)
    lower, upper = (np.asarray(b, float) for b in NONINT[dim])
    support, requested = NONINT_SUPPORT, 0.2 * NONINT_SUPPORT
    skin = skin_of(lower, upper, periodic, support, requested)
    points = uniform_points(rng, 900 if dim == 2 else 1500, lower, upper)
    fn = _engine.mirror_pairs_2d if dim == 2 else _engine.mirror_pairs_3d
    for fraction in (0.5 * (1 - 1e-9), 0.3):
        moved = displaced(rng, points, lower, upper, periodic, fraction * skin)
        expected, ambiguous = brute_mirror_pairs(moved, lower, upper, periodic, support, axis, side)
        assert len(expected) > 50 and any(k == j for k, j in expected)
        k, j = fn(points, lower, upper, list(periodic), support, axis, side, requested, moved)
        got = set(zip(np.asarray(k).tolist(), np.asarray(j).tolist()))
        assert len(got) == len(k), "a pair was reported more than once"
        assert not (expected - got - ambiguous) and not (got - expected - ambiguous)


def test_mirror_pairs_refuse_a_periodic_plane_axis() -> None:
    lower, upper = np.zeros(2), np.ones(2)
    with pytest.raises(ValueError, match="periodic"):
        _engine.mirror_pairs_2d(np.full((4, 2), 0.5), lower, upper, [True, False], 0.1, 0, -1)


def test_moves_beyond_half_the_skin_can_lose_pairs() -> None:
    """Two points sorted two cells apart and moved towards each other by more than half the skin
    are within the support but outside each other's stencil: the bound is needed."""
    support, requested = 0.1, 0.02
    lower, upper, periodic = np.zeros(2), np.ones(2), (False, False)
    skin = skin_of(lower, upper, periodic, support, requested)
    edge = 1.0 / np.floor(1.0 / (support + requested))
    points = np.array([[1.5 * edge, 0.5], [3.5 * edge, 0.5]])  # in cells 1 and 3
    step = 0.5 * (2 * edge - 0.9 * support)  # each moves this far: they end 0.9 support apart
    assert step > 0.5 * skin
    moved = points + np.array([[step, 0.0], [-step, 0.0]])
    assert np.linalg.norm(moved[0] - moved[1]) < support
    for search in ("stored_cell", "half"):  # (a search around the current position still finds it)
        assert moved_pairs(points, moved, lower, upper, periodic, support, requested, search) == set()
        assert moved_pairs(moved, moved, lower, upper, periodic, support, requested, search) == {(0, 1)}


def test_grid_skin_on_short_axes() -> None:
    s = 0.125
    # A periodic axis of exactly three supports is cut into cells of the support: no skin there.
    assert skin_of((0.0, 0.0), (3 * s, 1.0), (True, False), s, 0.2 * s) == 0.0
    # A non-periodic axis two cells long is searched whole from either cell: it does not limit.
    assert skin_of((0.0, 0.0), (1.0, 0.2), (False, False), s, 0.2 * s) >= 0.2 * s
    # No skin asked for: the cells still have what the rounding of extent / support down to whole
    # cells leaves (7 cells of 1/7), but the searches use none of it.
    assert skin_of((0.0, 0.0), (1.0, 1.0), (False, False), s, 0.0, cells=True) == pytest.approx(1 / 7 - s, rel=1e-6)
    assert skin_of((0.0, 0.0), (1.0, 1.0), (False, False), s, 0.0) == 0.0


@pytest.mark.parametrize("periodic", [(False, False, False), (True, True, True)])
def test_searches_use_the_skin_asked_for_where_the_cells_leave_more(periodic) -> None:
    """The periodic 3-D Taylor-Green box of 22 spacings (support 3 dx) takes 6 cells of 1.22
    supports for a skin of 0.05: the searches, the candidate lists and the sorting reach 0.05."""
    support = 3.0 / 22
    lower, upper = np.zeros(3), np.ones(3)
    assert skin_of(lower, upper, periodic, support, 0.05 * support, cells=True) == pytest.approx(0.2222 * support, rel=1e-3)
    assert skin_of(lower, upper, periodic, support, 0.05 * support) == pytest.approx(0.05 * support, rel=1e-12)
    # Two points 1.1 supports apart at the sort are no candidates (they would be, listed out to
    # the cells' 1.22), so a move beyond the half skin that brings them within the support loses
    # them (the engine sorts before that).
    points = np.array([[0.5, 0.5, 0.5], [0.5 + 1.1 * support, 0.5, 0.5]])
    moved = points + np.array([[0.06 * support, 0, 0], [-0.06 * support, 0, 0]])
    assert np.linalg.norm(moved[1] - moved[0]) < support
    assert moved_pairs(points, moved, lower, upper, periodic, support, 0.05 * support, "listed") == set()
    assert moved_pairs(moved, moved, lower, upper, periodic, support, 0.05 * support, "listed") == {(0, 1)}


def _dambreak(skin: float | None, integrator: str, tight: bool):
    """The ~2 300-particle dam break; ``tight``: its domain stretched so that the cells are only 0.2 %
    longer than the support (the whole cells of the usual domain leave a skin of 1.5 % by themselves)."""
    scene = bench.dambreak_scene(31, integrator)
    scene.physics = replace(scene.physics, neighbour_skin=skin)
    if tight:
        support, lo, up = 2 * scene.smoothing_length, np.array(scene.domain.lower), np.array(scene.domain.upper)
        up = lo + np.ceil((up - lo) / support) * support * 1.002
        scene.domain = replace(scene.domain, upper=tuple(up))
    return build_simulation(scene, threads=2).simulation


@pytest.mark.parametrize("integrator,skin", [("verlet", 0.2), ("symplectic", 0.2), ("symplectic", 0.001)])
def test_lazy_sorting_matches_sorting_every_step(integrator: str, skin: float) -> None:
    """The same pairs in another summation order: the states agree to round-off after 200 steps
    of the dam break's collapse, while the particles are sorted far less often. A skin of 0.001
    of the support makes the symplectic corrector's pass sort in mid-step too (its predicted
    positions), which shows as more sorts than steps."""
    tight = skin < 0.01
    lazy, every = _dambreak(skin, integrator, tight), _dambreak(0.0, integrator, tight)
    steps = 200
    for sim in (lazy, every):
        while sim.step < steps:
            sim.advance(sim.time + 1e-3)
    assert lazy.step == every.step
    a, b = lazy.fields(), every.fields()
    ia, ib = np.argsort(a["particle_id"]), np.argsort(b["particle_id"])
    dx = bench.dambreak_scene(31, integrator).particle_spacing
    assert np.max(np.abs(a["position"][ia] - b["position"][ib])) < 1e-11 * dx
    assert np.max(np.abs(a["velocity"][ia] - b["velocity"][ib])) < 1e-11 * np.max(np.abs(b["velocity"]))
    assert every.sort_count >= every.step
    if skin >= 0.1:
        assert lazy.sort_count < every.sort_count / 3
    else:  # a small skin: sorted about every step, some of them in mid-step
        assert lazy.sort_count > every.step


def _matched_by_position(a: dict, b: dict) -> tuple[float, np.ndarray]:
    """Largest distance from each particle of ``a`` to the nearest of ``b``, and that match. (Particles
    created by an inlet take their ids in storage order, which depends on when the runs sorted.)"""
    from scipy.spatial import cKDTree

    distance, match = cKDTree(b["position"]).query(a["position"])
    assert len(set(match.tolist())) == len(match), "two particles matched one"
    return float(distance.max()), match


@pytest.mark.parametrize("name", ["channel", "plane_jet"])
def test_open_boundaries_sort_when_due_and_at_each_creation(name: str) -> None:
    """With open boundaries the default skin sorts only when due or when a buffer created or deleted
    a particle (either breaks the cell order, so a missed sort would lose pairs): the run must match
    sorting every step to round-off, particle for particle, with far fewer sorts than steps."""
    from sphlab.bench_processes import timed_scene, with_physics

    def scene(skin: float | None):
        physics = {"neighbour_skin": skin}
        if name == "channel":
            return with_physics(scenes.open_channel(end_time=1.0), physics)
        return timed_scene({"scene": name, "physics": physics})

    base = scene(None)
    lazy, every = (build_simulation(s, threads=2).simulation for s in (base, scene(0.0)))
    for sim in (lazy, every):
        sim.advance(0.3 * base.end_time)
    assert lazy.step == every.step
    assert every.sort_count >= every.step
    assert lazy.sort_count < 0.6 * every.sort_count
    events = [sum(c["created"] + c["deleted"] for c in sim.open_boundary_counters()) for sim in (lazy, every)]
    assert events[0] == events[1] > 0, "the run must create and delete particles to test this"
    a, b = lazy.fields(), every.fields()
    assert len(a["position"]) == len(b["position"])
    dx = base.particle_spacing
    distance, match = _matched_by_position(a, b)
    assert distance < 1e-9 * dx
    assert np.array_equal(a["kind"], b["kind"][match])
    assert np.max(np.abs(a["velocity"] - b["velocity"][match])) < 1e-9 * np.max(np.abs(b["velocity"]))
    assert np.max(np.abs(a["density"] - b["density"][match])) < 1e-9 * np.max(b["density"])


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_bad_skin_is_refused(value: float) -> None:
    scene = scenes.taylor_green(20)
    scene.physics = replace(scene.physics, neighbour_skin=value)
    with pytest.raises(SceneError, match="neighbour_skin"):
        scene.validate()


@pytest.mark.parametrize("count", [255, 256, 4097, 40_000])
def test_candidate_list_chunks_keep_every_pair(count: int) -> None:
    """The half-pair loop's list is built in chunks of points, one thread per chunk: 256 points
    each for small sets, 2048 for large ones (candidate_list.hpp). Around those sizes, with a
    partial last chunk, the list must hold exactly the pairs of the cells' half stencil (itself
    checked against brute force above), after moves within half the skin, periodic on one axis."""
    rng = np.random.default_rng(count)
    lower, upper, periodic = (0.0, 0.0), (1.0, 1.0), (True, False)
    support = 0.9 / np.sqrt(count)  # about 2.5 neighbours per point: the large case stays cheap
    skin = skin_of(lower, upper, periodic, support, 0.2 * support)
    points = uniform_points(rng, count, lower, upper)
    moved = displaced(rng, points, lower, upper, periodic, 0.3 * skin)
    half = moved_pairs(points, moved, lower, upper, periodic, support, 0.2 * support, "half")
    listed = moved_pairs(points, moved, lower, upper, periodic, support, 0.2 * support, "listed")
    assert len(half) > count
    assert listed == half
