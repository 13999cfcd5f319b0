"""The report page from a saved smoke run: tables, run facts, figure links, valid HTML."""

from __future__ import annotations

import re
import shutil
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote

import pytest

from sphlab import report
from sphlab.cli import main

VOID = {"meta", "img", "br", "hr", "link", "input"}


class _Checker(HTMLParser):
    """Collects img/a targets and checks that every non-void tag is closed in order."""

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.srcs: list[str] = []
        self.hrefs: list[str] = []
        self.cells: list[str] = []
        self._in_cell = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.srcs.append(a["src"])
        if tag == "a":
            self.hrefs.append(a["href"])
        if tag in ("td", "th"):
            self._in_cell = True
            self.cells.append("")
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self._in_cell = False
        if not self.stack or self.stack.pop() != tag:
            self.errors.append(f"unbalanced </{tag}>")

    def handle_data(self, data):
        if self._in_cell:
            self.cells[-1] += data


@pytest.fixture(scope="module")
def built(dambreak_smoke, tmp_path_factory):
    """The report written into a copy of the smoke results directory (as `make report` does)."""
    src, results = dambreak_smoke
    out = tmp_path_factory.mktemp("report") / "results"
    shutil.copytree(src / "dambreak", out / "dambreak")
    md, page = report.write_report(out, out)
    return out, md.read_text(), page.read_text(), results


def test_files_written(built):
    out, md, page, _ = built
    assert (out / "report.md").is_file() and (out / "report.html").is_file()
    assert md.startswith("# sphlab validation report") and page.startswith("<!DOCTYPE html>")


def test_markdown_has_comparison_rows_and_run_facts(built):
    _, md, _, results = built
    comp = results["comparison"]
    assert "| metric | ours | reference | abs. error | tolerance |" in md
    for metric, ours, tol in zip(comp["metric"].values, comp["ours"].values, comp["tolerance"].values):
        assert re.search(rf"^\| {re.escape(str(metric))} \| {ours:.4g} \| 0 \| [^|]+ \| {tol:.3g} \|", md, re.M), metric
    assert f"wall time {comp.attrs['wall_time_s']:.1f} s" in md
    assert f"particles {comp.attrs['particle_count']}" in md
    assert "## dambreak" in md and "preset smoke" in md


def test_markdown_figure_links_exist(built):
    out, md, _, _ = built
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert any(link.endswith("front_position.png") for link in links)
    for link in links:
        assert (out / unquote(link)).is_file(), link


def test_html_is_valid_and_complete(built):
    out, _, page, results = built
    checker = _Checker()
    checker.feed(page)
    checker.close()
    assert not checker.errors and not checker.stack, (checker.errors, checker.stack)
    comp = results["comparison"]
    for metric in comp["metric"].values:
        assert str(metric) in checker.cells
    assert f"{comp.attrs['particle_count']}" in page and f"{comp.attrs['wall_time_s']:.1f} s" in page
    assert checker.srcs and any(s.endswith("front_position.png") for s in checker.srcs)
    for target in checker.srcs + checker.hrefs:
        assert not target.startswith("/") and (out / unquote(target)).is_file(), target


def test_text_is_escaped(dambreak_smoke, tmp_path):
    src, results = dambreak_smoke
    comp = results["comparison"].copy(deep=True)
    comp["source"].values[0] = "<script>alert(1)</script> & co"
    study = report.StudyResult("x<y", tmp_path, comp, [])
    page = report.html_page([study], tmp_path)
    assert "<script>" not in page and "&lt;script&gt;" in page and "x&lt;y" in page
    checker = _Checker()
    checker.feed(page)
    assert not checker.errors


def test_figures_relative_to_other_out_dir(dambreak_smoke, tmp_path):
    src, _ = dambreak_smoke
    md, _ = report.write_report(src, tmp_path / "elsewhere")
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md.read_text()):
        assert (md.parent / unquote(link)).resolve().is_file(), link


def test_cli_report_and_no_results(built, tmp_path, capsys):
    out, _, _, _ = built
    assert main(["report", "--from", str(out), "--out", str(out)]) == 0
    assert "report.html" in capsys.readouterr().out
    with pytest.raises(FileNotFoundError, match="no study results"):
        report.write_report(tmp_path, tmp_path)
    assert main(["report", "--from", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "run a study first" in capsys.readouterr().err
