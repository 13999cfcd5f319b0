"""The matched DualSPHysics case: ``python -m sphlab.bench --case dualsphysics --out DIR``.

DualSPHysics v5.4's 2-D validation dam break CaseDambreakVal2D at dp = 0.005 m
(:func:`dualsphysics_scene`), timed over its whole first 0.03 s at 1 and 2 threads after waiting
for idle CPUs, each repeat also as two 1-thread copies at once (the host's ceiling for the
2-thread speed-up), against the issue's anchors for DualSPHysics' CPU solver on this machine
kind. Writes ``DIR/bench/dualsphysics.{json,md}``. With ``--intermittent-load BURN_MS,SLEEP_MS``
every run (and the ceiling) is timed beside a process that takes a core in bursts, as another
job on a shared host does (``DIR/bench/dualsphysics_intermittent.{json,md}``).
A benchmark, not a test: the numbers depend on the machine and on its load.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import statistics
import time
from pathlib import Path
from typing import Any, Sequence

from sphlab import geometry
from sphlab.bench import G, machine_info, mean_neighbours, ratio_text
from sphlab.bench_load import busy_core, parse_duty
from sphlab.bench_timing import time_full_runs_interleaved
from sphlab.provenance import provenance_attrs
from sphlab.scene import ArtificialViscosity, Domain, Fluid, Output, Physics, Scene, SoundSpeed, Wall

# DualSPHysics v5.4's 2-D validation dam break (examples/main/01_DamBreak/CaseDambreakVal2D) at
# dp = 0.005 m and the anchors for its CPU solver on this 2-core machine kind.
DUALSPHYSICS = {
    "case": "CaseDambreakVal2D", "particle_spacing": 0.005, "column": (1.0, 2.0), "tank": (4.0, 3.0),
    "smoothing_length_factor": 1.414, "alpha": 0.02, "delta": 0.1, "courant": 0.2, "sound_speed_coefficient": 20.0,
    "end_time": 0.03, "particles": 82001, "steps": 1885,
    "particle_steps_per_s": {1: 1.65e6, 2: 3.2e6}, "range_2_threads": (3.1e6, 3.3e6), "target_2_threads": 4.8e6,
}
# Wall rows: the rows within 2h = 2.83 dp of the first fluid row (at dp and 2 dp; a third row would
# be at 3 dp, outside the support), so the nearest fluid particle still has a full support.
# geometry.wall_layers rounds 2h/dp up (3 rows); DualSPHysics' case has a single row.
DUALSPHYSICS_WALL_LAYERS = 2


def dualsphysics_scene(particle_spacing: float = DUALSPHYSICS["particle_spacing"],
                       end_time: float = DUALSPHYSICS["end_time"]) -> Scene:
    """The matched DualSPHysics dam break: a 1 m x 2 m column in an open-top 4 m x 3 m tank,
    Wendland kernel, h/dp = 1.414, artificial viscosity alpha = 0.02, delta = 0.1 density diffusion
    (Fourtakas form, as DualSPHysics' DDT type 2), Verlet, CFL 0.2, c_s = 20 sqrt(g 2 m),
    hydrostatic initial density; diagnostics every 0.01 s, no probes."""
    d = DUALSPHYSICS
    dp, (a, height), (length, tank_height) = particle_spacing, d["column"], d["tank"]
    layers = DUALSPHYSICS_WALL_LAYERS
    pad = (layers + 1) * dp
    return Scene(
        name="dambreak_dualsphysics_2d", particle_spacing=dp, smoothing_length_factor=d["smoothing_length_factor"],
        domain=Domain((-pad, -pad), (length + pad, tank_height + pad)),
        physics=Physics(sound_speed=SoundSpeed(math.sqrt(G * height), d["sound_speed_coefficient"]),
                        viscosity=ArtificialViscosity(d["alpha"]), density_diffusion=d["delta"],
                        courant=d["courant"], kernel="wendland", integrator="verlet"),
        end_time=end_time, fluids=[Fluid(geometry.box((0.0, 0.0), (a, height), dp))],
        walls=[Wall(geometry.tank_walls((0.0, 0.0), (length, tank_height), dp, layers, open_top=True), name="tank")],
        hydrostatic_surface=height, output=Output(diagnostics_interval=min(0.01, end_time)),
        parameters={"matches": d["case"], "particle_spacing": dp, "wall_layers": layers})


def dualsphysics_case(threads: Sequence[int], repeats: int, wait: float, quick: bool = False,
                      rounds: int = 20) -> list[dict[str, Any]]:
    """The matched DualSPHysics dam break timed over its whole 0.03 s at each thread count (fastest
    of ``repeats`` runs, each after waiting up to ``wait`` s for idle CPUs); ``quick`` runs a coarse
    version (dp = 0.02 m, 0.005 s) of the same scene. With 1 thread among ``threads``, each repeat
    also runs as many 1-thread copies at once as the largest thread count: the machine's ceiling
    for that speed-up. Within a repeat the runs are interleaved (:func:`time_full_runs_interleaved`,
    ``rounds`` parts of the end time each), so each repeat's speed-up and ceiling come from the
    same minutes of the host (``efficiency_vs_ceiling_per_repeat``); the headline
    ``efficiency_vs_ceiling`` takes the fastest of each over the repeats, which may mix them."""
    from sphlab.bench_scaling import wait_idle  # imports sphlab.bench: import here, not at the top

    scene = dualsphysics_scene(0.02, 0.005) if quick else dualsphysics_scene()
    copies = max(threads) if 1 in threads and max(threads) > 1 else 0
    variants = {str(t): (t, 1) for t in threads} | ({"copies": (1, copies)} if copies else {})
    best: dict[int, dict[str, Any]] = {}
    copies_wall, per_repeat = math.inf, []
    for _ in range(repeats):
        idle = wait_idle(max(threads) - 0.3, wait)
        recs = time_full_runs_interleaved(scene, variants, rounds)
        for t in threads:
            rec = {**recs[str(t)], "idle_cpus": idle}
            print(f"  dualsphysics: N={rec['particles']} threads={t} steps={rec['steps']} {rec['wall_time']:.2f} s "
                  f"{rec['particle_steps_per_s'] / 1e6:.2f} Mpart-steps/s (load {rec['load_1min']:.2f}, "
                  f"{idle:.2f} CPUs idle before, CPU share {rec['cpu_share']:.2f})", flush=True)
            if t not in best or rec["wall_time"] < best[t]["wall_time"]:
                best[t] = rec
        if copies:
            wall = recs["copies"]["wall_time"]
            # this repeat's efficiency: speed-up t1/tN over the ceiling copies t1/t_copies
            per_repeat.append(wall / (copies * recs[str(copies)]["wall_time"]))
            print(f"  dualsphysics: {copies} 1-thread copies at once {wall:.2f} s; this repeat's {copies}-thread "
                  f"efficiency vs ceiling {per_repeat[-1]:.2f}", flush=True)
            copies_wall = min(copies_wall, wall)
    fluid_nb, all_nb = mean_neighbours(scene)
    d = DUALSPHYSICS
    for rec in best.values():
        rec.update(mean_neighbours=fluid_nb, mean_neighbours_all=all_nb,
                   interactions_per_s=rec["particles"] * all_nb * rec["steps"] / rec["wall_time"],
                   speedup=best[min(best)]["wall_time"] / rec["wall_time"] if min(best) == 1 else math.nan,
                   dualsphysics_particle_steps_per_s=d["particle_steps_per_s"].get(rec["threads"], math.nan),
                   particles_vs_dualsphysics=rec["particles"] / d["particles"] - 1.0,
                   steps_vs_dualsphysics=rec["steps"] / d["steps"] - 1.0)
        rec["ratio_to_dualsphysics"] = rec["particle_steps_per_s"] / rec["dualsphysics_particle_steps_per_s"]
        rec["ratio_to_target"] = (rec["particle_steps_per_s"] / d["target_2_threads"]
                                  if rec["threads"] == 2 else math.nan)
        # copies x one run's work in copies_wall, over one run's rate
        ceiling = (copies * best[1]["wall_time"] / copies_wall
                   if copies and rec["threads"] == copies and math.isfinite(copies_wall) else math.nan)
        rec["speedup_ceiling"] = ceiling
        rec["efficiency_vs_ceiling"] = rec["speedup"] / ceiling
        rec["copies_wall_time"] = copies_wall if rec["threads"] == copies else math.nan
        rec["efficiency_vs_ceiling_per_repeat"] = per_repeat if rec["threads"] == copies else []
        # the typical repeat: steadier than the fastest-of-each headline on a host whose speed moves
        rec["efficiency_vs_ceiling_median"] = (statistics.median(per_repeat) if rec["threads"] == copies and per_repeat
                                               else math.nan)
    return [best[t] for t in sorted(best)]


def dualsphysics_markdown(records: list[dict[str, Any]], quick: bool) -> str:
    """The DualSPHysics comparison as a Markdown report."""
    d = DUALSPHYSICS
    lo, hi = d["range_2_threads"]

    lines = [f"# sphlab on DualSPHysics' {d['case']} (dp = {d['particle_spacing']} m, first {d['end_time']} s)"
             + (" - QUICK coarse version (dp = 0.02 m, 0.005 s), not the matched case" if quick else ""), "",
             "| threads | N (DualSPHysics 82001) | steps (DualSPHysics 1885) | wall (s) | Mpart-steps/s | "
             "DualSPHysics Mpart-steps/s | sphlab / DualSPHysics | / target 4.8e6 | Minteract/s | neighbours "
             "fluid/all | sort/inter/integ/probes % | speed-up | ceiling | efficiency vs ceiling | load | idle CPUs | "
             "CPU share |",
             "|" + "---|" * 17]
    for r in records:
        split = "/".join(f"{100 * t / r['wall_time']:.0f}" for t in r["phase_time"])
        dsph = (f"{d['particle_steps_per_s'][1] / 1e6:.2f}" if r["threads"] == 1 else
                f"{lo / 1e6:.1f}-{hi / 1e6:.1f}" if r["threads"] == 2 else "-")
        ratio = (f"{r['particle_steps_per_s'] / hi:.2f}-{r['particle_steps_per_s'] / lo:.2f}" if r["threads"] == 2
                 else f"{r['ratio_to_dualsphysics']:.2f}")
        target = f"{r['ratio_to_target']:.2f}" if r["threads"] == 2 else "-"
        lines.append(f"| {r['threads']} | {r['particles']} ({100 * r['particles_vs_dualsphysics']:+.1f} %) | "
                     f"{r['steps']} ({100 * r['steps_vs_dualsphysics']:+.1f} %) | {r['wall_time']:.2f} | "
                     f"{r['particle_steps_per_s'] / 1e6:.2f} | {dsph} | {ratio} | {target} | "
                     f"{r['interactions_per_s'] / 1e6:.1f} | {r['mean_neighbours']:.1f}/{r['mean_neighbours_all']:.1f} | "
                     f"{split} | {r['speedup']:.2f} | {ratio_text(r['speedup_ceiling'])} | {ratio_text(r['efficiency_vs_ceiling'])} | "
                     f"{r['load_1min']:.2f} | {r['idle_cpus']:.2f} | "
                     f"{r['cpu_share']:.2f} |")
    lines += ["", f"- scene: fluid {d['column'][0]:g} m x {d['column'][1]:g} m ({records[0]['fluid_particles']} "
              f"particles) in an open-top {d['tank'][0]:g} m x {d['tank'][1]:g} m tank with "
              f"{DUALSPHYSICS_WALL_LAYERS} wall rows (DualSPHysics: one row, 80000 fluid + 2001 boundary); "
              f"Wendland, h/dp = {d['smoothing_length_factor']}, artificial viscosity alpha = {d['alpha']}, "
              f"delta = {d['delta']} (Fourtakas), Verlet (Euler step every 10 steps; DualSPHysics: 40), "
              f"CFL {d['courant']}, c_s = {d['sound_speed_coefficient']:g} sqrt(g 2 m), hydrostatic start",
              "- timed: the whole run from t = 0 to the end time (every step), scene building excluded; the runs of "
              "a repeat (each thread count, the 1-thread copies) advanced in turn, 1/20 of the end time each, so "
              "that the host's drift hits them alike; fastest of the repeats (the efficiency vs ceiling of each "
              "repeat alone, below, keeps to one repeat's minutes); speed-up = 1-thread wall / this wall; 2-thread ratio to DualSPHysics given "
              "against its 3.1-3.3e6 range; neighbours within 2h at t = 0, self included; CPU share = process CPU "
              "time / (wall x threads), near 1 when nothing else ran; ceiling = throughput of as many 1-thread "
              "copies run at once as threads over one 1-thread run's (fastest repeat of each), what the host gives "
              "independent runs; efficiency vs ceiling = speed-up / ceiling"]
    for r in records:
        eff = [f"{e:.2f}" for e in r.get("efficiency_vs_ceiling_per_repeat", [])]
        if eff:
            lines.append(f"- efficiency vs ceiling of each repeat alone (its copies' wall over {r['threads']} x its "
                         f"{r['threads']}-thread wall): {', '.join(eff)}; median "
                         f"**{r['efficiency_vs_ceiling_median']:.2f}**")
    return "\n".join(lines)


def write_dualsphysics(records: list[dict[str, Any]], out: Path, quick: bool, attrs: dict[str, Any],
                       duty: tuple[float, float] | None = None) -> tuple[Path, Path]:
    """DIR/bench/dualsphysics.{json,md} (``dualsphysics_intermittent.*`` with ``duty``, the burner's
    (burn_ms, sleep_ms), so that a loaded run does not overwrite the quiet one)."""
    import json

    bench_dir = out / "bench"
    bench_dir.mkdir(parents=True, exist_ok=True)
    md = dualsphysics_markdown(records, quick)
    if duty:
        md += (f"\n- run beside a process burning a core {duty[0]:g} ms of every {sum(duty):g} ms "
               f"(`--intermittent-load {duty[0]:g},{duty[1]:g}`): the 1-thread runs, the 2-thread runs and the "
               "1-thread copies of the ceiling all under that load")
    md += (f"\n- machine: {attrs.get('cpu_model')}, {attrs.get('cpu_count')} CPUs; engine flags "
           f"`{attrs.get('compiler_flags')}`; git {attrs.get('git_commit', '?')}\n")
    stem = "dualsphysics_intermittent" if duty else "dualsphysics"
    js, mdp = bench_dir / f"{stem}.json", bench_dir / f"{stem}.md"
    js.write_text(json.dumps({"dualsphysics": DUALSPHYSICS | {"particle_steps_per_s": {
        str(k): v for k, v in DUALSPHYSICS["particle_steps_per_s"].items()}}, "quick": quick,
        "records": records, "attrs": attrs, "intermittent_load_ms": list(duty) if duty else None},
        indent=1, default=str))
    mdp.write_text(md)
    return js, mdp


def run_dualsphysics(args: argparse.Namespace) -> None:
    """The --case dualsphysics part of main: time, print and write DIR/bench/dualsphysics.{json,md}."""
    threads = [int(t) for t in args.threads.split(",")]
    repeats = max(1, args.repeats or (1 if args.quick else 3))  # 3: a median repeat (the host moves)
    duty = parse_duty(args.intermittent_load)
    # beside the burner the CPUs are never idle: do not wait for them
    wait = args.wait_idle if args.wait_idle is not None else (0.0 if args.quick or duty else 60.0)
    load = os.getloadavg()
    print(f"DualSPHysics case: load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
          + (f"; beside a process burning a core {duty[0]:g} ms of every {sum(duty):g} ms" if duty else ""))
    start = time.perf_counter()
    with busy_core(duty) if duty else contextlib.nullcontext():
        records = dualsphysics_case(threads, repeats, wait, args.quick)
    attrs = provenance_attrs({"threads": threads, "repeats": repeats, "wait_idle": wait, "quick": args.quick,
                              "intermittent_load_ms": list(duty) if duty else "none"},
                             max(threads), time.perf_counter() - start, extra={
                                 **machine_info(), "load_average_start": list(load),
                                 "load_average_end": list(os.getloadavg()),
                                 "physics": repr(dualsphysics_scene(0.05, 0.001).physics)})
    js, md = write_dualsphysics(records, args.out, args.quick, attrs, duty)
    print(md.read_text())
    print(f"wrote {js} and {md}")
