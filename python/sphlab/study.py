"""The study protocol and the one driver that runs any study.

A study is a module in ``sphlab.studies`` (source: ``studies/<name>.py``) with:

- ``PRESETS``: ``{"smoke": {...}, "quick": {...}, "paper": {...}}`` parameter dicts; a preset
  may carry ``"too_large_for_this_machine": "reason"``, and then runs only when forced;
- ``REFERENCES``: reference dataset names in ``reference_data/<name>/``;
- ``build(params) -> Scene``; ``analyse(raw) -> Dataset``; ``compare(derived, reference) ->
  Dataset`` (see :func:`sphlab.compare.comparison_dataset`); ``figures(derived, comparison,
  outdir) -> list[Path]``.

Analysis never plots; figures never compute. The driver writes ``raw.nc``, ``derived.nc`` and
``comparison.nc`` (atomically) and the figures into ``OUT/<name>/``.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol

import xarray as xr

from sphlab import io, reference
from sphlab.run import run
from sphlab.scene import Scene


class Study(Protocol):
    PRESETS: dict[str, dict[str, Any]]
    REFERENCES: list[str]

    def build(self, params: dict[str, Any]) -> Scene: ...
    def analyse(self, raw: xr.Dataset) -> xr.Dataset: ...
    def compare(self, derived: xr.Dataset, reference: dict[str, xr.Dataset]) -> xr.Dataset: ...
    def figures(self, derived: xr.Dataset, comparison: xr.Dataset, outdir: Path) -> list[Path]: ...


def available() -> dict[str, list[str]]:
    """Study names and their presets."""
    import sphlab.studies as pkg

    out = {}
    for info in pkgutil.iter_modules(pkg.__path__):
        if not info.name.startswith("_"):
            out[info.name] = list(load(info.name).PRESETS)
    return out


def load(name: str) -> ModuleType:
    """Import the study module ``sphlab.studies.<name>``."""
    try:
        return importlib.import_module(f"sphlab.studies.{name}")
    except ModuleNotFoundError as err:
        if err.name == f"sphlab.studies.{name}":
            raise KeyError(f"unknown study {name!r}; available: {sorted(available())}") from None
        raise


def parameters(study: ModuleType, preset: str, overrides: dict[str, Any] | None = None,
               force: bool = False) -> dict[str, Any]:
    """The preset's parameters with overrides; refuses presets too large for this machine."""
    if preset not in study.PRESETS:
        raise KeyError(f"unknown preset {preset!r}; choose one of {list(study.PRESETS)}")
    params = dict(study.PRESETS[preset])
    known = set(getattr(study, "DEFAULTS", {})).union(*study.PRESETS.values(), {"preset"})
    unknown = sorted(set(overrides or {}) - known)
    if unknown:
        raise KeyError(f"unknown parameter(s) {unknown} for this study; known: {sorted(known)}")
    params.update({k: _as_type_of(known_value(study, k), v) for k, v in (overrides or {}).items()})
    params["preset"] = preset
    reason = params.get("too_large_for_this_machine")
    if reason and not force:
        raise RuntimeError(f"preset {preset!r} is too large for this machine: {reason}. "
                           "Run it on a bigger machine with force=True (CLI: --force).")
    return params


def known_value(study: ModuleType, name: str) -> Any:
    """The value a study gives ``name`` without overrides: its DEFAULTS, else the first preset
    that sets it (None if neither does)."""
    defaults = getattr(study, "DEFAULTS", {})
    if name in defaults:
        return defaults[name]
    return next((p[name] for p in study.PRESETS.values() if name in p), None)


def _as_type_of(known: Any, value: Any) -> Any:
    """An integer given where the study's value is a float becomes that float, so that
    ``--set speed=20`` or ``--axis speed=20,30`` is the same case (and sweep cache key) as the
    preset's 20.0; anything else passes unchanged."""
    if isinstance(known, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def sweep_axes(study: ModuleType, preset: str, overrides: dict[str, Any] | None = None) -> dict[str, list] | None:
    """The axes a preset sweeps: the study's ``sweep_axes(preset, params)`` if it defines one
    (the axes may depend on a parameter such as the case), else ``SWEEPS[preset]``."""
    if hasattr(study, "sweep_axes"):
        params = {**getattr(study, "DEFAULTS", {}), **study.PRESETS.get(preset, {}), **(overrides or {})}
        return study.sweep_axes(preset, params)
    return getattr(study, "SWEEPS", {}).get(preset)


def load_references(study: ModuleType, name: str) -> dict[str, xr.Dataset]:
    return {ref: reference.load(name, ref) for ref in study.REFERENCES}


def run_study(name: str, preset: str = "quick", out: str | Path = "results", threads: int | None = None,
              overrides: dict[str, Any] | None = None, progress: bool = True, force: bool = False,
              make_figures: bool = True, scheduler: str | None = None, checkpoint_every: float | None = None,
              resume_from: str | Path | None = None, adapt_threads: bool = True) -> dict[str, xr.Dataset]:
    """build -> run -> analyse -> compare -> figures; returns raw, derived and comparison.
    ``adapt_threads``: as :func:`sphlab.run.run`.

    A preset listed in the study's ``SWEEPS`` runs as a dask sweep over those axes instead
    (:func:`run_grid`), on ``scheduler`` if given.
    """
    study = load(name)
    axes = sweep_axes(study, preset, overrides)
    if axes:
        return run_grid(name, preset, out, axes, overrides, scheduler=scheduler, threads=threads,
                        progress=progress, force=force, make_figures=make_figures, adapt_threads=adapt_threads)
    params = parameters(study, preset, overrides, force)
    scene = study.build(params)
    scene.parameters = {**params, **scene.parameters}
    outdir = Path(out) / name
    meta = {"study": name, "preset": preset, "overrides": dict(overrides or {}), "threads": threads, "force": force,
            "adapt_threads": adapt_threads}
    raw = run(scene, threads=threads, progress=progress, checkpoint_every=checkpoint_every,
              checkpoint_path=outdir / "checkpoint.nc", resume_from=resume_from, checkpoint_meta=meta,
              adapt_threads=adapt_threads)
    io.write_dataset(raw, outdir / "raw.nc")
    if "snapshot_time" in raw.coords:
        io.export_snapshots_vtk(raw, outdir / "vtk")  # open vtk/particles.vtk.series in ParaView
    derived = study.analyse(raw)
    derived.attrs.update({k: raw.attrs[k] for k in ("wall_time_s", "particle_count", "steps",
                                                     "particle_steps_per_s", "threads", "git_commit")})
    derived.attrs["preset"] = preset
    io.write_dataset(derived, outdir / "derived.nc")
    comparison = study.compare(derived, load_references(study, name))
    comparison.attrs.update({k: raw.attrs[k] for k in ("wall_time_s", "particle_count", "steps",
                                                        "particle_steps_per_s", "threads", "git_commit")})
    comparison.attrs.update(study=name, preset=preset)
    io.write_dataset(comparison, outdir / "comparison.nc")
    if make_figures:
        study.figures(derived, comparison, outdir)
    return {"raw": raw, "derived": derived, "comparison": comparison}


def resume(directory: str | Path, progress: bool = True) -> dict[str, xr.Dataset]:
    """Continue the study whose checkpoint is ``directory/checkpoint.nc`` (written by
    ``run_study(..., checkpoint_every=T)``) and finish it as the uninterrupted run would."""
    from sphlab import checkpoint

    path = Path(directory) / "checkpoint.nc"
    meta = checkpoint.load(path).meta
    if not isinstance(meta.get("study"), str) or not isinstance(meta.get("preset"), str):
        raise checkpoint.CheckpointError(f"checkpoint {str(path)!r} does not name its study and preset; "
                                         "it was not written by run_study")
    return run_study(meta["study"], meta["preset"], Path(directory).parent, threads=meta.get("threads"),
                     overrides=meta.get("overrides"), progress=progress, force=bool(meta.get("force")),
                     resume_from=path, adapt_threads=bool(meta.get("adapt_threads", True)))


def run_grid(name: str, preset: str, out: str | Path, axes: dict[str, list], overrides: dict[str, Any] | None = None,
             scheduler: str | None = None, threads: int | None = None, progress: bool = True, force: bool = False,
             make_figures: bool = True, adapt_threads: bool = True) -> dict[str, xr.Dataset]:
    """Run the study over ``axes`` as one sweep, then its grid-level ``analyse_sweep`` ->
    ``compare_sweep`` -> ``figures_sweep``; the merged sweep is the "raw" result. ``threads``
    and ``adapt_threads`` apply to each case (:func:`sphlab.sweep.run_sweep`)."""
    from sphlab.sweep import Sweep, run_sweep

    study = load(name)
    merged = run_sweep(Sweep(name, preset, axes, dict(overrides or {})), out=out, scheduler=scheduler,
                       threads_per_case=threads, progress=progress, force=force, adapt_threads=adapt_threads)
    outdir = Path(out) / name
    derived = study.analyse_sweep(merged)
    derived.attrs.update(preset=preset, result_kind="sweep", wall_time_s=merged.attrs.get("wall_time_s", 0.0),
                         cases=merged.attrs.get("cases", 0))
    io.write_dataset(derived, outdir / "derived.nc")
    comparison = study.compare_sweep(derived, load_references(study, name))
    comparison.attrs.update(study=name, preset=preset, result_kind="sweep",
                            wall_time_s=merged.attrs.get("wall_time_s", 0.0), cases=merged.attrs.get("cases", 0))
    io.write_dataset(comparison, outdir / "comparison.nc")
    if make_figures:
        study.figures_sweep(derived, comparison, outdir)
    return {"raw": merged, "derived": derived, "comparison": comparison}


def redraw(name: str, source: str | Path) -> list[Path]:
    """Redraw a study's figures from saved results, without rerunning."""
    study = load(name)
    outdir = Path(source) / name
    derived = io.read_dataset(outdir / "derived.nc")
    comparison = io.read_dataset(outdir / "comparison.nc")
    try:
        if derived.attrs.get("result_kind") == "sweep":
            return study.figures_sweep(derived, comparison, outdir)
        return study.figures(derived, comparison, outdir)
    except (KeyError, ValueError) as err:
        raise io.ResultFileError(f"{outdir / 'derived.nc'} and comparison.nc are not results of study {name!r} "
                                 f"(missing or malformed {err}); re-run 'sphlab study {name}'") from err
