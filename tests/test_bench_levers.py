"""The levers benchmark's bookkeeping (no variant builds, no timings): the verdict rule and the
Markdown table from a synthetic report."""

from __future__ import annotations

import re

import pytest

from sphlab import bench_levers as bl


def test_verdict_rule():
    assert bl.verdict("cells_per_support_2", 0.90, 0.92, True).startswith("pays, bitwise identical")
    assert bl.verdict("fast_math", 0.90, 0.92, False).startswith("pays but changes results")
    assert bl.verdict("cells_per_support_2", 1.05, 1.10, True).startswith("slower")
    assert bl.verdict("cells_per_support_3", 1.00, 0.97, True).startswith("no gain")
    assert "not portable" in bl.verdict("march_native", 0.8, 0.8, False)


def test_which_variants_build_their_own_engine():
    """Flag and commit variants get their own build; scene variants run on the default one."""
    assert bl.own_build(bl.VARIANTS["fast_math"]) and bl.own_build(bl.VARIANTS["before_pair_batch"])
    assert not bl.own_build(bl.VARIANTS["default"]) and not bl.own_build(bl.VARIANTS["sort_every_step"])
    assert all(len(v.commit) in (0, 7, 40) for v in bl.VARIANTS.values())
    assert bl.own_build(bl.VARIANTS["no_lto"])  # a CMake definition only


def test_the_worker_modules_load_no_engine_on_import():
    """A variant's worker imports these modules and only then loads its own build of the engine
    (bench_processes.load_engine): had an import loaded the installed engine first, every variant
    would time the default build and every ratio would read 1."""
    import subprocess
    import sys

    for module in ("sphlab.bench_levers", "sphlab.bench_lever_variants", "sphlab.bench_processes", "sphlab.bench_load"):
        code = f"import sys, {module}; print('sphlab._engine' in sys.modules)"
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        assert out.strip() == "False", module


def test_intermittent_load_option_is_checked():
    with pytest.raises(SystemExit):
        bl.main(["--variants", "fast_math", "--intermittent-load", "5", "--build-only"])


def test_timed_scenes_are_a_dam_break_taylor_green_or_a_study_smoke_scene():
    from sphlab.bench_processes import STUDY_SCENES, timed_scene

    jet = timed_scene({"scene": "square_jet"})
    assert jet.dimension == 3 and jet.open_boundaries
    assert timed_scene({"scene": "dambreak", "resolution": 10, "inviscid": False}).dimension == 2
    assert set(STUDY_SCENES) >= {"square_jet", "cylinder", "cube", "hull"}
    assert timed_scene({"scene": "hull"}).symmetry_plane == "-y"
    tg = timed_scene({"scene": "taylor_green", "size": 400})  # wall-free: 20 x 20 fluid particles, periodic
    assert not tg.walls and sum(len(f.points) for f in tg.fluids) == 400 and all(tg.domain.periodic)
    assert tg.physics.integrator == "verlet"
    tg3 = timed_scene({"scene": "taylor_green_3d", "size": 1000})  # 10^3, periodic on every axis
    assert tg3.dimension == 3 and not tg3.walls and len(tg3.fluids[0].points) == 1000 and all(tg3.domain.periodic)
    tank = timed_scene({"scene": "still_water_3d", "size": 1e4})  # the scaling benchmark's 9 477-particle tank
    assert tank.dimension == 3 and sum(len(w.points) for w in tank.walls) + len(tank.fluids[0].points) == 9477
    with pytest.raises(ValueError, match="square_jet"):
        timed_scene({"scene": "round_jet"})


def test_a_commit_variant_outside_git_history_is_a_clear_error(tmp_path):
    """A tree without the commit (a tarball here; a shallow clone likewise) cannot build it."""
    tree = tmp_path / "tree"
    (tree / "engine").mkdir(parents=True)
    with pytest.raises(RuntimeError, match="commit f3e5150"):
        bl.build_variant("before_pair_batch", tree, tmp_path / "scratch")


def test_markdown_table_from_synthetic_report(tmp_path, monkeypatch):
    acc = {"dambreak_impact_T": 2.98, "dambreak_final_kinetic_energy": 38.0, "dambreak_digest": "a",
           "taylor_green_digest": "b", "taylor_green_max_velocity_error": 0.009, "dambreak_max_position_diff_dx": 0.0,
           "dambreak_velocity_rms_rel_diff": 0.0, "tg_max_position_diff_dx": 0.0, "tg_velocity_rms_rel_diff": 0.0}
    report = {"particles": 1000, "steps": 10, "warmup": 2, "repeats": 1, "threads": [1, 2],
              "results": {n: {str(t): {"ratio": r, "particle_steps_per_s": 1e6 * t} for t in (1, 2)}
                          for n, r in (("default", 1.0), ("cells_per_support_2", 1.1), ("fast_math", 0.9))},
              "accuracy": {"default": acc, "cells_per_support_2": acc,
                           "fast_math": {**acc, "dambreak_digest": "c", "dambreak_max_position_diff_dx": 1e-3}},
              "machine": {"cpu_model": "x", "cpu_count": 2}, "load_start": 0.1, "load_end": 0.2,
              "command": "python -m sphlab.bench_levers", "default_spread": {"1": 1.02, "2": 1.04}}
    md = bl.markdown(report)
    rows = [ln for ln in md.splitlines() if ln.startswith("| (")]
    assert len(rows) == 3
    assert "bitwise identical" in next(r for r in rows if "cells_per_support_2" in r)
    assert "differ (roundoff)" in next(r for r in rows if "fast_math" in r)
    assert "## Not tried" in md and all(name in md for name, _ in bl.NOT_TRIED)
    assert "single-precision" not in md.split("## Not tried")[1]  # measured since: variant float_pair_terms
    # Every row has the header's 9 cells: a "|" in a description is escaped.
    header = next(ln for ln in md.splitlines() if ln.startswith("| lever"))
    cells = lambda line: len(re.split(r"(?<!\\)\|", line))  # noqa: E731
    assert all(cells(r) == cells(header) for r in rows)
    piped = {**bl.VARIANTS, "piped": bl.Variant("i", "tests |rho/rho0 - 1| per particle", "-DX=1")}
    monkeypatch.setattr(bl, "VARIANTS", piped)
    md = bl.markdown({**report, "results": {**report["results"], "piped": report["results"]["fast_math"]},
                      "accuracy": {**report["accuracy"], "piped": acc}})
    row = next(ln for ln in md.splitlines() if ln.startswith("| (") and "piped" in ln)
    assert cells(row) == cells(header) and "\\|rho/rho0 - 1\\|" in row


def test_interleaved_scene_variants_cover_the_same_steps():
    """Scene variants advanced side by side: the same steps, the reference's ratio 1, and sorting
    every step (neighbour_skin = 0) sorts at least once a step while the default sorts less."""
    from sphlab import bench_interleaved as bi

    rows = bi.compare(["default", "sort_every_step"], "dambreak_2d", 1e3, 1, steps=60, chunk_steps=30)
    default, every = rows
    assert default["ratio"] == 1.0 and default["steps"] == every["steps"] >= 50
    assert every["sorts"] >= every["steps"] > default["sorts"]


def test_interleaved_thread_counts_side_by_side():
    """--side-by-side: each thread count and the 1-thread copies run the same steps; speed-ups are
    throughput ratios to the 1-thread run (the copies' counts both simulations)."""
    from sphlab import bench_interleaved as bi

    rows = bi.compare(["default"], "dambreak_2d", 1e3, [1, 2], steps=60, chunk_steps=30)
    one, two, copies = rows
    assert [(r["threads"], r["copies"]) for r in rows] == [(1, 1), (2, 1), (1, 2)]
    assert one["steps"] == two["steps"] == copies["steps"] >= 50
    assert one["speed_up"] == 1.0
    assert two["speed_up"] == pytest.approx(one["wall_time"] / two["wall_time"])
    assert copies["speed_up"] == pytest.approx(2 * one["wall_time"] / copies["wall_time"])


def test_side_by_side_builds_advance_in_turn():
    """--side-by-side: one persistent worker per variant (here the installed extension for both a
    build and a scene variant), every one advanced the same chunks, the walls the sum of them."""
    from sphlab import _engine, bench, bench_processes

    ext = _engine.__file__
    r = bench.nearest(bench.dambreak_count, 1e3)
    specs = {n: {"variant": n, "extension": ext, "resolution": r, "inviscid": n == "inviscid", "physics": {},
                 "dim": 2, "threads": [1, 2], "warmup": 2} for n in ("default", "inviscid")}
    results, chunks = bench_processes.side_by_side_runs(["default", "inviscid"], specs, [1, 2], steps=25, chunk_steps=10)
    for n in ("default", "inviscid"):
        assert [(c["threads"], c["steps"]) for c in chunks[n]] == [(1, 10), (2, 10), (1, 10), (2, 10), (1, 5), (2, 5)]
        for t in ("1", "2"):
            assert results[n][t]["steps"] >= 25
            assert results[n][t]["wall_time"] == pytest.approx(sum(c["wall_time"] for c in chunks[n]
                                                                   if str(c["threads"]) == t))


def test_side_by_side_workers_take_no_cpu_between_their_turns():
    """A worker whose OpenMP threads never sleep (OMP_WAIT_POLICY=ACTIVE) is stopped while the
    others advance: before the stops, its idle team spun on a core through every other turn (the
    wait-policy checks of session 23 compared every policy against a core taken by ACTIVE)."""
    from sphlab import _engine, bench, bench_processes
    from sphlab.bench_scaling import policy_env

    r = bench.nearest(bench.dambreak_count, 1e3)
    names = ["first", "second"]
    specs = {n: {"variant": n, "extension": _engine.__file__, "resolution": r, "inviscid": False, "physics": {},
                 "dim": 2, "threads": [2], "warmup": 2} for n in names}
    envs = {n: policy_env("active") for n in names}  # this process's GOMP_SPINCOUNT would cut the spins short
    assert "GOMP_SPINCOUNT" not in envs["first"]
    settle = 0.02
    results, chunks = bench_processes.side_by_side_runs(names, specs, [2], steps=200, chunk_steps=40, envs=envs,
                                                        settle=settle)
    for me, other in (names, names[::-1]):
        others_turns = sum(c["wall_time"] for c in chunks[other]) + settle * (len(chunks[me]) + len(chunks[other]))
        assert results[me]["idle_cpu_seconds"] < 0.3 * others_turns, (results[me]["idle_cpu_seconds"], others_turns)
