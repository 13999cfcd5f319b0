"""Regression checks: a study's smoke-preset derived values against stored expected values.

``regression/<study>.json`` holds, per quantity, the expected value and the tolerances::

    {"study": "dambreak", "preset": "smoke",
     "values": {"impact_time": {"expected": 2.98, "rel_tolerance": 0.05, "abs_tolerance": 1e-09}, ...},
     "history": [{"updated_utc": ..., "why": ..., "git_commit": ..., "engine_version": ...}]}

The quantities of a run are every 0-d numeric data variable of the derived Dataset and each
comparison metric's ``ours`` (as ``comparison:<metric>``). A value passes when
``|got - expected| <= abs_tolerance + rel_tolerance * |expected|``; non-finite values are stored
as strings (``"nan"``, ``"inf"``) and must match exactly.

These tolerances are NOT physics claims: they only guard against unintended change of the
numbers (refactoring, compiler flags, thread counts). The physics claims are the ``compare``
tolerances against the literature, on the quick/paper presets, shown by ``sphlab report``.
Changing the stored values is deliberate: :func:`update` (``sphlab regress --update NAME --why``)
records why in ``history``.
"""

from __future__ import annotations

import datetime as _dt
import fnmatch
import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import xarray as xr

from sphlab import study

__all__ = ["Mismatch", "PRESET", "DEFAULT_REL_TOLERANCE", "DEFAULT_ABS_TOLERANCE", "regression_dir", "path",
           "run_smoke", "quantities", "load", "compare_values", "check", "format_diff", "update"]

PRESET = "smoke"
# Guards against unintended change only (see the module docstring), not a physics claim.
DEFAULT_REL_TOLERANCE = 0.05
DEFAULT_ABS_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Mismatch:
    """One regression quantity that failed: out of tolerance, missing from the run, or new.

    ``expected`` is None for a quantity the stored file lacks; ``got`` is None for one the run
    no longer produces.
    """

    study: str
    metric: str
    expected: float | None
    got: float | None
    rel_tolerance: float
    abs_tolerance: float
    problem: str

    @property
    def allowed(self) -> float:
        """The allowed |got - expected|."""
        scale = abs(self.expected) if self.expected is not None and math.isfinite(self.expected) else 0.0
        return self.abs_tolerance + self.rel_tolerance * scale


def regression_dir() -> Path:
    """``$SPHLAB_REGRESSION_DIR``, else ``regression/`` of the sphlab checkout containing the
    working directory (a parent with ``pyproject.toml``), else ``./regression``."""
    env = os.environ.get("SPHLAB_REGRESSION_DIR")
    if env:
        return Path(env)
    cwd = Path.cwd().resolve()
    for parent in (cwd, *cwd.parents):
        if (parent / "regression").is_dir() and (parent / "pyproject.toml").is_file():
            return parent / "regression"
    return cwd / "regression"


def path(name: str, directory: str | Path | None = None) -> Path:
    """The stored-values file of study ``name``."""
    return Path(directory if directory is not None else regression_dir()) / f"{name}.json"


def run_smoke(name: str, threads: int | None = None) -> dict[str, xr.Dataset]:
    """Run the study's smoke preset in a temporary directory (no figures, no progress bar)."""
    study.load(name)  # unknown study -> KeyError naming the available ones, before any work
    with tempfile.TemporaryDirectory(prefix=f"sphlab-regress-{name}-") as tmp:
        return study.run_study(name, PRESET, tmp, threads=threads, progress=False, make_figures=False)


def quantities(results: dict[str, xr.Dataset], skip: tuple[str, ...] = ()) -> dict[str, float]:
    """The regression quantities of one run (0-d numeric derived variables, comparison ``ours``
    as ``comparison:<metric>``), less the names matching a ``skip`` pattern (fnmatch: a study's
    ``REGRESSION_SKIP``, for wall-clock measurements and smoke-run quantities that round-off moves
    beyond any tolerance, which no stored value can pin)."""
    out: dict[str, float] = {}
    derived = results["derived"]
    for key, var in derived.data_vars.items():
        if var.ndim == 0 and var.dtype.kind in "biuf":
            out[str(key)] = float(var.values)
    comparison = results.get("comparison")
    if comparison is not None and "metric" in comparison.coords:
        for metric, ours in zip(comparison["metric"].values, comparison["ours"].values):
            out[f"comparison:{metric}"] = float(ours)
    return {k: v for k, v in out.items() if not any(fnmatch.fnmatchcase(k, pattern) for pattern in skip)}


def _skip(name: str) -> tuple[str, ...]:
    return tuple(getattr(study.load(name), "REGRESSION_SKIP", ()))


def _encode(value: float) -> float | str:
    return value if math.isfinite(value) else str(value)  # JSON has no NaN/inf


def _decode(value: Any) -> float:
    return float(value)


def load(name: str, directory: str | Path | None = None) -> dict[str, Any]:
    """The stored-values document of study ``name``; clear errors if unknown or not stored."""
    study.load(name)
    p = path(name, directory)
    if not p.is_file():
        raise FileNotFoundError(f"no stored regression values for {name!r} at {p}; create them with "
                                f"`sphlab regress --update {name} --why \"initial values\"`")
    doc = json.loads(p.read_text("utf-8"))
    if doc.get("study") != name or doc.get("preset") != PRESET:
        raise ValueError(f"{p} is for study {doc.get('study')!r}, preset {doc.get('preset')!r}; "
                         f"expected {name!r}, {PRESET!r}")
    return doc


def compare_values(name: str, stored: dict[str, dict[str, Any]], got: dict[str, float]) -> list[Mismatch]:
    """Mismatches between stored ``values`` entries and the quantities of a run, sorted by name."""
    out: list[Mismatch] = []
    for metric in sorted(set(stored) | set(got)):
        entry = stored.get(metric)
        if entry is None:
            out.append(Mismatch(name, metric, None, got[metric], DEFAULT_REL_TOLERANCE, DEFAULT_ABS_TOLERANCE,
                                "new quantity, not stored"))
            continue
        expected = _decode(entry["expected"])
        rel, tol = float(entry["rel_tolerance"]), float(entry["abs_tolerance"])
        if metric not in got:
            out.append(Mismatch(name, metric, expected, None, rel, tol, "missing from the run"))
            continue
        value = got[metric]
        if math.isfinite(expected) and math.isfinite(value):
            ok = abs(value - expected) <= tol + rel * abs(expected)
        else:  # nan matches nan, inf matches inf of the same sign
            ok = (math.isnan(expected) and math.isnan(value)) or expected == value
        if not ok:
            out.append(Mismatch(name, metric, expected, value, rel, tol, "out of tolerance"))
    return out


def check(name: str, results: dict[str, xr.Dataset] | None = None,
          directory: str | Path | None = None) -> list[Mismatch]:
    """Compare a smoke run of ``name`` (run now unless ``results`` is given) with the stored values."""
    doc = load(name, directory)
    if results is None:
        results = run_smoke(name)
    preset = results["derived"].attrs.get("preset", PRESET)
    if preset != PRESET:
        raise ValueError(f"regression values are for the {PRESET!r} preset, the results are {preset!r}")
    return compare_values(name, doc["values"], quantities(results, _skip(name)))


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.6g}"


def format_diff(mismatches: list[Mismatch]) -> str:
    """A readable table of mismatches: metric, expected, got, tolerance and the problem."""
    if not mismatches:
        return "no regression mismatches"
    header = ("metric", "expected", "got", "difference", "tolerance", "problem")
    rows = [header]
    for m in mismatches:
        diff = (_fmt(m.got - m.expected) if m.got is not None and m.expected is not None else "-")
        tol = f"±{m.allowed:.3g} (rel {m.rel_tolerance:g}, abs {m.abs_tolerance:g})"
        rows.append((m.metric, _fmt(m.expected), _fmt(m.got), diff, tol, m.problem))
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    names = sorted({m.study for m in mismatches})
    title = f"regression mismatches ({PRESET} preset) for {', '.join(names)}: {len(mismatches)}"
    hint = ("If the change is intended, update the stored values deliberately: "
            + "; ".join(f"sphlab regress --update {n} --why \"...\"" for n in names))
    return "\n".join([title, *lines, hint])


def _provenance(results: dict[str, xr.Dataset]) -> tuple[str, str]:
    """(git_commit, engine_version) of the run, from its attrs."""
    attrs: dict[str, Any] = {}
    for key in ("derived", "comparison", "raw"):  # raw last: it carries the full provenance
        if key in results:
            attrs.update(results[key].attrs)
    commit = attrs.get("git_commit")
    if commit is None:
        from sphlab.provenance import git_commit

        commit = git_commit()
    version = attrs.get("engine_version")
    if version is None:
        from sphlab import __version__

        version = __version__
    return str(commit), str(version)


def update(name: str, why: str, results: dict[str, xr.Dataset] | None = None,
           directory: str | Path | None = None) -> Path:
    """Store the quantities of a smoke run as the expected values, recording ``why``.

    Tolerances already stored for a quantity are kept (edit them in the file, deliberately);
    new quantities get the defaults; quantities the run no longer has are dropped. The file is
    written atomically (temp file + ``os.replace``). Returns its path.
    """
    if not isinstance(why, str) or not why.strip():
        raise ValueError("updating regression values needs a reason: why='...' (CLI: --why \"...\")")
    study.load(name)
    p = path(name, directory)
    old: dict[str, Any] = load(name, directory) if p.is_file() else {"history": [], "values": {}}
    if results is None:
        results = run_smoke(name)
    values = {}
    for metric, value in quantities(results, _skip(name)).items():
        prev = old["values"].get(metric, {})
        values[metric] = {"expected": _encode(value),
                          "rel_tolerance": float(prev.get("rel_tolerance", DEFAULT_REL_TOLERANCE)),
                          "abs_tolerance": float(prev.get("abs_tolerance", DEFAULT_ABS_TOLERANCE))}
    commit, version = _provenance(results)
    entry = {"updated_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
             "why": why.strip(), "git_commit": commit, "engine_version": version}
    doc = {"study": name, "preset": PRESET,
           "note": "Tolerances guard against unintended change of the smoke-preset numbers; they are not "
                   "physics claims (those are the compare tolerances, see sphlab report).",
           "values": values, "history": [*old.get("history", []), entry]}
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(doc, fh, indent=2)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p
