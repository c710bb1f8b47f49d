"""Single-threaded BLAS for the planner's small matrices.

NumPy's OpenBLAS starts threads for products above a size threshold, and the planner's
batched evaluations (seed screen, pair terms, the Newton Hessian at N = 20: 40 x 380 x 40)
are just above it. Measured on this project's 2-core machine at load 6.8
(``/tmp`` script, 50 evaluations of :func:`~pcpg_planner.core.newton.potential_derivatives`
for 20 planar agents): 24.2 ms of CPU and 48 ms wall per evaluation with the default
threads, 1.23 ms CPU and 2.5 ms wall with one thread -- threads that spin while waiting
for a time slice on a shared machine cost twenty times the work. A tick is a few
milliseconds of small products, so the planner sets OpenBLAS to one thread
(``SolverOptions.blas_threads``; 0 leaves the library's default). It is process-wide, as
every BLAS thread setting is.

The limit is set with threadpoolctl (the library scikit-learn uses for the same purpose),
which finds every BLAS loaded in the process; where there is none, nothing is changed
(:func:`limit_threads` returns False).
"""

from __future__ import annotations

import threading
from typing import Any

from threadpoolctl import threadpool_info, threadpool_limits

__all__ = ["limit_threads", "loaded_blas"]

_lock = threading.Lock()  # threadpoolctl's limiter is not documented as thread-safe


def loaded_blas() -> list[dict[str, Any]]:
    """threadpoolctl's records of the BLAS libraries loaded in this process."""
    return [lib for lib in threadpool_info() if lib.get("user_api") == "blas"]


def limit_threads(threads: int = 1) -> bool:
    """Set every loaded BLAS to ``threads`` threads (call again after loading a library
    that brings its own, e.g. CasADi's IPOPT plugin); whether any BLAS is loaded (and so
    now limited). ``threads`` <= 0 changes nothing."""
    import numpy  # noqa: F401  (make sure NumPy's BLAS is loaded)

    if threads <= 0:
        return False
    with _lock:
        # the limit stays until restored; the limiter object is not needed after the call
        threadpool_limits(limits=threads, user_api="blas")
        return bool(loaded_blas())
