"""sphlab against PySPH on matched scenes: ``python -m sphlab.bench_peers --out DIR [--quick]``.

PySPH (``pysph`` 1.0b2 from PyPI) runs from its own environment (``--peer-venv``, default
``.venv-peers``; ``make bench-peers`` creates it), never as a package dependency. Both codes run
in this session, alternating, with the same thread count: PySPH's own examples
``dam_break_2d`` (WCSPH) and ``taylor_green`` (EDAC), and sphlab on the same particles with the
settings matched where sphlab has them; every remaining difference is listed as "physics
differs". Wall times are the solver loops only (PySPH's "Run took"; sphlab's one ``advance``
call to the end time): setup, code generation and compilation are excluded. Particle counts are
real particles (PySPH's periodic ghosts are not counted). Writes ``DIR/bench_peers.nc`` and
``DIR/bench_peers.md``. A benchmark, not a test: the numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import xarray as xr

from sphlab.bench import machine_info  # imports sphlab.engine, which sets GOMP_SPINCOUNT
from sphlab.bench_scaling import wait_idle
from sphlab.engine import build_simulation
from sphlab.io import write_dataset
from sphlab.provenance import provenance_attrs
from sphlab.scene import ArtificialViscosity, Domain, Fluid, Output, Physics, Scene, SoundSpeed, Wall

PYSPH_PIN = "pysph==1.0b2"
SETUP = "python3 -m venv {v} && {v}/bin/pip install '" + PYSPH_PIN + "' matplotlib   (or: make bench-peers)"
G = 9.81
# PySPH's dam_break_2d.py: column 1 x 2 m in a 4 x 4 m open tank, dx 0.03, 4 wall layers.
DB_DX, DB_HDX, DB_ALPHA, DB_CFL = 0.03, 1.3, 0.1, 0.3
DB_C0 = 10.0 * math.sqrt(2 * G * 2.0)
DB_DIFFERS = [
    "integrator: PySPH PECIntegrator (predict-evaluate-correct, WCSPHStep) vs sphlab Verlet (DualSPHysics "
    "form, an Euler-like correction every 10 steps, Physics.verlet_correction_interval); both one "
    "interaction pass per step",
    "XSPH velocity correction (eps = 0.5) in PySPH only",
    "smoothing length: PySPH updates h from the density every step (Ferrari, update_h=True); sphlab keeps h fixed",
    "time step: both cfl 0.3 x min(sqrt(h/|a|), h/(c0 + h max v.x/r^2)); PySPH damps the first 50 steps (n_damp)",
    "neither uses density diffusion (PySPH's default without --delta-sph, so sphlab density_diffusion=None, "
    "unlike the sphlab study's delta = 0.1)",
]
# PySPH 1.0b2's dam_break_2d, as shipped, turns unstable here after t ~ 0.8 s (densities 0.2-1.4 rho0,
# |u| up to 285 m/s) and segfaults at t ~ 0.94 s, so the default end time is 0.7 s, past the impact.
DB_MATCHED = ("same end time, same particles (PySPH's 2278 fluid + 1660 wall, 4 layers), Wendland C2 (PySPH "
              "WendlandQuintic), "
              "h/dx 1.3, alpha 0.1 (beta 0), c0 = 10 sqrt(2 g 2 m), gamma 7, uniform initial density, boundary "
              "density clamped at rho0 in both (PySPH TaitEOSHGCorrection)")
TG_MATCHED = "Re 100, U 1, nx x nx lattice, exact initial u and p, c0 = 10 U, end time"
TG_DIFFERS = [
    "scheme: PySPH EDAC (pressure evolution equation, summation density, transport velocity with background "
    "pressure pb = c0^2 rho0, artificial stress) vs sphlab WCSPH (continuity + Tait EOS gamma 7, density "
    "diffusion delta 0.1, particle shifting A = 10)",
    "kernel: PySPH QuinticSpline at h/dx = 1.0 vs sphlab Wendland C2 at h/dx = 1.5 (both support 3 dx, "
    "~28 neighbours)",
    "time step: PySPH fixed dt = 0.25 h/(c0 + U) vs sphlab adaptive, Courant 0.2",
    "rho0: 1 (PySPH) vs 1000 kg/m^3 (sphlab); same c0 = 10 U, nu = 1/Re, initial u and p",
]

class PeerUnavailable(RuntimeError):
    """PySPH cannot be installed, found or run here; the message says why."""


def peer_python(venv: Path) -> tuple[Path, str]:
    """The peer environment's Python and its PySPH version; :class:`PeerUnavailable` if unusable."""
    py = Path(os.path.abspath(venv)) / "bin" / "python"  # not resolve(): the venv's python is a symlink
    if not py.exists():
        raise PeerUnavailable(f"no PySPH environment at {venv} ({py} missing). Create it with:\n  "
                              + SETUP.format(v=venv))
    if not (shutil.which("cc") or shutil.which("gcc")):
        raise PeerUnavailable("PySPH compiles generated code at run time, and no C compiler (cc/gcc) is on PATH")
    r = subprocess.run([str(py), "-c", "import pysph, compyle; print(pysph.__version__)"], capture_output=True,
                       text=True, timeout=300)
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise PeerUnavailable(f"{py} cannot import pysph: {last}. Reinstall with:\n  " + SETUP.format(v=venv))
    return py, r.stdout.strip()


def profile_calls(path: Path) -> dict[str, int]:
    """Calls per function from PySPH's ``profile_info.csv`` (rank,level,function,calls,time)."""
    with open(path) as fh:
        return {row["function"]: int(row["calls"]) for row in csv.DictReader(fh)}


def particle_count(stdout: str) -> int:
    """Real particles from a PySPH example's output: Taylor-Green's "nfluid = N" (its "No of
    particles" block counts periodic ghosts too), else the sum of the "No of particles" block."""
    tg = re.findall(r"nfluid = (\d+)", stdout)
    if tg:
        return int(tg[-1])
    block = stdout.split("No of particles:", 1)[-1].split("-----", 1)[0]
    counts = [int(n) for name, n in re.findall(r"^\s*(\w+):\s+(\d+)\s*$", block, re.M) if name != "Total"]
    if "No of particles:" not in stdout or not counts:
        raise PeerUnavailable(f"cannot read the particle count from PySPH's output:\n{stdout[-1000:]}")
    return sum(counts)


def run_pysph(py: Path, example: str, args: Sequence[str], workdir: Path, threads: int,
              timeout: float = 3600.0) -> dict[str, Any]:
    """Run ``python -m pysph.examples.<example> --openmp ARGS`` in a fresh output folder."""
    out = Path(tempfile.mkdtemp(prefix=f"{example}_", dir=workdir))
    cmd = [str(py), "-m", f"pysph.examples.{example}", "--openmp", "-d", str(out), *args]
    env = {**os.environ, "OMP_NUM_THREADS": str(threads)}  # the same GOMP_SPINCOUNT as sphlab's runs
    load, start = os.getloadavg()[0], time.perf_counter()
    r = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True, timeout=timeout)
    total = time.perf_counter() - start
    if r.returncode != 0:
        tail = "\n".join((r.stdout + r.stderr).strip().splitlines()[-15:])
        raise PeerUnavailable(f"PySPH run failed (exit {r.returncode}): {' '.join(cmd)}\n{tail}")
    info = json.loads((out / f"{example}.info").read_text())
    calls = profile_calls(out / "profile_info.csv")
    rec: dict[str, Any] = {
        "code": "pysph", "particles": particle_count(r.stdout),
        "steps": calls["Solver._get_timestep"] - 1, "wall_time": float(info["cpu_time"]),
        "total_wall_time": total, "interaction_passes": calls.get("acceleration_eval_0", 0),
        "l1_velocity_error": math.nan, "load_1min": load,
        "end_time": float(args[list(args).index("--tf") + 1]) if "--tf" in args else math.nan,
        "command": f"OMP_NUM_THREADS={threads} {py} -m pysph.examples.{example} --openmp {' '.join(args)}"}
    if (out / "results.npz").exists():  # Taylor-Green post-processing: L1 error at each output time
        res = np.load(out / "results.npz")
        rec["l1_velocity_error"], rec["end_time"] = float(res["l1"][-1]), float(res["t"][-1])
    shutil.rmtree(out, ignore_errors=True)
    return rec


def pysph_dambreak_points(dx: float = DB_DX) -> tuple[np.ndarray, np.ndarray]:
    """Fluid and wall positions of PySPH's dam_break_2d (get_2d_block + get_2d_tank, 4 layers)."""
    n1, n2 = int(1.0 / dx) + 1, int(2.0 / dx) + 1
    fx, fy = np.mgrid[-0.5:0.5:n1 * 1j, -1.0:1.0:n2 * 1j]
    fluid = np.column_stack([fx.ravel() + 0.5 + dx, fy.ravel() + 1.0 + dx])
    tx, ty = np.mgrid[-3 * dx:4.0 + 4 * dx:dx, -3 * dx:4.0 + 4 * dx:dx]
    wall = ~((tx > 0) & (tx < 4.0) & (ty > 0) & (ty < 4.0 + 40.0))
    return fluid, np.column_stack([tx[wall], ty[wall]])


def dambreak_scene(end_time: float, dx: float = DB_DX) -> Scene:
    """sphlab on PySPH's dam-break particles and settings (see :data:`DB_DIFFERS` for the rest)."""
    fluid, wall = pysph_dambreak_points(dx)
    return Scene(name="dambreak_pysph", particle_spacing=dx, smoothing_length_factor=DB_HDX,
                 domain=Domain((-0.2, -0.2), (4.3, 6.0)),
                 physics=Physics(sound_speed=SoundSpeed(math.sqrt(G * 2.0), DB_C0 / math.sqrt(G * 2.0)),
                                 viscosity=ArtificialViscosity(DB_ALPHA), density_diffusion=None,
                                 kernel="wendland", integrator="verlet", courant=DB_CFL),
                 end_time=end_time, fluids=[Fluid(fluid)], walls=[Wall(wall, name="tank")],
                 output=Output(diagnostics_interval=end_time / 20))


def taylor_green_scene(nx: int, end_time: float = 0.5, reynolds: float = 100.0, shifting: float = 10.0) -> Scene:
    """The tests' Taylor-Green vortex (:func:`sphlab.scenes.taylor_green`), sampled 50 times."""
    from sphlab.scenes import taylor_green

    scene = taylor_green(nx, end_time, reynolds, shifting)
    scene.output = Output(diagnostics_interval=end_time / 50, snapshot_times=[end_time])
    return scene


def l1_velocity_error(pos: np.ndarray, vel: np.ndarray, t: float, reynolds: float = 100.0) -> float:
    """PySPH's Taylor-Green L1 error: mean |(|u| - |u_exact|)| / mean |u_exact| at the particles."""
    x, y = pos[:, 0], pos[:, 1]
    decay = math.exp(-8 * math.pi ** 2 * t / reynolds)
    cx, sx, cy, sy = np.cos(2 * np.pi * x), np.sin(2 * np.pi * x), np.cos(2 * np.pi * y), np.sin(2 * np.pi * y)
    exact = decay * np.hypot(cx * sy, sx * cy)
    return float(np.mean(np.abs(np.linalg.norm(vel, axis=1) - exact)) / np.mean(exact))


def run_sphlab(scene: Scene, threads: int) -> dict[str, Any]:
    """Advance ``scene`` to its end in one call (as PySPH's solver loop: no output chunks); the
    Taylor-Green L1 velocity error from the final fluid state."""
    load, start = os.getloadavg()[0], time.perf_counter()
    sim = build_simulation(scene, threads, adapt_threads=False).simulation
    begin = time.perf_counter()
    sim.advance(scene.end_time)
    wall = time.perf_counter() - begin
    f = sim.fields()
    fluid = f["kind"] == 0
    rec: dict[str, Any] = {
        "code": "sphlab", "particles": len(f["position"]), "steps": int(sim.step), "wall_time": wall,
        "total_wall_time": time.perf_counter() - start,
        "interaction_passes": int(sim.step) * (2 if scene.physics.integrator == "symplectic" else 1),
        "l1_velocity_error": math.nan, "end_time": float(sim.time), "load_1min": load,
        "command": f"sphlab: bench_peers.{'taylor_green_scene' if scene.name == 'taylor_green' else 'dambreak_scene'}"
                   f"(...) advanced to t = {scene.end_time:g} s with {threads} threads"}
    if scene.name == "taylor_green":
        rec["l1_velocity_error"] = l1_velocity_error(f["position"][fluid], f["velocity"][fluid], float(sim.time))
    return rec


def cases(db_tf: float, tg_nx: Sequence[int], tg_tf: float,
          db_dx: Sequence[float] = (DB_DX,)) -> list[dict[str, Any]]:
    """The matched pairs: PySPH arguments, the sphlab scene factory, and what differs. The dam
    break runs at PySPH's dx = 0.03 ("dambreak_2d") and at any finer ``db_dx`` given
    ("dambreak_2d_dx0.01": PySPH's ``--dx``, the same particles in both codes)."""
    out = []
    for dx in db_dx:
        name = "dambreak_2d" if math.isclose(dx, DB_DX) else f"dambreak_2d_dx{dx:g}"
        extra = [] if math.isclose(dx, DB_DX) else ["--dx", str(dx)]
        out.append({"case": name, "pysph": ("dam_break_2d", ["--tf", str(db_tf), "--disable-output", *extra]),
                    "scene": lambda dx=dx: dambreak_scene(db_tf, dx), "differs": DB_DIFFERS,
                    "matched": DB_MATCHED.replace("PySPH's 2278 fluid + 1660 wall", "PySPH's") if extra else DB_MATCHED})
    for nx in tg_nx:
        out.append({"case": f"taylor_green_nx{nx}",
                    "pysph": ("taylor_green", ["--scheme", "edac", "--nx", str(nx), "--tf", str(tg_tf),
                                               "--pfreq", "100000000"]),
                    "scene": lambda nx=nx: taylor_green_scene(nx, tg_tf), "differs": TG_DIFFERS,
                    "matched": TG_MATCHED})
    return out


def compare(plan: list[dict[str, Any]], py: Path, threads: int, repeats: int, workdir: Path,
            wait: float = 0.0) -> list[dict[str, Any]]:
    """Warm PySPH's code cache, then alternate PySPH and sphlab runs (each after waiting up to
    ``wait`` s for ``threads`` idle CPUs); keep each one's fastest."""
    for c in plan:  # compile PySPH's generated extension once per example (cached in ~/.pysph)
        example, args = c["pysph"]
        run_pysph(py, example, [*args, "--max-steps", "2"], workdir, threads)
    best: dict[tuple[str, str], dict[str, Any]] = {}
    for k in range(repeats):
        for c in plan:
            order = ("pysph", "sphlab") if k % 2 == 0 else ("sphlab", "pysph")
            for code in order:
                idle = wait_idle(threads - 0.3, wait)
                rec = (run_pysph(py, *c["pysph"], workdir, threads) if code == "pysph"
                       else run_sphlab(c["scene"](), threads))
                rec.update(case=c["case"], threads=threads, idle_cpus=idle, differs=c["differs"], matched=c["matched"],
                           physics_differs="; ".join(c["differs"]))
                rec["particle_steps_per_s"] = rec["particles"] * rec["steps"] / rec["wall_time"]
                print(f"  {c['case']} {code}: N={rec['particles']} steps={rec['steps']} {rec['wall_time']:.2f} s "
                      f"load {rec['load_1min']:.2f}, {idle:.2f} CPUs idle before", flush=True)
                key = (c["case"], code)
                if key not in best or rec["wall_time"] < best[key]["wall_time"]:
                    best[key] = rec
    return list(best.values())


NUMERIC = {"particles": ("1", "total particles"), "steps": ("1", "time steps to the end time"),
           "wall_time": ("s", "solver wall time (setup and compilation excluded)"),
           "total_wall_time": ("s", "wall time including setup (PySPH: the whole process)"),
           "particle_steps_per_s": ("s-1", "particles x steps / wall_time"),
           "interaction_passes": ("1", "neighbour interaction passes (acceleration evaluations)"),
           "l1_velocity_error": ("1", "Taylor-Green: mean |(|u| - |u_exact|)| / mean |u_exact| at the end"),
           "load_1min": ("1", "1-minute load average when the run started"), "threads": ("1", "OpenMP threads"),
           "idle_cpus": ("1", "idle CPUs over 0.25 s just before the run (/proc/stat)"),
           "end_time": ("s", "simulated end time (PySPH dam break: the --tf it was given)")}


def ratios(records: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Per case: sphlab/PySPH wall time, throughput, steps and L1 error."""
    out: dict[str, dict[str, float]] = {}
    for case in dict.fromkeys(r["case"] for r in records):
        s, p = ({r["code"]: r for r in records if r["case"] == case}[k] for k in ("sphlab", "pysph"))
        out[case] = {"wall_time_ratio": s["wall_time"] / p["wall_time"],
                     "throughput_ratio": s["particle_steps_per_s"] / p["particle_steps_per_s"],
                     "steps_ratio": s["steps"] / p["steps"],
                     "l1_error_ratio": s["l1_velocity_error"] / p["l1_velocity_error"]}
    return out


def to_dataset(records: list[dict[str, Any]], attrs: dict[str, Any]) -> xr.Dataset:
    """One row per (case, code), ratios per case."""
    ds = xr.Dataset(coords={"run": [f"{r['case']}:{r['code']}" for r in records]})  # differs: "; "-joined
    for key, (units, long_name) in NUMERIC.items():
        ds[key] = ("run", np.array([r[key] for r in records]), {"units": units, "long_name": long_name})
    for key in ("case", "code", "command", "physics_differs"):
        ds[key] = ("run", np.array([r[key] for r in records], dtype=object))
    rat = ratios(records)
    ds = ds.assign_coords(case_name=list(rat))
    for key in ("wall_time_ratio", "throughput_ratio", "steps_ratio", "l1_error_ratio"):
        ds[key] = ("case_name", np.array([rat[c][key] for c in rat]),
                   {"units": "1", "long_name": f"sphlab / PySPH {key[:-6]}"})
    ds.attrs.update(attrs)
    return ds


def markdown(records: list[dict[str, Any]], load: Sequence[float], end_load: Sequence[float], version: str) -> str:
    """The results, ratios and physics differences as Markdown."""
    lines = [f"# sphlab vs PySPH {version}", "", f"Load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, "
             f"at end {end_load[0]:.2f}; {os.cpu_count()} CPUs; fastest of the alternating repeats; both codes with "
             f"GOMP_SPINCOUNT={os.environ.get('GOMP_SPINCOUNT', 'unset')}. Wall = solver loop only.", "",
             "| case | code | N | threads | steps | wall (s) | Mpart-steps/s | L1 vel. error | load | idle CPUs |",
             "|" + "---|" * 10]
    for r in records:
        lines.append(f"| {r['case']} | {r['code']} | {r['particles']} | {r['threads']} | {r['steps']} | "
                     f"{r['wall_time']:.2f} | {r['particle_steps_per_s'] / 1e6:.3f} | {r['l1_velocity_error']:.4f} | "
                     f"{r['load_1min']:.2f} | {r['idle_cpus']:.2f} |")
    lines += ["", "| case | wall sphlab/PySPH | throughput sphlab/PySPH | steps sphlab/PySPH | L1 sphlab/PySPH |",
              "|---|---|---|---|---|"]
    lines += [f"| {c} | {v['wall_time_ratio']:.3f} | {v['throughput_ratio']:.2f} | {v['steps_ratio']:.2f} | "
              f"{v['l1_error_ratio']:.2f} |" for c, v in ratios(records).items()]
    for case in dict.fromkeys(r["case"] for r in records):
        rec = next(r for r in records if r["case"] == case)
        lines += ["", f"**{case}** matched: {rec['matched']}. Physics differs:"] + [f"- {d}" for d in rec["differs"]]
        lines += [f"- {r['code']} command: `{r['command']}`" for r in records if r["case"] == case]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status (2: PySPH unavailable)."""
    ap = argparse.ArgumentParser(prog="python -m sphlab.bench_peers", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", type=Path)
    ap.add_argument("--quick", action="store_true", help="short end times, nx = 20, one repeat")
    ap.add_argument("--peer-venv", default=Path(".venv-peers"), type=Path, help="virtualenv holding PySPH")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=None, help="alternating repeats (default 2; 1 with --quick)")
    ap.add_argument("--dambreak-tf", type=float, default=None,
                    help="dam-break end time in s (default 0.7; PySPH's example blows up after ~0.8 s)")
    ap.add_argument("--dambreak-dx", default=None,
                    help="dam-break particle spacings in m (default 0.03, PySPH's example; PySPH 1.0b2 segfaulted "
                         "here at --dx 0.01 before t = 0.7 s)")
    ap.add_argument("--tg-nx", default=None, help="Taylor-Green resolutions (default 50,100)")
    ap.add_argument("--tg-tf", type=float, default=None, help="Taylor-Green end time (default 0.5)")
    ap.add_argument("--wait-idle", type=float, default=None,
                    help="wait up to this many s before each run for enough idle CPUs (default 30; 0 with --quick)")
    args = ap.parse_args(argv)
    try:
        py, version = peer_python(args.peer_venv)
    except PeerUnavailable as err:
        print(f"bench_peers: PySPH is not available: {err}", file=sys.stderr)
        return 2
    db_tf = args.dambreak_tf or (0.02 if args.quick else 0.7)
    tg_tf = args.tg_tf or (0.05 if args.quick else 0.5)
    tg_nx = [int(n) for n in (args.tg_nx or ("20" if args.quick else "50,100")).split(",")]
    db_dx = [float(v) for v in (args.dambreak_dx or "0.03").split(",")]
    repeats = max(1, args.repeats or (1 if args.quick else 2))
    wait = args.wait_idle if args.wait_idle is not None else (0.0 if args.quick else 30.0)
    load = os.getloadavg()
    print(f"PySPH {version} from {py}; load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bench_peers_") as tmp:
        try:
            records = compare(cases(db_tf, tg_nx, tg_tf, db_dx), py, args.threads, repeats, Path(tmp), wait)
        except PeerUnavailable as err:
            print(f"bench_peers: {err}", file=sys.stderr)
            return 3
    end_load = os.getloadavg()
    options = {"quick": args.quick, "threads": args.threads, "repeats": repeats, "dambreak_tf": db_tf,
               "dambreak_dx": db_dx,
               "tg_nx": tg_nx, "tg_tf": tg_tf, "peer_venv": str(args.peer_venv), "wait_idle": wait}
    attrs = provenance_attrs(options, args.threads, time.perf_counter() - start, extra={
        **machine_info(), "pysph_version": version, "load_average_start": list(load),
        "load_average_end": list(end_load), "benchmark": "sphlab vs PySPH on matched scenes"})
    args.out.mkdir(parents=True, exist_ok=True)
    write_dataset(to_dataset(records, attrs), args.out / "bench_peers.nc")
    text = markdown(records, load, end_load, version)
    (args.out / "bench_peers.md").write_text(text)
    print(text)
    print(f"wrote {args.out / 'bench_peers.nc'} and {args.out / 'bench_peers.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
