"""Checkpoints: the full engine state plus everything a run has recorded, in one netCDF file
written atomically (temp file + rename), so a killed process leaves the previous checkpoint
readable. A run resumed from a checkpoint continues bitwise-identically for the same thread
count. Nothing is pickled: arrays and JSON only.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from sphlab import io

# Engine arrays that carry state across steps (pressure follows from density).
STATE_FIELDS = ("position", "velocity", "density", "mass", "smoothing_length", "kind", "body_id", "particle_id")
# Present only when the scene uses what needs them: moving bodies (their particles' positions at
# t = 0), the Verlet integrator (its previous step), the SPS closure (its lagged stress).
OPTIONAL_FIELDS = ("reference_position", "velocity_previous", "density_previous", "sps_stress")
FORMAT = "sphlab-checkpoint-1"


class CheckpointError(ValueError):
    """A checkpoint is unreadable or does not belong to the scene being resumed."""


@dataclass
class Checkpoint:
    fields: dict[str, np.ndarray]
    clock: dict[str, Any]
    recorded: dict[str, np.ndarray]  # flat name -> array, see sphlab.run._Recorder.state()
    meta: dict[str, Any] = field(default_factory=dict)


def _variables(prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, xr.Variable]:
    out = {}
    for name, a in arrays.items():
        a = np.asarray(a)
        key = f"{prefix}{name}"
        out[key] = xr.Variable(tuple(f"{key}_{k}" for k in range(a.ndim)), a)
    return out


def save(path: str | Path, fields: dict[str, np.ndarray], clock: dict[str, Any],
         recorded: dict[str, np.ndarray], meta: dict[str, Any]) -> Path:
    """Write a checkpoint atomically and return its path."""
    variables = _variables("field__", {k: fields[k] for k in STATE_FIELDS + OPTIONAL_FIELDS if k in fields})
    variables.update(_variables("rec__", recorded))
    ds = xr.Dataset(variables)
    ds.attrs.update(format=FORMAT, clock_json=json.dumps(clock), meta_json=json.dumps(meta, default=str))
    return io.write_dataset(ds, path)


def load(path: str | Path) -> Checkpoint:
    """Read a checkpoint; a truncated, corrupt or foreign file raises CheckpointError."""
    try:
        ds = io.read_dataset(path)
    except io.ResultFileError as err:
        raise CheckpointError(f"checkpoint {str(path)!r} is unreadable: {err}") from err
    if ds.attrs.get("format") != FORMAT:
        raise CheckpointError(f"{str(path)!r} is not a sphlab checkpoint (format {ds.attrs.get('format')!r})")
    try:
        clock = json.loads(ds.attrs["clock_json"])
        meta = json.loads(ds.attrs["meta_json"])
        fields = {k: ds[f"field__{k}"].values for k in STATE_FIELDS}
        fields.update({k: ds[f"field__{k}"].values for k in OPTIONAL_FIELDS if f"field__{k}" in ds})
        if not isinstance(clock, dict) or not isinstance(meta, dict):
            raise TypeError("clock_json and meta_json must hold JSON objects")
        for key in ("time", "last_dt", "step", "verlet_counter", "next_sample_times"):
            clock[key]  # noqa: B018 - presence check
    except (KeyError, TypeError, json.JSONDecodeError) as err:
        raise CheckpointError(f"checkpoint {str(path)!r} is incomplete or malformed: {err!r}") from err
    recorded = {k[len("rec__"):]: ds[k].values for k in ds.data_vars if k.startswith("rec__")}
    return Checkpoint(fields, clock, recorded, meta)


def restore(simulation, checkpoint: Checkpoint) -> None:
    """Write the checkpoint's state into a freshly built simulation of the same scene."""
    c = checkpoint.clock
    ob = c.get("open_boundaries")
    if ob is not None:  # the particle count changes with open boundaries: take the saved one
        simulation.resize_particles(len(checkpoint.fields["particle_id"]))
        try:
            simulation.restore_open_boundaries(int(ob["next_id"]), int(ob["stray_deleted"]),
                                               [tuple(z) for z in ob["counters"]])
        except (ValueError, KeyError, TypeError) as err:
            raise CheckpointError(f"checkpoint open-boundary state does not fit this scene: {err}") from err
    views = simulation.fields()
    for name in STATE_FIELDS + tuple(k for k in OPTIONAL_FIELDS if k in views):
        if name not in checkpoint.fields:
            raise CheckpointError(f"checkpoint has no field {name!r}: it was written for a scene with other physics")
        saved = checkpoint.fields[name]
        if views[name].shape != saved.shape:
            raise CheckpointError(f"checkpoint field {name!r} has shape {saved.shape}, the scene {views[name].shape}: "
                                  "it was written for another scene")
        views[name][...] = saved
    simulation.restore_clock(c["time"], c["last_dt"], c["step"], c["verlet_counter"], c["next_sample_times"])
