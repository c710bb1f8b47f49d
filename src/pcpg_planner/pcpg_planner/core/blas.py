"""Single-threaded BLAS for the planner's small matrices.

NumPy's OpenBLAS starts threads for products above a size threshold, and the planner's
batched evaluations (seed screen, pair terms, the Newton Hessian at N = 20: 40 x 380 x 40)
are just above it. Measured on this project's 2-core machine at load 6.8
(``/tmp`` script, 50 evaluations of :func:`~pcpg_planner.core.newton.potential_derivatives`
for 20 planar agents): 24.2 ms of CPU and 48 ms wall per evaluation with the default
threads, 1.23 ms CPU and 2.5 ms wall with one thread -- threads that spin while waiting
for a time slice on a shared machine cost twenty times the work. A tick is a few
milliseconds of small products, so the planner sets OpenBLAS to one thread
(:data:`THREADS`; the environment variable ``PCPG_BLAS_THREADS`` overrides it, 0 leaves
the library's default). It is process-wide, as every BLAS thread setting is.

The library is found among the process's loaded objects (``/proc/self/maps``); where
there is none, or no known setter, nothing is changed (:func:`limit_threads` returns
False).
"""

from __future__ import annotations

import ctypes
import os
import threading

__all__ = ["THREADS", "limit_threads"]

#: OpenBLAS threads for the planner's process (see the module notes).
THREADS = 1
_SETTERS = ("scipy_openblas_set_num_threads64_", "openblas_set_num_threads64_",
            "openblas_set_num_threads")
_seen: set[str] = set()  #: libraries looked at
_limited: set[str] = set()  #: libraries set to THREADS
_lock = threading.Lock()


def _loaded_openblas() -> list[str]:
    try:
        with open("/proc/self/maps") as fh:
            paths = {line.split()[-1] for line in fh if "openblas" in line.lower()}
    except OSError:
        return []
    return sorted(p for p in paths if p.startswith("/"))


def limit_threads() -> bool:
    """Set every loaded OpenBLAS not yet seen to :data:`THREADS` threads (call again after
    loading a library that brings its own, e.g. CasADi's IPOPT plugin); whether any
    loaded OpenBLAS is now limited."""
    import numpy  # noqa: F401  (make sure NumPy's OpenBLAS is loaded)

    try:
        threads = int(os.environ.get("PCPG_BLAS_THREADS", THREADS))
    except ValueError:
        threads = THREADS
    if threads <= 0:
        return False
    with _lock:
        for path in _loaded_openblas():
            if path in _seen:
                continue
            _seen.add(path)
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            for name in _SETTERS:
                fn = getattr(lib, name, None)
                if fn is not None:
                    fn.argtypes = [ctypes.c_int]
                    fn(threads)
                    _limited.add(path)
                    break
        return bool(_limited)
