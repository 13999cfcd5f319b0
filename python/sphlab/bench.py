"""Engine throughput benchmark: ``python -m sphlab.bench --out DIR [--quick] [--sizes 1e4,1e5,1e6] [--case C]``.

Times a fixed number of steps (after a short warm-up) of the 2-D dam break at several sizes and
of a 3-D tank of still water and a 3-D dam break (about 2e5 particles), each with 1 and 2 threads
and as two 1-thread copies at once (the machine's own ceiling for the 2-thread speed-up), plus the
dam break with full physics (artificial viscosity + density diffusion) against its inviscid,
diffusion-free specialisation. The variants of a case run side by side, a few steps each in turn,
so that the shared host's drift cancels in their ratios.
The throughput cases use the Verlet integrator (one interaction pass per step, as DualSPHysics'
reference numbers). Writes ``DIR/bench_engine.nc`` and ``DIR/bench_engine.png`` and prints a
Markdown table. A benchmark, not a test: the numbers depend on the machine and on its load.

``--case dualsphysics`` runs instead (``--case all``: as well) the matched DualSPHysics case of
:mod:`sphlab.bench_dualsphysics`, which writes ``DIR/bench/dualsphysics.{json,md}``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
import warnings
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import xarray as xr

from sphlab import geometry
from sphlab.bench_timing import (PHASES, TimedVariant, run_concurrently, run_steps, time_case,  # noqa: F401
                                 time_side_by_side)
from sphlab import _engine
from sphlab.io import write_dataset
from sphlab.provenance import provenance_attrs
from sphlab.scene import Domain, Fluid, Physics, Scene, SoundSpeed, Wall
from sphlab.studies import dambreak

H_FACTOR = 1.3
LAYERS = geometry.wall_layers(1.0, H_FACTOR)  # boundary layers at h/dx = 1.3
G = 9.81


def dambreak_count(r: int) -> int:
    """Total particles of the dam break at resolution r = a/dx: column r x 2r, closed 4r x 3r tank."""
    return 2 * r * r + (4 * r + 2 * LAYERS) * (3 * r + 2 * LAYERS) - 12 * r * r


def still_water_count(n: int) -> int:
    """Total particles of the 3-D still-water tank: fluid n x n x n/2 inside open-top walls."""
    return (n + 2 * LAYERS) ** 2 * (max(2, n // 2) + LAYERS)


def nearest(count: Callable[[int], int], target: float) -> int:
    """The integer resolution whose particle count is closest to ``target``."""
    n = 2
    while count(n + 1) <= target:
        n += 1
    return n if target - count(n) <= count(n + 1) - target else n + 1


def dambreak_scene(resolution: int, integrator: str, inviscid: bool = False) -> Scene:
    """The dam-break study scene (probes included) at h/dx = 1.3; ``inviscid`` drops viscosity and diffusion."""
    scene = dambreak.build({"column_width": 0.146, "resolution": resolution, "end_T": 8.0, "snapshots_T": [],
                            "integrator": integrator, "smoothing_length_factor": H_FACTOR})
    if inviscid:
        scene.physics = dataclasses.replace(scene.physics, viscosity=None, density_diffusion=None)
    return scene


def dambreak_3d_scene(r: int, integrator: str) -> Scene:
    """3-D dam break: a column a x a x 2a (a = r dx) at one end of an open tank 4a long, a wide
    and 3a high (the 2-D case extruded over one column width), h/dx = 1.3."""
    dx = 0.01
    a = r * dx
    pad = (LAYERS + 1) * dx
    return Scene(name="dambreak_3d", particle_spacing=dx, smoothing_length_factor=H_FACTOR,
                 domain=Domain((-pad,) * 3, (4 * a + pad, a + pad, 3 * a + pad)),
                 physics=Physics(sound_speed=SoundSpeed(math.sqrt(G * 2 * a), 10.0), integrator=integrator),
                 end_time=1.0, fluids=[Fluid(geometry.box((0, 0, 0), (a, a, 2 * a), dx))],
                 walls=[Wall(geometry.tank_walls((0, 0, 0), (4 * a, a, 3 * a), dx, LAYERS))],
                 hydrostatic_surface=2 * a, parameters={"column_particles": r})


def dambreak_3d_count(r: int) -> int:
    """Total particles of :func:`dambreak_3d_scene` at resolution r."""
    scene = dambreak_3d_scene(r, "verlet")
    return sum(len(p.points) for p in [*scene.fluids, *scene.walls])


def still_water_scene(n: int, integrator: str) -> Scene:
    """Still water of depth n/2 dx in an open 3-D tank of n x n dx, initialised hydrostatically."""
    dx, nz = 0.01, max(2, n // 2)
    side, depth = n * dx, nz * dx
    pad = (LAYERS + 1) * dx
    return Scene(name="still_water_3d", particle_spacing=dx, smoothing_length_factor=H_FACTOR,
                 domain=Domain((-pad,) * 3, (side + pad, side + pad, 1.25 * depth + pad)),
                 physics=Physics(sound_speed=SoundSpeed(math.sqrt(G * depth), 10.0), integrator=integrator),
                 end_time=1.0, fluids=[Fluid(geometry.box((0, 0, 0), (side, side, depth), dx))],
                 walls=[Wall(geometry.tank_walls((0, 0, 0), (side, side, depth), dx, LAYERS))],
                 hydrostatic_surface=depth, parameters={"side_particles": n, "depth_particles": nz})


# The still-water layer's depth in particle spacings: its floor's share does not change with N.
LAYER_DEPTH = 16


def still_water_layer_count(n: int) -> int:
    """Total particles of :func:`still_water_layer_scene`: n x n columns of LAYER_DEPTH fluid over LAYERS floor."""
    return n * n * (LAYER_DEPTH + LAYERS)


def still_water_layer_scene(n: int, integrator: str) -> Scene:
    """Still water LAYER_DEPTH dx deep over a floor, n x n dx and periodic across, initialised
    hydrostatically. A walled 3-D scene whose make-up is the same at every n: its fluid and its
    floor (every floor particle within 2h of the fluid) both grow as n^2, where a tank's walls
    grow as n^2 and its fluid as n^3."""
    dx = 0.01
    side, depth = n * dx, LAYER_DEPTH * dx
    pad = (LAYERS + 1) * dx
    return Scene(name="still_water_layer_3d", particle_spacing=dx, smoothing_length_factor=H_FACTOR,
                 domain=Domain((0.0, 0.0, -pad), (side, side, 1.25 * depth + pad), (True, True, False)),
                 physics=Physics(sound_speed=SoundSpeed(math.sqrt(G * depth), 10.0), integrator=integrator),
                 end_time=1.0, fluids=[Fluid(geometry.box((0, 0, 0), (side, side, depth), dx))],
                 walls=[Wall(geometry.box((0, 0, -LAYERS * dx), (side, side, 0), dx))],
                 hydrostatic_surface=depth, parameters={"side_particles": n, "depth_particles": LAYER_DEPTH})


def ratio_text(x: float) -> str:
    """A ratio for the Markdown tables: two decimals, '-' where it is undefined (NaN)."""
    return "-" if math.isnan(x) else f"{x:.2f}"


CHUNK_STEPS = 8  # steps per turn of the side-by-side timing


def default_steps(n: int, quick: bool) -> int:
    """Timed steps per repeat: ~200 at 1e4 particles, ~50 at 1e5, 16 at 1e6 and above (10 in quick mode)."""
    return 10 if quick else max(2 * CHUNK_STEPS, round(200 * (1e4 / n) ** 0.6))


def _pairs_within_support(scene: Scene, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (i, j) of ``points`` within 2h, in ``scene``'s domain (its periodic axes wrapped)."""
    fn = _engine.neighbour_pairs_2d if scene.dimension == 2 else _engine.neighbour_pairs_3d
    i, j = fn(np.ascontiguousarray(points, float), np.asarray(scene.domain.lower, float),
              np.asarray(scene.domain.upper, float), list(scene.domain.periodic or (False,) * scene.dimension),
              2.0 * scene.smoothing_length)
    return np.asarray(i), np.asarray(j)


def _initial_pairs(scene: Scene) -> tuple[np.ndarray, np.ndarray, int, int]:
    """The pairs (i, j) within 2h of the initial positions, fluid particles first (index < nf),
    with nf and the particle count."""
    pts = np.concatenate([f.points for f in scene.fluids] + [w.points for w in scene.walls]
                         + [b.points for b in scene.bodies])
    nf = sum(len(f.points) for f in scene.fluids)
    i, j = _pairs_within_support(scene, pts)
    return i, j, nf, len(pts)


def current_interacting_pairs(scene: Scene, fields: dict[str, np.ndarray]) -> int:
    """The pairs the half-pair pass evaluates in a simulation's current state (``fields``, of a
    simulation of ``scene``): those within 2h with at least one fluid end. A flow that deforms its
    initial lattice changes them: the Taylor-Green lattice's 12.0 per particle become 13.0 by
    t = 0.01 and 13.5-14.0 by t = 0.05-0.1, at any resolution."""
    pts = np.asarray(fields["position"])
    if scene.domain.periodic and any(scene.domain.periodic):  # a point may sit just past a periodic face
        lower, extent = np.asarray(scene.domain.lower, float), np.asarray(scene.domain.upper, float) - scene.domain.lower
        wrap = np.asarray(scene.domain.periodic)
        pts = np.where(wrap, lower + np.mod(pts - lower, extent), pts)
    i, j = _pairs_within_support(scene, pts)
    fluid = np.asarray(fields["kind"]) == 0
    return int(np.count_nonzero(fluid[i] | fluid[j]))


def mean_neighbours(scene: Scene) -> tuple[float, float]:
    """Mean neighbours (self included) within 2h of the initial positions: over fluid, over all."""
    i, j, nf, n = _initial_pairs(scene)
    fluid = (np.count_nonzero(i < nf) + np.count_nonzero(j < nf)) / nf + 1.0
    return float(fluid), float(2.0 * len(i) / n + 1.0)


def active_particles(scene: Scene) -> int:
    """The particles the step does work for, at the initial positions: every fluid particle, and
    each wall or body particle with a fluid particle within 2h (the others have no pair to
    evaluate and skip their neighbour scan)."""
    i, j, nf, _ = _initial_pairs(scene)
    near = np.concatenate([j[i < nf], i[j < nf]])  # the other end of each pair with a fluid end
    return nf + int(np.count_nonzero(np.unique(near) >= nf))


def interacting_pairs(scene: Scene) -> int:
    """The pairs the half-pair pass evaluates at the initial positions: those within 2h with at
    least one fluid end (two walls or bodies never interact)."""
    i, j, nf, _ = _initial_pairs(scene)
    return int(np.count_nonzero((i < nf) | (j < nf)))


def _side_by_side(variants: dict[str, tuple[Scene, int, int]], steps: int, quick: bool, repeats: int,
                  extra: dict[str, dict[str, Any]], neighbours_of: Scene) -> list[dict[str, Any]]:
    """The variants timed side by side (:func:`time_side_by_side`) over ``steps`` x ``repeats`` steps."""
    records = time_side_by_side(variants, steps * repeats, max(1, steps * repeats // (5 if quick else CHUNK_STEPS)))
    nb = mean_neighbours(neighbours_of)  # after the timing, so its pair arrays do not raise the peak RSS
    return [{**rec, **extra[key], "mean_neighbours": nb[0], "mean_neighbours_all": nb[1]} for key, rec in records.items()]


def physics_cases(resolution: int, threads: int, quick: bool, repeats: int) -> list[dict[str, Any]]:
    """Full physics against the inviscid, diffusion-free dam break at one thread count."""
    full, inviscid = dambreak_scene(resolution, "verlet"), dambreak_scene(resolution, "verlet", True)
    extra = {k: {"scene": "dambreak_2d", "group": "physics", "physics": k} for k in ("full", "inviscid")}
    return _side_by_side({"full": (full, threads, 1), "inviscid": (inviscid, threads, 1)},
                         default_steps(dambreak_count(resolution), quick), quick, repeats, extra, full)


def throughput_cases(name: str, scene: Scene, threads: Sequence[int], quick: bool,
                     repeats: int) -> list[dict[str, Any]]:
    """One scene timed at every thread count, and as that many 1-thread copies at once (group
    "concurrent": the machine's ceiling for the speed-up, see :func:`time_case`), side by side."""
    steps = default_steps(sum(len(p.points) for p in [*scene.fluids, *scene.walls, *scene.bodies]), quick)
    variants = {f"{name}/t{t}": (scene, t, 1) for t in threads}
    extra = {f"{name}/t{t}": {"scene": name, "group": "throughput", "physics": "full"} for t in threads}
    for t in threads:
        if t > 1:
            variants[f"{name}/{t}x1"] = (scene, 1, t)
            extra[f"{name}/{t}x1"] = {"scene": name, "group": "concurrent", "physics": "full"}
    return _side_by_side(variants, steps, quick, repeats, extra, scene)


def run_cases(sizes: Sequence[float], size_3d: float, physics_size: float, threads: Sequence[int],
              quick: bool, repeats: int, size_dambreak_3d: float = 0.0) -> list[dict[str, Any]]:
    """Run every case, smallest first (so the process peak RSS tracks the current size)."""
    plan: list[tuple[int, Callable[[], list[dict[str, Any]]]]] = []
    for r in sorted({nearest(dambreak_count, s) for s in sizes}):
        plan.append((dambreak_count(r), lambda r=r: throughput_cases("dambreak_2d", dambreak_scene(r, "verlet"),
                                                                     threads, quick, repeats)))
    n3 = nearest(still_water_count, size_3d)
    plan.append((still_water_count(n3), lambda: throughput_cases("still_water_3d", still_water_scene(n3, "verlet"),
                                                                 threads, quick, repeats)))
    if size_dambreak_3d:
        r3 = nearest(dambreak_3d_count, size_dambreak_3d)
        plan.append((dambreak_3d_count(r3), lambda: throughput_cases("dambreak_3d", dambreak_3d_scene(r3, "verlet"),
                                                                     threads, quick, repeats)))
    rp = nearest(dambreak_count, physics_size)
    plan.append((dambreak_count(rp), lambda: physics_cases(rp, threads[0], quick, repeats)))
    records: list[dict[str, Any]] = []
    for _, run in sorted(plan, key=lambda c: c[0]):
        records += run()
    def matching(rec: dict[str, Any], group: str, threads: int) -> dict[str, Any] | None:
        found = [b for b in records if (b["scene"], b["particles"], b["physics"], b["group"], b["threads"])
                 == (rec["scene"], rec["particles"], rec["physics"], group, threads)]
        return found[0] if found else None

    for rec in records:
        rec["interactions_per_s"] = rec["particle_steps_per_s"] * rec["mean_neighbours_all"]
        base = matching(rec, "throughput" if rec["group"] == "concurrent" else rec["group"], 1)
        # throughput over the 1-thread run's: the speed-up, or for the concurrent copies its ceiling
        rec["speedup"] = rec["particle_steps_per_s"] / base["particle_steps_per_s"] if base else math.nan
    for rec in records:
        ceiling = matching(rec, "concurrent", rec["threads"]) if rec["group"] == "throughput" else None
        rec["speedup_ceiling"] = ceiling["speedup"] if ceiling else math.nan
        rec["efficiency_vs_ceiling"] = rec["speedup"] / rec["speedup_ceiling"] if ceiling else math.nan
    return records


def machine_info() -> dict[str, Any]:
    """CPU model, core counts and the engine's compiler flags."""
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            model = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), model)
    except OSError:
        pass
    return {"cpu_model": model, "cpu_count": os.cpu_count() or 0, "cpu_affinity": len(os.sched_getaffinity(0)),
            "compiler_flags": str(_engine.compiler_flags),
            "gomp_spincount": os.environ.get("GOMP_SPINCOUNT", "unset")}


VARIABLES: dict[str, tuple[str, str]] = {
    "particles": ("1", "total particles (fluid + boundary)"),
    "fluid_particles": ("1", "fluid particles"),
    "threads": ("1", "OpenMP threads"),
    "steps": ("1", "timed steps (after the warm-up)"),
    "wall_time": ("s", "wall time of the timed steps"),
    "particle_steps_per_s": ("s-1", "particles x steps / wall time"),
    "interactions_per_s": ("s-1", "neighbour interactions per second: particle_steps_per_s x mean_neighbours_all"),
    "mean_neighbours": ("1", "mean neighbours within 2h of a fluid particle at t = 0, self included"),
    "mean_neighbours_all": ("1", "mean neighbours within 2h over all particles at t = 0, self included"),
    "cost_ns": ("ns", "wall time per particle-step"),
    "cost_ns_fluid": ("ns", "wall time per fluid particle-step (the same time over the fluid particles only)"),
    "peak_rss_per_particle": ("B", "process peak RSS (ru_maxrss, whole run so far) / particles"),
    "rss_increase_per_particle": ("B", "RSS growth from building the simulation and warming up / particles"),
    "speedup": ("1", "particle-steps/s over the 1-thread run's (group concurrent: of that many 1-thread copies "
                     "at once, the machine's ceiling for the speed-up)"),
    "speedup_ceiling": ("1", "throughput of this many 1-thread copies run at once over one 1-thread run's (NaN: "
                             "1 thread, or not a throughput case)"),
    "efficiency_vs_ceiling": ("1", "speed-up / speedup_ceiling: the engine's own parallel efficiency, the shared "
                                   "caches, memory bandwidth and host taken out"),
    "load_1min": ("1", "1-minute load average when the run started (the machine is shared)"),
}


def to_dataset(records: list[dict[str, Any]], attrs: dict[str, Any]) -> xr.Dataset:
    """One row per case; derived ratios as scalars."""
    labels = [f"{r['group']}:{r['scene']}:{r['physics']}:N{r['particles']}:t{r['threads']}" for r in records]
    ds = xr.Dataset(coords={"case": labels, "phase": list(PHASES)})
    for key, (units, long_name) in VARIABLES.items():
        ds[key] = ("case", np.array([r[key] for r in records]), {"units": units, "long_name": long_name})
    ds["phase_time"] = (("case", "phase"), np.array([r["phase_time"] for r in records]),
                        {"units": "s", "long_name": "engine wall time per phase during the timed steps"})
    for key, text in (("scene", "benchmark scene"), ("group", "throughput, concurrent (1-thread copies at once, threads = copies) or physics comparison"),
                      ("physics", "full: artificial viscosity + density diffusion; inviscid: neither"),
                      ("integrator", "time integrator (verlet: one interaction pass per step)")):
        ds[key] = ("case", np.array([r[key] for r in records], dtype=object), {"long_name": text})
    one = [r for r in records if r["group"] == "throughput" and r["scene"] == "dambreak_2d" and r["threads"] == 1]
    small, large = min(one, key=lambda r: r["particles"]), max(one, key=lambda r: r["particles"])
    ds["cost_ratio_largest_vs_smallest"] = ((), large["cost_ns"] / small["cost_ns"], {
        "units": "1", "long_name": f"2-D cost per particle-step, 1 thread, N={large['particles']} / "
                                   f"N={small['particles']}"})
    phys = {r["physics"]: r for r in records if r["group"] == "physics"}
    ds["physics_time_ratio"] = ((), phys["full"]["wall_time"] / phys["inviscid"]["wall_time"], {
        "units": "1", "long_name": f"wall time full physics / inviscid no diffusion, 2-D, "
                                   f"N={phys['full']['particles']}, {phys['full']['threads']} thread(s)"})
    ds.attrs.update(attrs)
    return ds


def markdown_table(records: list[dict[str, Any]]) -> str:
    """The per-case results as a Markdown table."""
    head = ("| case | group | physics | N | threads | steps | wall (s) | Mpart-steps/s | Minteract/s | neighbours "
            "fluid/all | sort/inter/integ/probes % | ns/part-step | speed-up | ceiling | efficiency vs ceiling | "
            "peak RSS/N (B) | RSS growth/N (B) | load |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]

    for r in records:
        split = "/".join(f"{100 * t / r['wall_time']:.0f}" for t in r["phase_time"])
        lines.append(f"| {r['scene']} | {r['group']} | {r['physics']} | {r['particles']} | {r['threads']} | "
                     f"{r['steps']} | {r['wall_time']:.3f} | {r['particle_steps_per_s'] / 1e6:.2f} | "
                     f"{r['interactions_per_s'] / 1e6:.1f} | {r['mean_neighbours']:.1f}/{r['mean_neighbours_all']:.1f}"
                     f" | {split} | {r['cost_ns']:.0f} | {r['speedup']:.2f} | {ratio_text(r['speedup_ceiling'])} | "
                     f"{ratio_text(r['efficiency_vs_ceiling'])} | {r['peak_rss_per_particle']:.0f} | "
                     f"{r['rss_increase_per_particle']:.0f} | {r['load_1min']:.1f} |")
    return "\n".join(lines)


def plot(records: list[dict[str, Any]], path: Path) -> None:
    """Cost per particle-step against N, and the phase split of every case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5))
    thr = [r for r in records if r["group"] == "throughput"]
    for scene, marker in (("dambreak_2d", "o-"), ("still_water_3d", "s"), ("dambreak_3d", "^")):
        for t in sorted({r["threads"] for r in thr}):
            rs = sorted((r for r in thr if r["scene"] == scene and r["threads"] == t), key=lambda r: r["particles"])
            if rs:
                ax.loglog([r["particles"] for r in rs], [r["cost_ns"] for r in rs], marker, label=f"{scene}, {t} thr")
    ax.set(xlabel="particles N", ylabel="ns per particle-step", title="Engine cost (Verlet)")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    names = [f"{r['scene'][:8]} {r['physics'][:4]} N={r['particles']:.0e} t{r['threads']}" for r in records]
    left = np.zeros(len(records))
    for k, phase in enumerate(PHASES + ("other",)):
        vals = np.array([(r["wall_time"] - sum(r["phase_time"])) if phase == "other" else r["phase_time"][k]
                         for r in records]) / np.array([r["wall_time"] for r in records])
        bx.barh(names, vals, left=left, label=phase)
        left += vals
    bx.set(xlabel="fraction of wall time", title="Phase split")
    bx.legend(fontsize=8, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m sphlab.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", type=Path)
    ap.add_argument("--quick", action="store_true", help="tiny sizes (~2e3 and ~1e4 particles), few steps")
    ap.add_argument("--sizes", default=None, help="2-D dam-break sizes, e.g. 1e4,1e5,1e6")
    ap.add_argument("--size-3d", type=float, default=None, help="3-D still-water size (default 1e5)")
    ap.add_argument("--size-dambreak-3d", type=float, default=None, help="3-D dam-break size (default 2e5)")
    ap.add_argument("--physics-size", type=float, default=None, help="full-vs-inviscid size (default 1e5)")
    ap.add_argument("--threads", default="1,2", help="thread counts, 1 first")
    ap.add_argument("--repeats", type=int, default=None,
                    help="engine cases: timed steps x this, the variants advanced side by side in chunks; "
                         "dualsphysics: interleaved full runs, fastest kept, and the median repeat's efficiency "
                         "(default 3; 1 with --quick)")
    ap.add_argument("--case", choices=("engine", "dualsphysics", "all"), default="engine",
                    help="engine: the throughput cases above (default); dualsphysics: only the matched DualSPHysics "
                         "dam break; all: both")
    ap.add_argument("--intermittent-load", default=None, metavar="BURN_MS,SLEEP_MS",
                    help="dualsphysics case: run it beside a process that burns a core for BURN_MS every BURN_MS + "
                         "SLEEP_MS (a busy shared host; the 2-thread efficiency is then against the ceiling under "
                         "the same load), e.g. 5,5")
    ap.add_argument("--wait-idle", type=float, default=None,
                    help="dualsphysics case: before each run wait up to this many s for enough idle CPUs "
                         "(default 60; 0 with --quick)")
    args = ap.parse_args(argv)
    if args.intermittent_load is not None:
        if args.case == "engine":
            ap.error("--intermittent-load applies to the DualSPHysics case: add --case dualsphysics")
        from sphlab.bench_load import parse_duty

        try:
            parse_duty(args.intermittent_load)
        except ValueError as e:
            ap.error(str(e))
    if args.case in ("dualsphysics", "all"):
        from sphlab.bench_dualsphysics import run_dualsphysics  # it imports this module

        run_dualsphysics(args)
        if args.case == "dualsphysics":
            return 0
    sizes = [float(s) for s in (args.sizes or ("2e3,1e4" if args.quick else "1e4,1e5,1e6")).split(",")]
    size_3d = args.size_3d or (2e3 if args.quick else 1e5)
    size_db3 = args.size_dambreak_3d or (2e3 if args.quick else 2e5)
    physics_size = args.physics_size or (2e3 if args.quick else 1e5)
    threads = [int(t) for t in args.threads.split(",")]
    load = os.getloadavg()
    print(f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    if load[0] > 0.5:
        warnings.warn(f"1-minute load {load[0]:.2f} > 0.5: the machine is busy, timings will be pessimistic "
                      "and thread speed-ups understated", stacklevel=1)
    start = time.perf_counter()
    repeats = max(1, args.repeats or (1 if args.quick else 2))
    records = run_cases(sizes, size_3d, physics_size, threads, args.quick, repeats, size_db3)
    wall = time.perf_counter() - start
    end_load = os.getloadavg()
    options = {"sizes": sizes, "size_3d": size_3d, "size_dambreak_3d": size_db3, "physics_size": physics_size,
               "threads": threads,
               "quick": args.quick, "repeats": repeats, "smoothing_length_factor": H_FACTOR}
    attrs = provenance_attrs(options, max(threads), wall, extra={
        **machine_info(), "load_average_start": list(load), "load_average_end": list(end_load),
        "integrator": "verlet", "benchmark": "sphlab engine throughput",
        "physics_2d": repr(dambreak_scene(4, "verlet").physics),
        "physics_3d": repr(still_water_scene(4, "verlet").physics),
        "note": f"the variants of a case (thread counts, 1-thread copies at once, physics) built and warmed up, then "
                f"advanced in turn {CHUNK_STEPS} steps at a time ({repeats} x default_steps timed steps each); "
                "timings exclude scene building and warm-up; "
                "peak RSS is the process peak so far (cases run smallest first)"})
    ds = to_dataset(records, attrs)
    args.out.mkdir(parents=True, exist_ok=True)
    write_dataset(ds, args.out / "bench_engine.nc")
    plot(records, args.out / "bench_engine.png")
    print(markdown_table(records))
    print(f"\n2-D cost ratio (1 thread): {float(ds['cost_ratio_largest_vs_smallest']):.2f} "
          f"({ds['cost_ratio_largest_vs_smallest'].attrs['long_name']})")
    print(f"full / inviscid time ratio: {float(ds['physics_time_ratio']):.3f}")
    for r in records:
        if r["group"] == "throughput" and r["threads"] > 1:
            print(f"{r['scene']} N={r['particles']}: {r['threads']}-thread speed-up {r['speedup']:.2f}, "
                  f"{r['threads']} 1-thread copies at once {r['speedup_ceiling']:.2f} (the machine's ceiling): "
                  f"efficiency {r['speedup'] / r['threads']:.2f} raw, {r['efficiency_vs_ceiling']:.2f} of the ceiling")
    print(f"load average at end: {end_load[0]:.2f}; wrote {args.out / 'bench_engine.nc'} and .png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
