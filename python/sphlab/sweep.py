"""Parameter sweeps of a study on dask.distributed, cached per case on disk.

A :class:`Sweep` is a study, a preset, fixed overrides and named parameter axes; each point of
the Cartesian product of the axes is one *case*, run as one task by :func:`run_case` (build ->
run -> analyse -> compare). Cases are cached in ``OUT/<study>/sweep/<key>/`` where the key hashes
the full case parameters and the engine version, so a rerun or a resumed sweep skips finished
cases. A failing case is recorded in its ``case.json`` and appears as NaN in the merged result,
``OUT/<study>/sweep.nc``, whose coordinates are the sweep axes.

With an external scheduler (e.g. dask-jobqueue on Slurm) ``OUT`` must be on a filesystem shared
by the workers and the client.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import itertools
import json
import math
import socket
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from sphlab import io
from sphlab import study as _study
from sphlab.provenance import git_commit, json_default
from sphlab.run import run

__all__ = ["Sweep", "run_case", "run_sweep", "engine_version"]

_SNAPSHOT_DIMS = ("snapshot_time", "particle")
# netCDF-C/HDF5 are not thread-safe: concurrent writes from threaded workers (processes=False)
# segfault, so this process serialises its netCDF I/O.
_NETCDF_LOCK = io.NETCDF_LOCK  # shared with sphlab.io (re-entrant)


def engine_version() -> str:
    """Version of the compiled engine (part of every cache key)."""
    from sphlab import _engine  # type: ignore[attr-defined]

    return str(_engine.__version__)


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=json_default)


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


@dataclass
class Sweep:
    """A study and preset swept over named parameter ``axes`` (``{name: [values]}``), with fixed
    ``overrides`` applied to every case; axis values win over overrides."""

    study: str
    preset: str
    axes: dict[str, list]
    overrides: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.axes = {name: list(values) for name, values in self.axes.items()}
        for name, values in self.axes.items():
            if not values or any(np.ndim(v) != 0 for v in values):
                raise ValueError(f"sweep axis {name!r}: give a non-empty list of scalars, not {values!r}")
            if len({_canonical(v) for v in values}) != len(values):
                raise ValueError(f"sweep axis {name!r} has repeated values: {values!r}")
        if not self.axes:
            raise ValueError("a sweep needs at least one axis")

    def cases(self) -> list[dict[str, Any]]:
        """The axis values of every case: the Cartesian product, last axis varying fastest."""
        names = list(self.axes)
        return [dict(zip(names, combo)) for combo in itertools.product(*self.axes.values())]

    def includes(self, case: dict[str, Any]) -> bool:
        """Whether a point of the product is one of the study's cases: a study whose grid is not a
        full product (e.g. the lamina's Table 4.1) defines ``in_sweep(preset, case) -> bool``; the
        points it leaves out are not run and appear with status "excluded" (NaN data)."""
        rule = getattr(_study.load(self.study), "in_sweep", None)
        return True if rule is None else bool(rule(self.preset, case))

    def parameters(self, case: dict[str, Any], force: bool = False) -> dict[str, Any]:
        """The full parameters of one case: preset, then overrides, then the case's axis values."""
        return _study.parameters(_study.load(self.study), self.preset, {**self.overrides, **case}, force)

    def case_key(self, params: dict[str, Any]) -> str:
        """16 hex chars of the sha256 of the study, the full case parameters (the study's
        DEFAULTS under them, so that changing a default reruns the cases it reaches) and the
        engine version. ``params`` may be a case's axis values or its full parameters (same key)."""
        defaults = getattr(_study.load(self.study), "DEFAULTS", {})
        full = {**defaults, **self.parameters(params, force=True)}
        payload = {"study": self.study, "parameters": full, "engine_version": engine_version()}
        return hashlib.sha256(_canonical(payload).encode()).hexdigest()[:16]


def _write_record(case_dir: Path, params: dict[str, Any], status: str, **extra: Any) -> None:
    """Write ``case_dir/case.json`` atomically (the marker of a finished case)."""
    rec = {"key": case_dir.name, "parameters": params, "status": status, "finished_utc": _now(),
           "engine_version": engine_version(), "git_commit": git_commit(), "hostname": socket.gethostname(), **extra}
    text = json.dumps(rec, indent=1, sort_keys=True, default=json_default)
    io._atomic_write(case_dir / "case.json", lambda tmp: tmp.write_text(text, "utf-8"))


def _failure(err: BaseException) -> dict[str, str]:
    tb = "".join(traceback.format_exception(type(err), err, err.__traceback__))
    return {"error_type": type(err).__name__, "error_message": str(err), "traceback": tb}


def run_case(study: str, preset: str, params: dict[str, Any], case_dir: str | Path,
             threads: int | None = None, adapt_threads: bool = True) -> Path:
    """Run one case and write ``derived.nc``, ``comparison.nc`` and, last, ``case.json`` into
    ``case_dir`` (all atomically); returns ``case_dir``. Particle snapshots are dropped from
    ``derived.nc``. Never raises for a failing case: ``case.json`` then has status ``"failed"``
    with the error type, message and traceback. ``threads``, ``adapt_threads``: as
    :func:`sphlab.run.run`."""
    case_dir = Path(case_dir)
    case_dir.mkdir(parents=True, exist_ok=True)
    (case_dir / "case.json").unlink(missing_ok=True)  # a case.json always describes its files
    started, t0, status, failure = _now(), time.perf_counter(), "done", {}
    try:
        mod = _study.load(study)
        scene = mod.build(params)
        scene.parameters = {**params, **scene.parameters}
        raw = run(scene, threads=threads, progress=False, adapt_threads=adapt_threads)
        derived = mod.analyse(raw)
        keep = {k: raw.attrs[k] for k in ("wall_time_s", "particle_count", "steps", "particle_steps_per_s",
                                          "threads", "adapt_threads", "thread_reductions", "reduced_thread_steps",
                                          "git_commit") if k in raw.attrs}
        derived.attrs.update(keep, preset=preset)
        comparison = mod.compare(derived, _study.load_references(mod, study))
        comparison.attrs.update(keep, study=study, preset=preset)
        derived = derived.drop_dims([d for d in _SNAPSHOT_DIMS if d in derived.dims])
        with _NETCDF_LOCK:
            io.write_dataset(derived, case_dir / "derived.nc")
            io.write_dataset(comparison, case_dir / "comparison.nc")
    except Exception as err:  # recorded, never raised: one bad case must not stop a sweep
        status, failure = "failed", _failure(err)
    _write_record(case_dir, params, status, study=study, preset=preset, started_utc=started, threads=threads,
                  wall_time_s=time.perf_counter() - t0, **failure)
    return case_dir


def _load_record(case_dir: Path) -> dict[str, Any] | None:
    """The case's ``case.json``, or None if missing or unreadable; a "done" record whose result
    files are missing counts as missing."""
    try:
        rec = json.loads((case_dir / "case.json").read_text("utf-8"))
    except (OSError, ValueError):
        return None
    if rec.get("status") == "done" and not all((case_dir / f).is_file() for f in ("derived.nc", "comparison.nc")):
        return None
    return rec


def _case_dataset(sweep: Sweep, case: dict[str, Any], case_dir: Path, rec: dict[str, Any]) -> xr.Dataset:
    """One case as a Dataset over length-1 sweep axes: derived 0-d variables, ``ours`` and
    ``passed`` over ``metric``, and ``status``, ``error``, ``case_key``, ``wall_time_s``."""
    error = {"done": "", "excluded": "not a case of the study's grid"}.get(
        rec["status"], f"{rec.get('error_type', '')}: {rec.get('error_message', '')}")
    ds = xr.Dataset({
        "status": ((), rec["status"], {"long_name": "case status (done/failed/excluded)"}),
        "error": ((), error, {"long_name": "error of a failed case"}),
        "case_key": ((), case_dir.name, {"long_name": "cache key: directory under sweep/"}),
        "wall_time_s": ((), float(rec.get("wall_time_s", math.nan)), {"units": "s", "long_name": "case wall time"}),
    })
    if rec["status"] == "done":
        with _NETCDF_LOCK:
            derived, comp = io.read_dataset(case_dir / "derived.nc"), io.read_dataset(case_dir / "comparison.nc")
        # 0-d results, plus the profiles/fields the study lists in SWEEP_FIELDS (same grid in every case).
        fields = [v for v in getattr(_study.load(sweep.study), "SWEEP_FIELDS", []) if v in derived]
        scalars = derived[[v for v in derived.data_vars if derived[v].ndim == 0] + fields].reset_coords(drop=True)
        compared = comp[["ours", "passed"]].assign(passed=comp["passed"].astype(float).assign_attrs(
            long_name="abs_error <= tolerance (1 yes, 0 no, NaN failed case)", units="1"))
        ds = xr.merge([ds, scalars, compared], combine_attrs="override")
    return ds.expand_dims({name: [case[name]] for name in sweep.axes})


def _nest(items: list[Any], shape: list[int]) -> Any:
    """Split a flat row-major list into nested lists of ``shape`` (for ``xr.combine_nested``)."""
    if not shape:
        return items[0]
    step = len(items) // shape[0]
    return [_nest(items[i * step:(i + 1) * step], shape[1:]) for i in range(shape[0])]


def _blank_like(template: xr.Dataset, part: xr.Dataset) -> xr.Dataset:
    """A finished case's variables and coordinates, NaN (numbers) or "" (text), under ``part``'s
    axis values and status: a failed or excluded case then merges with cases that carry array
    fields (their extra coordinates would otherwise be missing from it)."""
    blank = template.copy()
    for name, var in blank.data_vars.items():
        if var.dtype.kind in "fciub":
            blank[name] = var.astype(float).copy(data=np.full(var.shape, np.nan))
        else:
            blank[name] = var.copy(data=np.full(var.shape, "", dtype=object))
    blank = blank.assign_coords({name: part[name].values for name in part.dims if name in blank.dims})
    return blank.assign({name: part[name] for name in part.data_vars})


def _merge(sweep: Sweep, cases: list[dict], dirs: list[Path], records: list[dict]) -> xr.Dataset:
    parts = [_case_dataset(sweep, c, d, r) for c, d, r in zip(cases, dirs, records)]
    template = next((p for p, r in zip(parts, records) if r["status"] == "done"), None)
    if template is not None:
        parts = [p if r["status"] == "done" else _blank_like(template, p) for p, r in zip(parts, records)]
    shape = [len(v) for v in sweep.axes.values()]
    # join="outer": cases at different resolutions have different profile coordinates (NaN-padded).
    ds = xr.combine_nested(_nest(parts, shape), concat_dim=list(sweep.axes), fill_value=np.nan,
                           join="outer", combine_attrs="drop_conflicts")
    ds = ds.assign_coords({n: ds[n].assign_attrs(long_name=f"sweep axis: parameter {n}") for n in sweep.axes})
    done = sum(r["status"] == "done" for r in records)
    excluded = sum(r["status"] == "excluded" for r in records)
    ds.attrs = {"study": sweep.study, "preset": sweep.preset, "engine_version": engine_version(),
                "axes_json": json.dumps(sweep.axes, default=json_default), "overrides_json": _canonical(sweep.overrides),
                "cases": len(records) - excluded, "cases_done": done,
                "cases_failed": len(records) - excluded - done, "cases_excluded": excluded,
                "wall_time_s": float(np.nansum(ds["wall_time_s"].values)), "git_commit": git_commit()}
    return ds


def _cluster(scheduler: str | None, workers: int | None, threads_per_case: int | None, processes: bool,
             n_cases: int) -> tuple[Any, Any, int, int | None]:
    """(client, own cluster or None, engine threads per case, max cases in flight or None)."""
    from dask.system import cpu_count
    from distributed import Client, LocalCluster
    from distributed.comm.addressing import parse_address, parse_host_port

    if scheduler is None:
        cores = cpu_count()
        n = workers or (max(1, cores // threads_per_case) if threads_per_case else min(cores, n_cases))
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes)
        try:
            client = Client(cluster, set_as_default=False)
        except BaseException:
            cluster.close()
            raise
        # At most one case in flight per worker, so an interruption leaves none running behind.
        return client, cluster, threads_per_case or max(1, cores // n), n
    try:  # a closed TCP port is refused at once; Client() alone would retry for its whole timeout
        scheme, loc = parse_address(scheduler)
        if scheme in ("tcp", "tls"):
            socket.create_connection(parse_host_port(loc), timeout=5).close()
        # Everything is submitted at once, so an adaptive cluster (dask-jobqueue) sees the backlog.
        return _connect(scheduler), None, threads_per_case or 1, None
    except (OSError, TimeoutError, ValueError) as err:
        raise ConnectionError(f"cannot reach the dask scheduler at {scheduler!r}: {err}") from err


def _connect(scheduler: str, timeout: float = 8.0) -> Any:
    """Client(scheduler), bounded in time: a peer that accepts the connection but never answers
    would otherwise hang the handshake, and a non-dask service makes dask's frame decoder fail
    with arbitrary errors (even MemoryError); both become ConnectionError. The client is never the
    process's default: one half made by a failed attempt would otherwise stay behind, and xarray
    would take its (dead) scheduler's locks for every netCDF write after it."""
    from distributed import Client

    result: dict[str, Any] = {}
    lock = threading.Lock()

    def attempt() -> None:
        try:
            client = Client(scheduler, timeout=f"{int(timeout)}s", set_as_default=False)
        except BaseException as err:  # noqa: BLE001 - reported below as ConnectionError
            result["error"] = err
            return
        with lock:
            if result.get("abandoned"):  # connected after the caller gave up: not left open
                client.close()
            else:
                result["client"] = client

    worker = threading.Thread(target=attempt, daemon=True)
    worker.start()
    worker.join(timeout + 2.0)
    with lock:
        if "client" in result:
            return result["client"]
        result["abandoned"] = True
    why = result.get("error", f"no dask handshake within {timeout + 2.0:g} s")
    raise ConnectionError(f"cannot connect to a dask scheduler at {scheduler!r}: {why!r}")


def run_sweep(sweep: Sweep, out: str | Path = "results", scheduler: str | None = None,
              workers: int | None = None, threads_per_case: int | None = None, progress: bool = True,
              processes: bool = True, on_case_done: Callable[[str], None] | None = None,
              retry_failed: bool = True, force: bool = False, adapt_threads: bool = True) -> xr.Dataset:
    """Run the missing cases of ``sweep``, merge all cases and write ``OUT/<study>/sweep.nc``.

    Without ``scheduler`` a ``LocalCluster`` of ``workers`` single-threaded workers (``processes``:
    worker processes, else threads) runs the cases, each with ``threads_per_case`` engine threads;
    by default the cores are shared out, one worker per core up to the number of cases to run.
    With ``scheduler`` (an address) the cases run on that cluster, ``threads_per_case`` defaulting
    to 1. Cases whose ``case.json`` says "done" are skipped; failed ones are rerun unless
    ``retry_failed`` is False. ``on_case_done(key)`` is called after each computed case (an
    exception there stops the sweep; finished cases stay cached). ``adapt_threads``: each case's
    run as :func:`sphlab.run.run`. Returns the merged Dataset.
    """
    from distributed import as_completed
    from tqdm.auto import tqdm

    cases = sweep.cases()
    params = [sweep.parameters(c, force) for c in cases]  # refuses too-large presets up front
    root = Path(out).resolve() / sweep.study
    dirs = [root / "sweep" / sweep.case_key(p) for p in params]
    included = [sweep.includes(c) for c in cases]
    records = [_load_record(d) if inc else {"status": "excluded"} for d, inc in zip(dirs, included)]
    todo = [i for i, r in enumerate(records) if r is None or (r["status"] not in ("done", "excluded") and retry_failed)]
    kept = [str(r["status"]) for i, r in enumerate(records) if i not in todo and r is not None and included[i]]
    counts = {"done": kept.count("done"), "running": 0, "failed": len(kept) - kept.count("done")}
    if todo:
        client = cluster = None
        bar = tqdm(total=sum(included), initial=len(kept), disable=not progress, unit="case",
                   desc=f"sweep {sweep.study}")
        try:
            client, cluster, threads, limit = _cluster(scheduler, workers, threads_per_case, processes, len(todo))
            pending, futures, ac = list(todo), {}, as_completed(loop=client.loop)  # (not the default client)

            def submit() -> None:
                while pending and (limit is None or len(futures) < limit):
                    i = pending.pop(0)
                    fut = client.submit(run_case, sweep.study, sweep.preset, params[i], str(dirs[i]), threads,
                                        adapt_threads, pure=False)
                    futures[fut] = i
                    ac.add(fut)
                counts["running"] = min(len(futures), sum(client.nthreads().values()))
                bar.set_postfix(counts)

            submit()
            for fut in ac:
                i = futures.pop(fut)
                try:
                    fut.result()
                except Exception as err:  # the task itself died (worker lost, cancelled, ...)
                    _write_record(dirs[i], params[i], "failed", **_failure(err))
                records[i] = _load_record(dirs[i]) or {  # e.g. OUT is not shared with the workers
                    "status": "failed", "error_type": "FileNotFoundError",
                    "error_message": f"no case.json in {dirs[i]} on the client (is OUT shared with the workers?)"}
                counts["done" if records[i]["status"] == "done" else "failed"] += 1
                bar.update(1)
                if on_case_done is not None:  # before submitting more: raising here orphans no case
                    on_case_done(dirs[i].name)
                submit()
        finally:
            bar.close()
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
    result = _merge(sweep, cases, dirs, records)  # type: ignore[arg-type]
    with _NETCDF_LOCK:
        io.write_dataset(result, root / "sweep.nc")
    return result
