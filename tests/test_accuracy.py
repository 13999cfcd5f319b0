"""The runtime-against-error driver on a tiny three-resolution dam break."""

import numpy as np

from sphlab import accuracy, study


def test_accuracy_sweep_summary(tmp_path, monkeypatch):
    mod = study.load("dambreak")
    tiny = {**mod.ACCURACY, "values": [8, 10, 12], "overrides": {"snapshots_T": [], "end_T": 3.2}}
    monkeypatch.setattr(mod, "ACCURACY", tiny)
    s = accuracy.accuracy("dambreak", tmp_path, workers=2, progress=False)
    assert list(s["resolution"].values) == [8, 10, 12]
    assert np.all(s["wall_time_s"] > 0)
    assert np.isfinite(s["error"]).all()
    assert (tmp_path / "dambreak" / "accuracy.nc").is_file() and (tmp_path / "dambreak" / "accuracy.png").is_file()
    assert s.attrs["convergence_impact_time"] in {"monotonic", "oscillatory", "divergent", "exact"}
    assert 2.0 < float(s["finest"].sel(quantity="impact_time")) < 4.0
