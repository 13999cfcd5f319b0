"""sphlab: a validation workbench around a compiled weakly-compressible SPH engine.

The compiled engine lives in :mod:`sphlab._engine`; it is imported lazily by the modules that
need it (:mod:`sphlab.run`), so the pure-Python parts (reference data, analysis, I/O) stay
importable without it.
"""

from __future__ import annotations

__version__ = "0.1.0"

# libgomp's spin count before a waiting OpenMP thread sleeps, set for the engine unless the user
# sets GOMP_SPINCOUNT or OMP_WAIT_POLICY (docs/performance.md, "Threads on a shared machine"). Long
# enough to bridge most of a step's barrier gaps on idle cores (a sleeping thread takes ~60 us to
# wake here); a busy core is the thread governor's job, which sheds the contended thread.
# 300 until 2026-12-21, chosen before the governor existed for runs with a fixed thread count.
GOMP_SPINCOUNT_DEFAULT = "3000"

__all__ = ["__version__", "GOMP_SPINCOUNT_DEFAULT"]
