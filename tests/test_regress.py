"""Regression checks of the smoke presets against ``regression/<study>.json``.

These tolerances guard against unintended change of the numbers, not physics (the physics claims
are the compare tolerances, see ``sphlab report``). If a check fails on purpose, update the stored
values deliberately: ``sphlab regress --update NAME --why "..."``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from sphlab import regress, study
from sphlab.cli import main

STORED = Path(__file__).resolve().parents[1] / "regression"


@pytest.fixture(scope="module")
def dambreak_results(dambreak_smoke):
    return dambreak_smoke[1]


@pytest.fixture
def stored_copy(tmp_path: Path) -> Path:
    """A scratch copy of the stored values, safe to tamper with."""
    shutil.copy(STORED / "dambreak.json", tmp_path / "dambreak.json")
    return tmp_path


@pytest.mark.parametrize("name", sorted(study.available()))
def test_smoke_values_match_stored(name, study_smoke):
    # The session's smoke run of each study, shared with the study's own tests (conftest.py).
    mismatches = regress.check(name, study_smoke(name)[1], STORED)
    assert not mismatches, "\n" + regress.format_diff(mismatches)


def test_stored_file_layout():
    doc = json.loads((STORED / "dambreak.json").read_text())
    assert doc["study"] == "dambreak" and doc["preset"] == "smoke"
    assert "impact_time" in doc["values"]
    assert any(k.startswith("comparison:front_mad_vs_") for k in doc["values"])
    for entry in doc["values"].values():
        assert set(entry) == {"expected", "rel_tolerance", "abs_tolerance"}
    assert doc["history"] and set(doc["history"][0]) == {"updated_utc", "why", "git_commit", "engine_version"}


def test_tampered_value_gives_readable_diff(dambreak_results, stored_copy):
    f = stored_copy / "dambreak.json"
    doc = json.loads(f.read_text())
    doc["values"]["impact_time"]["expected"] = 99.0
    f.write_text(json.dumps(doc))
    mismatches = regress.check("dambreak", dambreak_results, stored_copy)
    assert [m.metric for m in mismatches] == ["impact_time"]
    m = mismatches[0]
    assert m.expected == 99.0 and m.got == pytest.approx(float(dambreak_results["derived"]["impact_time"]))
    diff = regress.format_diff(mismatches)
    for text in ("metric", "expected", "got", "tolerance", "impact_time", "99", f"{m.got:.6g}",
                 "rel 0.05", "out of tolerance", "--update dambreak --why"):
        assert text in diff, (text, diff)


def test_missing_and_new_values_are_mismatches(dambreak_results, stored_copy):
    f = stored_copy / "dambreak.json"
    doc = json.loads(f.read_text())
    del doc["values"]["peak_wall_pressure"]
    doc["values"]["gone_quantity"] = {"expected": 1.0, "rel_tolerance": 0.05, "abs_tolerance": 1e-9}
    f.write_text(json.dumps(doc))
    problems = {m.metric: m.problem for m in regress.check("dambreak", dambreak_results, stored_copy)}
    assert problems == {"peak_wall_pressure": "new quantity, not stored", "gone_quantity": "missing from the run"}


def test_nan_matches_nan():
    stored = {"x": {"expected": "nan", "rel_tolerance": 0.05, "abs_tolerance": 1e-9}}
    assert regress.compare_values("s", stored, {"x": float("nan")}) == []
    assert len(regress.compare_values("s", stored, {"x": 1.0})) == 1


def test_update_needs_why(dambreak_results, tmp_path):
    for why in ("", "   "):
        with pytest.raises(ValueError, match="reason"):
            regress.update("dambreak", why, dambreak_results, tmp_path)
    assert not list(tmp_path.iterdir())
    with pytest.raises(SystemExit):
        main(["regress", "--update", "dambreak"])  # argparse refuses before any run


def test_update_writes_values_and_history(dambreak_results, tmp_path):
    p = regress.update("dambreak", "first", dambreak_results, tmp_path)
    doc = json.loads(p.read_text())
    got = regress.quantities(dambreak_results)
    assert {k: v["expected"] for k, v in doc["values"].items()} == pytest.approx(got)
    assert doc["values"]["impact_time"]["rel_tolerance"] == regress.DEFAULT_REL_TOLERANCE
    assert [h["why"] for h in doc["history"]] == ["first"]
    assert doc["history"][0]["engine_version"] and doc["history"][0]["git_commit"]
    doc["values"]["impact_time"]["rel_tolerance"] = 0.2  # a deliberate tolerance edit survives updates
    p.write_text(json.dumps(doc))
    regress.update("dambreak", "second", dambreak_results, tmp_path)
    doc = json.loads(p.read_text())
    assert [h["why"] for h in doc["history"]] == ["first", "second"]
    assert doc["values"]["impact_time"]["rel_tolerance"] == 0.2
    assert regress.check("dambreak", dambreak_results, tmp_path) == []
    assert sorted(x.name for x in tmp_path.iterdir()) == ["dambreak.json"]  # no temp files left


def test_unknown_study_and_missing_file(tmp_path):
    with pytest.raises(KeyError, match="unknown study"):
        regress.check("no_such_study", directory=tmp_path)
    with pytest.raises(FileNotFoundError, match="--update dambreak"):
        regress.check("dambreak", directory=tmp_path)


def test_cli_exit_codes(dambreak_results, stored_copy, monkeypatch, capsys):
    monkeypatch.setattr(regress, "run_smoke", lambda name, threads=None: dambreak_results)
    assert main(["regress", "dambreak", "--dir", str(stored_copy)]) == 0
    f = stored_copy / "dambreak.json"
    doc = json.loads(f.read_text())
    doc["values"]["impact_time"]["expected"] = 99.0
    f.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["regress", "dambreak", "--dir", str(stored_copy)]) == 1
    assert "impact_time" in capsys.readouterr().out
    assert main(["regress", "--update", "dambreak", "--why", "test", "--dir", str(stored_copy)]) == 0
    assert json.loads(f.read_text())["history"][-1]["why"] == "test"
    assert main(["regress", "no_such_study"]) == 2


def test_skip_patterns_leave_out_wall_clock_values(dambreak_results):
    every = regress.quantities(dambreak_results)
    kept = regress.quantities(dambreak_results, skip=("impact_*", "comparison:front_mad_vs_*"))
    assert "impact_time" in every and "impact_time" not in kept
    assert not any(k.startswith("comparison:front_mad_vs_") for k in kept)
    assert set(every) - set(kept) == {k for k in every if k == "impact_time" or k.startswith("comparison:front_mad_vs_")}
    assert regress._skip("cube") == ("time_*_s", "comparison:interaction_share")
