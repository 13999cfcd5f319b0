"""Reference data shipped with sphlab, each CSV with a JSON provenance sidecar.

Layout: ``<root>/<study>/<dataset>.csv`` (header row, numeric values only) next to
``<root>/<study>/<dataset>.json`` (provenance, see ``reference_data/README.md``).
Sidecars are parsed with :mod:`json` only.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

ENV_VAR = "SPHLAB_REFERENCE_DATA"
REQUIRED_FIELDS: tuple[str, ...] = (
    "citation", "doi", "source_location", "how_obtained", "obtained_by", "uncertainty", "columns",
)
COMPUTED = "computed by code in this repository"
HOW_OBTAINED: tuple[str, ...] = ("digitised from a figure", "typed from a table", COMPUTED)

__all__ = [
    "ENV_VAR", "REQUIRED_FIELDS", "HOW_OBTAINED", "ReferenceDataError",
    "reference_root", "check_provenance", "list_datasets", "load",
]


class ReferenceDataError(KeyError, ValueError):
    """Unknown study/dataset (a ``KeyError``) or bad file/provenance (a ``ValueError``)."""

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


def reference_root() -> Path:
    """Directory holding the reference studies.

    ``$SPHLAB_REFERENCE_DATA`` if set; else the wheel's ``sphlab/reference_data``;
    else the source tree's ``reference_data/``.
    """
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env).expanduser()
    packaged = Path(__file__).parent / "reference_data"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parents[2] / "reference_data"


def _read_sidecar(path: Path) -> dict[str, Any]:
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReferenceDataError(f"{path}: missing provenance sidecar") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReferenceDataError(f"{path}: malformed JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise ReferenceDataError(f"{path}: malformed JSON: top level must be an object")
    return meta


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ReferenceDataError(f"{path}: unreadable CSV: {exc}") from None
    if not rows or not rows[0]:
        raise ReferenceDataError(f"{path}: malformed CSV: no header row")
    header = [h.strip() for h in rows[0]]
    if any(not h for h in header) or len(set(header)) != len(header):
        raise ReferenceDataError(f"{path}: malformed CSV: empty or duplicate column name in {header}")
    body = [r for r in rows[1:] if r]
    if not body:
        raise ReferenceDataError(f"{path}: malformed CSV: no data rows")
    values = np.empty((len(body), len(header)))
    for i, row in enumerate(body):
        if len(row) != len(header):
            raise ReferenceDataError(
                f"{path}: malformed CSV: data row {i + 1} has {len(row)} fields, header has {len(header)}")
        for j, cell in enumerate(row):
            try:
                values[i, j] = float(cell)
            except ValueError:
                values[i, j] = math.nan
            if not math.isfinite(values[i, j]):
                raise ReferenceDataError(
                    f"{path}: malformed CSV: non-numeric value {cell!r} in data row {i + 1}, "
                    f"column {header[j]!r}")
    return {name: values[:, j] for j, name in enumerate(header)}


def _empty(value: Any) -> bool:
    if isinstance(value, str):
        return not value.strip()
    return value is None or (isinstance(value, (dict, list)) and not value)


def _problems(meta: dict[str, Any], columns: list[str], where: Path) -> list[str]:
    out = [f"{where}: missing field {f!r}" for f in REQUIRED_FIELDS if f not in meta]
    out += [f"{where}: empty field {f!r}" for f in REQUIRED_FIELDS if f in meta and _empty(meta[f])]
    how = meta.get("how_obtained")
    if "how_obtained" in meta and how not in HOW_OBTAINED:
        out.append(f"{where}: how_obtained {how!r} is not one of {list(HOW_OBTAINED)}")
    if str(meta.get("doi", "")).strip().lower() == "none" and how != COMPUTED:
        out.append(f"{where}: doi 'none' is only allowed when how_obtained is {COMPUTED!r}")
    if how == COMPUTED and _empty(meta.get("generator")):
        out.append(f"{where}: how_obtained is {COMPUTED!r} but no 'generator' names the function")
    cols = meta.get("columns")
    if "columns" in meta and not isinstance(cols, dict):
        return out + [f"{where}: 'columns' must map column names to {{units, long_name}}"]
    cols = cols or {}
    for name in columns:
        entry = cols.get(name)
        for key in ("units", "long_name"):
            if not isinstance(entry, dict) or not isinstance(entry.get(key), str) or _empty(entry[key]):
                out.append(f"{where}: CSV column {name!r} has no {key!r} in 'columns'")
    out += [f"{where}: 'columns' lists {n!r}, which is not in the CSV" for n in cols if n not in columns]
    return out


def _inspect(csv_path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray], list[str]]:
    data = _read_csv(csv_path)
    sidecar = csv_path.with_suffix(".json")
    meta = _read_sidecar(sidecar)
    return meta, data, _problems(meta, list(data), sidecar)


def check_provenance(csv_path: str | os.PathLike[str]) -> list[str]:
    """Problems with a reference CSV and its sidecar; an empty list means complete.

    Reports a missing or malformed sidecar, malformed CSV, missing/empty required fields,
    a bad ``how_obtained`` or ``doi``, and mismatches between CSV columns and ``columns``.
    """
    try:
        return _inspect(Path(csv_path))[2]
    except ReferenceDataError as exc:
        return [str(exc)]


def list_datasets(study: str | None = None) -> list[tuple[str, str]]:
    """Sorted ``(study, dataset)`` pairs under :func:`reference_root`, optionally of one study."""
    root = reference_root()
    found = sorted((p.parent.name, p.stem) for p in root.glob("*/*.csv"))
    if study is None:
        return found
    if study not in {s for s, _ in found}:
        raise ReferenceDataError(
            f"unknown reference study {study!r} under {root}; available: {sorted({s for s, _ in found})}")
    return [item for item in found if item[0] == study]


def _flatten(meta: dict[str, Any], prefix: str = "") -> dict[str, str]:
    out: dict[str, str] = {}
    for key, value in meta.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}_"))
        else:
            out[prefix + key] = value if isinstance(value, str) else json.dumps(value)
    return out


def load(study: str, dataset: str) -> xr.Dataset:
    """Load one reference dataset as an :class:`xarray.Dataset` along dimension ``sample``.

    Each CSV column becomes a variable with ``units`` and ``long_name`` attributes; the
    provenance fields (nested ones flattened as ``parent_child``, all strings; ``columns``
    omitted) plus ``reference_study`` and ``reference_dataset`` become dataset attributes.

    Raises:
        ReferenceDataError: unknown study/dataset (lists what exists), or a malformed
            CSV/JSON or incomplete provenance (names the file and the problem).
    """
    names = [d for _, d in list_datasets(study)]
    if dataset not in names:
        raise ReferenceDataError(
            f"unknown reference dataset {dataset!r} in study {study!r}; available: {names}")
    csv_path = reference_root() / study / f"{dataset}.csv"
    meta, data, problems = _inspect(csv_path)
    if problems:
        raise ReferenceDataError(f"{csv_path}: incomplete provenance: " + "; ".join(problems))
    cols = meta["columns"]
    variables = {name: ("sample", values, {k: str(v) for k, v in cols[name].items()})
                 for name, values in data.items()}
    attrs = _flatten({k: v for k, v in meta.items() if k != "columns"})
    attrs.update(reference_study=study, reference_dataset=dataset)
    return xr.Dataset(variables, attrs=attrs)
