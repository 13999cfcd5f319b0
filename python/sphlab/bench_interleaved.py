"""Scene variants of the levers compared in one process: ``python -m sphlab.bench_interleaved``.

The shared host's speed drifts by 20-40 % over seconds, more than most levers change, so variants
timed in separate processes one after another (:mod:`sphlab.bench_levers`) need many repeats. A
scene variant (Physics fields replaced, the installed engine) can instead run side by side: one
simulation per variant, all advanced to the same times in short chunks, one after the other, each
chunk's wall time added to its variant's, so a drift hits them all alike. Every ``advance`` call
starts from a sort, so a chunk should hold tens of steps (``--chunk-steps``). ``--side-by-side`` puts
the thread counts in the same loop, which measures the parallel speed-up free of the drift
(``--variants default --side-by-side``), next to the same number of 1-thread copies run at once:
the machine's own ceiling for it (on this shared host 1.49-1.85 for two cores, not 2). A
benchmark, not a test.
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
from sphlab.bench_lever_variants import VARIANTS
from sphlab.bench_processes import with_physics
from sphlab.bench_timing import run_concurrently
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


def compare(names: Sequence[str], case: str, size: float, threads: int | Sequence[int], steps: int,
            chunk_steps: int) -> list[dict[str, Any]]:
    """Wall time per (variant, thread count) over the same simulated interval, advanced side by side.

    ``threads`` is one count or several: with several, every variant runs at each of them in the
    same loop, so the thread-count speed-up is measured under the same drift as the variants, and
    the first variant also runs as that many 1-thread copies at once (``copies`` > 1: what the
    machine gives independent work on that many cores, the ceiling of the speed-up; see
    :func:`sphlab.bench.time_case`). ``ratio`` is a row's wall time over the first row's;
    ``speed_up`` the row's throughput over its variant's at the first count.
    """
    counts = [threads] if isinstance(threads, int) else list(threads)
    scenes = {n: with_physics(case_scene(case, size), dict(VARIANTS[n].physics)) for n in names}
    runs = [(n, t, 1) for t in counts for n in names] + [(names[0], 1, t) for t in counts if len(counts) > 1 and t > 1]
    sims = [[build_simulation(scenes[n], t, adapt_threads=False).simulation for _ in range(c)] for n, t, c in runs]
    scene = scenes[names[0]]
    dt0 = scene.physics.courant * scene.smoothing_length / scene.physics.sound_speed_value  # acoustic limit
    end = scene.end_time if case in ("peer", "taylor_green") else steps * dt0
    chunk = end / max(1, round((end / dt0) / chunk_steps))
    wall = [0.0] * len(runs)
    t = 0.0
    while t < end * (1 - 1e-12):
        t = min(end, t + chunk)
        for k, group in enumerate(sims):
            if len(group) == 1:
                start = time.perf_counter()
                group[0].advance(t)
                wall[k] += time.perf_counter() - start
            else:
                wall[k] += run_concurrently([lambda s=s: s.advance(t) for s in group])
    rows = []
    for (n, t, c), group, w in zip(runs, sims, wall):
        base = next(w0 for (n0, t0, c0), w0 in zip(runs, wall) if n0 == n and t0 == counts[0] and c0 == 1)
        sim = group[0]
        rows.append({"variant": n, "case": case, "threads": t, "copies": c, "particles": len(sim.fields()["position"]),
                     "steps": int(sim.step), "sorts": int(sim.sort_count), "wall_time": w,
                     "ratio": w / wall[0], "speed_up": c * base / w,
                     "parallel_efficiency": base / w * counts[0] / t, "phase_time": sim.timings()})  # per core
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
    ap.add_argument("--side-by-side", action="store_true",
                    help="run the thread counts side by side too (the speed-up under one drift), not one after another")
    ap.add_argument("--steps", type=int, default=200, help="about this many steps (dambreak_* cases)")
    ap.add_argument("--chunk-steps", type=int, default=50)
    ap.add_argument("--out", type=Path, default=None, help="also write OUT/bench/interleaved_<case>.json")
    args = ap.parse_args(argv)
    names = ["default"] + [n for n in args.variants.split(",") if n and n != "default"]
    bad = [n for n in names if n not in VARIANTS or (n != "default" and not VARIANTS[n].physics)]
    if bad:
        ap.error(f"not scene variants: {bad}; choose from {scene_variants}")
    print(f"load average at start: {os.getloadavg()[0]:.2f}", flush=True)
    counts = [int(x) for x in args.threads.split(",")]
    groups = [counts] if args.side_by_side else [[c] for c in counts]
    rows = []
    for group in groups:
        for r in compare(names, args.case, args.size, group, args.steps, args.chunk_steps):
            p = r["phase_time"]
            label = f"{r['copies']}x1-thread copies" if r["copies"] > 1 else f"t{r['threads']}"
            print(f"{r['case']} N={r['particles']} {label} {r['variant']}: steps {r['steps']} sorts {r['sorts']} "
                  f"wall {r['wall_time']:.3f} s ratio {r['ratio']:.3f} speed-up {r['speed_up']:.3f} (sort "
                  f"{p['sort']:.3f}, interaction {p['interaction']:.3f}, integration {p['integration']:.3f})", flush=True)
            rows.append(r)
    if args.out:
        path = args.out / "bench" / f"interleaved_{args.case}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"rows": rows, "machine": bench.machine_info(), "command":
                                    "python -m sphlab.bench_interleaved " + " ".join(sys.argv[1:] if argv is None else argv)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
