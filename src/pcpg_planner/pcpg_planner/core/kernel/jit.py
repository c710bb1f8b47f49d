"""numba set-up of the decision kernel: where compiled functions are cached, and ``njit``.

numba compiles each kernel function on its first call (about 20-40 s of CPU for the whole
kernel on this project's machine, docs/performance.md) and, with ``cache=True``, writes the
machine code next to a fingerprint of the source, so later processes load it in well under
a second. The cache directory must be writable; it is, in order of precedence:

1. ``PCPG_KERNEL_CACHE_DIR`` (the project's own setting);
2. ``NUMBA_CACHE_DIR`` (numba's own, when the user has set it);
3. ``$XDG_CACHE_HOME/pcpg/numba``, else ``~/.cache/pcpg/numba``;
4. a directory under the system's temporary directory, when none of these is writable.

The directory is chosen once, when this module is first imported (numba reads it when a
cached function is defined), and handed to numba through its ``NUMBA_CACHE_DIR`` setting.
The machine code goes to a subdirectory ``kernel-<fingerprint>`` of it, named by a hash of
every source file of this package (:func:`sources_fingerprint`): numba invalidates a cached
function only when its *own* file changes, so a caller in ``response.py`` would otherwise
keep the compiled code of an edited callee in ``safe.py`` (numba's documented limitation);
with the fingerprint an edit anywhere in the kernel recompiles the whole kernel once.
numba is imported only here and only when the kernel is used: the reference path needs no
compiler and no numba.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

from ..errors import PCPGError

__all__ = ["CACHE_ENV", "KernelUnavailableError", "cache_dir", "njit", "njit_ieee"]

#: Environment variable naming the kernel's cache directory.
CACHE_ENV = "PCPG_KERNEL_CACHE_DIR"

_F = TypeVar("_F", bound=Callable[..., Any])


class KernelUnavailableError(PCPGError):
    """The compiled kernel cannot be used here (numba is not installed)."""


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".pcpg-write-probe"
        probe.write_text("")
        probe.unlink()
        return True
    except OSError:
        return False


def _choose_cache_dir() -> Path:
    wanted = [os.environ.get(CACHE_ENV), os.environ.get("NUMBA_CACHE_DIR")]
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    for item in [*wanted, str(base / "pcpg" / "numba")]:
        if item and _writable(Path(item)):
            return Path(item)
    fallback = Path(tempfile.gettempdir()) / f"pcpg-numba-{os.getuid()}"
    fallback.mkdir(parents=True, exist_ok=True)
    return fallback


def sources_fingerprint(folder: Path | None = None) -> str:
    """The first 16 hex digits of the sha256 of the kernel's sources: every ``*.py`` in
    ``folder`` (default: this package), names and bytes, in name order."""
    digest = hashlib.sha256()
    for path in sorted((folder or Path(__file__).parent).glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def _kernel_dir(base: Path, fingerprint: str) -> Path:
    # a child process inherits NUMBA_CACHE_DIR set below: it is already the subdirectory
    name = f"kernel-{fingerprint}"
    return base if base.name == name else base / name


_CACHE_DIR = _kernel_dir(_choose_cache_dir(), sources_fingerprint())
_CACHE_DIR.mkdir(parents=True, exist_ok=True)
os.environ["NUMBA_CACHE_DIR"] = str(_CACHE_DIR)
_numba: Any = None
_IMPORT_ERROR: ImportError | None = None
try:
    import numba as _numba
except ImportError as exc:  # pragma: no cover - numba is in requirements.txt
    _IMPORT_ERROR = exc
else:
    _numba.config.CACHE_DIR = str(_CACHE_DIR)  # in case numba was imported before


def cache_dir() -> Path:
    """The directory numba caches the kernel's machine code in (the chosen directory's
    ``kernel-<fingerprint>`` subdirectory)."""
    return _CACHE_DIR


def njit(func: _F) -> _F:
    """``numba.njit(cache=True)``; without numba the function is returned unchanged, and
    :func:`pcpg_planner.core.kernel.require` refuses the kernel path with the reason."""
    if _numba is None:
        return func
    return cast(_F, _numba.njit(cache=True, nogil=True)(func))


def njit_ieee(func: _F) -> _F:
    """:func:`njit` with NumPy's error model: a float division by zero gives inf or NaN
    (IEEE 754, as NumPy's) instead of raising ZeroDivisionError, so the compiler can
    vectorise a loop with a division (Python's model branches on every divisor). The
    same values wherever no divisor is zero."""
    if _numba is None:
        return func
    return cast(_F, _numba.njit(cache=True, nogil=True, error_model="numpy")(func))


def require() -> None:
    """Raise :class:`KernelUnavailableError` when numba cannot be imported."""
    if _IMPORT_ERROR is not None:
        raise KernelUnavailableError(
            f"The compiled decision kernel needs numba ({_IMPORT_ERROR}); install it "
            "(pip install numba) or use the reference path (--path reference).")
