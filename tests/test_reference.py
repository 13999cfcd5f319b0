"""Reference data: provenance completeness, loader behaviour, and physical sanity of the data."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from sphlab import reference as ref
from sphlab.reference import ReferenceDataError

MM1 = "martin_moyce_1952_a1.125in"
DAMBREAK = [d for s, d in ref.list_datasets() if s == "dambreak"]


def incomplete(root: Path) -> dict[str, list[str]]:
    """Every CSV under ``root`` mapped to its provenance problems, if it has any."""
    found = {str(p): ref.check_provenance(p) for p in sorted(root.glob("*/*.csv"))}
    return {path: problems for path, problems in found.items() if problems}


@pytest.fixture
def tmp_root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A copy of the shipped reference data, selected through ``SPHLAB_REFERENCE_DATA``."""
    root = tmp_path / "ref"
    shutil.copytree(ref.reference_root(), root, ignore=shutil.ignore_patterns("*.md"))
    monkeypatch.setenv(ref.ENV_VAR, str(root))
    assert ref.reference_root() == root
    return root


def edit_sidecar(root: Path, stem: str = MM1, **changes: object) -> Path:
    path = root / "dambreak" / f"{stem}.json"
    meta = json.loads(path.read_text())
    for key, value in changes.items():
        if value is None:
            del meta[key]
        else:
            meta[key] = value
    path.write_text(json.dumps(meta))
    return path


# --- provenance ---------------------------------------------------------------------------

def test_dambreak_sets_present() -> None:
    assert DAMBREAK == sorted([MM1, "martin_moyce_1952_a2.25in", "koshizuka_oka_1996_experiment",
                               "koshizuka_oka_1996_mps"])


def test_every_reference_csv_has_complete_provenance() -> None:
    root = ref.reference_root()
    assert list(root.glob("*/*.csv")), f"no reference CSVs under {root}"
    assert incomplete(root) == {}


@pytest.mark.parametrize("field", ref.REQUIRED_FIELDS)
def test_removed_field_makes_completeness_check_fail(tmp_root: Path, field: str) -> None:
    assert incomplete(tmp_root) == {}
    sidecar = edit_sidecar(tmp_root, **{field: None})
    problems = incomplete(tmp_root)
    assert list(problems) == [str(sidecar.with_suffix(".csv"))]
    assert any(field in p and sidecar.name in p for p in problems[str(sidecar.with_suffix(".csv"))])
    with pytest.raises(ReferenceDataError, match=sidecar.name):
        ref.load("dambreak", MM1)


@pytest.mark.parametrize(("changes", "expected"), [
    ({"uncertainty": "  "}, "empty field 'uncertainty'"),
    ({"how_obtained": "found on the internet"}, "how_obtained"),
    ({"doi": "none"}, "doi 'none'"),
    ({"columns": {"T": {"units": "1", "long_name": "time"}}}, "'Z' has no 'units'"),
    ({"columns": {"T": {"units": "1", "long_name": "t"}, "Z": {"units": "1"}}}, "'Z' has no 'long_name'"),
    ({"columns": {"T": {"units": "1", "long_name": "t"}, "Z": {"units": "1", "long_name": "z"},
                  "H": {"units": "1", "long_name": "h"}}}, "'H', which is not in the CSV"),
    ({"how_obtained": "computed by code in this repository", "doi": "none"}, "generator"),
])
def test_provenance_problems_detected(tmp_root: Path, changes: dict, expected: str) -> None:
    edit_sidecar(tmp_root, **changes)
    problems = ref.check_provenance(tmp_root / "dambreak" / f"{MM1}.csv")
    assert any(expected in p for p in problems), problems


def test_computed_data_may_have_doi_none_with_generator(tmp_root: Path) -> None:
    edit_sidecar(tmp_root, how_obtained="computed by code in this repository", doi="none",
                 generator="sphlab.analysis.some_function")
    assert ref.check_provenance(tmp_root / "dambreak" / f"{MM1}.csv") == []


# --- loader -------------------------------------------------------------------------------

@pytest.mark.parametrize(("dataset", "n", "first", "last"), [
    (MM1, 10, (0.849, 1.245), (5.316, 6.717)),
    ("martin_moyce_1952_a2.25in", 15, (0.832, 1.217), (9.237, 13.970)),
    ("koshizuka_oka_1996_experiment", 9, (0.0, 1.0), (3.096, 3.624)),
    ("koshizuka_oka_1996_mps", 18, (0.0, 1.002), (2.943, 3.997)),
])
def test_load_values_and_attrs(dataset: str, n: int, first: tuple, last: tuple) -> None:
    ds = ref.load("dambreak", dataset)
    assert set(ds.data_vars) == {"T", "Z"} and ds.sizes == {"sample": n}
    assert (float(ds.T[0]), float(ds.Z[0])) == first
    assert (float(ds.T[-1]), float(ds.Z[-1])) == last
    for name in ("T", "Z"):
        assert ds[name].attrs["units"] == "1"
        assert ds[name].attrs["long_name"]
    assert "sqrt(2 g / a)" in ds.T.attrs["long_name"] and "x_front / a" in ds.Z.attrs["long_name"]
    assert ds.attrs["reference_study"] == "dambreak" and ds.attrs["reference_dataset"] == dataset
    assert ds.attrs["how_obtained"] == "digitised from a figure" and ds.attrs["status"] == "S"
    assert "columns" not in ds.attrs and "geometry_column_height" in ds.attrs
    assert all(isinstance(v, str) for v in ds.attrs.values())


def test_default_root_is_source_tree(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ref.ENV_VAR, raising=False)
    packaged = Path(ref.__file__).parent / "reference_data"
    expected = packaged if packaged.is_dir() else Path(ref.__file__).resolve().parents[2] / "reference_data"
    assert ref.reference_root() == expected


def test_unknown_dataset_and_study() -> None:
    with pytest.raises(ReferenceDataError, match=r"'nope'.*available: \[.*martin_moyce") as err:
        ref.load("dambreak", "nope")
    assert isinstance(err.value, KeyError) and isinstance(err.value, ValueError)
    with pytest.raises(KeyError, match=r"'nostudy'.*available: \[.*'dambreak'"):
        ref.load("nostudy", MM1)


def test_malformed_json(tmp_root: Path) -> None:
    (tmp_root / "dambreak" / f"{MM1}.json").write_text('{"citation": "x",')
    with pytest.raises(ValueError, match=rf"{MM1}\.json: malformed JSON"):
        ref.load("dambreak", MM1)
    (tmp_root / "dambreak" / f"{MM1}.json").write_text('["not", "an", "object"]')
    with pytest.raises(ReferenceDataError, match=rf"{MM1}\.json: malformed JSON"):
        ref.load("dambreak", MM1)


def test_missing_sidecar(tmp_root: Path) -> None:
    (tmp_root / "dambreak" / f"{MM1}.json").unlink()
    assert any("missing provenance sidecar" in p for p in ref.check_provenance(tmp_root / "dambreak" / f"{MM1}.csv"))
    with pytest.raises(ReferenceDataError, match=rf"{MM1}\.json: missing provenance sidecar"):
        ref.load("dambreak", MM1)


@pytest.mark.parametrize("bad_row", ["0.9,abc", "0.9,nan", "0.9", "0.9,1.0,2.0"])
def test_malformed_csv(tmp_root: Path, bad_row: str) -> None:
    path = tmp_root / "dambreak" / f"{MM1}.csv"
    path.write_text(path.read_text() + bad_row + "\n")
    with pytest.raises(ReferenceDataError, match=rf"{MM1}\.csv: malformed CSV"):
        ref.load("dambreak", MM1)


# --- physics sanity of the data itself ----------------------------------------------------

@pytest.mark.parametrize("dataset", DAMBREAK)
def test_dambreak_front_is_physical(dataset: str) -> None:
    """The front starts at the column toe (Z = 1 at T = 0), only advances, and never outruns
    Ritter's dry-bed front speed dZ/dT = 2, so 1 <= Z <= 1 + 2 T at every sample."""
    ds = ref.load("dambreak", dataset)
    t, z = ds.T.values, ds.Z.values
    assert np.all(np.diff(t) > 0)
    assert np.all(np.diff(z) >= 0)
    tol = 0.02  # digitisation uncertainty stated in the sidecars
    assert np.all(z >= 1 - tol)
    assert np.all(z <= 1 + 2 * t + tol)
    if t[0] == 0:
        assert z[0] == pytest.approx(1.0, abs=tol)
    if ds.attrs["geometry_tank_length"] == "4a":
        assert z.max() <= 4 + tol
