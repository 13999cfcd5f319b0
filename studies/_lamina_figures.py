"""Figures and Table 4.2 of the lamina study (thesis Ch. 4.3): velocity, vorticity and pressure over
half a period (Figs. 4.2-4.6), the force over growing boxes (Fig. 4.7), the Fourier coefficients
against KC (Figs. 4.8-4.9), Delta (Fig. 4.10), the damping surface (Fig. 4.11), the fit
correlation (Fig. 4.12) and Table 4.2 with this project's fit as a column. Plotting only: every
number drawn comes from the derived dataset, the references or ``sphlab.sader``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import xarray as xr

from sphlab import sader

FIELD_BETA = 976.0  # the thesis shows its fields at beta = 976 (Figs. 4.2-4.6)
EQ_4_11 = (-0.821, 0.305, 1.150)


def _done(derived: xr.Dataset) -> np.ndarray:
    return derived["status"].values == "done"


def _plate(ax, z_over_A: float, kc: float) -> None:
    """The plate as a thick segment at its position z / B = (z / A) KC / (2 pi)."""
    z = z_over_A * kc / (2 * math.pi)
    ax.plot([-0.5, 0.5], [z, z], "-", color="k", lw=2.5, solid_capstyle="butt")
    ax.set_aspect("equal")


def _field_cases(derived: xr.Dataset) -> list[tuple[float, float]]:
    """(beta, KC) with fields: beta = 976 if run (else the first beta), smallest, middle, largest KC."""
    if "field_speed" not in derived:
        return []
    betas = [b for b in derived["beta"].values if (derived["status"].sel(beta=b).values == "done").any()]
    if not betas:
        return []
    beta = FIELD_BETA if FIELD_BETA in betas else betas[0]
    row = derived.sel(beta=beta)
    kcs = row["KC"].values[row["status"].values == "done"]
    picks = sorted({kcs[0], kcs[len(kcs) // 2], kcs[-1]})
    return [(float(beta), float(kc)) for kc in picks]


def field_panels(case: xr.Dataset, beta: float, kc: float, outdir: Path, stem: str) -> list[Path]:
    """|u| / U_REF (left) and vorticity B / U_REF (right) at each sample of the half period, as
    Figs. 4.2-4.4."""
    from sphlab.plotting import plt, save

    times = case["field_time"].values
    x, z = case["field_x"].values, case["field_z"].values
    fig, axes = plt.subplots(len(times), 2, figsize=(7.0, 2.3 * len(times)), squeeze=False)
    speed_max = max(1.0, float(np.nanmax(case["field_speed"].values)))
    lim = 10.0
    for k, t in enumerate(times):
        c0 = axes[k, 0].contourf(x, z, case["field_speed"].values[k], levels=np.linspace(0, speed_max, 21),
                                 cmap="viridis")
        c1 = axes[k, 1].contourf(x, z, np.clip(case["field_vorticity"].values[k], -lim, lim),
                                 levels=np.linspace(-lim, lim, 21), cmap="RdBu_r")
        for ax in axes[k]:
            _plate(ax, float(case["field_plate_z"].values[k]), kc)
        axes[k, 0].set_ylabel(f"t/T = {t:.3f}\nz / B")
    fig.colorbar(c0, ax=axes[:, 0], label="|u| / U_REF", shrink=0.6)
    fig.colorbar(c1, ax=axes[:, 1], label="vorticity B / U_REF", shrink=0.6)
    for ax in axes[-1]:
        ax.set_xlabel("x / B")
    axes[0, 0].set_title(f"beta = {beta:g}, KC = {kc:.3f}")
    return save(fig, outdir, stem)


def pressure_panels(case: xr.Dataset, beta: float, kc: float, outdir: Path, stem: str) -> list[Path]:
    """Pressure / (rho U_REF^2) over the half period, as Figs. 4.5-4.6, less each snapshot's median:
    the closed weakly compressible box carries a uniform, oscillating pressure that exerts no net
    force on the plate and would hide the pattern."""
    from sphlab.plotting import plt, save

    times = case["field_time"].values
    x, z = case["field_x"].values, case["field_z"].values
    fig, axes = plt.subplots(1, len(times), figsize=(2.6 * len(times), 3.0), squeeze=False)
    p = case["field_pressure"].values
    if np.isfinite(p).any():
        p = p - np.nanmedian(p, axis=(-2, -1), keepdims=True)
    lim = float(np.nanpercentile(np.abs(p), 99)) if np.isfinite(p).any() else 1.0
    for k, t in enumerate(times):
        c = axes[0, k].contourf(x, z, np.clip(p[k], -lim, lim), levels=np.linspace(-lim, lim, 21), cmap="coolwarm")
        _plate(axes[0, k], float(case["field_plate_z"].values[k]), kc)
        axes[0, k].set_title(f"t/T = {t:.3f}", fontsize=9)
        axes[0, k].set_xlabel("x / B")
    axes[0, 0].set_ylabel("z / B")
    fig.colorbar(c, ax=axes[0, :], label="(p - median) / (rho U_REF^2)", shrink=0.8)
    fig.suptitle(f"beta = {beta:g}, KC = {kc:.3f}", fontsize=10)
    return save(fig, outdir, stem)


def fundamental_coefficients(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """-A1 and B1 of the body force against KC per beta, as Fig. 4.8."""
    from sphlab.plotting import plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    body = derived.sel(force_method="body")
    for beta in derived["beta"].values:
        row = body.sel(beta=beta)
        ok = row["status"].values == "done"
        kc = row["KC"].values[ok]
        axes[0].plot(kc, -row["A"].sel(harmonic=1).values[ok], "o-", label=f"beta = {beta:g}")
        axes[1].plot(kc, row["B"].sel(harmonic=1).values[ok], "o-")
    return _save_against_kc(fig, axes, ("-A1 (damping)", "B1 (added mass)"), outdir, "fourier_fundamental")


def _save_against_kc(fig, axes, ylabels: tuple[str, str], outdir: Path, stem: str) -> list[Path]:
    """Label a pair of panels drawn against KC (legend on the first) and save the figure."""
    from sphlab.plotting import save

    for ax, label in zip(axes, ylabels):
        ax.set_xlabel("KC")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=8)
    return save(fig, outdir, stem)


def higher_harmonics(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """|A0|, |A2|..|A5| (top) and |B2|..|B5| (bottom) against KC per beta, as Fig. 4.9."""
    from sphlab.plotting import plt, save

    betas = derived["beta"].values
    fig, axes = plt.subplots(2, len(betas), figsize=(3.2 * len(betas), 5.6), squeeze=False, sharex=True)
    body = derived.sel(force_method="body")
    for j, beta in enumerate(betas):
        row = body.sel(beta=beta)
        ok = row["status"].values == "done"
        kc = row["KC"].values[ok]
        for n in (0, 2, 3, 4, 5):
            axes[0, j].plot(kc, np.abs(row["A"].sel(harmonic=n).values[ok]), "o-", ms=3, label=f"A{n}")
        for n in (2, 3, 4, 5):
            axes[1, j].plot(kc, np.abs(row["B"].sel(harmonic=n).values[ok]), "o-", ms=3, label=f"B{n}")
        axes[0, j].set_title(f"beta = {beta:g}", fontsize=9)
        axes[1, j].set_xlabel("KC")
    axes[0, 0].set_ylabel("|A_n|")
    axes[1, 0].set_ylabel("|B_n|")
    axes[0, 0].legend(fontsize=7)
    axes[1, 0].legend(fontsize=7)
    return save(fig, outdir, "fourier_higher_harmonics")


def delta_against_kc(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """Re and Im Delta against KC per beta, with Eq. 4.11 (dotted) and this fit (solid), Fig. 4.10."""
    from sphlab.plotting import plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    kc_fine = np.linspace(0.05, 4.5, 100)
    for beta in derived["beta"].values:
        row = derived.sel(beta=beta)
        ok = row["status"].values == "done"
        kc = row["KC"].values[ok]
        re_delta = (row["theta_real_body"] - row["gamma_real"]).values[ok]
        line, = axes[0].plot(kc, re_delta, "o", label=f"beta = {beta:g}")
        axes[1].plot(kc, row["delta_imag_body"].values[ok], "o", color=line.get_color())
        axes[1].plot(kc_fine, sader.damping_power_law(beta, kc_fine, *EQ_4_11), ":", color=line.get_color())
        if "fit_a" in derived:
            axes[1].plot(kc_fine, sader.damping_power_law(beta, kc_fine, *_fit(derived)), "-", color=line.get_color())
    axes[0].axhline(0.0, color="0.5", lw=0.6)
    return _save_against_kc(fig, axes, ("Re Delta", "Im Delta (dotted: Eq. 4.11; solid: this fit)"), outdir,
                            "delta_vs_kc")


def _fit(derived: xr.Dataset) -> tuple[float, float, float]:
    return tuple(float(derived[f"fit_{n}"]) for n in "abc")  # type: ignore[return-value]


def damping_surface(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """-Im Theta over (beta, KC), as the surface of Fig. 4.11."""
    from sphlab.plotting import plt, save

    beta, kc = xr.broadcast(derived["beta"], derived["KC"])
    ok = _done(derived) & np.isfinite(derived["theta_imag_body"].values)
    if ok.sum() < 3:
        return []
    fig = plt.figure(figsize=(6.5, 5))
    ax = fig.add_subplot(projection="3d")
    b, k, d = beta.values[ok], kc.values[ok], -derived["theta_imag_body"].values[ok]
    try:
        ax.plot_trisurf(b, k, d, cmap="viridis", alpha=0.8, edgecolor="none")
    except (RuntimeError, ValueError):  # too few or collinear points for a triangulation
        pass
    ax.scatter(b, k, d, color="k", s=10)
    ax.set_xlabel("beta")
    ax.set_ylabel("KC")
    ax.set_zlabel("-Im Theta")
    return save(fig, outdir, "damping_surface")


def fit_correlation(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """-Im Delta of each case against this fit's and Eq. 4.11's prediction, as Fig. 4.12."""
    from sphlab.plotting import plt, save

    if "fit_a" not in derived:
        return []
    beta, kc = xr.broadcast(derived["beta"], derived["KC"])
    ok = _done(derived) & np.isfinite(derived["delta_imag_body"].values)
    b, k, y = beta.values[ok], kc.values[ok], -derived["delta_imag_body"].values[ok]
    fig, ax = plt.subplots(figsize=(4.6, 4.2))
    ax.plot(-sader.damping_power_law(b, k, *_fit(derived)), y, "s", label=f"this fit (R^2 = {float(derived['fit_r2']):.3f})")
    ax.plot(-sader.damping_power_law(b, k, *EQ_4_11), y, "o", mfc="none", label="Eq. 4.11")
    top = max(float(np.nanmax(y)), 1e-3) * 1.1
    ax.plot([0, top], [0, top], "-k", lw=0.7)
    ax.set_xlabel("-Im Delta, power law (Eq. 4.10)")
    ax.set_ylabel("-Im Delta, SPH")
    ax.legend(fontsize=8)
    return save(fig, outdir, "fit_correlation")


def table_4_2(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """Table 4.2 (Eq. 4.6 against Eq. 4.11 at KC = 11.42 beta^-0.625) with this fit as a column;
    written as markdown and CSV."""
    if "table_this_fit" not in derived:
        return []
    rows = []
    for beta, kc, ours in zip(derived["table_beta"].values, derived["table_kc"].values,
                              derived["table_this_fit"].values):
        eq46 = -float(np.imag(sader.aureli_theta(beta, kc)) - np.imag(sader.sader_gamma(beta)))
        eq411 = -float(sader.damping_power_law(beta, kc, *EQ_4_11))
        rows.append({"beta": f"{beta:g}", "KC": f"{kc:.4f}", "eq_4_6": f"{eq46:.4f}", "eq_4_11": f"{eq411:.4f}",
                     "this_fit": f"{float(ours):.4f}",
                     # the thesis's "% Difference": |Eq. 4.6 - fit| / fit
                     "difference_percent": f"{100 * abs(eq46 - float(ours)) / float(ours):.1f}"})
    outdir.mkdir(parents=True, exist_ok=True)
    csv_path = outdir / "table4_2.csv"
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    a, b, c = _fit(derived)
    lines = ["# Table 4.2: -Im Delta at the validity limit of Eq. 4.6 (KC = 11.42 beta^-0.625)", "",
             f"This project's fit of Eq. 4.10: a = {a:.3f}, b = {b:.3f}, c = {c:.3f}, "
             f"R^2 = {float(derived['fit_r2']):.3f} over {int(derived['fit_cases'])} cases "
             f"(preset {derived.attrs.get('preset', '?')}); thesis Eq. 4.11: a = -0.821, b = 0.305, c = 1.150.", "",
             "| beta | KC | Eq. 4.6 (Aureli 2012) | Eq. 4.11 (thesis) | this fit | abs(Eq. 4.6 - this fit) / this fit |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['beta']} | {r['KC']} | {r['eq_4_6']} | {r['eq_4_11']} | {r['this_fit']} | "
              f"{r['difference_percent']} % |" for r in rows]
    md_path = outdir / "table4_2.md"
    md_path.write_text("\n".join(lines) + "\n")
    return [md_path, csv_path]


def grid_figures(derived: xr.Dataset, comparison: xr.Dataset, outdir: Path) -> list[Path]:
    paths: list[Path] = []
    for beta, kc in _field_cases(derived):
        case = derived.sel(beta=beta, KC=kc)
        tag = f"beta{beta:g}_kc{kc:.3f}"
        paths += field_panels(case, beta, kc, outdir, f"fields_{tag}")
        paths += pressure_panels(case, beta, kc, outdir, f"pressure_{tag}")
    if "A" in derived:
        paths += fundamental_coefficients(derived, outdir)
        paths += higher_harmonics(derived, outdir)
    paths += delta_against_kc(derived, outdir)
    paths += damping_surface(derived, outdir)
    paths += fit_correlation(derived, outdir)
    paths += table_4_2(derived, outdir)
    return paths


def domain_force_histories(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """The force over the third and fourth periods for each box, with z(t) scaled, as Fig. 4.7."""
    from sphlab.plotting import plt, save

    t = derived["cycle_time"].values
    window = (t >= 2) & (t <= 4)
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    scale = 0.0
    for box in derived["domain_widths"].values:
        f = derived["force_history"].sel(domain_widths=box).values[window]
        diff = float(derived["force_difference_to_largest"].sel(domain_widths=box))
        label = f"{box} B (RMS diff. {100 * diff:.1f} %"
        if "theta_change_to_largest" in derived:
            label += f", Theta {100 * float(derived['theta_change_to_largest'].sel(domain_widths=box)):.1f} %"
        ax.plot(t[window], f, label=label + ")")
        scale = max(scale, float(np.nanmax(np.abs(f))) if np.isfinite(f).any() else 0.0)
    ax.plot(t[window], scale * np.sin(2 * np.pi * t[window]), ":b", label="z(t), scaled")
    ax.set_xlabel("t / T")
    ax.set_ylabel("F (N/m)")
    ax.legend(fontsize=7)
    return save(fig, outdir, "force_vs_domain")


def theta_along_axis(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """Re and Im Theta (body force) along the first axis of any other sweep."""
    from sphlab.plotting import plt, save

    axis = next(iter(derived["status"].dims), None)
    if axis is None:
        return []
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    x = derived[axis].values

    def along(name: str) -> np.ndarray:  # the first value of any further sweep axis
        return derived[name].isel({d: 0 for d in derived[name].dims if d != axis}).values

    for ax, name, ref in ((axes[0], "theta_real_body", "gamma_real"), (axes[1], "theta_imag_body", "gamma_imag")):
        ax.plot(x, along(name), "o-", label="SPH")
        if ref in derived:
            ax.plot(x, along(ref), "--k", label="Sader Gamma")
        ax.set_xlabel(axis)
        ax.set_ylabel(name.replace("_body", ""))
    axes[0].legend(fontsize=8)
    return save(fig, outdir, f"theta_vs_{axis}")
