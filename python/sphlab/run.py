"""Run a scene and collect its results as one xarray Dataset.

The engine advances in coarse chunks (``advance`` releases the GIL); probes, body forces and
diagnostics are sampled inside the engine and gathered here at the end, with a progress bar
showing simulated time, steps/s and the ETA.
"""

from __future__ import annotations

import time as wallclock
from pathlib import Path

import numpy as np
import xarray as xr
from tqdm.auto import tqdm

from sphlab.engine import KIND_NAMES, EngineHandle, build_simulation
from sphlab.errors import BlowUpError
from sphlab.provenance import provenance_attrs
from sphlab.scene import ElevationProbes, LayerForce, PointProbes, Scene


def axis_names(dim: int) -> list[str]:
    return ["x", "z"] if dim == 2 else ["x", "y", "z"]


def _var(dims, data, units: str, long_name: str) -> xr.Variable:
    return xr.Variable(dims, data, attrs={"units": units, "long_name": long_name})


def snapshot(handle: EngineHandle) -> dict[str, np.ndarray]:
    """Copy of the particle fields sorted by particle_id (storage order changes every step)."""
    f = handle.simulation.fields()
    order = np.argsort(f["particle_id"], kind="stable")
    return {k: np.array(v[order]) for k, v in f.items()}


_PAD = {"kind": 255, "body_id": -1, "particle_id": -1}


def _stack_snapshots(snaps: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Stacks snapshots along a new first axis; with open boundaries the particle count varies,
    so shorter snapshots are padded (NaN, kind -1, ids -1) to the longest."""
    n = max(len(s["particle_id"]) for s in snaps)
    out = {}
    for key in snaps[0]:
        first = snaps[0][key]
        fill = _PAD.get(key, np.nan)
        arr = np.full((len(snaps), n) + first.shape[1:], fill, dtype=first.dtype)
        for k, s in enumerate(snaps):
            arr[k, :len(s[key])] = s[key]
        out[key] = arr
    return out


class _Recorder:
    """Accumulates what the engine sampled, chunk by chunk, so a failed run keeps it."""

    def __init__(self, handle: EngineHandle) -> None:
        self.handle = handle
        self.probes: dict[str, list[dict]] = {}
        self.bodies: list[dict] = []
        self.diagnostics: list[dict] = []
        self.snapshots: list[tuple[float, dict]] = []

    def collect(self) -> None:
        sim = self.handle.simulation
        for group in sim.take_point_probes() + sim.take_elevation_probes() + sim.take_layer_forces():
            self.probes.setdefault(group["name"], []).append(group)
        self.bodies.append(sim.take_body_forces())
        self.diagnostics.append(sim.take_diagnostics())

    def state(self) -> dict[str, np.ndarray]:
        """Everything recorded so far as flat arrays (for checkpoints)."""
        out: dict[str, np.ndarray] = {}
        for name, chunks in self.probes.items():
            out[f"probe__{name}__time"] = self._cat(chunks, "time")
            out[f"probe__{name}__values"] = self._cat(chunks, "values")
        for key in ("time", "force", "moment", "position"):
            if self.bodies:
                out[f"body__{key}"] = self._cat(self.bodies, key)
        for key in (self.diagnostics[0] if self.diagnostics else {}):
            out[f"diag__{key}"] = self._cat(self.diagnostics, key)
        if self.snapshots:
            out["snap__time"] = np.array([t for t, _ in self.snapshots])
            for key in self.snapshots[0][1]:
                out[f"snap__{key}"] = np.stack([s[key] for _, s in self.snapshots])
        return out

    def load_state(self, rec: dict[str, np.ndarray]) -> None:
        """Inverse of :meth:`state`."""
        for key, value in rec.items():
            kind, _, rest = key.partition("__")
            if kind == "probe":
                name, _, part = rest.rpartition("__")
                chunk = self.probes.setdefault(name, [{"name": name}])[0]
                chunk[part] = value
            elif kind in ("body", "diag"):
                chunks = self.bodies if kind == "body" else self.diagnostics
                if not chunks:
                    chunks.append({})
                chunks[0][rest] = value
        if "snap__time" in rec:
            keys = [k[len("snap__"):] for k in rec if k.startswith("snap__") and k != "snap__time"]
            self.snapshots = [(float(t), {k: rec[f"snap__{k}"][i] for k in keys}) for i, t in enumerate(rec["snap__time"])]

    @staticmethod
    def _cat(chunks: list[dict], key: str) -> np.ndarray:
        return np.concatenate([c[key] for c in chunks])

    def dataset(self, wall_time: float) -> xr.Dataset:
        h = self.handle
        scene, sim, dim = h.scene, h.simulation, h.scene.dimension
        xyz = axis_names(dim)
        ds = xr.Dataset(coords={"xyz": xyz})
        d = self.diagnostics
        ds = ds.assign_coords(time=_var("time", self._cat(d, "time"), "s", "time of diagnostics sample"))
        ds["step"] = _var("time", self._cat(d, "step"), "1", "time step index")
        ds["dt"] = _var("time", self._cat(d, "dt"), "s", "last time step")
        ds["fluid_count"] = _var("time", self._cat(d, "fluid_count"), "1", "number of fluid particles")
        ds["total_mass"] = _var("time", self._cat(d, "total_mass"), "kg", "total fluid mass")
        ds["momentum"] = _var(("time", "xyz"), self._cat(d, "momentum"), "kg m s-1", "total fluid momentum")
        ds["kinetic_energy"] = _var("time", self._cat(d, "kinetic_energy"), "J", "fluid kinetic energy")
        ds["max_density_deviation"] = _var("time", self._cat(d, "max_density_deviation"), "1",
                                           "max |rho/rho0 - 1| over fluid particles")
        if scene.open_boundaries:
            ds = ds.assign_coords(open_boundary=[b.name for b in scene.open_boundaries])
            ds["particle_count"] = _var("time", self._cat(d, "particle_count"), "1",
                                        "number of particles of every kind")
            ob = ("time", "open_boundary")
            ds["open_mass_in"] = _var(ob, self._cat(d, "open_mass_in"), "kg (per m in 2-D)",
                                      "fluid mass that entered the fluid domain through the boundary since t = 0")
            ds["open_mass_out"] = _var(ob, self._cat(d, "open_mass_out"), "kg (per m in 2-D)",
                                       "fluid mass that left the fluid domain through the boundary since t = 0")
            ds["open_created"] = _var(ob, self._cat(d, "open_created"), "1", "particles inserted since t = 0")
            ds["open_deleted"] = _var(ob, self._cat(d, "open_deleted"), "1", "particles deleted since t = 0")
        for probe in scene.probes:
            chunks = self.probes.get(probe.name, [])
            if not chunks:
                continue
            t = self._cat(chunks, "time")
            vals = self._cat(chunks, "values")
            tdim, pdim = f"{probe.name}_time", f"{probe.name}_point"
            ds = ds.assign_coords({tdim: _var(tdim, t, "s", f"sample time of probe {probe.name}")})
            if isinstance(probe, LayerForce):
                ds[f"{probe.name}_force"] = _var((tdim, "xyz"), vals, "N (per m in 2-D)",
                                                f"-sum m a over the first fluid layer around body {probe.body}")
                continue
            pts = h.probe_points[probe.name]
            if isinstance(probe, PointProbes):
                ds[f"{probe.name}_position"] = _var((pdim, "xyz"), pts, "m", "probe position at t = 0")
                ds[f"{probe.name}_pressure"] = _var((tdim, pdim), vals[:, :, 0], "Pa", "interpolated pressure")
                ds[f"{probe.name}_density"] = _var((tdim, pdim), vals[:, :, 1], "kg m-3", "interpolated density")
                ds[f"{probe.name}_kernel_sum"] = _var((tdim, pdim), vals[:, :, 2], "1",
                                                     "sum of V W over fluid (about 1 wet, 0 dry)")
                ds[f"{probe.name}_velocity"] = _var((tdim, pdim, "xyz"), vals[:, :, 3:], "m s-1",
                                                   "interpolated velocity")
            elif isinstance(probe, ElevationProbes):
                ds[f"{probe.name}_location"] = _var((pdim, "horizontal"), pts, "m", "horizontal line position")
                ds[f"{probe.name}_elevation"] = _var((tdim, pdim), vals, "m",
                                                    "free-surface elevation (NaN: dry line)")
        if h.body_names:
            b = [c for c in self.bodies if len(c["time"])]
            if b:
                moment_dim = ["y"] if dim == 2 else xyz
                ds = ds.assign_coords(body=h.body_names, moment_axis=moment_dim,
                                      body_time=_var("body_time", self._cat(b, "time"), "s",
                                                     "time of the state the body force was evaluated on"))
                ds["body_force"] = _var(("body_time", "body", "xyz"), self._cat(b, "force"), "N (per m in 2-D)",
                                        "hydrodynamic force of the fluid on the body")
                ds["body_moment"] = _var(("body_time", "body", "moment_axis"), self._cat(b, "moment"),
                                         "N m (per m in 2-D)",
                                         "moment about the body reference point (2-D: counter-clockwise in x-z)")
                ds["body_position"] = _var(("body_time", "body", "xyz"), self._cat(b, "position"), "m",
                                           "body reference point")
        if self.snapshots:
            ds = ds.assign_coords(snapshot_time=_var("snapshot_time", [t for t, _ in self.snapshots], "s",
                                                     "time of particle snapshot"))
            stack = _stack_snapshots([s for _, s in self.snapshots])
            spec = {"position": ("m", "particle position"), "velocity": ("m s-1", "particle velocity"),
                    "density": ("kg m-3", "particle density"), "pressure": ("Pa", "particle pressure")}
            for name, (units, long_name) in spec.items():
                dims = ("snapshot_time", "particle", "xyz") if stack[name].ndim == 3 else ("snapshot_time", "particle")
                ds[name] = _var(dims, stack[name], units, long_name)
            ds["kind"] = _var(("snapshot_time", "particle"), stack["kind"].astype(np.int8), "1",
                              KIND_NAMES + ", -1 padding (fewer particles at that time)")
            ds["body_id"] = _var(("snapshot_time", "particle"), stack["body_id"], "1", "body index, -1 none")
            ds["particle_id"] = _var(("snapshot_time", "particle"), stack["particle_id"], "1", "particle identity")
            same = all(np.array_equal(stack["particle_id"][0], ids) for ids in stack["particle_id"][1:])
            if same:
                ds["mass"] = _var("particle", stack["mass"][0], "kg", "particle mass")
            else:  # open boundaries: particles come and go
                ds["mass"] = _var(("snapshot_time", "particle"), stack["mass"], "kg", "particle mass")
        steps = int(sim.step)
        n = len(sim.fields()["position"])
        timings = sim.timings()
        counts = sim.thread_counts()
        ds.attrs.update(provenance_attrs(scene.parameters, h.threads, wall_time, extra={
            "adapt_threads": int(counts["adaptive"]), "thread_reductions": counts["reductions"],
            "reduced_thread_steps": counts["reduced_thread_steps"],
            "scene": scene.name, "dimension": dim, "particle_count": n,
            "fluid_count": int(sum(len(f.points) for f in scene.fluids)),
            "particle_spacing": scene.particle_spacing, "smoothing_length": scene.smoothing_length,
            "sound_speed": scene.physics.sound_speed_value, "kernel": scene.physics.kernel,
            "integrator": scene.physics.integrator, "viscosity": repr(scene.physics.viscosity),
            "density_diffusion": repr(scene.physics.density_diffusion), "shifting": repr(scene.physics.shifting),
            "end_time": float(sim.time), "steps": steps,
            "particle_steps_per_s": n * steps / wall_time if wall_time > 0 else 0.0,
            **{f"time_{k}_s": v for k, v in timings.items()},
        }))
        return ds


def run(scene: Scene, threads: int | None = None, progress: bool = True, checkpoint_every: float | None = None,
        checkpoint_path: str | Path | None = None, resume_from: str | Path | None = None,
        checkpoint_meta: dict | None = None, adapt_threads: bool = True) -> xr.Dataset:
    """Run ``scene`` to its end time and return the results Dataset.

    The engine advances in chunks ending at the first step past each time of a fixed grid
    (end_time / 200 apart); only the snapshot times and the end time are landed on exactly, so
    neither the progress bar nor checkpointing cuts a step short or changes the trajectory. With ``checkpoint_every``
    (simulated seconds) the full state is written atomically to ``checkpoint_path`` at the first
    chunk end past each interval; ``resume_from`` continues from such a file, bitwise-identically
    for the same thread count.

    ``adapt_threads`` (default): the engine uses fewer threads while other processes share its
    cores (:func:`sphlab.engine.build_simulation`); the results are the same bitwise, and the
    attributes ``adapt_threads``, ``thread_reductions`` and ``reduced_thread_steps`` say what it did.

    On a blow-up, raises :class:`~sphlab.errors.BlowUpError` whose ``partial`` attribute holds the
    Dataset of everything recorded up to the last good state.
    """
    from sphlab import checkpoint as ckpt

    handle = build_simulation(scene, threads, adapt_threads)
    sim = handle.simulation
    rec = _Recorder(handle)
    end = float(scene.end_time)
    wall_before = 0.0
    if resume_from is not None:
        state = ckpt.load(resume_from)
        ckpt.restore(sim, state)
        rec.load_state(state.recorded)
        wall_before = float(state.meta.get("wall_time_s", 0.0))
    landings = sorted({float(t) for t in scene.output.snapshot_times} | {end})  # times hit exactly
    grid = {end * k / 200 for k in range(1, 201)} | set(landings)
    targets = sorted(t for t in grid if t > sim.time * (1 + 1e-12) or (t == 0.0 and sim.time == 0.0))
    next_checkpoint = (sim.time + checkpoint_every) if checkpoint_every else float("inf")
    start = wallclock.perf_counter() - wall_before
    bar = tqdm(total=end, initial=sim.time, disable=not progress, unit="s", desc=scene.name,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| t={n:.4g}/{total:.4g} s [{elapsed}<{remaining}{postfix}]")
    try:
        for target in targets:
            if sim.time < target * (1 - 1e-12):
                sim.advance(target, stop_at=next(t for t in landings if t >= target))
                rec.collect()
                elapsed = wallclock.perf_counter() - start
                bar.set_postfix_str(f"{sim.step / max(elapsed, 1e-9):.0f} steps/s, dt={sim.last_dt:.2e} s",
                                    refresh=False)
                bar.update(sim.time - bar.n)
            if target in scene.output.snapshot_times:
                rec.snapshots.append((float(sim.time), snapshot(handle)))
            if sim.time >= next_checkpoint * (1 - 1e-12) and sim.time < end * (1 - 1e-12):
                meta = {**(checkpoint_meta or {}), "wall_time_s": wallclock.perf_counter() - start}
                clock = sim.clock()
                if scene.open_boundaries:
                    clock["open_boundaries"] = sim.open_boundary_state()
                ckpt.save(checkpoint_path, sim.fields(), clock, rec.state(), meta)
                next_checkpoint += checkpoint_every
    except BlowUpError as err:
        rec.collect()
        err.partial = rec.dataset(wallclock.perf_counter() - start)
        raise
    finally:
        bar.close()
    rec.collect()
    return rec.dataset(wallclock.perf_counter() - start)
