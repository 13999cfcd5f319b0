"""Fourier analysis of the fluid force on a harmonically oscillating lamina (thesis Sec. 4.3.3-4.3.4).

The lamina moves as z(t) = A sin(w t), w = 2 pi f (Eq. 4.1), with KC = 2 pi A / B (Eq. 4.3).
``force`` is always the fluid force per unit length ON the plate, along +z (the axis of z).

Window convention: ``cycles=(3, 4)`` means "the third and fourth oscillation periods", i.e. the
half-open window t/T in [cycles[0] - 1, cycles[1]) = [2, 4), T = 1/f, with t = 0 where z = 0 and
z' > 0. Time samples need not be uniform.

Sign convention (thesis, i.e. exp(+i w t), the complex conjugate of Sader 1998): see
:func:`hydrodynamic_function`; Re Theta > 0 is added mass, Im Theta < 0 is damping, and small-KC
results approach :func:`sphlab.sader.sader_gamma`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["MIN_SAMPLES_PER_HARMONIC", "force_scale", "fourier_fit", "hydrodynamic_function",
           "theta_from_force", "synthetic_force"]

MIN_SAMPLES_PER_HARMONIC = 4  #: samples required per harmonic per period in the fit window


def _positive(name: str, value: float) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(out) or out <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return out


def force_scale(rho: float, frequency: float, B: float, KC: float) -> float:
    """rho f^2 B^3 KC^2, the force scale of Eq. 4.7 (N/m for a force per unit length)."""
    return (_positive("rho", rho) * _positive("frequency", frequency) ** 2
            * _positive("B", B) ** 3 * _positive("KC", KC) ** 2)


def fourier_fit(t: ArrayLike, force: ArrayLike, frequency: float, rho: float, B: float, KC: float,
                cycles: tuple[int, int] = (3, 4), harmonics: int = 5) -> dict[str, Any]:
    """Least-squares Fourier series of the normalised force, thesis Eq. 4.7:

        F(t) / (rho f^2 B^3 KC^2) = A0 + sum_{n=1..N} [A_n cos(2 pi n f t) + B_n sin(2 pi n f t)]

    solved with ``numpy.linalg.lstsq`` over t/T in [cycles[0] - 1, cycles[1]) (module docstring).

    Returns a dict: ``A`` (array, A[n] = A_n, n = 0..N), ``B`` (array, B[n] = B_n, with B[0] = 0 by
    definition so indices match), ``residual_rms`` (RMS of the fit residual divided by the RMS of
    the normalised force in the window), ``window`` (t_start, t_end) in s, ``window_periods``
    (t/T bounds), ``n_samples``, ``harmonics``, ``scale`` (rho f^2 B^3 KC^2).

    Raises:
        ValueError: naming the argument, for bad shapes/values, a window outside ``t``, or fewer
            than 4 samples per harmonic per period in the window.
    """
    t_arr = np.asarray(t, dtype=float)
    f_arr = np.asarray(force, dtype=float)
    if t_arr.ndim != 1:
        raise ValueError(f"t must be one-dimensional, got shape {t_arr.shape}")
    if f_arr.shape != t_arr.shape:
        raise ValueError(f"force must have the shape of t {t_arr.shape}, got {f_arr.shape}")
    if not (np.all(np.isfinite(t_arr)) and np.all(np.isfinite(f_arr))):
        raise ValueError("t and force must be finite")
    if t_arr.size > 1 and np.any(np.diff(t_arr) <= 0):
        raise ValueError("t must be strictly increasing")
    scale = force_scale(rho, frequency, B, KC)
    freq = float(frequency)
    if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)) or harmonics < 1:
        raise ValueError(f"harmonics must be an integer >= 1, got {harmonics!r}")
    try:
        first, last = (int(c) for c in cycles)
    except (TypeError, ValueError):
        raise ValueError(f"cycles must be a pair of integers, got {cycles!r}") from None
    if (first, last) != tuple(cycles) or not 1 <= first <= last:
        raise ValueError(f"cycles must be integers with 1 <= cycles[0] <= cycles[1], got {cycles!r}")
    period = 1.0 / freq
    t0, t1 = (first - 1) * period, last * period
    if t_arr.size < 2:
        raise ValueError(f"t has {t_arr.size} sample(s); the window needs at least two")
    dt = float(np.median(np.diff(t_arr)))
    if t_arr[0] > t0 + dt or t_arr[-1] < t1 - 2 * dt:
        raise ValueError(f"cycles {cycles!r}: window t in [{t0:g}, {t1:g}) s lies outside "
                         f"t = [{t_arr[0]:g}, {t_arr[-1]:g}] s (frequency {freq:g} Hz)")
    inside = (t_arr >= t0 - 1e-9 * period) & (t_arr < t1 - 1e-9 * period)
    n = int(inside.sum())
    needed = MIN_SAMPLES_PER_HARMONIC * harmonics * (last - first + 1)
    if n < needed:
        raise ValueError(f"t: only {n} samples in the window t/T in [{first - 1}, {last}); "
                         f"{harmonics} harmonics need >= {needed} "
                         f"({MIN_SAMPLES_PER_HARMONIC} per harmonic per period)")
    tw, y = t_arr[inside], f_arr[inside] / scale
    phase = 2 * math.pi * freq * np.outer(tw, np.arange(1, harmonics + 1))
    design = np.column_stack([np.ones_like(tw), np.cos(phase), np.sin(phase)])
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ coef
    y_rms = float(np.sqrt(np.mean(y ** 2)))
    return {
        "A": coef[: harmonics + 1].copy(),
        "B": np.concatenate([[0.0], coef[harmonics + 1:]]),
        "residual_rms": float(np.sqrt(np.mean(resid ** 2))) / y_rms if y_rms > 0 else math.nan,
        "window": (t0, t1), "window_periods": (float(first - 1), float(last)),
        "n_samples": n, "harmonics": int(harmonics), "scale": scale,
    }


def hydrodynamic_function(A1: float, B1: float, KC: float) -> complex:
    """Theta = (2 / pi^2) KC (B1 + i A1), thesis Eq. 4.9 (Eq. 4.5 combined with Eq. 4.8).

    Derivation and sign. Take phasors relative to the displacement, x(t) = Im[X e^{i w t}], so
    z = A sin(w t) has Z = A (real) and d/dt -> i w (the exp(+i w t) convention, complex conjugate
    of Sader's exp(-i w t)). The first harmonic F1(t) = s (A1 cos + B1 sin)(w t), s = rho f^2 B^3
    KC^2, then has phasor F = s (B1 + i A1) (Eq. 4.8). Writing F = (pi/4) rho w^2 B^2 Theta Z
    (Sader's form, which is Eq. 4.5 with A = KC B / (2 pi)) gives Eq. 4.9. In time,

        F1(t) = (pi/4) rho B^2 w^2 A [Re Theta sin(w t) + Im Theta cos(w t)].

    An added mass m_a pushes -m_a z'' = +m_a w^2 A sin(w t): in phase with sin, B1 > 0,
    Re Theta = m_a / ((pi/4) rho B^2) > 0. A damper c pushes -c z' = -c w A cos(w t): A1 < 0,
    Im Theta = -c / ((pi/4) rho B^2 w) < 0. So with ``force`` the fluid force on the plate along
    +z, small-KC results approach the thesis' Gamma = conj(Sader's Gamma) (Re ~ 1.18,
    Im ~ -0.156 at beta = 244). A force measured along -z (or the plate's force on the fluid)
    flips both signs.
    """
    kc = _positive("KC", KC)
    return complex(2.0 / math.pi ** 2 * kc * complex(float(B1), float(A1)))


def theta_from_force(t: ArrayLike, force: ArrayLike, frequency: float, rho: float, B: float,
                     KC: float, cycles: tuple[int, int] = (3, 4), harmonics: int = 5) -> dict[str, Any]:
    """:func:`fourier_fit` followed by :func:`hydrodynamic_function` of its first harmonic.

    Returns the fit dict with ``theta`` (complex, thesis convention) added.
    """
    fit = fourier_fit(t, force, frequency, rho, B, KC, cycles=cycles, harmonics=harmonics)
    fit["theta"] = hydrodynamic_function(fit["A"][1], fit["B"][1], KC)
    return fit


def synthetic_force(t: ArrayLike, frequency: float, rho: float, B: float, KC: float, theta: complex,
                    higher: dict[int, complex] | None = None, mean: float = 0.0) -> np.ndarray:
    """Force of a lamina with hydrodynamic function ``theta`` (Eq. 4.5 back in time, see
    :func:`hydrodynamic_function`), plus optional harmonics ``higher = {n: A_n + i B_n}``
    and a mean ``mean`` given in the normalised units of Eq. 4.7. For tests and demonstrations.
    """
    t_arr = np.asarray(t, dtype=float)
    w = 2 * math.pi * _positive("frequency", frequency)
    amplitude = _positive("KC", KC) * _positive("B", B) / (2 * math.pi)
    th = complex(theta)
    out = math.pi / 4 * _positive("rho", rho) * B ** 2 * w ** 2 * amplitude * (
        th.real * np.sin(w * t_arr) + th.imag * np.cos(w * t_arr))
    scale = force_scale(rho, frequency, B, KC)
    for n, c in (higher or {}).items():
        out = out + scale * (complex(c).real * np.cos(n * w * t_arr) + complex(c).imag * np.sin(n * w * t_arr))
    return out + scale * mean
