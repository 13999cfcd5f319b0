"""Benchmark variants in persistent worker processes, advanced side by side.

A variant that cannot share a process with the others (another build of the engine, another
OpenMP wait policy: libgomp reads it once, when it loads) runs in its own Python process, which
builds its simulations, warms them up and then advances them chunk by chunk on request, while the
others are stopped (SIGSTOP: an idle OpenMP team that spins, as OMP_WAIT_POLICY=ACTIVE's does,
would otherwise take a core from the variant whose turn it is); so the host's drift hits every
variant alike, as :func:`sphlab.bench_timing.time_side_by_side` does within one process. Used by
:mod:`sphlab.bench_levers` (``--side-by-side``) and :mod:`sphlab.bench_scaling` (wait policies).
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from typing import Any, Sequence

SETTLE_S = 0.01  # pause before each side-by-side chunk (side_by_side_runs)


def load_engine(extension: str) -> Any:
    """Load ``extension`` as sphlab._engine before anything imports the installed one."""
    import importlib.util

    import sphlab  # the package only: the engine is loaded below

    if "OMP_WAIT_POLICY" not in os.environ:  # as sphlab.engine does, before libgomp loads
        os.environ.setdefault("GOMP_SPINCOUNT", sphlab.GOMP_SPINCOUNT_DEFAULT)

    spec = importlib.util.spec_from_file_location("sphlab._engine", extension)
    mod = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    sys.modules["sphlab._engine"] = mod
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    sphlab._engine = mod  # type: ignore[attr-defined]
    return mod


# Study scenes a variant can be timed on besides the dam break (``spec["scene"]``): the smoke
# preset's scene of the study (or the preset a third entry names), with these parameters. They
# exercise what the dam break does not: open-boundary buffers and walls at outlets, shifting,
# bodies, symmetry planes, SPS.
STUDY_SCENES = {
    "square_jet": ("jet", {"case": "square-flat"}),  # 3-D, ~5 000 particles, shifting
    "plane_jet": ("jet", {"case": "plane"}),         # 2-D
    "cylinder": ("cylinder", {}),                     # 2-D, a body in an open channel
    "cube": ("cube", {}),                             # 3-D, a body in an open channel
    "hull": ("hull", {}),                             # 3-D, a moving body, a symmetry plane
    "hull_sps": ("hull", {"viscosity_model": "sps"}), # the same with laminar + SPS viscosity
    "hull_quick": ("hull", {}, "quick"),              # the quick preset's hull (make study-hull), 38 484
}


# Timing-spec scene -> sphlab.bench_scaling.scene_for's name: the periodic 2-D Taylor-Green vortex (no
# walls), the periodic 3-D one, the 3-D still-water tank and the still-water layer (periodic across).
SCALING_SCENES = {"taylor_green": "taylor_green_2d", "taylor_green_3d": "taylor_green_3d",
                  "still_water_3d": "still_water_3d", "still_water_layer_3d": "still_water_layer_3d"}


def timed_scene(spec: dict[str, Any]) -> Any:
    """The scene a timing spec names: ``spec["scene"]`` from :data:`STUDY_SCENES`, else the dam break
    of :mod:`sphlab.bench` (``dim``, ``resolution``, ``inviscid``), its matched DualSPHysics dam break
    (``"dualsphysics"``) or a scaling-benchmark scene (:data:`SCALING_SCENES`, ``size``), with
    ``physics`` replaced."""
    from sphlab import bench, bench_dualsphysics, study

    name = spec.get("scene", "dambreak")
    if name in STUDY_SCENES:
        study_name, overrides, *preset = STUDY_SCENES[name]  # the smoke preset unless a third entry names one
        mod = study.load(study_name)
        scene = mod.build(study.parameters(mod, preset[0] if preset else "smoke", overrides))
    elif name == "dualsphysics":  # the matched DualSPHysics dam break of the target (82 001 particles)
        scene = bench_dualsphysics.dualsphysics_scene()
    elif name in SCALING_SCENES:  # the scaling benchmark's scenes, about spec["size"] particles
        from sphlab.bench_scaling import scene_for

        scene = scene_for(SCALING_SCENES[name], spec.get("size", 1e4))
    elif name != "dambreak":
        raise ValueError(f"scene {name!r}: expected 'dambreak', 'dualsphysics', one of {sorted(SCALING_SCENES)} or "
                         f"one of {sorted(STUDY_SCENES)}")
    elif spec.get("dim", 2) == 3:
        scene = bench.dambreak_3d_scene(spec["resolution"], "verlet")
    else:
        scene = bench.dambreak_scene(spec["resolution"], "verlet", spec["inviscid"])
    return with_physics(scene, spec.get("physics", {}))


def with_physics(scene: Any, physics: dict[str, Any]) -> Any:
    """``scene`` with the Physics fields in ``physics`` replaced (a scene variant)."""
    if physics:
        scene.physics = dataclasses.replace(scene.physics, **physics)
    return scene


def chunk_worker(spec: dict[str, Any]) -> None:
    """Subprocess side of :func:`side_by_side_runs`: build the scene's simulation (:func:`timed_scene`)
    at every thread count (with the engine's thread governor where ``spec["adapt_threads"]``),
    warm them up, print READY, then for each line "THREADS STEPS" on stdin advance that simulation
    STEPS steps and print its wall time; an empty line ends it, with the records on a RESULT line
    (per thread count, and ``idle_cpu_seconds``: the process's CPU time between its turns)."""
    load_engine(spec["extension"])
    from sphlab.bench_timing import TimedVariant, cpu_seconds  # after load_engine: the variant's engine

    scene = timed_scene(spec)
    timed = {t: TimedVariant(scene, t, 1, spec["warmup"], spec.get("adapt_threads", False)) for t in spec["threads"]}
    print("READY", flush=True)
    idle_cpu, replied = 0.0, cpu_seconds()
    for line in sys.stdin:
        idle_cpu += cpu_seconds() - replied  # between the last reply and this command: others' turns
        if not line.strip():
            break
        t, k = (int(x) for x in line.split())
        before = timed[t].wall
        timed[t].advance(k)
        print(f"WALL {timed[t].wall - before!r}", flush=True)
        replied = cpu_seconds()
    records: dict[str, Any] = {str(t): {k: v for k, v in timed[t].record().items()
                                        if k in ("particles", "threads", "steps", "wall_time", "phase_time",
                                                 "particle_steps_per_s", "load_1min", "cpu_share",
                                                 "reduced_thread_steps")}
                               for t in spec["threads"]}
    records["idle_cpu_seconds"] = idle_cpu
    print("RESULT " + json.dumps(records), flush=True)


def side_by_side_runs(names: Sequence[str], specs: dict[str, dict[str, Any]], threads: Sequence[int], steps: int,
                      chunk_steps: int, envs: dict[str, dict[str, str]] | None = None,
                      preambles: dict[str, str] | None = None, settle: float = SETTLE_S
                      ) -> tuple[dict[str, dict[str, Any]], dict[str, list[dict[str, Any]]]]:
    """Every variant's build in its own persistent process (:func:`chunk_worker`), all advanced in
    turn ``chunk_steps`` steps at a time, so the host's drift hits every build alike, as
    :mod:`sphlab.bench_interleaved` does for scene variants. The processes start one after another
    (each builds and warms up alone), and the others are stopped (SIGSTOP) while
    one advances: the idle OpenMP threads of a process that spins at its barriers (libgomp's default
    spins about 300 000 times; OMP_WAIT_POLICY=ACTIVE never stops) would otherwise take a core from
    the one whose turn it is. Each result's ``idle_cpu_seconds`` is the CPU its process used between
    its turns (about 0 when the stops work). ``envs`` / ``preambles``: a variant's process
    environment and Python run before the worker (the OpenMP wait policies of
    :mod:`sphlab.bench_scaling`); each result's ``stderr`` is that process's standard error.
    ``settle``: seconds of pause before each chunk."""
    procs: dict[str, subprocess.Popen] = {}

    def reply(n: str, tag: str) -> str:
        line = procs[n].stdout.readline()  # type: ignore[union-attr]
        if not line.startswith(tag):
            procs[n].kill()
            err = procs[n].communicate()[1]
            raise RuntimeError(f"worker {n}: expected {tag}, got {line!r} (exit {procs[n].poll()}):\n{err[-3000:]}")
        return line[len(tag):].strip()

    def send(n: str, line: str) -> None:  # the line waits in the pipe; then the worker goes on
        procs[n].stdin.write(line + "\n")  # type: ignore[union-attr]
        procs[n].stdin.flush()  # type: ignore[union-attr]
        os.kill(procs[n].pid, signal.SIGCONT)

    try:
        for n in names:  # one at a time: no variant's build and warm-up compete with another's
            code = (preambles or {}).get(n, "") + f"from sphlab.bench_processes import chunk_worker; chunk_worker({specs[n]!r})"
            procs[n] = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True, bufsize=1, env=(envs or {}).get(n),
                                        start_new_session=True)  # a terminal's Ctrl-Z / fg does not resume it
            reply(n, "READY")
            os.kill(procs[n].pid, signal.SIGSTOP)
        chunks: dict[str, list[dict[str, Any]]] = {n: [] for n in names}
        done, turn = 0, 0
        while done < steps:
            k = min(chunk_steps, steps - done)
            order = list(names[turn % len(names):]) + list(names[:turn % len(names)])  # rotate who goes first
            for n in order:
                for t in threads:
                    time.sleep(settle)
                    send(n, f"{t} {k}")
                    chunks[n].append({"threads": t, "steps": k, "wall_time": float(reply(n, "WALL"))})
                os.kill(procs[n].pid, signal.SIGSTOP)
            done += k
            turn += 1
        results = {}
        for n in names:
            send(n, "")
            results[n] = json.loads(reply(n, "RESULT"))
            results[n]["stderr"] = procs[n].communicate(timeout=60)[1]
        return results, chunks
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
