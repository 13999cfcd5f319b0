"""sphlab: a validation workbench around a compiled weakly-compressible SPH engine.

The compiled engine lives in :mod:`sphlab._engine`; it is imported lazily by the modules that
need it (:mod:`sphlab.run`), so the pure-Python parts (reference data, analysis, I/O) stay
importable without it.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
