"""Scene variants of the levers compared in one process: ``python -m sphlab.bench_interleaved``.

The shared host's speed drifts by 20-40 % over seconds, more than most levers change, so variants
timed in separate processes one after another (:mod:`sphlab.bench_levers`) need many repeats. A
scene variant (Physics fields replaced, the installed engine) can instead run side by side: one
simulation per variant, all advanced to the same times in short chunks, one after the other, each
chunk's wall time added to its variant's, so a drift hits them all alike. Every ``advance`` call
starts from a sort, so a chunk should hold tens of steps (``--chunk-steps``). A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from sphlab import bench, bench_peers
from sphlab.bench_levers import VARIANTS, with_physics
from sphlab.engine import build_simulation
from sphlab.scene import Scene

CASES = ("peer", "taylor_green", "dambreak_2d", "dambreak_3d")


def case_scene(case: str, size: float) -> Scene:
    """peer: PySPH's dam break as ``make bench-peers`` runs it (3 938 particles, t = 0.7 s);
    taylor_green: its Taylor-Green vortex (nx = 50, t = 0.5); dambreak_2d / dambreak_3d: the dam
    breaks of :mod:`sphlab.bench` at about ``size`` particles."""
    if case == "peer":
        return bench_peers.dambreak_scene(0.7)
    if case == "taylor_green":
        return bench_peers.taylor_green_scene(50)
    if case == "dambreak_2d":
        return bench.dambreak_scene(bench.nearest(bench.dambreak_count, size), "verlet")
    return bench.dambreak_3d_scene(bench.nearest(bench.dambreak_3d_count, size), "verlet")


def compare(names: Sequence[str], case: str, size: float, threads: int, steps: int,
            chunk_steps: int) -> list[dict[str, Any]]:
    """Wall time per variant (the first is the reference) over the same simulated interval."""
    scenes = [with_physics(case_scene(case, size), dict(VARIANTS[n].physics)) for n in names]
    sims = [build_simulation(s, threads).simulation for s in scenes]
    scene = scenes[0]
    dt0 = scene.physics.courant * scene.smoothing_length / scene.physics.sound_speed_value  # acoustic limit
    end = scene.end_time if case in ("peer", "taylor_green") else steps * dt0
    chunk = end / max(1, round((end / dt0) / chunk_steps))
    wall = [0.0] * len(sims)
    t = 0.0
    while t < end * (1 - 1e-12):
        t = min(end, t + chunk)
        for k, sim in enumerate(sims):
            start = time.perf_counter()
            sim.advance(t)
            wall[k] += time.perf_counter() - start
    rows = []
    for n, sim, w in zip(names, sims, wall):
        rows.append({"variant": n, "case": case, "threads": threads, "particles": len(sim.fields()["position"]),
                     "steps": int(sim.step), "sorts": int(sim.sort_count), "wall_time": w,
                     "ratio": w / wall[0], "phase_time": sim.timings()})
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m sphlab.bench_interleaved", description=__doc__.splitlines()[0])
    scene_variants = [n for n, v in VARIANTS.items() if v.physics]
    ap.add_argument("--variants", default=",".join(scene_variants),
                    help=f"comma-separated scene variants (default: {','.join(scene_variants)}); default first")
    ap.add_argument("--case", choices=CASES, default="peer")
    ap.add_argument("--size", type=float, default=1e5, help="particles of the dambreak_* cases")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--steps", type=int, default=200, help="about this many steps (dambreak_* cases)")
    ap.add_argument("--chunk-steps", type=int, default=50)
    ap.add_argument("--out", type=Path, default=None, help="also write OUT/bench/interleaved_<case>.json")
    args = ap.parse_args(argv)
    names = ["default"] + [n for n in args.variants.split(",") if n and n != "default"]
    bad = [n for n in names if n not in VARIANTS or (n != "default" and not VARIANTS[n].physics)]
    if bad:
        ap.error(f"not scene variants: {bad}; choose from {scene_variants}")
    print(f"load average at start: {os.getloadavg()[0]:.2f}", flush=True)
    rows = []
    for threads in (int(x) for x in args.threads.split(",")):
        for r in compare(names, args.case, args.size, threads, args.steps, args.chunk_steps):
            p = r["phase_time"]
            print(f"{r['case']} N={r['particles']} t{threads} {r['variant']}: steps {r['steps']} sorts {r['sorts']} "
                  f"wall {r['wall_time']:.3f} s ratio {r['ratio']:.3f} (sort {p['sort']:.3f}, interaction "
                  f"{p['interaction']:.3f}, integration {p['integration']:.3f})", flush=True)
            rows.append(r)
    if args.out:
        path = args.out / "bench" / f"interleaved_{args.case}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"rows": rows, "machine": bench.machine_info(), "command":
                                    "python -m sphlab.bench_interleaved " + " ".join(sys.argv[1:] if argv is None else argv)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
