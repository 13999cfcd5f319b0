"""Figures of the dam-break study: front against the references, wall pressure, and particle
snapshots coloured by velocity and by pressure (as thesis Figs. 5.3-5.18)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from sphlab.plotting import plt
from sphlab.plotting import save as _save

MARKERS = {"koshizuka_oka_1996_experiment": ("o", "Koshizuka & Oka 1996, experiment"),
           "koshizuka_oka_1996_mps": ("x", "Koshizuka & Oka 1996, MPS"),
           "martin_moyce_1952_a2.25in": ("s", "Martin & Moyce 1952, a = 2.25 in"),
           "martin_moyce_1952_a1.125in": ("^", "Martin & Moyce 1952, a = 1.125 in")}


def draw(derived: xr.Dataset, comparison: xr.Dataset, outdir: Path, references: dict[str, xr.Dataset]) -> list[Path]:
    paths = []
    fig, ax = plt.subplots(figsize=(6, 4))
    impact = float(derived["impact_time"])
    before = derived["T"] <= (impact if np.isfinite(impact) else np.inf)  # no front after the impact
    ax.plot(derived["T"][before], derived["front_position"][before], "-", color="k", label="sphlab")
    for name, ref in references.items():
        m, label = MARKERS.get(name, ("d", name))
        ax.plot(ref["T"], ref["Z"], m, mfc="none", label=label)
    ax.axhline(4.0, color="grey", lw=0.8, ls=":")
    ax.set_xlabel(r"$T = t\sqrt{2g/a}$")
    ax.set_ylabel(r"$Z = x_{front}/a$")
    ax.set_ylim(0.9, 4.1)
    ax.set_xlim(0, 3.5)
    ax.legend(fontsize=8)
    ax.set_title("Dam-break surge front")
    paths += _save(fig, outdir, "front_position")

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(derived["T_wall"], derived["wall_pressure"], "-k")
    ax.set_xlabel(r"$T = t\sqrt{2g/a}$")
    ax.set_ylabel(r"$P/(\rho g a)$")
    ax.set_title("Pressure on the right wall near the floor")
    paths += _save(fig, outdir, "wall_pressure")

    if "snapshot_T" in derived.coords:
        n = derived.sizes["snapshot_time"]
        for field, label, cmap in (("velocity", "|u| (m/s)", "viridis"), ("pressure", "P (Pa)", "coolwarm")):
            fluid_all = derived["kind"].values == 0
            values_all = (np.linalg.norm(derived["velocity"].values, axis=-1) if field == "velocity"
                          else derived["pressure"].values)[fluid_all]
            # One colour scale for all panels, robust to the odd splash particle hitting the lid.
            vmin, vmax = np.percentile(values_all, [1, 99])
            fig, axes = plt.subplots(int(np.ceil(n / 2)), 2, figsize=(9, 1.9 * np.ceil(n / 2)), squeeze=False)
            for k in range(axes.size):
                ax = axes.flat[k]
                ax.set_axis_off()
                if k >= n:
                    continue
                s = derived.isel(snapshot_time=k)
                pos = s["position"].values
                fluid = s["kind"].values == 0
                value = np.linalg.norm(s["velocity"].values, axis=1) if field == "velocity" else s["pressure"].values
                ax.scatter(pos[~fluid, 0], pos[~fluid, 1], s=0.3, c="0.6")
                sc = ax.scatter(pos[fluid, 0], pos[fluid, 1], s=0.5, c=value[fluid], cmap=cmap, vmin=vmin, vmax=vmax)
                ax.set_aspect("equal")
                ax.set_title(f"T = {float(s['snapshot_T']):.2f}", fontsize=8)
                fig.colorbar(sc, ax=ax, shrink=0.8, label=label)
            paths += _save(fig, outdir, f"snapshots_{field}")
    return paths
