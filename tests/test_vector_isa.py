"""The half-pair loop's vectorised copies (engine/include/sphlab/core/vector_isa.hpp): one build
runs its pair terms with SSE2 ("baseline") or, where the CPU has it, AVX2 code, chosen at run
time. Each pair's arithmetic is the same operation by operation (no fused multiply-add), so both
copies must give the same results bitwise, on every kind of scene the half-pair loop covers:
2-D and 3-D, both kernels, every viscosity, density diffusion, shifting, bodies, periodic axes."""

from __future__ import annotations

import hashlib
import platform
from pathlib import Path

import numpy as np
import pytest

from sphlab import _engine
from sphlab.engine import build_simulation

from test_interaction_forms import HALF_PAIR_SCENES


def _cpu_has_avx2() -> bool:
    try:
        return " avx2 " in f" {Path('/proc/cpuinfo').read_text().replace(chr(10), ' ')} "
    except OSError:
        return False


AVX2 = platform.machine() in ("x86_64", "AMD64") and _cpu_has_avx2()
needs_avx2 = pytest.mark.skipif(not AVX2, reason="this CPU has no AVX2: only the baseline copy runs")


@pytest.fixture
def restore_isa():
    before = _engine.vector_isa()
    yield
    _engine.set_vector_isa(before)


def test_the_best_instruction_set_is_the_default() -> None:
    assert _engine.vector_isa() == ("avx2" if AVX2 else "baseline")


def test_an_unknown_instruction_set_is_a_clear_error(restore_isa) -> None:
    with pytest.raises(ValueError, match="'baseline' or 'avx2'"):
        _engine.set_vector_isa("avx512")
    _engine.set_vector_isa("baseline")
    assert _engine.vector_isa() == "baseline"


@pytest.mark.skipif(AVX2, reason="this CPU has AVX2")
def test_avx2_is_refused_where_the_cpu_lacks_it(restore_isa) -> None:
    with pytest.raises(ValueError, match="not available"):
        _engine.set_vector_isa("avx2")


def _digest(isa: str, make, t: float, threads: int = 2) -> str:
    _engine.set_vector_isa(isa)
    sim = build_simulation(make(), threads).simulation
    sim.advance(t)
    f = sim.fields()
    h = hashlib.sha256()
    for name in ("position", "velocity", "density", "pressure"):
        h.update(np.ascontiguousarray(f[name]).tobytes())
    h.update(repr(sim.step).encode())
    return h.hexdigest()


@needs_avx2
@pytest.mark.parametrize("name", list(HALF_PAIR_SCENES))
def test_avx2_and_baseline_copies_agree_bitwise(name: str, restore_isa) -> None:
    make, t = HALF_PAIR_SCENES[name]
    t = min(t, 0.03)  # bitwise equal at every step: the dam breaks' first 0.03 s (walls hit from t = 0) suffice
    assert _digest("avx2", make, t) == _digest("baseline", make, t)
