"""Hostile input: malformed reference files, corrupt or truncated result files and checkpoints,
and unreachable or misbehaving dask schedulers each give the documented, clear error; none is
loaded with pickle or evaluated as code.

Every code-execution probe carries a *live* payload: a pickle whose ``__reduce__`` (or a YAML
``!!python/object/apply`` tag, or a jsonpickle ``py/reduce`` object) creates a marker file when
loaded the unsafe way. Each test first shows the payload works against a control marker, then
checks that sphlab leaves its own marker uncreated. test_io.py and test_reference.py cover the
basic damaged-file and malformed-CSV cases; this file adds the adversarial ones.
"""

from __future__ import annotations

import ast
import io as _stdio
import json
import pickle
import re
import shutil
import socket
import subprocess
import sys
import textwrap
import time
import tokenize
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from sphlab import io as sio
from sphlab import reference as ref
from sphlab import study
from sphlab.reference import ReferenceDataError

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_SOURCES = sorted((ROOT / "python" / "sphlab").rglob("*.py")) + sorted((ROOT / "studies").rglob("*.py"))
MM1 = "martin_moyce_1952_a1.125in"


# ---------------------------------------------------------------------------------------------
# Live payloads


class _OpenOnUnpickle:
    """Unpickling this calls open(path, "w"): the marker appears iff the bytes were unpickled."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def pickle_bomb(marker: Path, protocol: int = pickle.HIGHEST_PROTOCOL) -> bytes:
    control = marker.with_name(marker.name + ".control")
    pickle.loads(pickle.dumps(_OpenOnUnpickle(control), protocol=protocol)).close()  # the payload is live
    assert control.exists()
    control.unlink()
    return pickle.dumps(_OpenOnUnpickle(marker), protocol=protocol)


def yaml_bomb(marker: Path) -> str:
    text = f'!!python/object/apply:builtins.open ["{marker}", "w"]\n'
    yaml = pytest.importorskip("yaml")  # only to prove the payload live; sphlab never imports yaml
    control = marker.with_name(marker.name + ".control")
    yaml.unsafe_load(text.replace(str(marker), str(control))).close()
    assert control.exists()
    control.unlink()
    return text


def jsonpickle_bomb(marker: Path) -> dict:
    """What jsonpickle.decode would turn into open(marker, "w"); json.loads leaves it a dict."""
    return {"py/reduce": [{"py/function": "builtins.open"}, {"py/tuple": [str(marker), "w"]}],
            "__reduce__": ["builtins.open", [str(marker), "w"]],
            "py/object": "builtins.open"}


def small_result() -> xr.Dataset:
    rng = np.random.default_rng(7)
    return xr.Dataset({"pressure": (("time", "point"), rng.random((400, 5))),
                       "position": (("point", "xyz"), rng.random((5, 2)))},
                      coords={"time": np.linspace(0, 1, 400), "xyz": ["x", "z"]},
                      attrs={"scene": "hostile", "parameters_json": json.dumps({"dx": 0.01})})


# ---------------------------------------------------------------------------------------------
# Result files


def truncation_lengths(n: int) -> dict[str, int]:
    return {"zero-byte": 0, "1-byte": 1, "half-signature": 4, "signature-only": 8, "superblock": 48,
            "512-bytes": 512, "quarter": n // 4, "half": n // 2, "three-quarters": 3 * n // 4,
            "last-block-missing": n - 512, "last-byte-missing": n - 1}


@pytest.fixture(scope="module")
def result_bytes(tmp_path_factory) -> bytes:
    path = sio.write_dataset(small_result(), tmp_path_factory.mktemp("full") / "full.nc")
    data = path.read_bytes()
    assert len(data) > 4096, "the file should span several HDF5 blocks"
    return data


@pytest.mark.parametrize("cut", list(truncation_lengths(10**6)))
def test_truncated_result_file_raises_result_file_error(tmp_path: Path, result_bytes: bytes, cut: str) -> None:
    length = truncation_lengths(len(result_bytes))[cut]
    target = tmp_path / "raw.nc"
    target.write_bytes(result_bytes[:length])
    with pytest.raises(sio.ResultFileError) as info:
        sio.read_dataset(target)
    assert str(target) in str(info.value) and "re-run" in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("protocol", [0, 2, pickle.HIGHEST_PROTOCOL])
def test_pickle_disguised_as_netcdf_is_refused_not_unpickled(tmp_path: Path, protocol: int) -> None:
    marker = tmp_path / "pwned"
    target = tmp_path / "raw.nc"
    target.write_bytes(pickle_bomb(marker, protocol))
    with pytest.raises(sio.ResultFileError, match="corrupt or incomplete"):
        sio.read_dataset(target)
    assert not marker.exists(), "the .nc file was unpickled"


@pytest.mark.parametrize("head", [b"CDF\x01", b"CDF\x02", b"CDF\x05", b"\x89HDF\r\n\x1a\n"],
                         ids=["classic", "64bit-offset", "cdf5", "hdf5"])
def test_netcdf_signature_followed_by_garbage(tmp_path: Path, head: bytes) -> None:
    """A right magic number and random bytes after it: an error, not a crash of the C library."""
    rng = np.random.default_rng(11)
    for k, size in enumerate((0, 100, 5000)):
        target = tmp_path / f"garbage{k}.nc"
        target.write_bytes(head + rng.bytes(size))
        with pytest.raises(sio.ResultFileError):
            sio.read_dataset(target)


def write_study_results(out: Path, derived: bytes | xr.Dataset, comparison: bytes | xr.Dataset) -> Path:
    d = out / "dambreak"
    d.mkdir(parents=True, exist_ok=True)
    for name, content in (("derived.nc", derived), ("comparison.nc", comparison)):
        if isinstance(content, bytes):
            (d / name).write_bytes(content)
        else:
            sio.write_dataset(content, d / name)
    return d


def test_redraw_of_a_pickled_or_truncated_result_raises_result_file_error(tmp_path: Path,
                                                                           result_bytes: bytes) -> None:
    marker = tmp_path / "pwned"
    d = write_study_results(tmp_path / "a", pickle_bomb(marker), small_result())
    with pytest.raises(sio.ResultFileError, match="derived.nc"):
        study.redraw("dambreak", tmp_path / "a")
    assert not marker.exists()
    d = write_study_results(tmp_path / "b", small_result(), result_bytes[: len(result_bytes) // 3])
    with pytest.raises(sio.ResultFileError, match="comparison.nc"):
        study.redraw("dambreak", tmp_path / "b")
    assert sorted(p.name for p in d.iterdir()) == ["comparison.nc", "derived.nc"]  # no figure half-written


def test_redraw_of_an_hdf5_file_with_the_wrong_variables_fails_without_output(tmp_path: Path) -> None:
    """A readable netCDF-4 (HDF5) file that is not this study's result: an error, no figures."""
    d = write_study_results(tmp_path, small_result(), small_result())
    with pytest.raises((KeyError, ValueError)):
        study.redraw("dambreak", tmp_path)
    assert sorted(p.name for p in d.iterdir()) == ["comparison.nc", "derived.nc"]


def test_redraw_with_the_wrong_variables_names_the_file(tmp_path: Path) -> None:
    write_study_results(tmp_path, small_result(), small_result())
    with pytest.raises(sio.ResultFileError, match="derived.nc"):
        study.redraw("dambreak", tmp_path)


def test_report_of_a_pickled_comparison_is_refused(tmp_path: Path) -> None:
    from sphlab import report

    marker = tmp_path / "pwned"
    write_study_results(tmp_path, small_result(), pickle_bomb(marker))
    with pytest.raises(sio.ResultFileError, match="comparison.nc"):
        report.collect(tmp_path)
    assert not marker.exists()


def test_pickled_sweep_case_record_counts_as_missing(tmp_path: Path) -> None:
    from sphlab import sweep

    marker = tmp_path / "pwned"
    case = tmp_path / "case"
    case.mkdir()
    (case / "case.json").write_bytes(pickle_bomb(marker))
    assert sweep._load_record(case) is None
    assert not marker.exists()


# ---------------------------------------------------------------------------------------------
# Reference data


@pytest.fixture
def tmp_root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    root = tmp_path / "ref"
    shutil.copytree(ref.reference_root(), root, ignore=shutil.ignore_patterns("*.md"))
    monkeypatch.setenv(ref.ENV_VAR, str(root))
    ref.load("dambreak", MM1)  # the copy is valid before each test breaks it
    return root


def test_yaml_object_tag_in_a_sidecar_is_malformed_json(tmp_root: Path, tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    (tmp_root / "dambreak" / f"{MM1}.json").write_text(yaml_bomb(marker))
    with pytest.raises(ReferenceDataError, match=r"malformed JSON"):
        ref.load("dambreak", MM1)
    assert not marker.exists()


def test_pickle_as_a_sidecar_is_malformed_json(tmp_root: Path, tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    (tmp_root / "dambreak" / f"{MM1}.json").write_bytes(pickle_bomb(marker))
    with pytest.raises(ReferenceDataError, match=r"malformed JSON"):
        ref.load("dambreak", MM1)
    assert not marker.exists()
    assert any("malformed JSON" in p for p in ref.check_provenance(tmp_root / "dambreak" / f"{MM1}.csv"))


def test_reduce_style_payload_in_a_sidecar_stays_plain_data(tmp_root: Path, tmp_path: Path) -> None:
    """Extra sidecar fields holding jsonpickle/``__reduce__`` objects load as strings, nothing runs."""
    marker = tmp_path / "pwned"
    path = tmp_root / "dambreak" / f"{MM1}.json"
    meta = json.loads(path.read_text())
    meta["notes"] = jsonpickle_bomb(marker)
    meta["payload"] = [jsonpickle_bomb(marker)]
    path.write_text(json.dumps(meta))
    ds = ref.load("dambreak", MM1)
    assert not marker.exists()
    assert all(isinstance(v, str) for v in ds.attrs.values())
    assert json.loads(ds.attrs["payload"]) == [jsonpickle_bomb(marker)]
    assert json.loads(ds.attrs["notes_py/reduce"]) == jsonpickle_bomb(marker)["py/reduce"]


def test_reduce_payload_as_the_columns_field_is_a_provenance_error(tmp_root: Path, tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    path = tmp_root / "dambreak" / f"{MM1}.json"
    meta = json.loads(path.read_text())
    meta["columns"] = {"T": jsonpickle_bomb(marker), "Z": jsonpickle_bomb(marker)}
    path.write_text(json.dumps(meta))
    with pytest.raises(ReferenceDataError, match="incomplete provenance"):
        ref.load("dambreak", MM1)
    assert not marker.exists()


FORMULAS = ["=1+1", "=cmd|' /C calc'!A0", "@SUM(1,2)", "+1+1", "-2+3", "=HYPERLINK(\"http://x\")",
            "__import__('os').system('touch {marker}')", "eval('1')", "1e999", "-Infinity", "0x10", "1,5"]


@pytest.mark.parametrize("cell", FORMULAS)
def test_formula_like_csv_value_is_refused_verbatim(tmp_root: Path, tmp_path: Path, cell: str) -> None:
    marker = tmp_path / "pwned"
    cell = cell.format(marker=marker)
    path = tmp_root / "dambreak" / f"{MM1}.csv"
    text = path.read_text()
    quoted = '"' + cell.replace('"', '""') + '"'
    path.write_text(text + f"0.95,{quoted}\n")
    with pytest.raises(ReferenceDataError, match=r"malformed CSV") as info:
        ref.load("dambreak", MM1)
    assert repr(cell) in str(info.value), "the message should quote the cell as text"
    assert not marker.exists()


def test_formula_as_a_csv_column_name_is_a_provenance_error(tmp_root: Path) -> None:
    path = tmp_root / "dambreak" / f"{MM1}.csv"
    lines = path.read_text().splitlines()
    lines[0] = 'T,"=HYPERLINK(""http://x"",""Z"")"'
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ReferenceDataError, match="HYPERLINK"):
        ref.load("dambreak", MM1)


@pytest.mark.parametrize("content", [b"T,Z\n0.9,\x001.2\n", b"T,Z\n0.9,\xff\xfe1.2\n", b"\xff\xfe\x00T\x00,\x00Z",
                                     b"", b"\n\n\n"], ids=["nul", "latin1", "utf16", "empty", "blank-lines"])
def test_binary_or_empty_csv_is_a_reference_data_error(tmp_root: Path, content: bytes) -> None:
    (tmp_root / "dambreak" / f"{MM1}.csv").write_bytes(content)
    with pytest.raises(ReferenceDataError, match=rf"{MM1}\.csv"):
        ref.load("dambreak", MM1)


# ---------------------------------------------------------------------------------------------
# Checkpoints (sphlab.checkpoint is being added alongside this file: skip cleanly without it)


@pytest.fixture
def ckpt():
    mod = pytest.importorskip("sphlab.checkpoint", reason="sphlab.checkpoint is not in this build")
    missing = [n for n in ("save", "load", "CheckpointError", "STATE_FIELDS") if not hasattr(mod, n)]
    if missing:
        pytest.skip(f"sphlab.checkpoint has no {missing}: its API changed; update this test")
    return mod


def fake_checkpoint(ckpt, path: Path, **meta) -> Path:
    n = 300
    fields = {name: np.arange(n * 2, dtype=float).reshape(n, 2) for name in ckpt.STATE_FIELDS}
    for name in ("density", "mass", "smoothing_length", "density_previous"):
        fields[name] = np.full(n, 1000.0)
    fields.update(kind=np.zeros(n, np.uint8), body_id=np.full(n, -1, np.int32), particle_id=np.arange(n))
    clock = {"time": 0.5, "last_dt": 1e-4, "step": 100, "verlet_counter": 3, "next_sample_times": [0.51]}
    recorded = {"diag__time": np.linspace(0, 0.5, 50), "diag__total_mass": np.full(50, 1.0)}
    return ckpt.save(path, fields, clock, recorded, {"study": "dambreak", "preset": "smoke", **meta})


def test_checkpoint_round_trip_of_the_fake(ckpt, tmp_path: Path) -> None:
    c = ckpt.load(fake_checkpoint(ckpt, tmp_path / "checkpoint.nc"))
    assert c.clock["step"] == 100 and c.meta["study"] == "dambreak"


def test_truncated_checkpoint_raises_checkpoint_error(ckpt, tmp_path: Path) -> None:
    data = fake_checkpoint(ckpt, tmp_path / "full.nc").read_bytes()
    for cut, length in truncation_lengths(len(data)).items():
        target = tmp_path / f"checkpoint-{cut}.nc"
        target.write_bytes(data[:length])
        with pytest.raises(ckpt.CheckpointError) as info:
            ckpt.load(target)
        assert str(target) in str(info.value), cut
        assert isinstance(info.value, ValueError)


def test_pickle_or_foreign_file_as_a_checkpoint(ckpt, tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    target = tmp_path / "checkpoint.nc"
    target.write_bytes(pickle_bomb(marker))
    with pytest.raises(ckpt.CheckpointError):
        ckpt.load(target)
    assert not marker.exists()
    sio.write_dataset(small_result(), target)  # readable netCDF, but a result, not a checkpoint
    with pytest.raises(ckpt.CheckpointError, match="not a sphlab checkpoint"):
        ckpt.load(target)


def test_checkpoint_with_hostile_json_attributes(ckpt, tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    path = fake_checkpoint(ckpt, tmp_path / "checkpoint.nc", payload=jsonpickle_bomb(marker))
    assert ckpt.load(path).meta["payload"] == jsonpickle_bomb(marker)  # plain data
    ds = sio.read_dataset(path)
    for attr, bad in (("clock_json", "{'time': __import__('os')}"), ("meta_json", yaml_bomb(marker))):
        broken = ds.copy()
        broken.attrs[attr] = bad
        sio.write_dataset(broken, path)
        with pytest.raises(ckpt.CheckpointError, match="incomplete"):
            ckpt.load(path)
    assert not marker.exists()


@pytest.mark.parametrize("attr, bad", [("clock_json", 5), ("meta_json", 1.5), ("meta_json", "{}"),
                                       ("meta_json", "[]")])
def test_checkpoint_attribute_of_the_wrong_type_is_a_checkpoint_error(ckpt, tmp_path: Path, attr: str,
                                                                      bad: object) -> None:
    directory = tmp_path / "dambreak"
    path = fake_checkpoint(ckpt, directory / "checkpoint.nc")
    ds = sio.read_dataset(path)
    ds.attrs[attr] = bad
    sio.write_dataset(ds, path)
    with pytest.raises(ckpt.CheckpointError):
        ckpt.load(path)
        if hasattr(study, "resume"):
            study.resume(directory, progress=False)


def test_checkpoint_of_another_scene_is_refused_by_restore(ckpt, tmp_path: Path) -> None:
    from sphlab.engine import build_simulation
    from sphlab.scene import Domain, Fluid, Physics, Scene, SoundSpeed

    if not hasattr(ckpt, "restore"):
        pytest.skip("sphlab.checkpoint.restore is not in this build")
    scene = Scene("other", 0.02, Domain((0.0, 0.0), (0.3, 0.3)), Physics(sound_speed=SoundSpeed(1.0, 10.0)),
                  end_time=0.1, fluids=[Fluid(np.array([[0.1, 0.1], [0.12, 0.1], [0.1, 0.12]]))])
    sim = build_simulation(scene, threads=1).simulation
    if not set(ckpt.STATE_FIELDS) <= set(sim.fields()):
        pytest.skip("the installed engine does not expose the checkpoint fields yet")
    before = {k: np.array(v) for k, v in sim.fields().items()}
    with pytest.raises(ckpt.CheckpointError, match="another scene"):
        ckpt.restore(sim, ckpt.load(fake_checkpoint(ckpt, tmp_path / "checkpoint.nc")))
    for name in ckpt.STATE_FIELDS:
        np.testing.assert_array_equal(sim.fields()[name], before[name], err_msg=name)


def test_resume_from_a_truncated_checkpoint(ckpt, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from sphlab import cli

    if not hasattr(study, "resume"):
        pytest.skip("sphlab.study.resume is not in this build")
    directory = tmp_path / "dambreak"
    data = fake_checkpoint(ckpt, directory / "checkpoint.nc").read_bytes()
    (directory / "checkpoint.nc").write_bytes(data[: len(data) // 2])
    with pytest.raises(ckpt.CheckpointError):
        study.resume(directory, progress=False)
    assert cli.main(["resume", str(directory), "--no-progress"]) == 2
    assert "checkpoint" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# Dask schedulers (a closed local port is test_sweep.py::test_unreachable_scheduler_fails_fast)


@pytest.mark.parametrize("address", ["tcp://no-such-host.invalid:8786", "not-an-address", "tcp://127.0.0.1",
                                     "inproc://nothing", "tcp://[::1:8786"])
def test_bad_scheduler_address_fails_fast_with_connection_error(tmp_path: Path, address: str) -> None:
    from sphlab.sweep import Sweep, run_sweep

    start = time.perf_counter()
    with pytest.raises(ConnectionError, match=re.escape(repr(address))):
        run_sweep(Sweep("dambreak", "smoke", {"alpha": [0.01]}), tmp_path, scheduler=address, progress=False)
    assert time.perf_counter() - start < 10
    assert not (tmp_path / "dambreak" / "sweep.nc").exists()
    # Nothing is left behind as the process's default dask client: xarray would then take that
    # dead scheduler's locks for every later netCDF write (seen after "inproc://nothing").
    import dask

    assert dask.config.get("scheduler", None) is None
    sio.write_dataset(xr.Dataset({"x": ("i", np.arange(3.0))}), tmp_path / "after.nc")


def test_cli_sweep_with_an_unreachable_scheduler_names_it(tmp_path: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    proc = subprocess.run([sys.executable, "-m", "sphlab", "sweep", "dambreak", "--preset", "smoke",
                           "--axis", "alpha=0.01", "--scheduler", address, "--out", str(tmp_path), "--no-progress"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0
    assert f"cannot reach the dask scheduler at {address!r}" in proc.stderr


# A peer that is not a dask scheduler. Run in a child process: a misbehaving dask client can leave
# threads behind that stall interpreter shutdown, and a hang must not take pytest with it.
FAKE_PEER = textwrap.dedent("""
    import socket, sys, threading
    from sphlab.sweep import Sweep, run_sweep
    mode, out = sys.argv[1], sys.argv[2]
    srv = socket.socket(); srv.bind(("127.0.0.1", 0)); srv.listen(8)
    held = []
    def serve():
        while True:
            conn, _ = srv.accept()
            if mode == "http":
                conn.sendall(b"HTTP/1.0 400 Bad Request\\r\\n\\r\\n"); conn.close()
            else:
                held.append(conn)  # accepts, then never answers
    threading.Thread(target=serve, daemon=True).start()
    address = "tcp://127.0.0.1:%d" % srv.getsockname()[1]
    try:
        run_sweep(Sweep("dambreak", "smoke", {"alpha": [0.01]}), out, scheduler=address, progress=False)
    except ConnectionError as err:
        print("CONNECTIONERROR", err, flush=True)
    except BaseException as err:
        print("OTHER", type(err).__name__, err, flush=True)
    import os; os._exit(0)
""")


def fake_peer(mode: str, out: Path, timeout: float) -> str:
    try:
        proc = subprocess.run([sys.executable, "-c", FAKE_PEER, mode, str(out)], capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return "HANG"
    return proc.stdout.strip() or proc.stderr.strip()[-500:]


def test_non_dask_service_at_the_scheduler_address(tmp_path: Path) -> None:
    assert fake_peer("http", tmp_path, timeout=60).startswith("CONNECTIONERROR")


@pytest.mark.slow
def test_silent_peer_at_the_scheduler_address_does_not_hang(tmp_path: Path) -> None:
    # sphlab.sweep._connect gives up after 8 + 2 s: allow that, the interpreter start and some slack
    assert fake_peer("silent", tmp_path, timeout=20).startswith("CONNECTIONERROR")


# ---------------------------------------------------------------------------------------------
# The package source never unpickles or evaluates


FORBIDDEN_CALLS = {
    "pickle.load", "pickle.loads", "pickle.Unpickler", "cPickle.load", "cPickle.loads", "_pickle.load",
    "_pickle.loads", "dill.load", "dill.loads", "cloudpickle.load", "cloudpickle.loads", "marshal.load",
    "marshal.loads", "shelve.open", "pandas.read_pickle", "pd.read_pickle", "yaml.unsafe_load",
    "yaml.full_load", "yaml.load_all", "eval", "exec", "builtins.eval", "builtins.exec", "jsonpickle.decode",
}
SAFE_YAML_LOADERS = {"SafeLoader", "CSafeLoader", "BaseLoader"}
GREP_PATTERNS = [r"\bpickle\s*\.\s*loads?\b", r"(?<![\w.])eval\s*\(", r"(?<![\w.])exec\s*\(",
                 r"\byaml\s*\.\s*load\s*\((?![^)]*Loader\s*=\s*(yaml\s*\.\s*)?C?SafeLoader)",
                 r"\bread_pickle\s*\(", r"allow_pickle\s*=\s*True", r"\bUnpickler\b", r"\bunsafe_load\b"]


def _dotted(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value)}.{node.attr}"
    return "?"


def ast_findings(source: str, where: str) -> list[str]:
    out = []
    aliases: dict[str, str] = {}
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                aliases[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                aliases[a.asname or a.name] = a.name
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        name = _dotted(node.func)
        head, _, rest = name.partition(".")
        full = aliases.get(head, head) + (f".{rest}" if rest else "")
        keywords = {k.arg: k.value for k in node.keywords}
        if name in FORBIDDEN_CALLS or full in FORBIDDEN_CALLS:
            out.append(f"{where}:{node.lineno}: calls {full}")
        elif full in ("yaml.load", "yaml.load_all"):
            loader = keywords.get("Loader", node.args[1] if len(node.args) > 1 else None)
            if loader is None or _dotted(loader).rpartition(".")[2] not in SAFE_YAML_LOADERS:
                out.append(f"{where}:{node.lineno}: yaml.load without SafeLoader")
        elif full.endswith(("numpy.load", "np.load")) or name == "np.load":
            flag = keywords.get("allow_pickle")
            if isinstance(flag, ast.Constant) and flag.value is True or flag is not None and \
                    not isinstance(flag, ast.Constant):
                out.append(f"{where}:{node.lineno}: np.load with allow_pickle")
    return out


def grep_findings(source: str, where: str) -> list[str]:
    """Regex over the code with comments and string literals blanked out (docstrings may say 'pickle')."""
    tokens = tokenize.generate_tokens(_stdio.StringIO(source).readline)
    lines = source.splitlines(keepends=True)
    code = [list(line) for line in lines]
    for tok in tokens:
        if tok.type in (tokenize.COMMENT, tokenize.STRING):
            (r0, c0), (r1, c1) = tok.start, tok.end
            for r in range(r0, r1 + 1):
                row = code[r - 1]
                start = c0 if r == r0 else 0
                end = c1 if r == r1 else len(row)
                for c in range(start, min(end, len(row))):
                    if row[c] != "\n":
                        row[c] = " "
    out = []
    for lineno, row in enumerate(code, 1):
        text = "".join(row)
        for pattern in GREP_PATTERNS:
            if re.search(pattern, text):
                out.append(f"{where}:{lineno}: {lines[lineno - 1].strip()}")
    return out


def test_source_checker_catches_what_it_should() -> None:
    bad = textwrap.dedent("""
        import pickle, yaml
        from pickle import loads as unpack
        import numpy as np
        pickle.load(open("x", "rb"))
        unpack(b"")
        eval("1")
        exec("pass")
        yaml.load(text)
        yaml.load(text, Loader=yaml.Loader)
        np.load("x.npy", allow_pickle=True)
    """)
    assert len(ast_findings(bad, "bad")) == 7, ast_findings(bad, "bad")
    assert len(grep_findings(bad, "bad")) == 6, grep_findings(bad, "bad")
    good = textwrap.dedent('''
        """Nothing is pickled: no pickle.load, no eval(...)."""
        import json, yaml
        json.loads("{}")  # not eval("{}")
        yaml.load(text, Loader=yaml.SafeLoader)
        yaml.safe_load(text)
        model.evaluate(x); ds.eval_metric(1); retrieval(1)
        s = "exec(code)"
    ''')
    assert ast_findings(good, "good") == [] and grep_findings(good, "good") == []


def test_package_source_never_unpickles_or_evaluates() -> None:
    assert len(PACKAGE_SOURCES) > 10, "did not find the package source"
    findings = []
    for path in PACKAGE_SOURCES:
        source = path.read_text(encoding="utf-8")
        where = str(path.relative_to(ROOT))
        findings += ast_findings(source, where) + grep_findings(source, where)
    assert not findings, "unsafe loading or evaluation in the package source:\n" + "\n".join(sorted(set(findings)))


def test_result_files_are_opened_with_an_explicit_netcdf_engine() -> None:
    """xarray picks a backend by guessing when none is named; sphlab always names netcdf4."""
    for path in PACKAGE_SOURCES:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and _dotted(node.func).endswith(("open_dataset", "open_mfdataset",
                                                                            "load_dataset", "open_dataarray")):
                engines = [k.value for k in node.keywords if k.arg == "engine"]
                assert engines and isinstance(engines[0], ast.Constant) and engines[0].value == "netcdf4", \
                    f"{path.relative_to(ROOT)}:{node.lineno}: open without engine='netcdf4'"


def test_live_payload_helpers_really_execute(tmp_path: Path) -> None:
    """Guard against a vacuous suite: the payloads used above do run when loaded unsafely."""
    marker = tmp_path / "ran"
    pickle.loads(pickle_bomb(marker)).close()
    assert marker.exists()
