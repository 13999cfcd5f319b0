"""The open-boundary benchmark's code path (``python -m sphlab.bench_open --quick``), not its timings.

A benchmark is never a timed test: this runs it at ~2e3 particles and checks the report's
structure and internal consistency only (no timing thresholds).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sphlab import bench_open


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench_open")
    assert bench_open.main(["--out", str(out), "--quick", "--threads", "1"]) == 0
    return out, json.loads((out / "bench" / "open_boundaries.json").read_text())


def test_files_written(quick):
    out, report = quick
    md = (out / "bench" / "open_boundaries.md").read_text()
    assert md.startswith("# Open-boundary bookkeeping cost")
    rows = [line for line in md.splitlines() if line.startswith("|")]
    assert len(rows) == 2 + len(report["cases"])  # header, rule, one row per case
    for name in ("git_commit", "cpu_model", "load_average_start", "command_line"):
        assert name in report["provenance"], name


def test_report_structure(quick):
    report = quick[1]
    assert report["phases"] == list(bench_open.PHASES)
    assert [c["kind"] for c in report["cases"]] == ["stream", "walls_extrapolate"]
    for c in report["cases"]:
        for key in ("particles", "steps", "wall_time", "particle_steps_per_s", "open_pct_of_phases",
                    "open_pct_of_wall", "events_per_step", "created", "deleted", "layers_recycled",
                    "throughput_ratio", "within_target", "baseline", "phase_time", "cpu_share", "idle_cpus"):
            assert key in c, key
        assert set(c["phase_time"]) == set(bench_open.PHASES)
        assert 1500 <= c["particles"] <= 3000
        assert c["steps"] >= 10 and c["baseline"]["steps"] == c["steps"]
        assert c["threads"] == 1 and c["integrator"] == "verlet"
    stream, walls = report["cases"]
    assert not stream["walls"] and stream["outlet_mode"] == "remove"
    assert walls["walls"] and walls["outlet_mode"] == "extrapolate"


def test_fractions_and_counts(quick):
    for c in quick[1]["cases"]:
        assert 0.0 <= c["open_pct_of_phases"] <= 100.0
        assert 0.0 <= c["open_pct_of_wall"] <= 100.0
        assert c["phase_time"]["open_boundaries"] > 0.0
        assert all(t >= 0.0 for t in c["phase_time"].values())
        assert c["created"] > 0 and c["deleted"] >= 0
        assert c["layers_recycled"] > 0.0
        assert c["events_per_step"] == pytest.approx((c["created"] + c["deleted"]) / c["steps"])
        assert c["particle_steps_per_s"] > 0 and c["baseline"]["particle_steps_per_s"] > 0
        assert math.isfinite(c["throughput_ratio"]) and c["throughput_ratio"] > 0
        assert c["baseline"]["phase_time"]["open_boundaries"] == 0.0  # the periodic box has none
        assert c["cpu_share"] > 0.0 and c["baseline"]["cpu_share"] > 0.0


def test_periodic_baseline_matches_channel():
    """The baseline holds the channel's fluid and inlet-buffer columns, periodic in x, no open boundaries."""
    p = bench_open.plan(2e3, True, "extrapolate", quick=True)
    channel = bench_open.channel_scene(p, "verlet")
    base = bench_open.periodic_baseline(channel)
    assert base.open_boundaries == [] and base.domain.periodic[0]
    rows = round(p["height"] / p["dx"])
    columns = round((p["length"] + p["buffer_breadth"]) / p["dx"])
    assert len(base.fluids[0].points) == rows * columns
    x = np.concatenate([w.points for w in base.walls])[:, 0]
    assert x.min() > 0.0 and x.max() < base.domain.upper[0]
    assert base.physics == channel.physics
