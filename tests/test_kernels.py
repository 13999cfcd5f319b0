"""Smoothing kernels: closed form, normalisation (Eq. 2.8), derivative, compact support.

Both kernels have support radius 2h. The tests compare the compiled kernels against closed forms
written out independently here, against quadrature and finite differences, and against lattice
sums (the discrete form of Eq. 2.8 that an SPH summation actually sees).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from sphlab import _engine

KERNELS = {"wendland": _engine.KernelType.wendland, "cubic_spline": _engine.KernelType.cubic_spline}
CASES = [(name, dim) for name in KERNELS for dim in (2, 3)]
IDS = [f"{name}-{dim}d" for name, dim in CASES]


def reference_kernel(name: str, dim: int, r: np.ndarray, h: float) -> np.ndarray:
    """W(r) written out from the literature, independent of the engine."""
    q = np.asarray(r, float) / h
    if name == "wendland":  # Eq. 2.13, Wendland C2
        sigma = 7.0 / (4.0 * math.pi * h**2) if dim == 2 else 21.0 / (16.0 * math.pi * h**3)
        return np.where(q < 2.0, sigma * (1.0 + 2.0 * q) * np.clip(1.0 - q / 2.0, 0.0, None) ** 4, 0.0)
    sigma = 10.0 / (7.0 * math.pi * h**2) if dim == 2 else 1.0 / (math.pi * h**3)  # Monaghan & Lattanzio 1985
    inner = 1.0 - 1.5 * q**2 + 0.75 * q**3
    outer = 0.25 * np.clip(2.0 - q, 0.0, None) ** 3
    return sigma * np.where(q < 1.0, inner, np.where(q < 2.0, outer, 0.0))


def w(name: str, dim: int, r, h: float) -> np.ndarray:
    return _engine.kernel_value(KERNELS[name], dim, np.atleast_1d(np.asarray(r, float)), h)


def dw(name: str, dim: int, r, h: float) -> np.ndarray:
    return _engine.kernel_derivative(KERNELS[name], dim, np.atleast_1d(np.asarray(r, float)), h)


@pytest.mark.parametrize("name,dim", CASES, ids=IDS)
def test_matches_closed_form(name: str, dim: int) -> None:
    """The engine's W equals the textbook formula (incl. sigma) to round-off, for several h."""
    for h in (0.013, 0.5, 1.0, 3.7):
        r = np.linspace(0.0, 2.5 * h, 2001)
        ref = reference_kernel(name, dim, r, h)
        np.testing.assert_allclose(w(name, dim, r, h), ref, rtol=1e-13, atol=1e-13 * ref.max())


@pytest.mark.parametrize("name,dim", CASES, ids=IDS)
def test_continuous_normalisation(name: str, dim: int) -> None:
    """Integral of W over R^D is 1 (Eq. 2.8): 2 pi int r W dr in 2-D, 4 pi int r^2 W dr in 3-D.

    Quadrature is split at r = h (the cubic spline's pieces join there) and run to 1e-13."""
    for h in (0.02, 1.0, 2.5):
        shell = (lambda r: 2.0 * math.pi * r) if dim == 2 else (lambda r: 4.0 * math.pi * r * r)
        f = lambda r: shell(r) * w(name, dim, r, h)[0]  # noqa: E731
        total = sum(integrate.quad(f, a, b, epsabs=1e-14, epsrel=1e-13, limit=200)[0]
                    for a, b in ((0.0, h), (h, 2.0 * h)))
        assert abs(total - 1.0) < 1e-8, (h, total)


def lattice_sum(name: str, dim: int, x0: np.ndarray, dx: float, h_over_dx: float) -> float:
    """sum_l W(x0 - x_l) dx^D over the cubic lattice x_l = dx * integers (the discrete Eq. 2.8)."""
    h = h_over_dx * dx
    reach = int(math.ceil(2.0 * h_over_dx)) + 2
    k = np.arange(-reach, reach + 1)
    grid = np.stack(np.meshgrid(*([k] * dim), indexing="ij"), axis=-1).reshape(-1, dim) * dx
    r = np.linalg.norm(grid - x0, axis=1)
    return float(w(name, dim, r, h).sum() * dx**dim)


def probe_points(dim: int) -> list[np.ndarray]:
    """On a lattice site, at a cell centre, on an edge centre, and at seeded random offsets."""
    rng = np.random.default_rng(2024 + dim)
    pts = [np.zeros(dim), np.full(dim, 0.5), np.r_[0.5, np.zeros(dim - 1)]]
    return pts + list(rng.uniform(0.0, 1.0, (8, dim)))


# Measured worst cases over probe_points at h/dx = 1.3 (sphlab 0.1.0): wendland 1.05e-2 (2-D)
# and 9.5e-3 (3-D), cubic spline 1.1e-3 (2-D) and 4.3e-3 (3-D). A 1e-3 bound at h/dx = 1.3 is
# not a property of these kernels (the Wendland C2 lattice error at h/dx = 1.3 is ~1 %), so the
# tight bound is asserted where it holds, at h/dx = 3, and h/dx = 1.3 gets 1.5e-2. A wrong
# normalisation constant (e.g. the 3-D sigma in 2-D, or a 15/7 pi instead of 10/7 pi) is off by
# 20 % or more and fails both.
LATTICE_TOLERANCE = {1.3: 1.5e-2, 1.5: 7.5e-3, 3.0: 1e-3}  # measured at 1.5: 5.1e-3 (wendland 2-D) at most


@pytest.mark.parametrize("h_over_dx", sorted(LATTICE_TOLERANCE))
@pytest.mark.parametrize("name,dim", CASES, ids=IDS)
def test_lattice_normalisation(name: str, dim: int, h_over_dx: float) -> None:
    tol = LATTICE_TOLERANCE[h_over_dx]
    dx = 0.01
    for x0 in probe_points(dim):
        s = lattice_sum(name, dim, x0 * dx, dx, h_over_dx)
        assert abs(s - 1.0) < tol, (x0, s)


@pytest.mark.parametrize("name,dim", CASES, ids=IDS)
def test_lattice_normalisation_is_scale_free(name: str, dim: int) -> None:
    """The lattice sum depends on h/dx only, not on dx (sigma scales as h^-D)."""
    x0 = np.array([0.3, 0.7, 0.1][:dim])
    sums = [lattice_sum(name, dim, x0 * dx, dx, 1.3) for dx in (1e-3, 0.01, 1.0, 7.0)]
    np.testing.assert_allclose(sums, sums[0], rtol=1e-12)


@pytest.mark.parametrize("name,dim", CASES, ids=IDS)
def test_derivative_matches_finite_differences(name: str, dim: int) -> None:
    """dW/dr against central differences, step 1e-5 h: |error| <= 1e-6 max|dW/dr|.

    (Relative to max|dW/dr| because dW/dr -> 0 at r = 0 and r = 2h; the O(eps^2) truncation
    error is ~1e-10 of the scale, so 1e-6 has a wide margin but catches any wrong factor.)"""
    h = 0.7
    eps = 1e-5 * h
    r = np.linspace(0.005 * h, 1.995 * h, 801)
    fd = (w(name, dim, r + eps, h) - w(name, dim, r - eps, h)) / (2.0 * eps)
    d = dw(name, dim, r, h)
    scale = np.abs(d).max()
    assert scale > 0.0
    np.testing.assert_allclose(d, fd, rtol=0.0, atol=1e-6 * scale)
    # and pointwise relative accuracy where the derivative is not near its zeros
    inner = (r > 0.1 * h) & (r < 1.8 * h)
    np.testing.assert_allclose(d[inner], fd[inner], rtol=1e-6)


@pytest.mark.parametrize("name,dim", CASES, ids=IDS)
def test_derivative_at_origin_is_zero(name: str, dim: int) -> None:
    assert dw(name, dim, 0.0, 1.0)[0] == 0.0
    assert w(name, dim, 0.0, 1.0)[0] == pytest.approx(reference_kernel(name, dim, np.zeros(1), 1.0)[0], rel=1e-14)


@pytest.mark.parametrize("name,dim", CASES, ids=IDS)
def test_compact_support(name: str, dim: int) -> None:
    """W = 0 and dW/dr = 0 for r >= 2h; W > 0 just inside.

    At r = 2h exactly the engine computes q = r (1/h), which can round to 2 - 1 ulp, so W(2h) may
    be a denormal-sized (1 - q/2)^3 or ^4 (seen: 7e-64 W(0) for h = 0.013) instead of 0; that is
    bounded by 1e-30 W(0). From 2h (1 + 4 eps) on, W and dW/dr must be exactly 0; dW/dr is 0
    at 2h itself (kernel_derivative cuts at r < 2h)."""
    for h in (0.013, 0.1, 0.7, 1.0, 4.0):
        w0 = w(name, dim, 0.0, h)[0]
        assert 0.0 <= w(name, dim, 2.0 * h, h)[0] <= 1e-30 * w0
        outside = np.array([2.0 * h * (1 + 4 * np.finfo(float).eps), 2.0 * h * (1 + 1e-9), 2.5 * h, 10.0 * h, 1e6 * h])
        assert np.all(w(name, dim, outside, h) == 0.0)
        assert np.all(dw(name, dim, np.r_[2.0 * h, outside], h) == 0.0)
        inside = np.array([0.0, 0.5 * h, h, 1.5 * h, 2.0 * h * (1 - 1e-6)])
        assert np.all(w(name, dim, inside, h) > 0.0)


@pytest.mark.parametrize("name,dim", CASES, ids=IDS)
def test_positive_and_decreasing(name: str, dim: int) -> None:
    """W > 0 and strictly decreasing on [0, 2h); dW/dr < 0 on (0, 2h)."""
    h = 1.0
    r = np.linspace(0.0, 2.0 * h, 4001)[:-1]
    values = w(name, dim, r, h)
    assert np.all(values > 0.0)
    assert np.all(np.diff(values) < 0.0)
    assert np.all(dw(name, dim, r[1:], h) < 0.0)


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("bad_h", [0.0, -1.0, -1e-12, float("nan")])
def test_bad_smoothing_length_raises(name: str, bad_h: float) -> None:
    r = np.linspace(0.0, 1.0, 5)
    with pytest.raises(ValueError, match="smoothing_length"):
        _engine.kernel_value(KERNELS[name], 2, r, bad_h)
    with pytest.raises(ValueError, match="smoothing_length"):
        _engine.kernel_derivative(KERNELS[name], 3, r, bad_h)


def test_infinite_smoothing_length_raises() -> None:
    r = np.linspace(0.0, 1.0, 5)
    try:
        _engine.kernel_value(KERNELS["wendland"], 2, r, float("inf"))
    except ValueError:
        return
    raise AssertionError("kernel_value accepted smoothing_length = inf")


@pytest.mark.parametrize("bad_dim", [0, 1, 4])
def test_bad_dimension_raises(bad_dim: int) -> None:
    with pytest.raises(ValueError, match="dim"):
        _engine.kernel_value(KERNELS["wendland"], bad_dim, np.ones(3), 1.0)
