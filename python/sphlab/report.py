"""The report: one Markdown and one HTML page over all saved study results.

Per study (every ``SOURCE/<name>/comparison.nc``): the comparison table (metric, ours, reference,
error, tolerance, ...), the wall time and particle count of the run, and its figures, linked by
path relative to the report. Only reads saved results; it never runs or plots anything.
The HTML is built with the standard library alone and every text is escaped.
"""

from __future__ import annotations

import datetime as _dt
import html
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote

import xarray as xr

from sphlab import io

__all__ = ["StudyResult", "collect", "markdown", "html_page", "write_report"]

COLUMNS = ("metric", "ours", "reference", "abs. error", "tolerance", "uncertainty", "units", "passed", "source")
FIGURE_SUFFIXES = (".png", ".svg", ".jpg")  # embedded; a same-named .pdf is linked beside
CLAIMS_NOTE = ("The comparison tolerances below are the physics claims, stated by each study against the "
               "literature. The regression tolerances in `regression/` are not: they only guard the smoke "
               "preset against unintended change.")


@dataclass
class StudyResult:
    """What the report shows of one study's saved run."""

    name: str
    directory: Path
    comparison: xr.Dataset
    figures: list[Path] = field(default_factory=list)

    @property
    def attrs(self) -> dict:
        return dict(self.comparison.attrs)

    def rows(self) -> list[tuple[str, ...]]:
        """The comparison table as text cells, in :data:`COLUMNS` order."""
        c = self.comparison
        out = []
        for k in range(c.sizes.get("metric", 0)):
            m = c.isel(metric=k)
            get = (lambda key, m=m: m[key].item() if key in m else "")
            out.append((str(m.metric.item()), _num(get("ours"), 4), _num(get("reference"), 4),
                        _num(get("abs_error"), 3), _num(get("tolerance"), 3), _num(get("uncertainty"), 3),
                        str(get("units")), "yes" if bool(get("passed")) else "no", str(get("source"))))
        return out

    def run_facts(self) -> list[tuple[str, str]]:
        """(label, value) of the run: preset, wall time, particle count, steps, threads, commit."""
        a = self.attrs
        facts = [("preset", str(a.get("preset", "?")))]
        if "wall_time_s" in a:
            facts.append(("wall time", f"{float(a['wall_time_s']):.1f} s"))
        if "particle_count" in a:
            facts.append(("particles", f"{int(a['particle_count'])}"))
        for key, label in (("steps", "steps"), ("threads", "threads"), ("git_commit", "git commit")):
            if key in a:
                facts.append((label, str(a[key])))
        if "particle_steps_per_s" in a:
            facts.append(("throughput", f"{float(a['particle_steps_per_s']):.3g} particle-steps/s"))
        return facts

    def caveat(self) -> str:
        """A warning for presets the stated tolerances are not meant for (smoke)."""
        if self.attrs.get("preset") == "smoke":
            return ("Smoke preset: a check of the chain, too coarse for the stated tolerances; the claims are "
                    "tested on the quick or paper preset.")
        return ""

    def passed(self) -> tuple[int, int]:
        """(metrics passed, metrics)."""
        if "passed" not in self.comparison:
            return 0, 0
        flags = [bool(v) for v in self.comparison["passed"].values]
        return sum(flags), len(flags)


def _num(value: object, digits: int) -> str:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(value)
    return "–" if math.isnan(x) else f"{x:.{digits}g}"


def collect(source: str | Path) -> list[StudyResult]:
    """Every study with a saved ``comparison.nc`` under ``source``, sorted by name."""
    out = []
    for comp_file in sorted(Path(source).glob("*/comparison.nc")):
        d = comp_file.parent
        figs = sorted(p for p in d.iterdir() if p.suffix.lower() in FIGURE_SUFFIXES and p.is_file())
        out.append(StudyResult(d.name, d, io.read_dataset(comp_file), figs))
    return out


def _rel(target: Path, out: Path) -> str:
    return Path(os.path.relpath(target.resolve(), out.resolve())).as_posix()


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _summary_rows(studies: list[StudyResult]) -> list[tuple[str, ...]]:
    rows = []
    for s in studies:
        ok, n = s.passed()
        facts = dict(s.run_facts())
        rows.append((s.name, facts.get("preset", "?"), f"{ok}/{n}", facts.get("wall time", "?"),
                     facts.get("particles", "?")))
    return rows


SUMMARY_COLUMNS = ("study", "preset", "metrics within tolerance", "wall time", "particles")


def markdown(studies: list[StudyResult], out: str | Path) -> str:
    """The Markdown page; figure paths are relative to ``out`` (where the page is written)."""
    out = Path(out)
    lines = ["# sphlab validation report", "",
             f"Generated {_dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')}.", "",
             CLAIMS_NOTE, "", "| " + " | ".join(SUMMARY_COLUMNS) + " |",
             "|" + "---|" * len(SUMMARY_COLUMNS)]
    lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in _summary_rows(studies)]
    for s in studies:
        lines += ["", f"## {s.name}", "", "Run: " + ", ".join(f"{k} {v}" for k, v in s.run_facts()) + ".", ""]
        lines += [f"*{s.caveat()}*", ""] if s.caveat() else []
        lines += ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
        lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in s.rows()]
        for fig in s.figures:
            rel = _rel(fig, out)
            lines += ["", f"![{s.name}: {fig.stem}]({quote(rel)})"]
            pdf = fig.with_suffix(".pdf")
            if pdf.is_file():
                lines.append(f"[{pdf.name}]({quote(_rel(pdf, out))})")
    return "\n".join(lines) + "\n"


def _html_table(columns: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    e = html.escape
    head = "".join(f"<th>{e(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>\n" for r in rows)
    return f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}</tbody>\n</table>"


_CSS = ("body{font-family:sans-serif;max-width:70em;margin:auto;padding:1em}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.2em .5em}"
        "th{background:#eee}img{max-width:100%;margin:.5em 0}figure{margin:1em 0}")


def html_page(studies: list[StudyResult], out: str | Path) -> str:
    """The HTML page (standard library only; all text escaped; figures by relative path)."""
    out, e = Path(out), html.escape
    stamp = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             "<title>sphlab validation report</title>", f"<style>{_CSS}</style>", "</head>", "<body>",
             "<h1>sphlab validation report</h1>", f"<p>Generated {e(stamp)}.</p>",
             f"<p>{e(CLAIMS_NOTE.replace('`', ''))}</p>", _html_table(SUMMARY_COLUMNS, _summary_rows(studies))]
    for s in studies:
        facts = ", ".join(f"{k} {v}" for k, v in s.run_facts())
        parts += [f'<h2 id="{e(s.name)}">{e(s.name)}</h2>', f"<p>Run: {e(facts)}.</p>"]
        parts += [f"<p><em>{e(s.caveat())}</em></p>"] if s.caveat() else []
        parts.append(_html_table(COLUMNS, s.rows()))
        for fig in s.figures:
            src = e(quote(_rel(fig, out)))
            caption = e(fig.stem)
            pdf = fig.with_suffix(".pdf")
            link = f' (<a href="{e(quote(_rel(pdf, out)))}">{e(pdf.name)}</a>)' if pdf.is_file() else ""
            parts.append(f'<figure><img src="{src}" alt="{e(s.name)}: {caption}">'
                         f"<figcaption>{caption}{link}</figcaption></figure>")
    parts += ["</body>", "</html>"]
    return "\n".join(parts) + "\n"


def write_report(source: str | Path = "results", out: str | Path = "results") -> tuple[Path, Path]:
    """Write ``out/report.md`` and ``out/report.html`` from the results under ``source``.

    Raises FileNotFoundError when ``source`` holds no study results.
    """
    studies = collect(source)
    if not studies:
        raise FileNotFoundError(f"no study results (*/comparison.nc) under {str(source)!r}; run a study first, "
                                "e.g. `make study-dambreak PRESET=quick`")
    out = Path(out)
    md = io.write_text(out / "report.md", markdown(studies, out))
    page = io.write_text(out / "report.html", html_page(studies, out))
    return md, page
