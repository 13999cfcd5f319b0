"""Cost of the open-boundary bookkeeping (thesis Table 6.2): ``python -m sphlab.bench_open --out DIR [--quick]``.

Times a fixed number of steps of the 2-D open channel (:func:`sphlab.scenes.open_channel`,
length 2 m, height 0.5 m, U = 1 m/s, inlet at x = 0, outlet at x = length) at about 1e4 and 1e5
particles with the outlet removing fluid, and at 1e5 with walls top and bottom and the
extrapolating outlet (the costlier mode: it interpolates velocity and pressure to every outflow
buffer particle each step). The bookkeeping is the engine's ``open_boundaries`` phase: the
insertion/removal pass (``update_open_boundaries``) plus the buffer extrapolation
(``extrapolate_buffers``). Reported per case: its share of the sum of all engine phases and of
the wall time of the timed steps, the events (created + deleted) per step, and the layers of
inflow recycled in the timed window. The warm-up covers one transit of the buffer (breadth / U)
so that the outflow buffer is populated when the timing starts. Each channel is paired with a
periodic box of the same particles without open boundaries (the channel's fluid and buffer
columns, its walls, a periodic x axis, the same physics), timed right after it, as the step-cost
baseline: the ratio of particle-steps/s measures the whole cost of the open boundaries (the
bookkeeping and the inflow particles' share of the interaction).

The Verlet integrator is the default, as in :mod:`sphlab.bench`: one interaction pass per step,
so the bookkeeping's share is the largest, and the engine phases are disjoint. With
``--integrator symplectic`` the engine's ``integration`` timer also contains the corrector's
interaction pass, which ``interaction`` counts again: the phase sum then exceeds the wall time
(``phase_sum_over_wall`` in the report) and the share of the wall time is the meaningful one.

Writes ``DIR/bench/open_boundaries.json`` and ``DIR/bench/open_boundaries.md`` and prints the
Markdown table. A benchmark, not a test: the numbers depend on the machine and on its load.
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from sphlab import geometry
from sphlab.bench import machine_info  # imports sphlab.engine, which sets GOMP_SPINCOUNT
from sphlab.bench_scaling import wait_idle
from sphlab.engine import build_simulation
from sphlab.provenance import json_default, provenance_attrs
from sphlab.scene import Domain, Fluid, Scene, Wall
from sphlab.scenes import open_channel

PHASES = ("sort", "interaction", "integration", "probes", "open_boundaries")
LENGTH, HEIGHT, SPEED = 2.0, 0.5, 1.0
TARGET_PCT = 5.0  # the target: bookkeeping < 5 % of the step time at 1e5 particles
TARGET_SIZE = 1e5
MIN_LAYERS = 6  # the timed window recycles at least this many inflow layers
CPU_SHARE_MIN = 0.85  # below: another process took CPU time from the timed steps
# (label, walls, outlet mode); the sizes come from the command line
KINDS = {"stream": (False, "remove"), "walls_extrapolate": (True, "extrapolate")}


def resolution(target: float, length: float = LENGTH, height: float = HEIGHT) -> tuple[int, float]:
    """(rows across, dx) for about ``target`` fluid particles, with height / dx a whole number (so
    the periodic cross-stream axis has no seam gap; length / height = 4 makes length / dx one too)."""
    rows = max(4, round(math.sqrt(target * height / length)))
    return rows, height / rows


def time_step_guess(scene: Scene) -> float:
    """The acoustic time step limit (the uniform stream's only one) before step 1."""
    return scene.physics.courant * scene.smoothing_length / scene.physics.sound_speed_value


def plan(target: float, walls: bool, outlet_mode: str, quick: bool, length: float = LENGTH,
         height: float = HEIGHT, speed: float = SPEED) -> dict[str, Any]:
    """Scene parameters, warm-up and timed steps of one case."""
    rows, dx = resolution(target, length, height)
    probe = open_channel(dx=dx, length=length, height=height, speed=speed, walls=walls, outlet_mode=outlet_mode)
    dt = time_step_guess(probe)
    breadth = probe.buffer_breadth(probe.open_boundaries[1])
    steps_per_layer = dx / (speed * dt)
    warmup = math.ceil(breadth / (speed * dt)) + 2  # one buffer transit: the outflow buffer is populated
    if quick:
        steps = math.ceil(3 * steps_per_layer)
    else:  # ~1500 steps at 1e4 particles, ~210 at 1e5; never fewer than MIN_LAYERS recycled layers
        steps = max(math.ceil(MIN_LAYERS * steps_per_layer), round(1500 * (1e4 / target) ** 0.85))
    end_time = 1.5 * (warmup + steps) * dt
    return {"target": target, "rows": rows, "dx": dx, "length": length, "height": height, "speed": speed,
            "walls": walls, "outlet_mode": outlet_mode, "warmup_steps": warmup, "steps": steps,
            "end_time": end_time, "buffer_breadth": breadth, "steps_per_layer": steps_per_layer}


def channel_scene(p: dict[str, Any], integrator: str) -> Scene:
    """The open channel of plan ``p``."""
    scene = open_channel(dx=p["dx"], length=p["length"], height=p["height"], speed=p["speed"],
                         end_time=p["end_time"], walls=p["walls"], outlet_mode=p["outlet_mode"])
    scene.physics = dataclasses.replace(scene.physics, integrator=integrator)
    return scene


def periodic_baseline(channel: Scene) -> Scene:
    """The channel's particles without open boundaries: fluid over [0, length + inlet breadth]
    (its fluid plus the inlet buffer's columns), its walls over the same x range, periodic in x
    (and across without walls), the same physics and output."""
    inlet, outlet = channel.open_boundaries[0], channel.open_boundaries[1]
    dx = channel.particle_spacing
    span = outlet.position + channel.buffer_breadth(inlet)
    fluid = channel.fluids[0]
    pts = geometry.box((0.0,) + tuple(inlet.lower), (span,) + tuple(inlet.upper), dx)
    walls = []
    for w in channel.walls:
        wp = np.asarray(w.points, float)
        walls.append(Wall(wp[(wp[:, 0] > 0.0) & (wp[:, 0] < span)]))
    periodic = channel.domain.periodic or (False,) * channel.dimension
    return dataclasses.replace(
        channel, name="periodic_baseline", open_boundaries=[], walls=walls,
        fluids=[Fluid(pts, velocity=fluid.velocity)],
        domain=Domain((0.0,) + tuple(channel.domain.lower[1:]), (span,) + tuple(channel.domain.upper[1:]),
                      (True,) + tuple(periodic[1:])))


def time_run(scene: Scene, threads: int, warmup: int, steps: int) -> dict[str, Any]:
    """Build a fresh simulation, take ``warmup`` steps, then time ``steps`` more."""
    gc.collect()
    load = os.getloadavg()[0]
    sim = build_simulation(scene, threads, adapt_threads=False).simulation
    guess = time_step_guess(scene)

    def run_steps(k: int) -> None:
        target = sim.step + k
        while sim.step < target:  # a step is cut short only at t_end: aim half a step early
            sim.advance(sim.time + (target - sim.step - 0.5) * (sim.time_step_limit()["dt"] or guess))

    def counters() -> tuple[int, int]:
        c = sim.open_boundary_counters()
        return sum(z["created"] for z in c), sum(z["deleted"] for z in c)

    run_steps(warmup)
    n0, (c0, d0), before, s0, t_sim0 = len(sim.fields()["position"]), counters(), sim.timings(), sim.step, sim.time
    start, cpu0 = time.perf_counter(), time.process_time()
    run_steps(steps)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
    after, (c1, d1), n1 = sim.timings(), counters(), len(sim.fields()["position"])
    done = sim.step - s0
    phase = {k: after[k] - before[k] for k in PHASES}
    out = {"particles": n0, "particles_end": n1, "threads": threads, "warmup_steps": warmup, "steps": done,
           "simulated_time": sim.time - t_sim0, "wall_time": wall, "phase_time": phase,
           "phase_sum_over_wall": sum(phase.values()) / wall,
           "particle_steps_per_s": 0.5 * (n0 + n1) * done / wall, "cost_ns": 1e9 * wall / (0.5 * (n0 + n1) * done),
           "created": c1 - c0, "deleted": d1 - d0, "created_total": c1, "deleted_total": d1,
           "stray_buffer_deleted": int(sim.stray_buffer_deleted), "load_1min": load,
           "cpu_share": cpu / (wall * threads)}
    sim = None  # free the particle arrays before the next case is built
    gc.collect()
    return out


def run_cases(cases: Sequence[tuple[str, float]], threads: Sequence[int], repeats: int, quick: bool,
              integrator: str = "verlet", wait: float = 0.0) -> list[dict[str, Any]]:
    """Each (kind, size) channel and its periodic baseline at every thread count, the pair run back
    to back and the repeats interleaved; each keeps its fastest run."""
    best: dict[tuple[str, float, int], dict[str, Any]] = {}
    base: dict[tuple[str, float, int], dict[str, Any]] = {}
    plans = {(k, s): plan(s, *KINDS[k], quick) for k, s in cases}
    for _ in range(repeats):
        for (kind, size), p in plans.items():
            channel = channel_scene(p, integrator)
            baseline = periodic_baseline(channel)
            for t in threads:
                key = (kind, size, t)
                idle = wait_idle(t - 0.3, wait)
                rec = {**time_run(channel, t, p["warmup_steps"], p["steps"]), "idle_cpus": idle}
                idle_b = wait_idle(t - 0.3, wait)
                rb = {**time_run(baseline, t, 10, p["steps"]), "idle_cpus": idle_b}
                ob = rec["phase_time"]["open_boundaries"]
                print(f"  {kind}: N={rec['particles']} threads={t} {rec['steps']} steps {rec['wall_time']:.2f} s, "
                      f"open boundaries {100 * ob / rec['wall_time']:.2f} % of wall, {rec['created']} created; "
                      f"periodic N={rb['particles']} {rb['wall_time']:.2f} s "
                      f"(load {rec['load_1min']:.2f}, {idle:.2f} CPUs idle before, CPU share {rec['cpu_share']:.2f}/"
                      f"{rb['cpu_share']:.2f})", flush=True)
                if key not in best or rec["wall_time"] < best[key]["wall_time"]:
                    best[key] = rec
                if key not in base or rb["wall_time"] < base[key]["wall_time"]:
                    base[key] = rb
    records = []
    for key, rec in best.items():
        kind, size, _ = key
        p, rb = plans[(kind, size)], base[key]
        ob, total = rec["phase_time"]["open_boundaries"], sum(rec["phase_time"].values())
        rec = {"case": f"{kind}:N{rec['particles']}:t{rec['threads']}", "kind": kind, "target_particles": size,
               "integrator": integrator, **{k: p[k] for k in ("dx", "length", "height", "speed", "walls",
                                                               "outlet_mode", "buffer_breadth")}, **rec}
        rec.update({
            "open_boundary_time_per_step": ob / rec["steps"],
            "open_pct_of_phases": 100.0 * ob / total if total > 0 else 0.0,
            "open_pct_of_wall": 100.0 * ob / rec["wall_time"],
            "events_per_step": (rec["created"] + rec["deleted"]) / rec["steps"],
            "layers_recycled": rec["created"] / p["rows"],
            "baseline": {k: rb[k] for k in ("particles", "steps", "wall_time", "phase_time", "particle_steps_per_s",
                                            "cost_ns", "load_1min", "idle_cpus", "cpu_share")},
            "throughput_ratio": rec["particle_steps_per_s"] / rb["particle_steps_per_s"],
        })
        rec["within_target"] = bool(rec["open_pct_of_wall"] < TARGET_PCT and rec["open_pct_of_phases"] < TARGET_PCT)
        records.append(rec)
    return records


HEADER = ("| case | outlet | walls | N | steps | wall (s) | Mpart-steps/s | open b. (ms/step) | open b. % of phases | "
          "open b. % of wall | events/step | created (layers) | periodic Mpart-steps/s | channel/periodic | "
          "load | idle CPUs | CPU share |")


def markdown_table(records: Sequence[dict[str, Any]]) -> str:
    """The per-case results as a Markdown table."""
    lines = [HEADER, "|" + "---|" * (HEADER.count("|") - 1)]
    for r in records:
        lines.append(
            f"| {r['kind']} t{r['threads']} | {r['outlet_mode']} | {'yes' if r['walls'] else 'no'} | "
            f"{r['particles']} | {r['steps']} | {r['wall_time']:.2f} | {r['particle_steps_per_s'] / 1e6:.2f} | "
            f"{1e3 * r['open_boundary_time_per_step']:.3f} | {r['open_pct_of_phases']:.2f} | "
            f"{r['open_pct_of_wall']:.2f} | {r['events_per_step']:.1f} | {r['created']} ({r['layers_recycled']:.1f}) | "
            f"{r['baseline']['particle_steps_per_s'] / 1e6:.2f} | {r['throughput_ratio']:.3f} | "
            f"{r['load_1min']:.2f} | {r['idle_cpus']:.2f} | {r['cpu_share']:.2f} |")
    return "\n".join(lines)


def target_lines(records: Sequence[dict[str, Any]]) -> list[str]:
    """The issue's check (< 5 % at 1e5 particles) for each case of the target size or larger."""
    out = []
    for r in records:
        if r["target_particles"] >= TARGET_SIZE:
            out.append(f"{r['case']}: open boundaries {r['open_pct_of_wall']:.2f} % of wall, "
                       f"{r['open_pct_of_phases']:.2f} % of phases: {'PASS' if r['within_target'] else 'FAIL'} "
                       f"(target < {TARGET_PCT:g} % at {TARGET_SIZE:.0e} particles)")
    return out


def run_benchmark(sizes: Sequence[float], walls_sizes: Sequence[float], threads: Sequence[int] = (2,),
                  repeats: int = 1, quick: bool = False, integrator: str = "verlet",
                  wait: float = 0.0) -> dict[str, Any]:
    """The whole benchmark as a JSON-ready report: ``cases`` (one record each) and the run facts."""
    load = os.getloadavg()
    start = time.perf_counter()
    cases = [("stream", float(s)) for s in sizes] + [("walls_extrapolate", float(s)) for s in walls_sizes]
    records = run_cases(cases, threads, repeats, quick, integrator, wait)
    end_load = os.getloadavg()
    options = {"sizes": list(sizes), "walls_sizes": list(walls_sizes), "threads": list(threads), "repeats": repeats,
               "quick": quick, "integrator": integrator, "wait_idle": wait, "length": LENGTH, "height": HEIGHT,
               "speed": SPEED}
    attrs = provenance_attrs(options, max(threads), time.perf_counter() - start, extra={
        **machine_info(), "load_average_start": list(load), "load_average_end": list(end_load),
        "benchmark": "sphlab open-boundary bookkeeping cost (thesis Table 6.2)"})
    busy = [r["case"] for r in records if r["idle_cpus"] < r["threads"] - 0.3 or r["cpu_share"] < CPU_SHARE_MIN]
    return {"benchmark": "open_boundaries", "target_pct": TARGET_PCT, "target_particles": TARGET_SIZE,
            "phases": list(PHASES), "cases": records, "provenance": attrs,
            "busy_machine_cases": busy,
            "note": f"fastest of {repeats} interleaved runs per case and per baseline; timings exclude building "
                    "and warm-up (one buffer transit for the channel, 10 steps for the periodic baseline); "
                    "'open b.' = the engine's open_boundaries phase (insertion/removal + buffer extrapolation); "
                    "events = particles created + deleted in the timed steps; layers = created / particles "
                    "per inflow layer; CPU share = this process's CPU time in the timed steps / (wall x "
                    "threads): near 1 when nothing else ran"}


def write_report(report: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """``out/bench/open_boundaries.json`` and ``.md``."""
    folder = out / "bench"
    folder.mkdir(parents=True, exist_ok=True)
    js, md = folder / "open_boundaries.json", folder / "open_boundaries.md"
    js.write_text(json.dumps(report, indent=2, default=json_default) + "\n")
    prov = report["provenance"]
    text = [f"# Open-boundary bookkeeping cost ({report['cases'][0]['integrator']}, "
            f"{', '.join(str(t) for t in sorted({r['threads'] for r in report['cases']}))} thread(s))", "",
            markdown_table(report["cases"]), "", *[f"- {line}" for line in target_lines(report["cases"])],
            f"- {report['note']}",
            f"- machine: {prov.get('cpu_model')}, {prov.get('cpu_count')} CPUs; load average "
            f"{json.loads(prov['load_average_start'])[0]:.2f} at start, {json.loads(prov['load_average_end'])[0]:.2f} "
            f"at end; git {prov.get('git_commit')}; command `{prov.get('command_line')}`"]
    if report["busy_machine_cases"]:
        text.append(f"- WARNING: another process held a CPU before or during {', '.join(report['busy_machine_cases'])}")
    md.write_text("\n".join(text) + "\n")
    return js, md


def parse_sizes(text: str | None, default: Sequence[float]) -> list[float]:
    """'1e4,1e5' -> [10000.0, 100000.0]; '' -> []."""
    if text is None:
        return list(default)
    return [float(s) for s in text.split(",") if s.strip()]


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m sphlab.bench_open", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", type=Path, help="writes OUT/bench/open_boundaries.{json,md}")
    ap.add_argument("--quick", action="store_true", help="~2e3 particles, 3 recycled layers, one repeat, no wait")
    ap.add_argument("--sizes", default=None, help="channel sizes, outlet removing fluid (default 1e4,1e5)")
    ap.add_argument("--walls-sizes", default=None, help="sizes with walls and the extrapolating outlet (default 1e5)")
    ap.add_argument("--threads", default="2", help="thread counts, e.g. 1,2 (default 2)")
    ap.add_argument("--integrator", default="verlet", choices=("verlet", "symplectic"))
    ap.add_argument("--repeats", type=int, default=None, help="interleaved repeats, fastest kept (default 2; 1 quick)")
    ap.add_argument("--wait-idle", type=float, default=None,
                    help="before each timed run, wait up to this many s for enough idle CPUs (default 30; 0 quick)")
    args = ap.parse_args(argv)
    sizes = parse_sizes(args.sizes, (2e3,) if args.quick else (1e4, 1e5))
    walls_sizes = parse_sizes(args.walls_sizes, (2e3,) if args.quick else (1e5,))
    threads = [int(t) for t in args.threads.split(",")]
    repeats = max(1, args.repeats or (1 if args.quick else 2))
    wait = args.wait_idle if args.wait_idle is not None else (0.0 if args.quick else 30.0)
    load = os.getloadavg()
    print(f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} CPUs")
    report = run_benchmark(sizes, walls_sizes, threads, repeats, args.quick, args.integrator, wait)
    js, md = write_report(report, args.out)
    print("\n" + markdown_table(report["cases"]))
    for line in target_lines(report["cases"]):
        print(line)
    if report["busy_machine_cases"]:
        print(f"WARNING: another process held a CPU before or during {', '.join(report['busy_machine_cases'])} "
              f"(idle CPUs before < threads - 0.3 or CPU share < {CPU_SHARE_MIN}): those timings are pessimistic")
    print(f"load average at end: {os.getloadavg()[0]:.2f}; wrote {js} and {md}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
