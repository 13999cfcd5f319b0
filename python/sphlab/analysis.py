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
