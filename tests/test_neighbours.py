"""Cell-linked-list neighbour search against an O(N^2) numpy brute force.

The engine's ``neighbour_pairs_{2d,3d}`` must return exactly the set of pairs (i < j) whose
minimum-image distance is below the support, once each, for every combination of periodic axes,
non-integer and integer numbers of cells per axis, points on cell faces and on the domain faces,
and clustered points with exact duplicates.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from sphlab import _engine

# Pairs whose distance lies within this relative band of the support are ambiguous: the engine's
# (x_i + shift) - x_j and the brute force's minimum image may round differently, so such a pair
# may be in or out. Points placed on cell faces on several axes produce pairs exactly one support
# apart; those are the only ones excused. Every other pair must agree exactly.
AMBIGUOUS = 1e-12


def brute_pairs(points: np.ndarray, lower, upper, periodic, support: float) -> tuple[set, set]:
    """All (i, j), i < j, with minimum-image distance < support; and the ambiguous pairs."""
    n, dim = points.shape
    extent = np.asarray(upper, float) - np.asarray(lower, float)
    r2 = np.zeros((n, n))
    for a in range(dim):
        d = points[:, None, a] - points[None, :, a]
        if periodic[a]:
            d -= extent[a] * np.round(d / extent[a])
        r2 += d * d
    upper_triangle = np.triu(np.ones((n, n), bool), k=1)
    i, j = np.nonzero(upper_triangle & (r2 < support * support))
    ai, aj = np.nonzero(upper_triangle & (np.abs(np.sqrt(r2) - support) < AMBIGUOUS * support))
    return set(zip(i.tolist(), j.tolist())), set(zip(ai.tolist(), aj.tolist()))


def engine_pairs(points: np.ndarray, lower, upper, periodic, support: float, half: bool = False) -> set:
    """The engine's pairs; ``half``: from the half stencil (each pair visited once, for symmetric
    evaluation), which must give the same set without duplicates."""
    fn = _engine.neighbour_pairs_2d if points.shape[1] == 2 else _engine.neighbour_pairs_3d
    i, j = fn(np.ascontiguousarray(points), np.asarray(lower, float), np.asarray(upper, float), list(periodic),
              float(support), half)
    i, j = np.asarray(i), np.asarray(j)
    assert i.shape == j.shape and i.ndim == 1
    assert np.all(i < j), "pairs must be reported with i < j"
    assert np.all((i >= 0) & (j < len(points)))
    pairs = set(zip(i.tolist(), j.tolist()))
    assert len(pairs) == len(i), "a pair was reported more than once"
    return pairs


def check_same(points: np.ndarray, lower, upper, periodic, support: float, min_pairs: int) -> None:
    lo, up = np.asarray(lower, float), np.asarray(upper, float)
    assert np.all((points >= lo) & (points < up)), "test set-up: points must lie in [lower, upper)"
    expected, ambiguous = brute_pairs(points, lo, up, periodic, support)
    assert len(expected) >= min_pairs, "test set-up: too few pairs to be a meaningful comparison"
    for half in (False, True):
        got = engine_pairs(points, lo, up, periodic, support, half)
        missing, extra = expected - got - ambiguous, got - expected - ambiguous
        assert not missing and not extra, (f"half={half}: {len(missing)} pairs missing (e.g. {sorted(missing)[:5]}), "
                                           f"{len(extra)} spurious (e.g. {sorted(extra)[:5]})")


def periodic_cases(dim: int) -> list[tuple[bool, ...]]:
    """None periodic, each single axis periodic, all periodic."""
    single = [tuple(a == k for a in range(dim)) for k in range(dim)]
    return [(False,) * dim, *single, (True,) * dim]


def case_ids(dim: int) -> list[str]:
    return ["".join("P" if p else "-" for p in c) for c in periodic_cases(dim)]


# Non-integer numbers of cells per axis: support 0.137 gives 7.30, 5.62 and 6.79 supports.
NONINT = {2: ((-0.3, 0.1), (0.7, 0.87)), 3: ((-0.3, 0.1, 2.0), (0.7, 0.87, 2.93))}
NONINT_SUPPORT = 0.137
# Integer numbers of cells, all binary-exact so the cell edge equals the support exactly.
INTEGER = {2: ((0.0, -1.0), (1.0, -0.25)), 3: ((0.0, -1.0, 0.5), (1.0, -0.25, 1.0))}
INTEGER_SUPPORT = 0.125


def uniform_points(rng: np.random.Generator, n: int, lower, upper) -> np.ndarray:
    lo, up = np.asarray(lower, float), np.asarray(upper, float)
    return lo + (up - lo) * rng.random((n, lo.size))


def face_points(rng: np.random.Generator, n: int, lower, upper, support: float) -> np.ndarray:
    """Points with one or more coordinates exactly on a cell face (as the engine lays the cells out:
    floor(extent/support) cells per axis), one ulp below a face, or on the domain faces."""
    lo, up = np.asarray(lower, float), np.asarray(upper, float)
    dim = lo.size
    cells = np.maximum(1, np.floor((up - lo) / support)).astype(int)
    pts = uniform_points(rng, n, lo, up)
    for p in pts:
        for a in range(dim):
            if rng.random() < 0.6:
                k = rng.integers(0, cells[a] + 1)
                x = lo[a] + k * (up[a] - lo[a]) / cells[a]
                if rng.random() < 0.3:
                    x = np.nextafter(x, -np.inf)
                p[a] = min(max(x, lo[a]), np.nextafter(up[a], -np.inf))
    # corners and faces of the domain, including the last representable coordinate below upper
    top = np.nextafter(up, -np.inf)
    corners = np.array([[(lo if c else top)[a] for a, c in enumerate(bits)]
                        for bits in itertools.product((True, False), repeat=dim)])
    return np.concatenate([pts, corners])


def clustered_points(rng: np.random.Generator, lower, upper, periodic, support: float) -> np.ndarray:
    """Dense Gaussian clusters (some straddling the domain faces) plus exact duplicates."""
    lo, up = np.asarray(lower, float), np.asarray(upper, float)
    dim = lo.size
    centres = np.concatenate([uniform_points(rng, 5, lo, up), lo[None, :] + 0.05 * support,
                              up[None, :] - 0.05 * support])
    pts = np.concatenate([c + rng.normal(0.0, 0.4 * support, (60, dim)) for c in centres])
    for a in range(dim):
        if periodic[a]:
            pts[:, a] = lo[a] + np.mod(pts[:, a] - lo[a], up[a] - lo[a])
            pts[:, a] = np.where(pts[:, a] >= up[a], lo[a], pts[:, a])  # mod can round up to the extent
        else:
            pts[:, a] = np.clip(pts[:, a], lo[a], np.nextafter(up[a], -np.inf))
    duplicates = pts[rng.choice(len(pts), 20, replace=False)]
    return np.concatenate([pts, duplicates, uniform_points(rng, 100, lo, up)])


@pytest.mark.parametrize("dim,periodic", [(d, p) for d in (2, 3) for p in periodic_cases(d)],
                         ids=[f"{d}d-{i}" for d in (2, 3) for i in case_ids(d)])
def test_uniform_random_non_integer_cells(dim: int, periodic: tuple[bool, ...]) -> None:
    rng = np.random.default_rng(100 + dim + 10 * sum(periodic) + int("".join(str(int(p)) for p in periodic), 2))
    lower, upper = NONINT[dim]
    n = 900 if dim == 2 else 1500
    check_same(uniform_points(rng, n, lower, upper), lower, upper, periodic, NONINT_SUPPORT, min_pairs=3 * n)


@pytest.mark.parametrize("dim,periodic", [(d, p) for d in (2, 3) for p in periodic_cases(d)],
                         ids=[f"{d}d-{i}" for d in (2, 3) for i in case_ids(d)])
def test_integer_cells_and_points_on_cell_faces(dim: int, periodic: tuple[bool, ...]) -> None:
    """Cell edge == support exactly, many points on (or one ulp below) cell and domain faces."""
    rng = np.random.default_rng(200 + dim + int("".join(str(int(p)) for p in periodic), 2))
    lower, upper = INTEGER[dim]
    n = 600 if dim == 2 else 1000
    pts = face_points(rng, n, lower, upper, INTEGER_SUPPORT)
    check_same(pts, lower, upper, periodic, INTEGER_SUPPORT, min_pairs=n)


@pytest.mark.parametrize("dim,periodic", [(d, p) for d in (2, 3) for p in periodic_cases(d)],
                         ids=[f"{d}d-{i}" for d in (2, 3) for i in case_ids(d)])
def test_non_integer_cells_and_points_on_cell_faces(dim: int, periodic: tuple[bool, ...]) -> None:
    rng = np.random.default_rng(300 + dim + int("".join(str(int(p)) for p in periodic), 2))
    lower, upper = NONINT[dim]
    n = 600 if dim == 2 else 1000
    pts = face_points(rng, n, lower, upper, NONINT_SUPPORT)
    check_same(pts, lower, upper, periodic, NONINT_SUPPORT, min_pairs=n)


@pytest.mark.parametrize("dim,periodic", [(d, p) for d in (2, 3) for p in periodic_cases(d)],
                         ids=[f"{d}d-{i}" for d in (2, 3) for i in case_ids(d)])
def test_clustered_points_with_duplicates(dim: int, periodic: tuple[bool, ...]) -> None:
    """Clusters make some cells hold ~100 points and most hold none; duplicates (r = 0) pair up."""
    rng = np.random.default_rng(400 + dim + int("".join(str(int(p)) for p in periodic), 2))
    lower, upper = NONINT[dim]
    pts = clustered_points(rng, lower, upper, periodic, NONINT_SUPPORT)
    check_same(pts, lower, upper, periodic, NONINT_SUPPORT, min_pairs=10 * len(pts))
    got = engine_pairs(pts, np.asarray(lower, float), np.asarray(upper, float), periodic, NONINT_SUPPORT)
    n0 = len(pts) - 120  # duplicates are rows n0 .. n0 + 19 (copies of earlier rows)
    for k in range(20):
        twin = int(np.flatnonzero(np.all(pts[:n0] == pts[n0 + k], axis=1))[0])
        assert (twin, n0 + k) in got


@pytest.mark.parametrize("dim", [2, 3])
def test_periodic_axis_of_exactly_three_supports(dim: int) -> None:
    """The shortest allowed periodic axis (3 cells): every image is visited once."""
    rng = np.random.default_rng(500 + dim)
    s = 0.125
    lower = np.zeros(dim)
    upper = np.array([3 * s, 0.61, 0.47][:dim])  # axis 0: 3 supports exactly; the others non-integer
    for periodic in [(True,) * dim, (True,) + (False,) * (dim - 1)]:
        pts = uniform_points(rng, 400 if dim == 2 else 700, lower, upper)
        check_same(pts, lower, upper, periodic, s, min_pairs=len(pts))


@pytest.mark.parametrize("dim", [2, 3])
def test_axis_shorter_than_one_support(dim: int) -> None:
    """A non-periodic axis shorter than the support has one (wide) cell; all pairs along it count."""
    rng = np.random.default_rng(600 + dim)
    s = 0.2
    lower = np.zeros(dim)
    upper = np.array([1.3, 0.07, 0.9][:dim])
    periodic = (True,) + (False,) * (dim - 1)
    pts = uniform_points(rng, 300 if dim == 2 else 600, lower, upper)
    check_same(pts, lower, upper, periodic, s, min_pairs=len(pts))


def test_pairs_across_the_periodic_face_use_the_minimum_image() -> None:
    """Two points 0.02 apart through the x = 0 / x = L face are neighbours only when x is periodic."""
    pts = np.array([[0.01, 0.5], [0.99, 0.5], [0.5, 0.5]])
    lo, up = np.zeros(2), np.ones(2)
    assert engine_pairs(pts, lo, up, (True, False), 0.1) == {(0, 1)}
    assert engine_pairs(pts, lo, up, (False, False), 0.1) == set()
    assert engine_pairs(pts, lo, up, (False, True), 0.1) == set()


def test_no_points() -> None:
    i, j = _engine.neighbour_pairs_3d(np.empty((0, 3)), np.zeros(3), np.ones(3), [True, True, True], 0.2)
    assert len(i) == 0 and len(j) == 0


@pytest.mark.parametrize("dim,axis", [(2, 0), (2, 1), (3, 0), (3, 1), (3, 2)])
def test_short_periodic_axis_raises(dim: int, axis: int) -> None:
    s = 0.125
    pts = np.full((4, dim), 0.1)
    fn = _engine.neighbour_pairs_2d if dim == 2 else _engine.neighbour_pairs_3d
    for length in (2.99 * s, 2.0 * s, 0.5 * s):
        upper = np.ones(dim)
        upper[axis] = length
        periodic = [a == axis for a in range(dim)]
        with pytest.raises(ValueError, match=f"periodic axis {axis}"):
            fn(pts, np.zeros(dim), upper, periodic, s)
        # the same axis, non-periodic, is fine
        fn(pts, np.zeros(dim), upper, [False] * dim, s)


@pytest.mark.parametrize("bad", ["support", "extent", "shape"])
def test_bad_arguments_raise(bad: str) -> None:
    pts, lo, up, support = np.full((3, 2), 0.5), np.zeros(2), np.ones(2), 0.2
    if bad == "support":
        for s in (0.0, -0.1, float("nan")):
            with pytest.raises(ValueError, match="support"):
                _engine.neighbour_pairs_2d(pts, lo, up, [False, False], s)
    elif bad == "extent":
        with pytest.raises(ValueError, match="upper bound"):
            _engine.neighbour_pairs_2d(pts, lo, np.array([1.0, 0.0]), [False, False], support)
    else:
        with pytest.raises(ValueError, match="points"):
            _engine.neighbour_pairs_2d(np.full((3, 3), 0.5), lo, up, [False, False], support)


def test_pair_one_ulp_inside_support_across_two_faces() -> None:
    support, cells, lower = 0.5178889191838757, 15, -4.784525053826433
    upper = 2.9838087339317028  # extent / support == 15.0, so the cell edge is the support
    xi = lower + 13 * (upper - lower) / cells  # on face 13; computed coordinate 12.999999999999998
    xj = np.nextafter(lower + 15 * (upper - lower) / cells, -np.inf)  # coordinate rounds to 14.0
    # This configuration once lost a pair when the cell edge equalled the support; the grid now
    # keeps the edge a relative 1e-9 above it. Probe the faces around it both ways.
    for shift in (0.0, -1e-12, 1e-12):
        a, b = xi + shift, xj + shift
        pts = np.array([[a, 0.5], [b, 0.5]])
        expected = {(0, 1)} if (b - a) ** 2 < support**2 else set()
        assert engine_pairs(pts, (lower, 0.0), (upper, 1.0), (False, False), support) == expected


def check_colouring(points: np.ndarray, lower, upper, periodic, support: float) -> int:
    """The half stencil's coloured tiles (what the half-pair interaction pass runs in parallel):
    every point is walked once, walking the colours visits every pair once, and within one colour
    no two tiles write to the same cell (a point writes to its own cell and its neighbours').
    Returns the number of colours."""
    fn = _engine.half_stencil_colouring_2d if points.shape[1] == 2 else _engine.half_stencil_colouring_3d
    out = fn(np.ascontiguousarray(points), np.asarray(lower, float), np.asarray(upper, float), list(periodic),
             float(support))
    assert sorted(np.asarray(out["point"]).tolist()) == list(range(len(points))), "every point walked exactly once"
    half = engine_pairs(points, lower, upper, periodic, support, half=True)  # checked against brute force above
    colour, tile, cell = (np.asarray(out[k]) for k in ("write_colour", "write_tile", "write_cell"))
    assert len(colour) == len(half) + len(points), "walking the colours must visit every pair once"
    for q in range(out["colour_count"]):
        writers: dict[int, set[int]] = {}
        for t, c in zip(tile[colour == q].tolist(), cell[colour == q].tolist()):
            writers.setdefault(c, set()).add(t)
        shared = {c: w for c, w in writers.items() if len(w) > 1}
        assert not shared, f"colour {q}: cells written from several tiles of the colour, e.g. {list(shared.items())[:3]}"
    return int(out["colour_count"])


@pytest.mark.parametrize("dim,periodic", [(d, p) for d in (2, 3) for p in periodic_cases(d)],
                         ids=[f"{d}d-{i}" for d in (2, 3) for i in case_ids(d)])
def test_half_stencil_colours_write_to_disjoint_cells(dim: int, periodic: tuple[bool, ...]) -> None:
    """Non-integer cell counts (7, 5 and 6 cells): tiles of 4 cells in 2-D give one tile per axis,
    of 2 cells in 3-D odd numbers of tiles (3, 2, 3), made even on a periodic axis, where the last
    tile wraps onto the first (one tile more, or one fewer where tiles would get too short). The
    clustered points leave many tiles empty."""
    rng = np.random.default_rng(700 + dim + int("".join(str(int(p)) for p in periodic), 2))
    lower, upper = NONINT[dim]
    pts = np.concatenate([uniform_points(rng, 900 if dim == 2 else 1500, lower, upper),
                          clustered_points(rng, lower, upper, periodic, NONINT_SUPPORT)])
    check_colouring(pts, lower, upper, periodic, NONINT_SUPPORT)


@pytest.mark.parametrize("dim,periodic", [(d, p) for d in (2, 3) for p in periodic_cases(d)],
                         ids=[f"{d}d-{i}" for d in (2, 3) for i in case_ids(d)])
def test_half_stencil_colours_with_many_tiles(dim: int, periodic: tuple[bool, ...]) -> None:
    """A smaller support: 2-D 30 x 23 cells (7 x 5 tiles of unequal length, made 8 or 6 on periodic
    axes), 3-D 14 x 10 x 13 cells (7 x 5 x 6 tiles, likewise)."""
    rng = np.random.default_rng(900 + dim + int("".join(str(int(p)) for p in periodic), 2))
    lower, upper = NONINT[dim]
    support = 0.0333 if dim == 2 else 0.0701
    pts = uniform_points(rng, 3000 if dim == 2 else 6000, lower, upper)
    colours = check_colouring(pts, lower, upper, periodic, support)
    assert colours >= 2 ** dim


@pytest.mark.parametrize("dim", [2, 3])
def test_half_stencil_colours_on_the_shortest_periodic_axes(dim: int) -> None:
    """Three cells on every periodic axis: the slowest axis' period 2 leaves one wrapping cell."""
    rng = np.random.default_rng(800 + dim)
    s = 0.125
    lower, upper = np.zeros(dim), np.full(dim, 3 * s)
    check_colouring(uniform_points(rng, 300 if dim == 2 else 600, lower, upper), lower, upper, (True,) * dim, s)


@pytest.mark.parametrize("dim", [2, 3])
def test_small_periodic_box_shares_every_colour_between_tiles(dim: int) -> None:
    """15 cells per periodic axis: 3 tiles of 4-5 cells would need a third colour per axis and leave
    one tile per colour (no work to share between threads); the tile count is made even instead,
    so every colour has several tiles."""
    rng = np.random.default_rng(1000 + dim)
    s = 1.0 / 15.5
    lower, upper = np.zeros(dim), np.ones(dim)
    pts = uniform_points(rng, 2000 if dim == 2 else 6000, lower, upper)
    assert check_colouring(pts, lower, upper, (True,) * dim, s) == 2 ** dim
    fn = _engine.half_stencil_colouring_2d if dim == 2 else _engine.half_stencil_colouring_3d
    tiles_per_colour = np.bincount(np.asarray(fn(pts, lower, upper, [True] * dim, s)["tile_colour"]))
    assert tiles_per_colour.min() >= 2 ** (dim - 1)


@pytest.mark.parametrize("periodic", [(False, False), (True, False), (True, True)], ids=["closed", "x", "xy"])
def test_half_stencil_colours_with_long_tiles_along_x(periodic: tuple[bool, ...]) -> None:
    """A wide 2-D box, about 290 x 20 cells: tiles run up to 16 cells along x (a tile's rows are
    contiguous storage) on an axis of at least 8 such tiles, 4 cells along y; the colouring still
    writes to disjoint cells, and there are far fewer tiles than with 4-cell rows (72 x 5)."""
    rng = np.random.default_rng(1100 + int("".join(str(int(p)) for p in periodic), 2))
    lower, upper, support = np.zeros(2), np.array([4.0, 0.3]), 0.0125
    pts = uniform_points(rng, 8000, lower, upper)
    assert check_colouring(pts, lower, upper, periodic, support) == 4
    tiles = len(np.asarray(_engine.half_stencil_colouring_2d(pts, lower, upper, list(periodic), support)["tile_colour"]))
    assert 16 * 4 <= tiles <= 20 * 6, f"{tiles} tiles: expected about 18 along x by 5 along y"
