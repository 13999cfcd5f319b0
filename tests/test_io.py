"""Tests for sphlab.io (atomic netCDF, robust reads, VTK export) and sphlab.provenance."""

from __future__ import annotations

import dataclasses
import enum
import json
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
import xarray as xr

from sphlab import io as sio
from sphlab import provenance

SNAP, PART, XYZ = ("snapshot_time",), ("particle",), ("xyz",)


def _snapshot_ds(n_snap: int = 3, n_part: int = 4, dims: int = 2) -> xr.Dataset:
    """A small particle-snapshot dataset following the sphlab result conventions."""
    rng, shape, xyz = np.random.default_rng(42), (n_snap, n_part), list("xz" if dims < 3 else "xyz")
    ds = xr.Dataset(
        {
            "position": (SNAP + PART + XYZ, rng.random((*shape, dims))),
            "velocity": (SNAP + PART + XYZ, rng.normal(size=(*shape, dims))),
            "density": (SNAP + PART, 1000 + rng.random(shape)),
            "pressure": (SNAP + PART, rng.random(shape) * 1e3),
            "mass": (PART, np.full(n_part, 0.5)),
            "kind": (SNAP + PART, np.zeros(shape, np.int8)),
            "body_id": (SNAP + PART, np.full(shape, -1, np.int32)),
            "particle_id": (SNAP + PART, np.tile(np.arange(n_part, dtype=np.int64), (n_snap, 1))),
        },
        coords={"snapshot_time": np.arange(n_snap) * 0.25, "xyz": xyz},
    )
    units = dict(position="m", velocity="m s-1", density="kg m-3", pressure="Pa", mass="kg")
    for name in ds.data_vars:
        ds[name].attrs.update(units=units.get(name, "1"), long_name=name.replace("_", " "))
    return ds


def _parse_vtk(path: Path) -> tuple[list[str], np.ndarray, np.ndarray, dict]:
    """Minimal legacy-binary VTK POLYDATA parser: header, points, vertices, point data."""
    buf, pos = path.read_bytes(), 0

    def line() -> str:
        nonlocal pos
        end = buf.index(b"\n", pos)
        text, pos = buf[pos:end].decode("ascii"), end + 1
        return text

    def block(dtype: str, count: int) -> np.ndarray:
        nonlocal pos
        arr = np.frombuffer(buf, dtype=dtype, count=count, offset=pos)
        pos += arr.nbytes
        assert line() == ""  # each binary block is followed by a newline
        return arr

    header = [line() for _ in range(5)]
    assert header[0] == "# vtk DataFile Version 3.0"
    assert header[2:4] == ["BINARY", "DATASET POLYDATA"]
    kw, n_str, typ = header[4].split()
    assert (kw, typ) == ("POINTS", "double")
    n = int(n_str)
    points = block(">f8", 3 * n).reshape(n, 3)
    assert line().split() == ["VERTICES", str(n), str(2 * n)]
    verts = block(">i4", 2 * n).reshape(n, 2)
    fields: dict[str, tuple[str, str, np.ndarray]] = {}
    if pos < len(buf):
        assert line().split() == ["POINT_DATA", str(n)]
    while pos < len(buf):
        section, name, typ, *_ = line().split()
        assert section in ("SCALARS", "VECTORS")
        if section == "SCALARS":
            assert line() == "LOOKUP_TABLE default"
        arr = block({"double": ">f8", "int": ">i4"}[typ], n * (1 if section == "SCALARS" else 3))
        fields[name] = (section, typ, arr if section == "SCALARS" else arr.reshape(n, 3))
    return header, points, verts, fields


def _temp_files(directory: Path) -> list[Path]:
    return [p for p in directory.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp")]


# --------------------------------------------------------------------------- netCDF
def test_round_trip_keeps_values_and_attrs(tmp_path: Path) -> None:
    ds = _snapshot_ds()
    params = {"dx": 0.01, "tags": ["a", "b"]}
    ds.attrs.update(case="dam", dx=0.01, steps=12, converged=True, note=None, parameters=params)
    ds["density"].attrs["clamped"] = False
    target = tmp_path / "nested" / "dir" / "run.nc"

    assert sio.write_dataset(ds, target) == target
    back = sio.read_dataset(target)
    xr.testing.assert_equal(back, ds)
    assert back["kind"].dtype == np.int8 and back["particle_id"].dtype == np.int64
    for name in ds.data_vars:
        assert back[name].attrs["units"] == ds[name].attrs["units"]
        assert back[name].attrs["long_name"] == ds[name].attrs["long_name"]
    assert (back.attrs["case"], back.attrs["dx"], back.attrs["steps"]) == ("dam", 0.01, 12)
    assert back.attrs["converged"] == 1 and back["density"].attrs["clamped"] == 0
    assert back.attrs["note"] == "none"
    assert json.loads(back.attrs["parameters"]) == params
    # The caller's dataset is untouched.
    assert ds.attrs["parameters"] is params and ds.attrs["converged"] is True
    assert ds["density"].attrs["clamped"] is False
    assert _temp_files(target.parent) == []
    # read_dataset loaded and closed the file: replacing it leaves `back` intact.
    sio.write_dataset(_snapshot_ds(n_part=6), target)
    assert sio.read_dataset(target).sizes["particle"] == 6 and back.sizes["particle"] == 4


@pytest.mark.parametrize("exc_type", [OSError, KeyboardInterrupt])
@pytest.mark.parametrize("previous", [True, False])
def test_interrupted_write_keeps_previous_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exc_type: type[BaseException], previous: bool
) -> None:
    target = tmp_path / "run.nc"
    before = sio.write_dataset(_snapshot_ds(), target).read_bytes() if previous else None

    def partial_write(self: xr.Dataset, path: str | Path, *args: object, **kwargs: object) -> None:
        Path(path).write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)  # part of a file, then die
        raise exc_type("no space left on device")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", partial_write)
    with pytest.raises(exc_type):
        sio.write_dataset(_snapshot_ds(n_part=9), target)

    assert sorted(p.name for p in tmp_path.iterdir()) == (["run.nc"] if previous else [])
    if previous:
        assert target.read_bytes() == before


@pytest.mark.parametrize("damage", ["truncate", "text"])
def test_damaged_file_raises_result_file_error(tmp_path: Path, damage: str) -> None:
    target = tmp_path / "run.nc"
    with pytest.raises(FileNotFoundError, match="run.nc"):
        sio.read_dataset(target)
    if damage == "truncate":  # cut a valid file in half, as a killed writer would
        data = sio.write_dataset(_snapshot_ds(n_snap=5, n_part=200), target).read_bytes()
        target.write_bytes(data[: len(data) // 2])
    else:
        target.write_text("this is not a netCDF file\n")

    with pytest.raises(sio.ResultFileError) as info:
        sio.read_dataset(target)
    message = str(info.value)
    assert str(target) in message
    assert "corrupt or incomplete" in message and "re-run" in message
    assert isinstance(info.value, ValueError)


# --------------------------------------------------------------------------- VTK
def test_write_vtk_2d_pads_to_x0z(tmp_path: Path) -> None:
    pos = np.array([[0.0, 1.0], [2.5, -3.0], [1e-9, 7.0]])
    fields = {
        "density": np.array([1000.0, 1001.5, 999.25]),
        "kind": np.array([0, 1, 2], np.int8),
        "particle_id": np.array([10, 11, 12], np.int64),
        "velocity": np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]),
    }
    path = sio.write_vtk(tmp_path / "out" / "p.vtk", pos, fields)

    _, points, verts, data = _parse_vtk(path)
    np.testing.assert_array_equal(points, [[0.0, 0.0, 1.0], [2.5, 0.0, -3.0], [1e-9, 0.0, 7.0]])
    np.testing.assert_array_equal(verts, [[1, 0], [1, 1], [1, 2]])
    assert {k: v[:2] for k, v in data.items()} == {
        "density": ("SCALARS", "double"), "kind": ("SCALARS", "int"),
        "particle_id": ("SCALARS", "int"), "velocity": ("VECTORS", "double"),
    }
    for name in ("density", "kind", "particle_id"):
        np.testing.assert_array_equal(data[name][2], fields[name])
    np.testing.assert_array_equal(data["velocity"][2], [[1, 0, 2], [3, 0, 4], [5, 0, 6]])
    assert _temp_files(path.parent) == []


def test_write_vtk_3d_and_bad_input(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    pos, vel, p = rng.random((50, 3)), rng.normal(size=(50, 3)), rng.random(50)
    _, points, _, data = _parse_vtk(
        sio.write_vtk(tmp_path / "p3.vtk", pos, {"velocity": vel, "pressure": p})
    )
    np.testing.assert_array_equal(points, pos)
    np.testing.assert_array_equal(data["velocity"][2], vel)
    np.testing.assert_array_equal(data["pressure"][2], p)
    with pytest.raises(ValueError):
        sio.write_vtk(tmp_path / "a.vtk", np.zeros((3, 4)), {})
    with pytest.raises(ValueError):
        sio.write_vtk(tmp_path / "b.vtk", np.zeros((3, 2)), {"density": np.zeros(2)})
    empty = sio.write_vtk(tmp_path / "e.vtk", np.zeros((0, 2)), {"density": np.zeros(0)})
    assert empty.read_bytes().endswith(b"POINTS 0 double\n\n")  # all-padded frame
    with pytest.raises(ValueError, match="position"):  # no particle snapshots at all
        sio.export_snapshots_vtk(xr.Dataset({"energy": ("time", np.zeros(3))}), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.vtk", "p3.vtk"]


@pytest.mark.parametrize("dims", [2, 3])
def test_export_snapshots_skips_padding_and_writes_collection(tmp_path: Path, dims: int) -> None:
    ds = _snapshot_ds(n_snap=3, n_part=5, dims=dims)
    # Open-boundary style padding: snapshot 1 has one padded slot, snapshot 2 has two.
    for snap, slots in ((1, [4]), (2, [0, 3])):
        ds["position"][snap, slots, :] = np.nan
        ds["kind"][snap, slots] = -1
    paths = sio.export_snapshots_vtk(ds, tmp_path / "vtk", prefix="run")

    vtk_files = [p for p in paths if p.suffix == ".vtk"]
    assert [p.name for p in vtk_files] == ["run_0000.vtk", "run_0001.vtk", "run_0002.vtk"]
    for i, path in enumerate(vtk_files):
        _, points, _, data = _parse_vtk(path)
        keep = ds["kind"].values[i] != -1
        assert len(points) == keep.sum() == 5 - i
        pos = ds["position"].values[i][keep]
        if dims == 2:  # written as (x, 0, z)
            pos = np.column_stack([pos[:, 0], np.zeros(len(pos)), pos[:, 1]])
        np.testing.assert_array_equal(points, pos)
        for name in ("density", "pressure", "kind", "body_id", "particle_id"):
            np.testing.assert_array_equal(data[name][2], ds[name].values[i][keep])
        np.testing.assert_array_equal(data["mass"][2], np.full(keep.sum(), 0.5))
        assert data["velocity"][0] == "VECTORS" and "position" not in data

    pvd, times = tmp_path / "vtk" / "run.pvd", [0.0, 0.25, 0.5]
    assert pvd in paths
    root = ET.parse(pvd).getroot()
    assert root.get("type") == "Collection"
    entries = root.find("Collection").findall("DataSet")
    assert [e.get("file") for e in entries] == [p.name for p in vtk_files]
    assert [float(e.get("timestep")) for e in entries] == times
    series = json.loads((tmp_path / "vtk" / "run.vtk.series").read_text())
    assert series["files"] == [{"name": p.name, "time": t} for p, t in zip(vtk_files, times)]
    assert _temp_files(tmp_path / "vtk") == []


# --------------------------------------------------------------------------- provenance
Scheme = enum.Enum("Scheme", {"WENDLAND": "wendland"})
Tank = dataclasses.make_dataclass("Tank", [("length", float), ("origin", np.ndarray)])
Params = dataclasses.make_dataclass(
    "Params", [("dx", float), ("tank", Tank), ("kernel", Scheme), ("output", Path), ("steps", int)]
)


def test_parameters_json_round_trips_dataclass(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("SPHLAB_GIT_COMMIT", "abc123")
    tank = Tank(2.0, np.array([0.0, 1.5]))
    params = Params(0.01, tank, Scheme.WENDLAND, Path("/tmp/out"), np.int64(7))
    attrs = provenance.provenance_attrs(params, threads=4, wall_time_s=1.5, extra={"case": "dam"})

    assert json.loads(attrs["parameters_json"]) == {
        "dx": 0.01, "tank": {"length": 2.0, "origin": [0.0, 1.5]}, "kernel": "wendland",
        "output": "/tmp/out", "steps": 7,
    }
    assert set(attrs) == {
        "sphlab_version", "engine_version", "git_commit", "threads", "wall_time_s", "created_utc",
        "hostname", "python_version", "numpy_version", "command_line", "parameters_json", "case",
    }
    assert all(isinstance(v, (str, int, float)) for v in attrs.values())
    assert (attrs["git_commit"], attrs["threads"], attrs["wall_time_s"]) == ("abc123", 4, 1.5)
    assert attrs["created_utc"].endswith("+00:00")

    ds = xr.Dataset({"e": ("time", np.zeros(2), {"units": "J", "long_name": "E"})}, attrs=attrs)
    assert sio.read_dataset(sio.write_dataset(ds, tmp_path / "r.nc")).attrs == attrs


@pytest.mark.parametrize(
    "error", [None, FileNotFoundError("git"), subprocess.TimeoutExpired("git", 2), OSError()]
)
def test_git_commit_without_git(monkeypatch: pytest.MonkeyPatch, error: Exception | None) -> None:
    monkeypatch.delenv("SPHLAB_GIT_COMMIT", raising=False)
    if error is None:
        monkeypatch.setenv("PATH", "")  # git not on PATH at all
    else:
        monkeypatch.setattr(provenance.subprocess, "run", mock.Mock(side_effect=error))
    assert provenance.git_commit() == "unknown"
    monkeypatch.setenv("SPHLAB_GIT_COMMIT", "deadbeef")  # the env override always wins
    assert provenance.git_commit() == "deadbeef"


@pytest.mark.skipif(shutil.which("git") is None, reason="git not installed")
def test_git_commit_in_scratch_repo(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv("SPHLAB_GIT_COMMIT", raising=False)
    # Stop git searching upwards, in case the temp dir itself sits inside some checkout.
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path.parent))
    assert provenance.git_commit(tmp_path) == "unknown"  # not a checkout
    git = ["git", "-C", str(tmp_path), "-c", "user.name=t", "-c", "user.email=t@t"]
    git += ["-c", "commit.gpgsign=false"]
    (tmp_path / "f.txt").write_text("1")
    for args in (["init", "-q"], ["add", "f.txt"], ["commit", "-qm", "x"]):
        subprocess.run([*git, *args], check=True)
    clean = provenance.git_commit(tmp_path)
    assert len(clean) == 40 and all(c in "0123456789abcdef" for c in clean)
    (tmp_path / "f.txt").write_text("2")
    assert provenance.git_commit(tmp_path) == clean + "-dirty"
