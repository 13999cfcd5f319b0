"""Result-file I/O: atomic netCDF writes, robust reads, and VTK export for ParaView.

Every writer here goes through :func:`_atomic_write`, so a crash or Ctrl-C mid-write leaves
either the previous file or the complete new one, never a half-written target.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import json
import os
import secrets
import threading
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np
import xarray as xr

__all__ = ["ResultFileError", "write_dataset", "read_dataset", "write_vtk", "export_snapshots_vtk"]

_SNAPSHOT_DIMS = {"snapshot_time", "particle", "xyz"}
_INT32 = np.iinfo(np.int32)


class ResultFileError(ValueError):
    """A result file exists but cannot be read (corrupt, truncated or not netCDF)."""


# --------------------------------------------------------------------------- atomic writes
def _fsync_dir(directory: Path) -> None:
    """fsync a directory so the rename itself survives a power cut (POSIX only)."""
    # Windows cannot open directories (its rename is durable anyway); some filesystems
    # refuse directory fsync. Neither is worth failing a finished write over.
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _atomic_write(path: str | os.PathLike[str], write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a hidden temp file beside ``path``, fsync it, rename it on top.

    The temp file lives in the target directory because ``os.replace`` is only atomic
    within one filesystem. On any exception (KeyboardInterrupt included) it is removed.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
    # O_EXCL: never clobber a concurrent writer's temp file; mode 0o666 lets umask apply,
    # so the final file gets normal permissions (mkstemp would force 0o600).
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:  # the writer may have closed its own handle already
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(target.parent)
    return target


# --------------------------------------------------------------------------- netCDF
def _safe_attr(value: Any) -> Any:
    """Map one attr value onto the types netCDF can store (str, numbers, numeric 1-D arrays)."""
    # bool before int: bool is an int subclass but netCDF has no boolean attr type.
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if value is None:
        return "none"
    if isinstance(value, (str, int, float)):
        return value
    if isinstance(value, np.generic):
        return value.item() if value.dtype.kind in "iufcU" else str(value)
    if isinstance(value, np.ndarray) and value.ndim <= 1 and value.dtype.kind in "iuf":
        return value
    if isinstance(value, np.ndarray) and value.dtype.kind == "b":
        return value.astype(np.int8)
    if isinstance(value, (_dt.datetime, _dt.date)):  # before Mapping/str fallbacks
        return value.isoformat()
    from sphlab.provenance import json_default  # shared JSON rules for parameter objects

    try:  # dicts, lists, dataclasses, N-d arrays...: JSON so they can be decoded again
        return json.dumps(value, default=json_default, sort_keys=True)
    except (TypeError, ValueError):
        return str(value)


# The netCDF/HDF5 C libraries are not thread-safe: two threads writing at once crash the process
# (seen in threaded dask sweeps). Every netCDF access in sphlab goes through this lock.
NETCDF_LOCK = threading.RLock()


def write_dataset(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to netCDF-4 at ``path`` atomically and return the path.

    Attrs of the dataset and of every variable are made netCDF-safe on a shallow copy
    (bool -> 0/1, dict/list -> JSON string, None -> ``"none"``); the caller's dataset is
    not modified. Parent directories are created.
    """
    # Shallow copy: new Variable objects with copied attrs dicts, array data shared.
    out = ds.copy(deep=False)
    out.attrs = {str(k): _safe_attr(v) for k, v in ds.attrs.items()}
    for name, var in out.variables.items():
        var.attrs = {str(k): _safe_attr(v) for k, v in ds.variables[name].attrs.items()}

    with NETCDF_LOCK:
        return _atomic_write(path, lambda tmp: out.to_netcdf(tmp, mode="w", engine="netcdf4"))


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically and return the path."""
    return _atomic_write(path, lambda tmp: tmp.write_text(text, "utf-8"))


def read_dataset(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a result file fully into memory and close it.

    Raises FileNotFoundError if ``path`` does not exist and :class:`ResultFileError` if it
    exists but is not a readable netCDF file.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(errno.ENOENT, "result file not found", str(p))
    try:
        # load() inside the context so the handle is closed before returning: callers may
        # overwrite the file next (os.replace of an open HDF5 file breaks on Windows/NFS).
        with NETCDF_LOCK, xr.open_dataset(p, engine="netcdf4", cache=False) as ds:
            return ds.load()
    except (PermissionError, IsADirectoryError):
        raise  # not corruption; the OS message is the useful one
    except Exception as exc:
        raise ResultFileError(
            f"result file {str(p)!r} is corrupt or incomplete "
            f"({type(exc).__name__}: {exc}); it was probably written by an interrupted run "
            "- re-run the simulation to regenerate it"
        ) from exc


# --------------------------------------------------------------------------- VTK
def _pad3(arr: np.ndarray) -> np.ndarray:
    """(N,2) -> (N,3) as (x, 0, z): sphlab 2-D is the x-z plane with z vertical."""
    if arr.shape[1] == 3:
        return arr
    return np.column_stack([arr[:, 0], np.zeros_like(arr[:, 0]), arr[:, 1]])


def _vtk_array(values: np.ndarray) -> tuple[str, np.ndarray]:
    """Pick the VTK type name and big-endian array for ``values``."""
    if values.dtype.kind == "b":
        values = values.astype(np.int32)
    if values.dtype.kind in "iu":
        if values.size == 0 or (values.min() >= _INT32.min and values.max() <= _INT32.max):
            return "int", values.astype(">i4")
        # Legacy 'long' has a platform-dependent width, so wide ints go out as double
        # (exact up to 2**53, ample for particle ids).
        return "double", values.astype(">f8")
    if values.dtype.kind == "f":
        return "double", values.astype(">f8")
    raise TypeError(f"cannot write dtype {values.dtype} to VTK")


def write_vtk(
    path: str | os.PathLike[str],
    position: np.ndarray,
    point_data: Mapping[str, np.ndarray] | None = None,
    title: str = "sphlab particles",
) -> Path:
    """Write points as a legacy binary VTK POLYDATA file (one VERTEX per point).

    ``position`` is (N,2) [x, z] or (N,3); 2-D input is written as (x, 0, z). Each
    ``point_data`` entry is (N,) -> SCALARS or (N,2)/(N,3) -> VECTORS (padded the same
    way). Integer arrays are written as ``int``, floats as ``double``, big-endian as the
    legacy format requires. The write is atomic.
    """
    pos = np.asarray(position, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] not in (2, 3):
        raise ValueError(f"position must be (N, 2) or (N, 3), got shape {pos.shape}")
    n = len(pos)
    if n > _INT32.max // 2:
        raise ValueError("too many points for the legacy VTK format")
    title = " ".join(title.split())[:255] or "sphlab"  # the title must be one line

    chunks: list[bytes] = [
        f"# vtk DataFile Version 3.0\n{title}\nBINARY\nDATASET POLYDATA\n".encode("ascii"),
        f"POINTS {n} double\n".encode("ascii"),
        _pad3(pos).astype(">f8").tobytes(),
        b"\n",
    ]
    if n:  # VTK's reader rejects an empty VERTICES block, so an empty frame is points only
        chunks.append(f"VERTICES {n} {2 * n}\n".encode("ascii"))
        cells = np.column_stack([np.ones(n, np.int64), np.arange(n)]).astype(">i4")
        chunks += [cells.tobytes(), b"\n"]
    if point_data and n:
        chunks.append(f"POINT_DATA {n}\n".encode("ascii"))
        for name, raw in point_data.items():
            arr = np.asarray(raw)
            if arr.shape[:1] != (n,):
                raise ValueError(f"point_data[{name!r}] has shape {arr.shape}, expected ({n}, ...)")
            vtk_name = "_".join(str(name).split())  # legacy names cannot contain spaces
            if arr.ndim == 1:
                vtk_type, data = _vtk_array(arr)
                header = f"SCALARS {vtk_name} {vtk_type} 1\nLOOKUP_TABLE default\n"
            elif arr.ndim == 2 and arr.shape[1] in (2, 3):
                # Pad before the byte-order cast: stacking could silently go native-endian.
                vtk_type, data = _vtk_array(_pad3(arr))
                header = f"VECTORS {vtk_name} {vtk_type}\n"
            else:
                raise ValueError(f"point_data[{name!r}] must be (N,), (N, 2) or (N, 3)")
            chunks += [header.encode("ascii"), np.ascontiguousarray(data).tobytes(), b"\n"]

    return _atomic_write(path, lambda tmp: tmp.write_bytes(b"".join(chunks)))


def _snapshot_times(ds: xr.Dataset, count: int) -> np.ndarray:
    """Snapshot times as float seconds (index if there is no coordinate)."""
    if "snapshot_time" not in ds.coords:
        return np.arange(count, dtype=np.float64)
    t = ds["snapshot_time"].values
    if t.dtype.kind in "mM":  # timedelta: as is; datetime: relative to the first snapshot
        return (t - t[0] if t.dtype.kind == "M" else t) / np.timedelta64(1, "s")
    return t.astype(np.float64)


def _xyz_order(da: xr.DataArray) -> xr.DataArray:
    """Put the xyz axis last and in x, (y), z order so columns match VTK's axes."""
    da = da.transpose(*[d for d in ("snapshot_time", "particle", "xyz") if d in da.dims])
    labels = [str(v) for v in da["xyz"].values] if "xyz" in da.coords else []
    wanted = [c for c in ("x", "y", "z") if c in labels]
    return da.sel(xyz=wanted) if labels and len(wanted) == len(labels) else da


def export_snapshots_vtk(
    ds: xr.Dataset, outdir: str | os.PathLike[str], prefix: str = "particles"
) -> list[Path]:
    """Export every particle snapshot of ``ds`` to ``outdir`` for ParaView.

    Writes ``{prefix}_NNNN.vtk`` per ``snapshot_time`` with every numeric variable over
    (``snapshot_time``|``particle``[, ``xyz``]) as point data, skipping NaN-padded
    particles (NaN position or ``kind == -1``). Also writes ``{prefix}.pvd`` (VTK
    collection with ``timestep`` attributes) and ``{prefix}.vtk.series`` (JSON): ParaView's
    .pvd reader only loads XML formats, so the .series file is what opens these legacy
    files as a time series there. Returns the .vtk paths, then the .pvd and .series paths.
    """
    if "position" not in ds.data_vars or "snapshot_time" not in ds["position"].dims:
        raise ValueError("dataset has no 'position' variable over 'snapshot_time'")
    position = _xyz_order(ds["position"])
    fields = {
        str(name): _xyz_order(da)
        for name, da in ds.data_vars.items()
        if name != "position" and "particle" in da.dims
        and set(da.dims) <= _SNAPSHOT_DIMS and da.dtype.kind in "biuf"
    }
    count = position.sizes["snapshot_time"]
    times = _snapshot_times(ds, count)
    out = Path(outdir)
    width = max(4, len(str(max(count - 1, 0))))
    vtk_paths: list[Path] = []
    for i in range(count):
        pos = position.isel(snapshot_time=i).values
        data = {
            name: (da.isel(snapshot_time=i) if "snapshot_time" in da.dims else da).values
            for name, da in fields.items()
        }
        keep = ~np.isnan(pos).any(axis=1)
        if "kind" in data:
            keep &= data["kind"] != -1
        title = f"sphlab {prefix} snapshot {i} t={float(times[i])!r}"
        kept = {name: arr[keep] for name, arr in data.items()}
        vtk_paths.append(write_vtk(out / f"{prefix}_{i:0{width}d}.vtk", pos[keep], kept, title))

    entries = "".join(
        f'    <DataSet timestep="{float(t)!r}" group="" part="0" file={quoteattr(p.name)}/>\n'
        for t, p in zip(times, vtk_paths)
    )
    pvd_text = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
        f"  <Collection>\n{entries}  </Collection>\n</VTKFile>\n"
    )
    files = [{"name": p.name, "time": float(t)} for t, p in zip(times, vtk_paths)]
    series_text = json.dumps({"file-series-version": "1.0", "files": files}, indent=1)
    written = [
        _atomic_write(out / name, lambda tmp, text=text: tmp.write_text(text, "utf-8"))
        for name, text in ((f"{prefix}.pvd", pvd_text), (f"{prefix}.vtk.series", series_text))
    ]
    return [*vtk_paths, *written]
