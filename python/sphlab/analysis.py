"""Analysis of run results: pure functions on arrays, no plotting, each unit-tested."""

from __future__ import annotations

import numpy as np


def wet_front(x: np.ndarray, fraction: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """Front position along a probe line: the largest x, interpolated linearly, where the fluid
    fraction (kernel sum) still reaches ``threshold`` in the first wet stretch of the line (the
    one that starts nearest x[0]; spray ahead of it is ignored).

    ``fraction`` has shape (time, point) with points ordered by increasing ``x``; returns one
    position per time (NaN when the line is dry).
    """
    x = np.asarray(x, float)
    f = np.nan_to_num(np.asarray(fraction, float), nan=0.0)
    out = np.full(f.shape[0], np.nan)
    for k, row in enumerate(f):
        wet = row >= threshold
        if not wet.any():
            continue
        first = int(np.argmax(wet))
        dry_after = np.flatnonzero(~wet[first:])
        last = len(row) - 1 if dry_after.size == 0 else first + int(dry_after[0]) - 1
        if last == len(row) - 1:
            out[k] = x[-1]
            continue
        f0, f1 = row[last], row[last + 1]
        out[k] = x[last] + (x[last + 1] - x[last]) * (f0 - threshold) / (f0 - f1)
    return out


def first_crossing(t: np.ndarray, signal: np.ndarray, threshold: float) -> float:
    """First time the signal reaches ``threshold`` (linear interpolation); NaN if never."""
    t, s = np.asarray(t, float), np.asarray(signal, float)
    above = np.nan_to_num(s, nan=-np.inf) >= threshold
    if not above.any():
        return float("nan")
    k = int(np.argmax(above))
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (t[k] - t[k - 1]) * (threshold - s[k - 1]) / (s[k] - s[k - 1]))


def interpolate_on(x_ref: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """y(x) linearly interpolated at x_ref; NaN outside the range of x (no extrapolation)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    return np.interp(x_ref, x[ok], y[ok], left=np.nan, right=np.nan)


def mean_absolute_deviation(x_ref: np.ndarray, y_ref: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[float, int]:
    """Mean |y(x_ref) - y_ref| over the reference points inside the range of x, and their count."""
    ours = interpolate_on(x_ref, x, y)
    ok = np.isfinite(ours)
    if not ok.any():
        return float("nan"), 0
    return float(np.mean(np.abs(ours[ok] - np.asarray(y_ref, float)[ok]))), int(ok.sum())


def subwindow_spread(values: np.ndarray, parts: int = 4) -> float:
    """Half the spread (max - min) of the means of ``parts`` equal sub-windows: a simple
    uncertainty of a time average."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size < parts:
        return float("nan")
    means = [c.mean() for c in np.array_split(v, parts)]
    return 0.5 * float(max(means) - min(means))


def richardson(values: np.ndarray, spacings: np.ndarray, safety_factor: float = 1.25) -> dict[str, float]:
    """Observed order of convergence, Richardson-extrapolated value and grid-convergence index
    from three resolutions (Roache 1994; Celik et al. 2008, J. Fluids Eng. 130, 078001).

    ``spacings`` are the particle spacings (any order); ``values`` the matching results. Returns
    ``order`` p, ``extrapolated`` f_0, ``gci_fine`` (relative, of the finest value) and
    ``convergence`` ("monotonic", "oscillatory" or "divergent"). Non-uniform refinement ratios
    are handled with Celik's fixed-point iteration for p.
    """
    h = np.asarray(spacings, float)
    f = np.asarray(values, float)
    if h.size != 3 or f.size != 3:
        raise ValueError("richardson: needs exactly three resolutions")
    order = np.argsort(h)
    h1, h2, h3 = h[order]
    f1, f2, f3 = f[order]
    r21, r32 = h2 / h1, h3 / h2
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0 or e32 == 0:
        return {"order": float("nan"), "extrapolated": float(f1), "gci_fine": 0.0, "convergence": "exact"}
    ratio = e32 / e21
    kind = "monotonic" if ratio > 0 else "oscillatory"
    s = np.sign(ratio)
    p = abs(np.log(abs(ratio))) / np.log(r21)
    for _ in range(100):  # Celik et al. (2008), Eq. 3-4
        q = np.log((r21**p - s) / (r32**p - s))
        p_new = abs(np.log(abs(ratio)) + q) / np.log(r21)
        if abs(p_new - p) < 1e-12:
            break
        p = p_new
    if abs(ratio) < 1:  # differences grow with refinement
        kind = "divergent"
    extrapolated = (r21**p * f1 - f2) / (r21**p - 1)
    gci = safety_factor * abs(e21 / f1) / (r21**p - 1) if f1 != 0 else float("nan")
    return {"order": float(p), "extrapolated": float(extrapolated), "gci_fine": float(gci), "convergence": kind}
