"""Sweeps on dask.distributed: a 2x2 dam-break smoke sweep on a LocalCluster, interrupted after two
cases and resumed, against an uninterrupted sweep; failing cases; cache keys; an unreachable
scheduler. Cases are tiny (a/dx = 10-12, T <= 0.6, no snapshots): well under a second each."""

from __future__ import annotations

import json
import socket
import time

import numpy as np
import pytest
import xarray as xr

from sphlab import io
from sphlab.sweep import Sweep, run_case, run_sweep

OVERRIDES = {"end_T": 0.6, "snapshots_T": []}
AXES = {"resolution": [10, 12], "alpha": [0.01, 0.02]}
RUN = {"processes": False, "threads_per_case": 1, "progress": False}


class Interrupt(Exception):
    pass


def _sweep() -> Sweep:
    return Sweep("dambreak", "smoke", {k: list(v) for k, v in AXES.items()}, dict(OVERRIDES))


def _finished(out) -> dict[str, float]:
    """case key -> mtime of its case.json, for the cases marked done."""
    found = {}
    for path in (out / "dambreak" / "sweep").glob("*/case.json"):
        if json.loads(path.read_text())["status"] == "done":
            found[path.parent.name] = path.stat().st_mtime_ns
    return found


def _without_wall_time(ds: xr.Dataset) -> xr.Dataset:
    ds = ds.drop_vars("wall_time_s")
    ds.attrs = {k: v for k, v in ds.attrs.items() if k != "wall_time_s"}
    return ds


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("fresh")
    return out, run_sweep(_sweep(), out, workers=2, **RUN)


def test_merged_dataset_has_sweep_axes_as_coordinates(uninterrupted):
    out, ds = uninterrupted
    assert list(ds["resolution"].values) == [10, 12]
    assert list(ds["alpha"].values) == [0.01, 0.02]
    assert ds["status"].dims == ("resolution", "alpha")
    assert (ds["status"] == "done").all()
    assert ds["ours"].dims == ("resolution", "alpha", "metric")
    assert "front_mad_vs_koshizuka_oka_1996_experiment" in ds["metric"].values
    # a/dx enters the derived resolution of Z directly: dx / a.
    np.testing.assert_allclose(ds["front_resolution"].isel(alpha=0).values, [1 / 10, 1 / 12])
    assert np.isfinite(ds["ours"].sel(metric="front_mad_vs_koshizuka_oka_1996_experiment")).all()
    xr.testing.assert_identical(io.read_dataset(out / "dambreak" / "sweep.nc"), ds)
    case = out / "dambreak" / "sweep" / str(ds["case_key"].values[0, 0])
    assert sorted(p.name for p in case.iterdir()) == ["case.json", "comparison.nc", "derived.nc"]
    assert "snapshot_time" not in io.read_dataset(case / "derived.nc").dims


def test_interrupted_sweep_resumes_only_missing_cases(tmp_path, uninterrupted):
    _, fresh = uninterrupted
    seen: list[str] = []

    def stop_after_two(key: str) -> None:
        seen.append(key)
        if len(seen) == 2:
            raise Interrupt

    # One worker: no third case is in flight when the second one finishes.
    with pytest.raises(Interrupt):
        run_sweep(_sweep(), tmp_path, workers=1, on_case_done=stop_after_two, **RUN)
    first = _finished(tmp_path)
    assert sorted(first) == sorted(seen)
    assert not (tmp_path / "dambreak" / "sweep.nc").exists()

    computed: list[str] = []
    resumed = run_sweep(_sweep(), tmp_path, workers=2, on_case_done=computed.append, **RUN)
    after = _finished(tmp_path)
    assert len(computed) == 2 and set(computed).isdisjoint(first)
    assert len(after) == 4 and all(after[k] == first[k] for k in first)  # finished cases untouched
    xr.testing.assert_identical(_without_wall_time(resumed), _without_wall_time(fresh))

    again: list[str] = []
    rerun = run_sweep(_sweep(), tmp_path, on_case_done=again.append, **RUN)
    assert again == []  # a complete sweep reruns nothing
    xr.testing.assert_identical(rerun, resumed)


def test_worker_processes_give_the_same_result(tmp_path, uninterrupted):
    _, fresh = uninterrupted
    ds = run_sweep(_sweep(), tmp_path, workers=2, threads_per_case=1, progress=False)  # processes=True
    xr.testing.assert_identical(_without_wall_time(ds), _without_wall_time(fresh))


def test_existing_scheduler(tmp_path, uninterrupted):
    from distributed import LocalCluster

    _, fresh = uninterrupted
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False) as cluster:
        ds = run_sweep(_sweep(), tmp_path, scheduler=cluster.scheduler_address, progress=False)
    xr.testing.assert_identical(_without_wall_time(ds), _without_wall_time(fresh))


def test_failing_case_is_recorded_and_others_finish(tmp_path):
    sweep = Sweep("dambreak", "smoke", {"resolution": [0, 10]}, dict(OVERRIDES))  # a/dx = 0 cannot build
    ds = run_sweep(sweep, tmp_path, workers=2, **RUN)
    assert list(ds["status"].values) == ["failed", "done"]
    assert ds.attrs["cases_failed"] == 1 and ds.attrs["cases_done"] == 1
    assert np.isnan(ds["impact_time"].sel(resolution=0)) and np.isnan(ds["ours"].sel(resolution=0)).all()
    assert np.isfinite(ds["front_resolution"].sel(resolution=10))
    assert "SceneError" in str(ds["error"].sel(resolution=0).values)
    rec = json.loads((tmp_path / "dambreak" / "sweep" / str(ds["case_key"].values[0]) / "case.json").read_text())
    assert rec["status"] == "failed" and rec["error_type"] == "SceneError"
    assert "Traceback" in rec["traceback"] and rec["parameters"]["resolution"] == 0


def test_run_case_never_raises(tmp_path):
    params = _sweep().parameters({"resolution": 10, "alpha": 0.01, "courant": 5.0})  # an invalid scene: SceneError
    case_dir = run_case("dambreak", "smoke", params, tmp_path / "case", threads=1)
    rec = json.loads((case_dir / "case.json").read_text())
    assert rec["status"] == "failed" and rec["error_type"] == "SceneError" and "courant" in rec["error_message"]


def test_cases_and_cache_key():
    sweep = _sweep()
    cases = sweep.cases()
    assert cases == [{"resolution": 10, "alpha": 0.01}, {"resolution": 10, "alpha": 0.02},
                     {"resolution": 12, "alpha": 0.01}, {"resolution": 12, "alpha": 0.02}]
    keys = [sweep.case_key(c) for c in cases]
    assert len(set(keys)) == 4 and all(len(k) == 16 and int(k, 16) >= 0 for k in keys)
    assert keys == [_sweep().case_key(c) for c in _sweep().cases()]  # stable
    assert sweep.case_key(sweep.parameters(cases[0])) == keys[0]  # full parameters give the same key
    other = Sweep("dambreak", "smoke", dict(AXES), {**OVERRIDES, "end_T": 0.5})
    assert other.case_key(cases[0]) != keys[0]  # a fixed parameter changed
    assert sweep.case_key({**cases[0], "courant": 0.25}) != keys[0]
    with pytest.raises(ValueError, match="repeated"):
        Sweep("dambreak", "smoke", {"alpha": [0.01, 0.01]})


def test_cache_key_follows_the_study_defaults(monkeypatch):
    # A changed default (a study file edited between runs) must not reuse the old cases.
    from sphlab import study

    sweep = Sweep("jet", "quick", {"speed": [20.0]})
    key = sweep.case_key({"speed": 20.0})
    mod = study.load("jet")
    monkeypatch.setitem(mod.DEFAULTS, "alpha", mod.DEFAULTS["alpha"] * 2)
    assert sweep.case_key({"speed": 20.0}) != key


def test_an_integer_for_a_float_parameter_is_the_same_case():
    # `sphlab sweep jet --axis speed=20,30` parses 20 as an int; the preset's sweep has 20.0. Both
    # must be one case (one cache entry), and an integer parameter must stay an integer.
    from sphlab import study

    ints, floats = Sweep("jet", "quick", {"speed": [20, 30]}), Sweep("jet", "quick", {"speed": [20.0, 30.0]})
    assert [ints.case_key(c) for c in ints.cases()] == [floats.case_key(c) for c in floats.cases()]
    p = study.parameters(study.load("jet"), "quick", {"speed": 20, "resolution": 30, "shifting": True})
    assert type(p["speed"]) is float and type(p["resolution"]) is int and p["shifting"] is True
    assert Sweep("jet", "quick", {"speed": [20.5]}).case_key({"speed": 20.5}) not in \
        [floats.case_key(c) for c in floats.cases()]


def test_unreachable_scheduler_fails_fast(tmp_path):
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    start = time.perf_counter()
    with pytest.raises(ConnectionError, match=address):
        run_sweep(_sweep(), tmp_path, scheduler=address, progress=False)
    assert time.perf_counter() - start < 5


def test_points_the_study_leaves_out_are_not_run(tmp_path, monkeypatch):
    """A grid that is not a full product (the lamina's Table 4.1): the study's in_sweep rule marks
    the other points "excluded"; they are never run, hold NaN and are not counted as cases."""
    from sphlab import study

    mod = study.load("dambreak")
    monkeypatch.setattr(mod, "in_sweep", lambda preset, case: case["resolution"] != 12, raising=False)
    sweep = Sweep("dambreak", "smoke", {"resolution": [10, 12]}, dict(OVERRIDES))
    assert [sweep.includes(c) for c in sweep.cases()] == [True, False]
    ds = run_sweep(sweep, tmp_path, workers=1, **RUN)
    assert list(ds["status"].values) == ["done", "excluded"]
    assert ds.attrs["cases"] == 1 and ds.attrs["cases_done"] == 1 and ds.attrs["cases_failed"] == 0
    assert ds.attrs["cases_excluded"] == 1
    assert np.isnan(ds["front_resolution"].sel(resolution=12)) and np.isfinite(ds["front_resolution"].sel(resolution=10))
    assert "not a case" in str(ds["error"].sel(resolution=12).values)
    done = [json.loads(p.read_text()) for p in (tmp_path / "dambreak" / "sweep").glob("*/case.json")]
    assert [rec["parameters"]["resolution"] for rec in done] == [10]


def test_failed_case_merges_with_cases_that_carry_array_fields():
    """A study's SWEEP_FIELDS bring coordinates (the lamina's force_method x harmonic) that a failed
    or excluded case lacks; in a 2-D grid whose last column has no finished case xarray refuses
    the merge. The blank copy of a finished case merges as NaN under the same coordinates and
    keeps the failed case's own status and error."""
    from sphlab.sweep import _blank_like

    def part(beta, kc, status):
        ds = xr.Dataset({"status": ((), status), "error": ((), "" if status == "done" else "SceneError: x")})
        if status == "done":
            ds["A"] = (("force_method", "harmonic"), np.full((2, 3), beta + kc))
            ds = ds.assign_coords(force_method=["body", "layer"], harmonic=np.arange(3))
        return ds.expand_dims({"beta": [beta], "KC": [kc]})

    grid = [[part(1.0, 0.1, "done"), part(1.0, 0.2, "done"), part(1.0, 0.3, "failed")],
            [part(2.0, 0.1, "done"), part(2.0, 0.2, "done"), part(2.0, 0.3, "excluded")]]
    with pytest.raises(ValueError, match="force_method"):  # a last column with no finished case
        xr.combine_nested(grid, concat_dim=["beta", "KC"], fill_value=np.nan)
    template = grid[0][0]
    fixed = [[p if str(p["status"].values.item()) == "done" else _blank_like(template, p) for p in row] for row in grid]
    merged = xr.combine_nested(fixed, concat_dim=["beta", "KC"], fill_value=np.nan)
    assert merged["A"].dims == ("beta", "KC", "force_method", "harmonic")
    assert np.isnan(merged["A"].sel(KC=0.3)).all() and (merged["A"].sel(beta=2.0, KC=0.2) == 2.2).all()
    assert merged["status"].values.tolist() == [["done", "done", "failed"], ["done", "done", "excluded"]]
    assert "SceneError" in str(merged["error"].sel(beta=1.0, KC=0.3).values)
