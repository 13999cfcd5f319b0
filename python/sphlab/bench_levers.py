"""Engine levers one by one (issue "Levers to try"): ``python -m sphlab.bench_levers --out DIR``.

Each lever (the table in :mod:`sphlab.bench_lever_variants`) is an engine build variant selected
by a compiler flag or a preprocessor macro (the default build is the release engine; every
macro's default is the current behaviour), or the
engine of an earlier commit (``Variant.commit``: a lever that replaced code, against its past), or,
for "unused physics costs nothing", a scene variant on the default build. Every variant's extension
is built once with pip into its own scratch directory (``--scratch``, default
``/tmp/sphlab_levers/<variant>``; CMake option ``SPHLAB_EXTRA_FLAGS``, see engine/CMakeLists.txt)
and reused while the engine sources and the flags are unchanged. Each measurement runs in a
fresh subprocess that loads that variant's ``_engine`` in place of the installed one (the Python
side is the current package), so all variants run in one benchmark invocation, interleaved
repeat by repeat, each timed step after waiting for idle CPUs; the fastest repeat of each
(variant, threads) is kept and reported as the time ratio variant / default (< 1: faster).

Scene: the 1e5-particle 2-D dam break of :mod:`sphlab.bench` (h/dx = 1.3, Verlet, full physics),
a fixed number of steps after a warm-up. Correctness of each variant: a digest of the dam-break
smoke run (positions, velocities, densities of its snapshots and its probe series) and of a
Taylor-Green run, compared with the default build's (bitwise identical or not), and for variants
that change results, the change in the dam-break impact time and in the Taylor-Green
max-velocity error. ``--vec-report`` adds what GCC's ``-fopt-info-vec-missed`` says about the
interaction loop. Writes ``DIR/bench/levers.{json,md}``. A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from sphlab.bench_lever_variants import NOT_TRIED, VARIANTS, Variant
from sphlab.bench_load import busy_core, parse_duty
from sphlab.bench_processes import SCALING_SCENES, STUDY_SCENES, load_engine, side_by_side_runs, timed_scene, with_physics

# The source tree the variants are built from: the working directory (make runs in the checkout),
# else the tree this file lies in when imported from a checkout.
ROOT = next((p for p in (Path.cwd(), Path(__file__).resolve().parents[2]) if (p / "engine" / "CMakeLists.txt").is_file()),
            Path.cwd())


SCRATCH = Path("/tmp/sphlab_levers")
ENGINE_SOURCES = ("engine", "CMakeLists.txt", "pyproject.toml")
ACCURACY_VERSION = 2  # bump when accuracy_numbers changes (invalidates the cached results checks)


# ------------------------------------------------------------------------------------------------
# Builds


def source_digest(root: Path) -> str:
    """Hash of the engine sources and build files (a variant is rebuilt when it changes)."""
    h = hashlib.sha256()
    for name in ENGINE_SOURCES:
        p = root / name
        files = sorted(f for f in p.rglob("*") if f.is_file()) if p.is_dir() else [p]
        for f in files:
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def extension_path(site: Path) -> Path | None:
    found = sorted((site / "sphlab").glob("_engine*.so"))
    return found[0] if found else None


def own_build(v: Variant) -> bool:
    """Whether the variant runs its own engine build (else the default one, with a scene change)."""
    return bool(v.flags or v.commit or v.cmake)


def build_variant(name: str, root: Path, scratch: Path) -> Path:
    """The variant's extension, built with pip into scratch/<name>/site unless up to date."""
    v = VARIANTS[name]
    key = f"commit {v.commit}:{v.flags}" if v.commit else f"{source_digest(root)}:{v.flags}"
    key += "".join(f":{k}={value}" for k, value in v.cmake)
    base = scratch / name
    site, stamp = base / "site", base / "stamp"
    if stamp.exists() and stamp.read_text() == key and extension_path(site):
        return extension_path(site)  # type: ignore[return-value]
    base.mkdir(parents=True, exist_ok=True)
    if v.commit:  # that commit's tree, exported from the checkout's history
        tree = base / "src"
        shutil.rmtree(tree, ignore_errors=True)
        tree.mkdir()
        got = subprocess.run(["git", "-C", str(root), "archive", v.commit], capture_output=True)
        if got.returncode != 0:
            raise RuntimeError(f"variant {name} is the engine of commit {v.commit}, which git cannot export from "
                               f"{root} ({got.stderr.decode().strip()}); a shallow clone needs `git fetch --unshallow`")
        subprocess.run(["tar", "-x", "-C", str(tree)], input=got.stdout, check=True)
        root = tree
    cmd = [sys.executable, "-m", "pip", "install", "--no-build-isolation", "--no-deps", "-q", "--upgrade",
           "--target", str(site), "-C", f"build-dir={base / 'build'}",
           "-C", f"cmake.define.SPHLAB_EXTRA_FLAGS={v.flags}",
           *[arg for k, value in v.cmake for arg in ("-C", f"cmake.define.{k}={value}")], str(root)]
    print(f"building {name} ({v.flags or 'release flags'}): {shlex.join(cmd)}", flush=True)
    start = time.perf_counter()
    subprocess.run(cmd, check=True)
    print(f"  built {name} in {time.perf_counter() - start:.0f} s", flush=True)
    stamp.write_text(key)
    ext = extension_path(site)
    if ext is None:
        raise RuntimeError(f"{name}: no _engine extension in {site}")
    return ext


# ------------------------------------------------------------------------------------------------
# Worker (runs in a subprocess with one variant's extension)


def _digest(arrays: Sequence[Any]) -> str:
    import numpy as np

    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def accuracy_numbers(state_file: str | None = None, physics: dict[str, Any] | None = None) -> dict[str, Any]:
    """Dam-break smoke run (impact time, digest) and Taylor-Green nx = 50 to t = 0.5 (error, digest);
    the final states go to ``state_file`` (npz) for the comparison with the default build. ``physics``:
    the Physics fields a scene variant replaces."""
    import numpy as np

    from sphlab import scenes
    from sphlab.run import run
    from sphlab.studies import dambreak

    physics = physics or {}
    scene = with_physics(dambreak.build({**dambreak.PRESETS["smoke"], "snapshots_T": [dambreak.PRESETS["smoke"]["end_T"]]}),
                         physics)
    raw = run(scene, threads=2, progress=False)
    derived = dambreak.analyse(raw)
    db = [raw[k].values for k in ("position", "velocity", "density", "floor_kernel_sum", "right_wall_pressure",
                                  "kinetic_energy")]
    tg = run(with_physics(scenes.taylor_green(50), physics), threads=2, progress=False)
    t = float(tg["snapshot_time"][-1])
    vmax = float(np.abs(tg["velocity"].isel(snapshot_time=-1)).max())
    if state_file:
        np.savez(state_file, dambreak_position=raw["position"].values[-1], dambreak_velocity=raw["velocity"].values[-1],
                 dambreak_dx=float(scene.particle_spacing), tg_position=tg["position"].values[-1],
                 tg_velocity=tg["velocity"].values[-1])
    return {"dambreak_pressure_probe": raw["right_wall_pressure"].values[:, 0].tolist(),
            "taylor_green_final_kinetic_energy": float(tg["kinetic_energy"].values[-1]),"dambreak_impact_T": float(derived["impact_time"]),
            "dambreak_peak_wall_pressure": float(derived["peak_wall_pressure"]),
            "dambreak_final_kinetic_energy": float(raw["kinetic_energy"].values[-1]),
            "dambreak_digest": _digest(db),
            "taylor_green_max_velocity_error": abs(vmax / np.exp(-8 * np.pi ** 2 * t / 100.0) - 1.0),
            "taylor_green_digest": _digest([tg[k].values for k in ("position", "velocity", "density")])}


def worker(spec: dict[str, Any]) -> None:
    """Subprocess side: print one RESULT line of JSON."""
    eng = load_engine(spec["extension"])
    from sphlab import bench
    from sphlab.bench_scaling import wait_idle

    out: dict[str, Any] = {"compiler_flags": str(eng.compiler_flags), "extension": spec["extension"]}
    if spec["mode"] == "accuracy":
        out.update(accuracy_numbers(spec.get("state_file"), spec.get("physics")))
    else:
        scene = timed_scene(spec)
        out["timings"] = []
        for t in spec["threads"]:
            idle = wait_idle(t - 0.3, spec["wait"])
            rec = bench.time_case(scene, t, spec["steps"], spec["warmup"])
            out["timings"].append({k: rec[k] for k in ("particles", "threads", "steps", "wall_time", "phase_time",
                                                       "particle_steps_per_s", "load_1min", "cpu_share")}
                                  | {"idle_cpus": idle})
    print("RESULT " + json.dumps(out))


def call_worker(spec: dict[str, Any]) -> dict[str, Any]:
    code = f"from sphlab.bench_levers import worker; worker({spec!r})"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=3600)
    if r.returncode != 0 or "RESULT " not in r.stdout:
        raise RuntimeError(f"worker {spec.get('variant')} failed:\n{r.stdout[-2000:]}\n{r.stderr[-4000:]}")
    return json.loads(r.stdout.split("RESULT ", 1)[1])


# ------------------------------------------------------------------------------------------------
# Vectorisation report


def vec_report(build_dir: Path, out_file: Path) -> dict[str, Any]:
    """Recompile dispatch_2d.cpp (the 2-D interaction loops) with -fopt-info-vec-missed/-optimized (and
    -fno-lto, so that the vectoriser runs in this compile) and summarise the messages about
    interaction.hpp, half_pair_batch.hpp and cell_list.hpp."""
    import shutil

    ninja = shutil.which("ninja") or str(Path(sys.executable).parent / "ninja")
    cmds = subprocess.run([ninja, "-C", str(build_dir), "-t", "commands"], capture_output=True, text=True,
                          check=True).stdout.splitlines()
    cmd = next(c for c in cmds if "dispatch_2d.cpp" in c and " -c " in c)
    args = shlex.split(cmd)
    k = args.index("-o")
    args[k + 1] = "/dev/null"
    drop = {i + 1 for i, a in enumerate(args) if a in ("-MT", "-MF")}
    args = [a for i, a in enumerate(args) if i not in drop and not a.startswith(("-MD", "-MT", "-MF"))]
    # pybind11 compiles with -flto (the vectoriser then runs at link time): vectorise here instead.
    args.append("-fno-lto")
    res = {}
    for kind in ("missed", "optimized"):
        r = subprocess.run(args + [f"-fopt-info-vec-{kind}"], capture_output=True, text=True, cwd=build_dir)
        lines = [ln for ln in r.stderr.splitlines() if re.search(r"(interaction|half_pair_batch|cell_list)\.hpp:\d+", ln)]
        res[kind] = lines
    out_file.parent.mkdir(parents=True, exist_ok=True)
    out_file.write_text("\n".join(f"[{k}] {ln}" for k, v in res.items() for ln in v) + "\n")

    def by_line(lines: list[str]) -> dict[str, dict[str, int]]:
        agg: dict[str, dict[str, int]] = {}
        for ln in lines:
            m = re.search(r"((?:interaction|half_pair_batch|cell_list)\.hpp:\d+):\d+: (?:missed|optimized): (.*)", ln)
            if not m:
                continue
            reason = re.sub(r"'[^']*'|_\d+|\d+", "#", m.group(2))[:140]
            agg.setdefault(m.group(1), {}).setdefault(reason, 0)
            agg[m.group(1)][reason] += 1
        return agg

    source: dict[str, str] = {}  # the source line each message points at
    for loc in {**by_line(res["missed"]), **by_line(res["optimized"])}:
        fname, line = loc.split(":")
        for root in (Path(a[2:]) for a in args if a.startswith("-I")):
            hits = list(root.rglob(fname))
            if hits:
                source[loc] = hits[0].read_text().splitlines()[int(line) - 1].strip()[:90]
                break
    return {"command": shlex.join(args + ["-fopt-info-vec-missed"]), "missed": by_line(res["missed"]),
            "optimized": by_line(res["optimized"]), "file": str(out_file), "source": source}


# ------------------------------------------------------------------------------------------------
# Report


def verdict(name: str, r1: float | None, r2: float | None, same: bool | None) -> str:
    """Kept or not, by the rule: keep only what pays (> 5 % at every thread count) and keeps results."""
    ratios = [r for r in (r1, r2) if r is not None]
    if name == "default":
        return "baseline"
    if name == "inviscid":
        return "n/a (scene option: unused physics is compiled out already)"
    pays = bool(ratios) and all(r < 0.95 for r in ratios)
    slower = bool(ratios) and all(r > 1.02 for r in ratios)
    if name == "march_native":
        return ("not default: not portable for the wheel (needs per-CPU dispatch)" + ("; pays" if pays else
                "; does not pay" if not any(r < 0.98 for r in ratios) else "; small gain"))
    if pays and same:
        return "pays, bitwise identical: candidate default"
    if pays:
        return "pays but changes results: not default"
    if slower:
        return "slower: not kept (current default kept)"
    return "no gain beyond 5 % (noise level): not kept"


def markdown(report: dict[str, Any]) -> str:
    res, acc = report["results"], report.get("accuracy", {})
    base_acc = acc.get("default")
    lines = ["# Engine levers, one by one (ratios from one run)", "",
             (f"Scene: {report.get('dim', 2)}-D dam break of `sphlab.bench`, N = {report['particles']}, h/dx = 1.3, "
              "Verlet, full physics unless stated; " if report.get("scene", "dambreak") == "dambreak" else
              f"Scene: the matched DualSPHysics dam break of `sphlab.bench` (CaseDambreakVal2D, dp = 5 mm), N = "
              f"{report['particles']}; " if report["scene"] == "dualsphysics" else
              f"Scene: `{SCALING_SCENES[report['scene']]}` of `sphlab.bench_scaling` (Verlet), N = {report['particles']}; "
              if report["scene"] in SCALING_SCENES else
              f"Scene: `{report['scene']}`, the {(STUDY_SCENES[report['scene']][2:] or ('smoke',))[0]} preset's scene "
              f"of the study {STUDY_SCENES[report['scene']][0]} {STUDY_SCENES[report['scene']][1]}, N = {report['particles']} "
              "at the start; ") + (
                 f"{report['steps'] * report['repeats']} timed steps after {report['warmup']} warm-up steps, every "
                 f"variant's build in its own process and all advanced in turn {report.get('chunk_steps')} steps at "
                 "a time (side by side: the host's drift hits them alike)" if report.get("side_by_side") else
                 f"{report['steps']} timed steps after {report['warmup']} warm-up steps; fastest of "
                 f"{report['repeats']} interleaved repeats per (variant, threads), each in a fresh process after "
                 "waiting for idle CPUs") + ". Ratio = variant wall time / default wall time in the same run "
             "(< 1: faster).", "",
             "| lever | variant | what changed | time ratio 1 thr | time ratio 2 thr | Mpart-steps/s 1/2 thr | "
             "results vs default | kept | command |", "|---|---|---|---|---|---|---|---|---|"]
    for name, v in VARIANTS.items():
        if name not in res:
            continue
        r = res[name]
        ratios = {t: r[str(t)]["ratio"] for t in report["threads"] if str(t) in r}
        thr = {t: r[str(t)]["particle_steps_per_s"] / 1e6 for t in report["threads"] if str(t) in r}
        if name == "inviscid":
            same = None
            resnote = "different physics (by design)"
        elif name in acc and base_acc:
            a = acc[name]
            same = (a["dambreak_digest"] == base_acc["dambreak_digest"]
                    and a["taylor_green_digest"] == base_acc["taylor_green_digest"])
            if name == "default":
                resnote = (f"impact T = {a['dambreak_impact_T']:.4f}, TG error "
                           f"{100 * a['taylor_green_max_velocity_error']:.3f} %")
            elif same:
                resnote = "bitwise identical (dam break + Taylor-Green)"
            else:
                ke = a["dambreak_final_kinetic_energy"] / base_acc["dambreak_final_kinetic_energy"] - 1.0
                resnote = (f"differ (roundoff): dam break after T = 3.2: max position diff "
                           f"{a['dambreak_max_position_diff_dx']:.1e} dx, velocity RMS diff "
                           f"{a['dambreak_velocity_rms_rel_diff']:.1e}, KE {ke:+.1e}, impact T "
                           f"{a['dambreak_impact_T'] - base_acc['dambreak_impact_T']:+.1e}; Taylor-Green: "
                           f"position diff {a['tg_max_position_diff_dx']:.1e} dx, velocity RMS diff "
                           f"{a['tg_velocity_rms_rel_diff']:.1e}, max-velocity error "
                           f"{100 * base_acc['taylor_green_max_velocity_error']:.2f} -> "
                           f"{100 * a['taylor_green_max_velocity_error']:.2f} %")
        else:
            same, resnote = None, "not checked"
        r1, r2 = ratios.get(1), ratios.get(2)
        fmt = lambda x: f"{x:.3f}" if x is not None else "-"  # noqa: E731
        cmd = f"`python -m sphlab.bench_levers --variants {name}`" if name != "default" else \
            "`python -m sphlab.bench_levers`"
        changed = v.changed.replace("|", "\\|")  # a table cell
        lines.append(f"| ({v.lever}) | {name} | {changed} | {fmt(r1)} | {fmt(r2)} | "
                     f"{'/'.join(f'{x:.2f}' for x in thr.values())} | {resnote} | "
                     f"{verdict(name, r1, r2, same)} | {cmd} |")
    spread = report.get("default_spread", {})
    if spread:
        lines += ["", "Noise: the default's own repeats spread by " + ", ".join(
            f"{100 * (v - 1):.0f} % at {t} thread(s)" for t, v in spread.items()) +
            " (slowest / fastest); ratios within about 5 % of 1 are not distinguishable from noise here. "
            "Results checks: dam-break smoke preset (to T = 3.2) and Taylor-Green nx = 50 (t = 0.5, shifting), "
            "2 threads; 'bitwise identical' = same digest of every snapshot and probe series. The Taylor-Green "
            "max-velocity error moves by a few tenths of a percent under any roundoff-level change (it reads "
            "one extreme particle of a disordered distribution), so its changes below are roundoff sensitivity, "
            "not accuracy; likewise its particle-by-particle differences grow from roundoff to O(dx) by t = 0.5 (the shifted, disordered particle motion amplifies any perturbation) while the decay it measures does not change."]
    vr = report.get("vec_report")
    lines += ["", "## Not tried", ""] + [f"- {a}: {b}" for a, b in NOT_TRIED]
    if vr:
        lines += ["", "## (g) Vectorisation report of the interaction loop (GCC `-fopt-info-vec-missed`, "
                  "dispatch_2d.cpp, release flags)", ""]
        keep = {"optimized": ("loop vectorized", "loop versioned"),
                "missed": ("not vectorized", "statement clobbers memory: # = sqrt")}
        for kind in ("optimized", "missed"):
            rows = []
            for loc, d in sorted(vr[kind].items()):
                reasons = [f"{reason.strip()} (x{n})" for reason, n in d.items() if reason.strip().startswith(keep[kind])]
                if reasons:
                    rows.append(f"  - `{loc}` `{vr['source'].get(loc, '')}`: " + "; ".join(reasons))
            lines.append(f"- {kind} (loops of all {report.get('rows', 15)} physics rows; SLP basic-block messages "
                         "omitted):" if rows else f"- {kind}: none on interaction.hpp/cell_list.hpp")
            lines += rows
        lines.append(f"- full messages: `{vr['file']}`; command: `{vr['command'][:200]}...`")
    lines += ["", "## Run", "",
              f"- machine: {report['machine'].get('cpu_model')}, {report['machine'].get('cpu_count')} CPUs; "
              f"load average {report['load_start']:.2f} at start, {report['load_end']:.2f} at end; "
              f"git {report.get('git_commit', '?')}",
              f"- command: `{report['command']}`; variants built with `pip install --no-build-isolation --no-deps "
              "--target SCRATCH/<variant>/site -C build-dir=SCRATCH/<variant>/build "
              "-C cmake.define.SPHLAB_EXTRA_FLAGS=<flags> .`",
              "- per-run idle CPUs before timing, load and CPU share are in levers.json"]
    return "\n".join(lines) + "\n"


def accuracy_checks(names: Sequence[str], ext: dict[str, str], scratch: Path) -> dict[str, Any]:
    """The results check of each build variant (untimed), cached in SCRATCH/<build>/accuracy.json
    while the build is unchanged."""
    out: dict[str, Any] = {}
    for n in names:
        if VARIANTS[n].inviscid:
            continue
        build = n if own_build(VARIANTS[n]) else "default"
        checked = n if VARIANTS[n].physics else build  # a scene variant has its own results
        (scratch / checked).mkdir(parents=True, exist_ok=True)
        cache = scratch / checked / "accuracy.json"
        stamp = f"{ACCURACY_VERSION}:{(scratch / build / 'stamp').read_text()}:{VARIANTS[n].physics}"
        state = scratch / checked / "state.npz"
        cached = json.loads(cache.read_text()) if cache.exists() else {}
        if cached.get("stamp") != stamp or not state.exists():
            cached = {"stamp": stamp, **call_worker({"mode": "accuracy", "variant": n, "extension": ext[n],
                                                     "state_file": str(state), "physics": dict(VARIANTS[n].physics)})}
            cache.write_text(json.dumps(cached))
        out[n] = {**cached, "state_file": str(state)}
        print(f"  results check {n}: impact T {cached['dambreak_impact_T']:.5f}, TG error "
              f"{cached['taylor_green_max_velocity_error']:.5f}, digests {cached['dambreak_digest']} "
              f"{cached['taylor_green_digest']}", flush=True)
    if "default" in out:
        for n in out:
            out[n].update(state_difference(out[n]["state_file"], out["default"]["state_file"]))
            out[n]["pressure_probe_max_diff"] = _max_abs_diff(out[n].pop("dambreak_pressure_probe"),
                                                              out["default"]["dambreak_pressure_probe"]) \
                if n != "default" else 0.0
        out["default"].pop("dambreak_pressure_probe", None)
    return out


def _max_abs_diff(a: Sequence[float], b: Sequence[float]) -> float:
    import numpy as np

    x, y = np.asarray(a, float), np.asarray(b, float)
    m = min(len(x), len(y))
    return float(np.nanmax(np.abs(x[:m] - y[:m]))) if m else float("nan")


def state_difference(file: str, reference: str) -> dict[str, float]:
    """Final-state differences to the default build: the largest particle position difference in
    particle spacings and the RMS velocity difference relative to the RMS velocity."""
    import numpy as np

    a, b = np.load(file), np.load(reference)
    out = {}
    for case, dx in (("dambreak", float(b["dambreak_dx"])), ("tg", 1.0 / 50)):
        d = a[f"{case}_position"] - b[f"{case}_position"]
        if case == "tg":
            d -= np.round(d)  # the unit periodic box: minimum image
        dpos = np.nanmax(np.linalg.norm(d, axis=1)) / dx
        va, vb = a[f"{case}_velocity"], b[f"{case}_velocity"]
        dv = float(np.sqrt(np.nanmean((va - vb) ** 2)) / np.sqrt(np.nanmean(vb ** 2)))
        out[f"{case}_max_position_diff_dx"], out[f"{case}_velocity_rms_rel_diff"] = float(dpos), dv
    return out


def time_variants(args: argparse.Namespace, names: list[str], ext: dict[str, str], r: int, threads: list[int],
                  warmup: int) -> tuple[dict[str, dict[str, Any]], dict[str, list[dict[str, Any]]], dict[str, float]]:
    """The timing part of :func:`main`: every variant, side by side or in repeats (fastest kept);
    returns the results per variant and thread count, every run, and the default's spread."""
    runs: dict[str, list[dict[str, Any]]] = {n: [] for n in names}
    results: dict[str, dict[str, Any]] = {}
    spread: dict[str, float] = {}
    if args.side_by_side:
        specs = {n: {"variant": n, "extension": ext[n], "resolution": r, "inviscid": VARIANTS[n].inviscid,
                     "scene": args.scene, "size": args.size,
                     "physics": dict(VARIANTS[n].physics), "dim": args.dim, "threads": threads, "warmup": warmup}
                 for n in names}
        results, runs = side_by_side_runs(names, specs, threads, args.steps * args.repeats, args.chunk_steps)
        for n in names:
            results[n].pop("stderr")
            print(f"  {n}: " + ", ".join(f"t{t} {results[n][str(t)]['wall_time']:.3f} s" for t in threads), flush=True)
    else:
        for rep in range(args.repeats):
            order = names[rep % len(names):] + names[:rep % len(names)]  # rotate who goes first
            for n in order:
                spec = {"mode": "timing", "variant": n, "extension": ext[n], "resolution": r, "scene": args.scene,
                        "size": args.size,
                        "inviscid":
                        VARIANTS[n].inviscid, "physics": dict(VARIANTS[n].physics), "dim": args.dim, "threads": threads,
                        "steps": args.steps, "warmup": warmup, "wait": args.wait_idle}
                res = call_worker(spec)
                runs[n] += res["timings"]
                print(f"  repeat {rep + 1} {n}: " + ", ".join(
                    f"t{x['threads']} {x['wall_time']:.3f} s (idle {x['idle_cpus']:.2f}, CPU share {x['cpu_share']:.2f})"
                    for x in res["timings"]), flush=True)
        for n in names:
            results[n] = {str(t): dict(min((x for x in runs[n] if x["threads"] == t), key=lambda x: x["wall_time"]))
                          for t in threads}
        spread = {str(t): max(x["wall_time"] for x in runs["default"] if x["threads"] == t)
                  / min(x["wall_time"] for x in runs["default"] if x["threads"] == t) for t in threads}
    return results, runs, spread


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m sphlab.bench_levers", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", type=Path, help="writes OUT/bench/levers.{json,md}")
    ap.add_argument("--variants", default=None,
                    help=f"comma-separated, default all: {','.join(VARIANTS)} (default is always included)")
    ap.add_argument("--source", default=ROOT, type=Path, help="source tree to build the variants from")
    ap.add_argument("--scratch", default=SCRATCH, type=Path)
    ap.add_argument("--scene", default="dambreak", choices=("dambreak", "dualsphysics", *SCALING_SCENES, *STUDY_SCENES),
                    help="the timed scene: the dam break (default; --dim, --size), a scene of the scaling benchmark "
                         "(--size: taylor_green, periodic 2-D, no walls; taylor_green_3d; still_water_3d, a tank) or a "
                         "study's smoke scene (sphlab.bench_processes.STUDY_SCENES); use the 3-D and study scenes with "
                         "--no-accuracy")
    ap.add_argument("--size", type=float, default=1e5, help="dam-break (or scaling scene) particles (default 1e5)")
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2,
                    help="the 2-D dam break (default) or the 3-D one of sphlab.bench (full physics only)")
    ap.add_argument("--steps", type=int, default=150, help="timed steps (default 150)")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats, fastest kept (default 3)")
    ap.add_argument("--wait-idle", type=float, default=None,
                    help="wait up to this many s for idle CPUs per run (default 60; 0 with --intermittent-load)")
    ap.add_argument("--side-by-side", action="store_true",
                    help="one persistent process per variant, all advanced in turn --chunk-steps steps at a time "
                         "(steps x repeats in all): ratios free of the host's drift")
    ap.add_argument("--chunk-steps", type=int, default=10, help="steps per turn with --side-by-side (default 10)")
    ap.add_argument("--build-only", action="store_true", help="build the variants and stop")
    ap.add_argument("--no-accuracy", action="store_true", help="skip the results check (digests, TG, impact time)")
    ap.add_argument("--accuracy-only", action="store_true",
                    help="build, run the (untimed, cached) results checks and stop")
    ap.add_argument("--vec-report", action="store_true", help="add the -fopt-info-vec-missed summary (lever g)")
    ap.add_argument("--intermittent-load", default=None, metavar="BURN_MS,SLEEP_MS",
                    help="time the variants beside a process that burns a core for BURN_MS every BURN_MS + SLEEP_MS "
                         "(a busy shared host), e.g. 5,5")
    args = ap.parse_args(argv)

    try:
        duty = parse_duty(args.intermittent_load)
    except ValueError as e:
        ap.error(str(e))
    if args.wait_idle is None:  # beside the burner the CPUs are never idle
        args.wait_idle = 0.0 if duty else 60.0
    names = ["default"] + [n for n in (args.variants.split(",") if args.variants else VARIANTS) if n != "default"]
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        ap.error(f"unknown variants {unknown}; known: {list(VARIANTS)}")
    if not (args.source / "engine").is_dir():
        ap.error(f"--source {args.source}: not the sphlab source tree (needs engine/); run from a checkout")
    ext = {}
    for n in list(names):
        build = n if own_build(VARIANTS[n]) else "default"
        if build not in ext:
            try:
                ext[build] = str(build_variant(build, args.source, args.scratch))
            except RuntimeError as e:
                if not VARIANTS[n].commit or args.variants:
                    raise
                # Run over all variants from a tree without that history (a shallow clone, a tarball).
                print(f"skipping {n}: {e}", flush=True)
                names.remove(n)
                continue
        ext[n] = ext[build]
    if args.build_only:
        return 0
    if args.accuracy_only:
        accuracy_checks(names, ext, args.scratch)
        return 0

    from sphlab import bench  # the installed package (sets GOMP_SPINCOUNT for the workers)
    from sphlab.provenance import git_commit

    threads = [int(t) for t in args.threads.split(",")]
    if args.dim == 3 and any(VARIANTS[n].inviscid for n in names):
        ap.error("--dim 3: the inviscid scene variant is 2-D only")
    r = bench.nearest(bench.dambreak_count if args.dim == 2 else bench.dambreak_3d_count, args.size)
    warmup = max(2, args.steps // 10)
    load0 = os.getloadavg()[0]
    print(f"load average at start: {load0:.2f}", flush=True)
    with busy_core(duty) if duty else contextlib.nullcontext():
        results, runs, spread = time_variants(args, names, ext, r, threads, warmup)
    for n in names:
        for t in threads:
            results[n][str(t)]["ratio"] = results[n][str(t)]["wall_time"] / results["default"][str(t)]["wall_time"]
    accuracy = {} if args.no_accuracy else accuracy_checks(names, ext, args.scratch)
    report = {"command": "python -m sphlab.bench_levers " + " ".join(argv if argv is not None else sys.argv[1:]),
              "particles": results["default"][str(threads[0])]["particles"], "scene": args.scene, "dim": args.dim, "steps": args.steps, "warmup": warmup,
              "repeats": args.repeats, "side_by_side": args.side_by_side, "chunk_steps": args.chunk_steps,
              "threads": threads, "results": results, "runs": runs, "accuracy": accuracy,
              "flags": {n: VARIANTS[n].flags for n in names},
              "commits": {n: VARIANTS[n].commit for n in names if VARIANTS[n].commit}, "machine": bench.machine_info(),
              "load_start": load0, "load_end": os.getloadavg()[0], "git_commit": git_commit(),
              "default_spread": spread, "intermittent_load_ms": list(duty) if duty else None}
    if args.vec_report:
        report["vec_report"] = vec_report(args.scratch / "default" / "build", args.out / "bench" / "vec_report.txt")
    bench_dir = args.out / "bench"
    bench_dir.mkdir(parents=True, exist_ok=True)
    (bench_dir / "levers.json").write_text(json.dumps(report, indent=1, default=str))
    md = markdown(report)
    (bench_dir / "levers.md").write_text(md)
    print(md)
    print(f"wrote {bench_dir / 'levers.json'} and {bench_dir / 'levers.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
