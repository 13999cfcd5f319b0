"""Command-line entry points that the other tests do not reach."""

import pytest

from sphlab.cli import main


def test_sweep_command_runs_and_merges(tmp_path, capsys):
    rc = main(["sweep", "dambreak", "--preset", "smoke", "--axis", "resolution=8,10", "--set", "end_T=0.3",
               "--set", "snapshots_T=[]", "--out", str(tmp_path), "--no-progress", "--threads", "1"])
    assert rc == 0
    assert (tmp_path / "dambreak" / "sweep.nc").is_file()
    assert "2 cases done, 0 failed" in capsys.readouterr().out


def test_scheduler_needs_a_sweep(capsys):
    assert main(["study", "dambreak", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "defines no sweep" in capsys.readouterr().err


def test_unknown_parameter_is_rejected():
    with pytest.raises(KeyError, match="unknown parameter"):
        main(["study", "dambreak", "--preset", "smoke", "--set", "resolutoin=10", "--no-progress"])
