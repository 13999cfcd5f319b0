"""Figures of the planing-hull study (thesis Ch. 3, Figs. 3.4-3.16) and Table 3.2 with this
project's columns. Drawing only: every number comes from the derived dataset or the reference
data; the sweep's Eq. 3.1 fits are only evaluated, a / (sqrt(2 pi) Fr_h) + b.

Only y >= 0 is simulated; maps and cross-cuts are drawn on the y < 0 half as in the thesis, by
mirroring y -> -y (said in every such title). Missing pieces (a model, failed cases, NaN fields,
reference files) are skipped, never raised on."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.patches import Rectangle

from sphlab import reference
from sphlab.plotting import plt, save
from sphlab.wake import THESIS_SIGNAL_INTERVAL

HULL_HALF_BEAM_L = 0.19  # schematic outline only: x/L in [-0.5, 0.5], |y|/L <= 0.19
D_L = 0.31  # d = h_w / 2 = 0.31 L, the lateral length of Fig. 3.5
Y_OVER_D = (0, 1, 2, 3)
X_STATIONS_L = (0.5, 0.0, -0.5, -1.0, -1.5, -2.0, -3.0, -4.0)  # Fig. 3.13 cuts (those inside the grid)
MIRRORED = "y mirrored to the y < 0 half (simulated: y >= 0)"
# model: (bottom-pressure variable, its label, thesis figures of maps, signatures, centre line)
PRESSURE = {"artificial": ("pressure_ratio", r"$(P - P_{hyd})/P_0$", "fig3_4", "fig3_5", "fig3_6"),
            "sps": ("theta", r"$\theta = 2(P - P_{hyd})/\rho U^2$", "fig3_9", "fig3_11", "fig3_12")}
MODEL_NAME = {"artificial": "artificial viscosity", "sps": "laminar + SPS"}
TABLE_MODELS = ("artificial", "sps")
ETA = r"$\eta = z/L$"


def _name(model) -> str:
    return MODEL_NAME.get(model, str(model))


def _num(ds: xr.Dataset, name: str) -> float:
    """A 0-d variable as a float; NaN when absent or not numeric."""
    try:
        return float(ds[name])
    except (KeyError, TypeError, ValueError):
        return math.nan


def _finite(ds: xr.Dataset, name: str) -> bool:
    return name in ds and bool(np.isfinite(np.asarray(ds[name].values, dtype=float)).any())


def _ref(name: str) -> xr.Dataset | None:
    try:
        return reference.load("hull", name)
    except (reference.ReferenceDataError, OSError):
        return None


def _map(fig, ax, da: xr.DataArray, xdim: str, ydim: str, label: str) -> bool:
    """Filled contours of a boat-frame field, y mirrored, diverging colours centred on 0, with the
    schematic hull outline. False (and a note) where there is nothing to draw."""
    z = np.asarray(da.transpose(ydim, xdim).values, dtype=float)
    vmax = float(np.nanmax(np.abs(z))) if np.isfinite(z).any() else 0.0
    if min(z.shape) < 2 or not vmax > 0:
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center")
        return False
    x, y = da[xdim].values, -da[ydim].values
    cs = ax.contourf(x, y, z, levels=np.linspace(-vmax, vmax, 21), cmap="RdBu_r", extend="both")
    fig.colorbar(cs, ax=ax, label=label, shrink=0.8, ticks=np.linspace(-vmax, vmax, 5), format="%.2g")
    ax.add_patch(Rectangle((-0.5, -HULL_HALF_BEAM_L), 1.0, HULL_HALF_BEAM_L, fill=False, ec="k", lw=1,
                           label="hull outline (schematic)"))
    ax.set(xlim=(x.min(), x.max()), ylim=(y.min(), 0.0), aspect="equal", xlabel="x / L (boat frame, + ahead)",
           ylabel="y / L")
    return True


def _wake_line(ax, ds: xr.Dataset, ymax: float, **kw) -> None:
    """The fitted wake line x = x0 - |y| / tan(beta), drawn on the mirrored half."""
    x0, beta = _num(ds, "wake_fit_x0_L"), _num(ds, "beta")
    if np.isfinite(x0) and np.isfinite(beta) and beta > 0:
        yy = np.linspace(0.0, ymax, 50)
        ax.plot(x0 - yy / math.tan(beta), -yy, **kw)


def _beta_text(ds: xr.Dataset) -> str:
    beta, se = math.degrees(_num(ds, "beta")), math.degrees(_num(ds, "beta_se"))
    if not np.isfinite(beta):
        return r"$\beta$ not fitted"
    return rf"$\beta$ = {beta:.1f}" + (f" ± {se:.1f}" if np.isfinite(se) else "") + "°"


# ----------------------------------------------------------------------------- one case
def _case_theta(ds: xr.Dataset, fr: str, outdir: Path) -> list[Path]:
    fig, ax = plt.subplots(figsize=(9, 4))
    if _map(fig, ax, ds["theta"], "x_L", "y_L", r"$\theta$ (filtered)"):
        _wake_line(ax, ds, float(ds["y_L"].max()), color="k", ls="--", label="fitted wake line, " + _beta_text(ds))
        if "wake_points_x_L" in ds and "wake_points_y_L" in ds:
            ax.plot(ds["wake_points_x_L"], -ds["wake_points_y_L"], "ko", ms=4, mfc="none", label="points of the fit")
        ax.legend(fontsize=7, loc="lower left")
    ax.set_title(f"Bottom pressure, {fr}; {MIRRORED}", fontsize=9)
    return save(fig, outdir, "theta_map_wake_fit")


def _case_centreline(ds: xr.Dataset, fr: str, outdir: Path) -> list[Path]:
    """Fig. 3.10: the centre-line theta, raw and after the two-level spline filter."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    x = ds["x_L"].values
    ax.axvspan(max(THESIS_SIGNAL_INTERVAL[0], x.min()), min(THESIS_SIGNAL_INTERVAL[1], x.max()), color="0.92",
               zorder=0, label="signal interval of the filter (Sec. 3.6.2)")
    if "theta_centreline_raw" in ds:
        ax.plot(x, ds["theta_centreline_raw"], "--", color="0.4", lw=0.8, label="sphlab, time-averaged")
    if "theta_centreline" in ds:
        ax.plot(x, ds["theta_centreline"], "-k", label="two-level smoothing spline")
    ax.plot([_num(ds, "x_max"), _num(ds, "x_min")], [_num(ds, "theta_max"), _num(ds, "theta_min")], "o",
            color="C3", ms=5, mfc="none", label=r"$\theta_{max}$, $\theta_{min}$ (dataset)")
    ax.set(xlabel="x / L", ylabel=r"$\theta$")
    ax.legend(fontsize=8)
    ax.set_title(f"Centre line (y/L = {float(ds['y_L'][0]):.3f}), {fr}", fontsize=9)
    return save(fig, outdir, "fig3_10_centreline_filter")


def case_figures(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """One case: theta map with the wake fit, the centre-line filter (Fig. 3.10), the eta map."""
    ds, paths = derived, []
    fr = f"Fr_h = {_num(ds, 'Fr_h'):.2f}"
    if "theta" in ds:
        paths += _case_theta(ds, fr, outdir)
    if _finite(ds, "theta_centreline") or _finite(ds, "theta_centreline_raw"):
        paths += _case_centreline(ds, fr, outdir)
    if "eta" in ds:
        fig, ax = plt.subplots(figsize=(9, 4))
        _map(fig, ax, ds["eta"], "xe_L", "ye_L", ETA)
        ax.set_title(f"Free-surface elevation, {fr}; box: hull outline (schematic); {MIRRORED}", fontsize=9)
        paths += save(fig, outdir, "eta_map")
    return paths


# ----------------------------------------------------------------------------- sweep
def _as_grid(ds: xr.Dataset) -> xr.Dataset:
    """The sweep with both axes as dimensions (a one-model or one-Froude sweep may lack one)."""
    for dim, missing in (("viscosity_model", "unknown"), ("Fr_h", math.nan)):
        if dim not in ds.dims:
            ds = (ds.set_coords(dim) if dim in ds else ds.assign_coords({dim: missing})).expand_dims(dim)
    return ds


def _done(ds: xr.Dataset, model) -> list[float]:
    """Fr_h of the finished cases of one model, in the sweep's order."""
    case = ds.sel(viscosity_model=model)
    status = case["status"].values if "status" in case else ["done"] * case.sizes["Fr_h"]
    text = [s.decode() if isinstance(s, bytes) else str(s) for s in np.ravel(status)]
    return [float(f) for f, s in zip(case["Fr_h"].values, text) if s == "done" and np.isfinite(f)]


def _with(ds, model, frs, var) -> list[float]:
    """The Fr_h among ``frs`` where ``var`` has data for this model."""
    return [f for f in frs if _finite(ds.sel(viscosity_model=model, Fr_h=f), var)] if var in ds else []


def _panels(n: int, width: float, height: float):
    rows, cols = math.ceil(n / 2) if n > 1 else 1, 2 if n > 1 else 1
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    fig.subplots_adjust(wspace=0.35, hspace=0.6, top=1 - 0.3 / (height * rows))
    for ax in axes.flat[n:]:
        ax.axis("off")
    return fig, list(axes.flat[:n])


def _per_fr(ds, model, frs, var, stem, title, outdir, draw, size) -> list[Path]:
    """One panel per Fr_h with data: ``draw(fig, ax, case, fr)``."""
    frs = _with(ds, model, frs, var)
    if not frs:
        return []
    fig, axes = _panels(len(frs), *size)
    for ax, fr in zip(axes, frs):
        draw(fig, ax, ds.sel(viscosity_model=model, Fr_h=fr), fr)
    fig.suptitle(title, fontsize=9, y=1.0, va="bottom")
    return save(fig, outdir, stem)


def _maps(ds, model, frs, var, dims, label, stem, title, outdir, wake=True) -> list[Path]:
    """Figs. 3.4, 3.7, 3.9: contour maps, one panel per Fr_h."""
    def draw(fig, ax, case, fr):
        if _map(fig, ax, case[var], *dims, label) and wake:
            _wake_line(ax, case, float(ds[dims[1]].max()), color="k", ls="--", lw=1)
        ax.set_title(f"Fr_h = {fr:.2f}" + (f", {_beta_text(case)}" if wake else ""), fontsize=9)
    title += f", {_name(model)}; box: hull outline (schematic)" + ("; dashed: fitted wake line" if wake else "")
    title += f"; {MIRRORED}"
    span = float(np.ptp(ds[dims[1]].values)) / max(float(np.ptp(ds[dims[0]].values)), 1e-9)
    return _per_fr(ds, model, frs, var, stem, title, outdir, draw, (5.5, 0.9 + 4.2 * min(span, 1.5)))


def _signatures(ds, model, frs, var, label, stem, outdir) -> list[Path]:
    """Figs. 3.5 / 3.11: the field along x at y/d = 0, 1, 2, 3 (nearest rows), one panel per Fr_h."""
    y = ds["y_L"].values
    step = float(np.median(np.diff(y))) if y.size > 1 else 0.0
    rows = {k: int(np.argmin(np.abs(y - k * D_L))) for k in Y_OVER_D if k * D_L <= y.max() + step}

    def draw(fig, ax, case, fr):
        for k, i in rows.items():
            ax.plot(ds["x_L"], case[var].isel(y_L=i), lw=1, label=f"y/d = {k} (|y|/L = {y[i]:.2f})")
        ax.axvspan(-0.5, 0.5, color="0.92", zorder=0)
        ax.set(xlabel="x / L", ylabel=label)
        ax.set_title(f"Fr_h = {fr:.2f}", fontsize=9)
        ax.legend(fontsize=6)
    title = f"Bottom pressure signatures, {_name(model)}; d = h_w/2 = {D_L} L; grey: hull (x/L in [-0.5, 0.5])"
    return _per_fr(ds, model, frs, var, stem, title, outdir, draw, (5.0, 3.0)) if rows else []


def _centrelines(ds, model, frs, var, dims, label, stem, title, outdir) -> list[Path]:
    """Figs. 3.6 / 3.8 / 3.12: the centre-line row of every Fr_h in one axis."""
    frs = _with(ds, model, frs, var)
    if not frs:
        return []
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for fr, colour in zip(frs, plt.cm.viridis(np.linspace(0.0, 0.9, len(frs)))):
        ax.plot(ds[dims[0]], ds[var].sel(viscosity_model=model, Fr_h=fr).isel({dims[1]: 0}), color=colour, lw=1.2,
                label=f"Fr_h = {fr:.2f}")
    ax.axvspan(-0.5, 0.5, color="0.92", zorder=0, label="hull")
    ax.set(xlabel="x / L", ylabel=label)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"{title}, {_name(model)}; first row off the centre plane, "
                 f"y/L = {float(ds[dims[1]][0]):.3f}", fontsize=9)
    return save(fig, outdir, stem)


def _theta_eta_cuts(ds, model, frs, outdir) -> list[Path]:
    """Fig. 3.13: theta and scaled eta across y at a few x/L stations, Fr_h = 3."""
    fr = next((f for f in frs if abs(f - 3.0) < 1e-6), None)
    case = ds.sel(viscosity_model=model, Fr_h=fr) if fr is not None else None
    if case is None or not (_finite(case, "theta") and _finite(case, "eta")):
        return []
    xs = [s for s in X_STATIONS_L if ds["x_L"].min() <= s <= ds["x_L"].max()]
    with np.errstate(divide="ignore", invalid="ignore"):  # a flat eta: no scale, no figure
        scale = float(np.nanmax(np.abs(case["theta"].values)) / np.nanmax(np.abs(case["eta"].values)))
    if not xs or not np.isfinite(scale):
        return []
    fig, axes = _panels(len(xs), 4.0, 2.4)
    for ax, s in zip(axes, xs):
        theta, eta = case["theta"].sel(x_L=s, method="nearest"), case["eta"].sel(xe_L=s, method="nearest")
        ax.plot(-ds["y_L"], theta, "-k", label=r"$\theta$")
        ax.plot(-ds["ye_L"], eta * scale, "--", color="C0", label=rf"$\eta$ × {scale:.3g}")
        ax.axhline(0.0, color="0.7", lw=0.5)
        xt, xe = float(theta["x_L"]), float(eta["xe_L"])
        ax.set_title(f"x/L = {xt:.2f}" + (f" (η at {xe:.2f})" if abs(xe - xt) > 1e-9 else ""), fontsize=9)
        ax.set_xlabel("y / L")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Bottom pressure (solid) and scaled wave elevation (dashed), Fr_h = {fr:.2f}, {_name(model)}; "
                 f"{MIRRORED}", fontsize=9, y=1.0, va="bottom")
    return save(fig, outdir, f"fig3_13_theta_eta_cuts_{model}")


def _fit(ds: xr.Dataset, model) -> tuple[float, float, float, list[float]]:
    """(a, b, R^2) of our Eq. 3.1 fit and the Fr_h with a finite beta it rests on."""
    case = ds.sel(viscosity_model=model)
    frs = [f for f in _done(ds, model) if np.isfinite(_num(case.sel(Fr_h=f), "beta"))]
    return _num(case, "fit_a"), _num(case, "fit_b"), _num(case, "fit_r2"), frs


def _eq3_1(a: float, b: float, fr) -> np.ndarray:
    return a / (math.sqrt(2 * math.pi) * np.asarray(fr, dtype=float)) + b


def _wake_angle_references(ax) -> None:
    eq, hav, tab = (_ref(n) for n in ("wake_angle_fit_thesis_eq3_1", "divergent_wave_angle_havelock",
                                      "wake_angle_table_3_2"))
    if eq is not None:
        ax.plot(eq["fr_h"], eq["beta_rad"], "-k", lw=1, label=r"thesis Eq. 3.1: $2.3/(\sqrt{2\pi}Fr_h) - 0.07$")
    if hav is not None:
        keep = hav["fr_h"].values >= 1.0
        ax.plot(hav["fr_h"][keep], hav["beta_rad"][keep], ":", color="0.4",
                label="divergent-wave angle, linear theory (Havelock 1908): a bound")
    if tab is not None:
        ax.plot(tab["fr_h"], tab["beta_sph_rad"], "ks", mfc="none", label="thesis Table 3.2, SPH")
        ax.plot(tab["fr_h"], tab["beta_rans_rad"], "kD", mfc="none", ms=5, label="thesis Table 3.2, RANS")


def _wake_angle(ds, models, outdir) -> list[Path]:
    """Fig. 3.16: beta against Fr_h, ours with the Eq. 3.1 fits, the thesis's and the bound."""
    fig, ax = plt.subplots(figsize=(7, 4.8))
    _wake_angle_references(ax)
    for k, model in enumerate(models):
        a, b, r2, frs = _fit(ds, model)
        if not frs:
            continue
        case = ds.sel(viscosity_model=model, Fr_h=frs)
        ax.errorbar(frs, case["beta"].values, yerr=case["beta_se"].values if "beta_se" in case else None,
                    fmt="o^v<>"[k % 5], color=f"C{k}", capsize=3, label=f"sphlab, {_name(model)}")
        if np.isfinite(a) and np.isfinite(b):
            fr = np.linspace(min(frs), max(frs), 100)
            ax.plot(fr, _eq3_1(a, b, fr), "-", color=f"C{k}", lw=1,
                    label=f"Eq. 3.1 fit, {model}: a = {a:.3g}, b = {b:.3g}, $R^2$ = {r2:.4f}")
    ax.set(xlabel=r"$Fr_h = U/\sqrt{g h_w}$", ylabel=r"$\beta$ (rad)")
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=7)
    ax.set_title("Low-pressure wake half-angle", fontsize=9)
    return save(fig, outdir, "fig3_16_wake_angle")


def _table3_2(ds, outdir) -> list[Path]:
    """Table 3.2 with our columns: our fit at the table's Fr_h, where inside the swept range."""
    tab = _ref("wake_angle_table_3_2")
    if tab is None:
        return []
    swept = [str(m) for m in ds["viscosity_model"].values.tolist()]
    cols = list(dict.fromkeys([*TABLE_MODELS, *swept]))
    fits = {m: _fit(ds, m) for m in swept}

    def ours(m, fr_h):  # (value or None, why blank)
        a, b, _, frs = fits.get(m, (math.nan, math.nan, math.nan, []))
        if not (np.isfinite(a) and np.isfinite(b)):
            return None, "no Eq. 3.1 fit" if m in fits else "not in this sweep"
        if not frs or not min(frs) - 1e-9 <= fr_h <= max(frs) + 1e-9:
            return None, "outside the swept Fr_h range"
        return float(_eq3_1(a, b, fr_h)), ""

    rows = [([float(v) for v in r], [ours(m, float(r[1])) for m in cols]) for r in
            zip(*(tab[c].values for c in ("fr_L", "fr_h", "beta_rans_rad", "beta_sph_rad")))]
    Path(outdir).mkdir(parents=True, exist_ok=True)
    csv_path, md_path = Path(outdir) / "table3_2.csv", Path(outdir) / "table3_2.md"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["fr_L", "fr_h", "beta_rans_rad", "beta_sph_thesis_rad", *[f"beta_sphlab_{m}_rad" for m in cols]])
        w.writerows([*(f"{v:.10g}" for v in ref), *("" if v is None else f"{v:.10g}" for v, _ in vals)]
                    for ref, vals in rows)
    lines = ["Table 3.2: low-pressure wake half-angle beta (rad). RANS and SPH (SPS viscosity) from the thesis; "
             "sphlab: our Eq. 3.1 fit a / (sqrt(2 pi) Fr_h) + b evaluated at Fr_h = Fr_L / sqrt(0.62), only inside "
             "the Fr_h range swept.", "",
             "| Fr_L | Fr_h | RANS | SPH (thesis) | " + " | ".join(f"sphlab {m}" for m in cols) + " |",
             "|" + "---|" * (4 + len(cols))]
    lines += [f"| {fl:.2f} | {fh:.2f} | {r:.4f} | {s:.4f} | "
              + " | ".join(why if v is None else f"{v:.4f}" for v, why in vals) + " |" for (fl, fh, r, s), vals in rows]
    md_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [csv_path, md_path]


def sweep_figures(derived: xr.Dataset, outdir: Path) -> list[Path]:
    """Figs. 3.4-3.9 and 3.11-3.12 per viscosity model, Figs. 3.10 (Fr_h = 2) and 3.13 (Fr_h = 3), Fig. 3.16,
    Table 3.2."""
    ds, paths = _as_grid(derived), []
    models = [m for m in ds["viscosity_model"].values.tolist() if _done(ds, m)]
    for model in models:
        frs = _done(ds, model)
        var, label, f_map, f_sig, f_cl = PRESSURE.get(model, PRESSURE["sps"])
        name = "Net bottom pressure" if var == "pressure_ratio" else "Bottom pressure theta (filtered)"
        paths += _maps(ds, model, frs, var, ("x_L", "y_L"), label, f"{f_map}_bottom_pressure_maps_{model}", name,
                       outdir)
        paths += _signatures(ds, model, frs, var, label, f"{f_sig}_signatures_{model}", outdir)
        paths += _centrelines(ds, model, frs, var, ("x_L", "y_L"), label, f"{f_cl}_centreline_{model}",
                              "Centre-line bottom pressure", outdir)
        if model == "sps":
            paths += _maps(ds, model, frs, "eta", ("xe_L", "ye_L"), ETA, "fig3_7_eta_maps_sps", "Wave elevation",
                           outdir, wake=False)
            paths += _centrelines(ds, model, frs, "eta", ("xe_L", "ye_L"), ETA, "fig3_8_eta_centreline_sps",
                                  "Wave elevation along the centre line", outdir)
    cut_model = "sps" if "sps" in models else (models[0] if models else None)
    if cut_model is not None:
        paths += _theta_eta_cuts(ds, cut_model, _done(ds, cut_model), outdir)
        frs = _done(ds, cut_model)
        if frs:  # Fig. 3.10 at the thesis's Fr_h = 2 (else the nearest run)
            fr = min(frs, key=lambda f: abs(f - 2.0))
            case = ds.sel(viscosity_model=cut_model, Fr_h=fr)
            paths += _case_centreline(case, f"Fr_h = {fr:.2f} ({_name(cut_model)})", outdir)
    if models and "beta" in ds:
        paths += _wake_angle(ds, models, outdir)
    return paths + _table3_2(ds, outdir)
