"""sphlab: a validation workbench around a compiled weakly-compressible SPH engine.

The compiled engine lives in :mod:`sphlab._engine`; it is imported lazily by the modules that
need it (:mod:`sphlab.run`), so the pure-Python parts (reference data, analysis, I/O) stay
importable without it.
"""

from __future__ import annotations

__version__ = "0.1.0"

# libgomp's spin count before a waiting OpenMP thread sleeps, set for the engine unless the user
# sets GOMP_SPINCOUNT or OMP_WAIT_POLICY (docs/performance.md, "Threads on a shared machine": as fast as
# spinning on idle cores, and degrading like a passive wait when another process holds a core).
GOMP_SPINCOUNT_DEFAULT = "300"

__all__ = ["__version__", "GOMP_SPINCOUNT_DEFAULT"]
