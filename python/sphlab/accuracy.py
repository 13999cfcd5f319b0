"""Runtime against error: a study at several resolutions (one sweep), with the observed order of
convergence, the Richardson-extrapolated value and the grid-convergence index (Roache) of its
convergence quantities, and a figure of error against wall time.

A study opts in with ``ACCURACY = {"axis": ..., "values": [...], "preset": ..., "spacing": ...,
"quantities": [...], "error_metric": ...}``: ``spacing`` names the 0-d derived variable giving
the relative particle spacing, ``quantities`` the 0-d derived variables to extrapolate, and
``error_metric`` the comparison metric plotted against wall time.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr

from sphlab import analysis, io, study
from sphlab.sweep import Sweep, run_sweep


def accuracy(name: str, out: str | Path = "results", scheduler: str | None = None, workers: int | None = None,
             progress: bool = True) -> xr.Dataset:
    """Run the study's accuracy sweep and return (and write) the convergence summary."""
    spec = study.load(name).ACCURACY
    axis = spec["axis"]
    sweep = Sweep(name, spec["preset"], {axis: list(spec["values"])}, dict(spec.get("overrides", {})))
    ds = run_sweep(sweep, out=out, scheduler=scheduler, workers=workers, progress=progress)
    done = ds.where(ds["status"] == "done", drop=True)
    if done.sizes[axis] < 3:
        raise RuntimeError(f"accuracy study of {name!r}: fewer than three resolutions finished")
    spacing = done[spec["spacing"]].values
    summary = xr.Dataset(coords={axis: done[axis].values, "quantity": list(spec["quantities"])})
    summary["spacing"] = (axis, spacing, {"units": "1", "long_name": f"particle spacing ({spec['spacing']})"})
    summary["wall_time_s"] = (axis, done["wall_time_s"].values, {"units": "s", "long_name": "wall time of the run"})
    summary["error"] = (axis, done["ours"].sel(metric=spec["error_metric"]).values,
                        {"units": "1", "long_name": spec["error_metric"]})
    rows = {"order": [], "extrapolated": [], "gci_fine": [], "finest": []}
    finest3 = np.argsort(spacing)[:3]  # Richardson needs three: the three finest when there are more
    for q in spec["quantities"]:
        r = analysis.richardson(done[q].values[finest3], spacing[finest3])
        rows["order"].append(r["order"])
        rows["extrapolated"].append(r["extrapolated"])
        rows["gci_fine"].append(r["gci_fine"])
        rows["finest"].append(float(done[q].values[np.argmin(spacing)]))
        summary.attrs[f"convergence_{q}"] = r["convergence"]
    summary["order"] = ("quantity", rows["order"], {"units": "1", "long_name": "observed order of convergence"})
    summary["extrapolated"] = ("quantity", rows["extrapolated"],
                               {"units": "1", "long_name": "Richardson-extrapolated value"})
    summary["gci_fine"] = ("quantity", rows["gci_fine"],
                           {"units": "1", "long_name": "grid-convergence index of the finest run (relative)"})
    summary["finest"] = ("quantity", rows["finest"], {"units": "1", "long_name": "value on the finest run"})
    summary.attrs.update(study=name, preset=spec["preset"], error_metric=spec["error_metric"])
    outdir = Path(out) / name
    io.write_dataset(summary, outdir / "accuracy.nc")
    figure(summary, outdir)
    return summary


def figure(summary: xr.Dataset, outdir: Path) -> list[Path]:
    """Error against wall time, one point per resolution."""
    from sphlab.plotting import plt, save

    axis = next(d for d in summary.dims if d != "quantity")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.loglog(summary["wall_time_s"], summary["error"], "o-k")
    for value, t, e in zip(summary[axis].values, summary["wall_time_s"].values, summary["error"].values):
        ax.annotate(f"{axis}={value}", (t, e), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel(summary.attrs["error_metric"])
    ax.set_title(f"{summary.attrs['study']}: error against run time")
    return save(fig, outdir, "accuracy")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sphlab.accuracy", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results")
    parser.add_argument("--scheduler", default=None)
    parser.add_argument("studies", nargs="*")
    args = parser.parse_args(argv)
    names = args.studies or [n for n in study.available() if hasattr(study.load(n), "ACCURACY")]
    for name in names:
        s = accuracy(name, args.out, scheduler=args.scheduler)
        print(f"{name}: error {s['error'].values.round(4).tolist()} at wall times "
              f"{s['wall_time_s'].values.round(1).tolist()} s")
        for k, q in enumerate(s["quantity"].values):
            print(f"  {q}: order {float(s['order'][k]):.2f}, extrapolated {float(s['extrapolated'][k]):.4g}, "
                  f"GCI {100 * float(s['gci_fine'][k]):.2f} % ({s.attrs[f'convergence_{q}']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
