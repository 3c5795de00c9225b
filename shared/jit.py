"""numba's ``njit`` as the project compiles every kernel with it: disk-cached, no fast-math.

One home for the decoration, so that the engine's kernels (:mod:`shared.engine.fast`, ``band``,
``solve_fast``) and perception's (:mod:`shared.perception.edge_kernel`) are compiled alike, and
one answer to "can numba be used here" (:func:`unusable_reason`). Each user keeps a NumPy
implementation beside its kernels and falls back to it, with a warning, when numba cannot be used.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any, TypeVar

_F = TypeVar("_F", bound=Callable[..., Any])

logger = logging.getLogger(__name__)

try:
    import numba

    NUMBA_IMPORT_ERROR: str | None = None
except Exception as exc:  # pragma: no cover - numba is a pinned dependency
    numba = None  # type: ignore[assignment]
    NUMBA_IMPORT_ERROR = f"{type(exc).__name__}: {exc}"

__all__ = [
    "NUMBA_IMPORT_ERROR",
    "jit",
    "jit_inline",
    "jit_restrict",
    "numba",
    "unusable_reason",
    "warmed_up",
]


def _noalias_pipeline() -> type:
    """A numba compiler pipeline, the default one, that declares the function's array arguments
    ``noalias`` (C's ``restrict``): numba has the flag but no decorator option for it."""
    from numba.core.compiler import CompilerBase, DefaultPassBuilder

    class NoAliasCompiler(CompilerBase):
        def define_pipelines(self) -> list[Any]:
            self.state.flags.noalias = True
            return [DefaultPassBuilder.define_nopython_pipeline(self.state)]  # type: ignore[no-untyped-call]

    return NoAliasCompiler


def jit(func: _F) -> _F:
    """``numba.njit`` with the disk cache when a cache location is usable, without it otherwise
    (``func`` itself when numba is missing).

    ``error_model="numpy"``: a division by zero gives inf/nan as in numpy instead of raising,
    which also spares the compiled code a zero test per division. No fast-math: LLVM may then
    neither reassociate nor contract into FMAs, so each operation rounds as NumPy's does.
    """
    return _njit(func, {})


def jit_inline(func: _F) -> _F:
    """:func:`jit`, inlined into its callers by numba itself (``inline="always"``), so that a
    loop calling it can still be vectorised: LLVM does not always inline a numba function that
    returns a tuple."""
    return _njit(func, {"inline": "always"})


def jit_restrict(func: _F) -> _F:
    """:func:`jit` for a kernel whose array arguments never overlap (the caller's promise, as
    C's ``restrict``): LLVM may then vectorise its loops without run-time overlap checks, which
    it gives up on beyond a handful of arrays. A per-function flag, no process-wide setting."""
    if numba is None:
        return func
    return _njit(func, {"pipeline_class": _noalias_pipeline()})


def _njit(func: _F, extra: dict[str, Any]) -> _F:
    if numba is None:
        return func
    options: dict[str, Any] = {"fastmath": False, "error_model": "numpy", "nogil": True, **extra}
    try:
        return numba.njit(cache=True, **options)(func)  # type: ignore[no-any-return]
    except RuntimeError as exc:
        # numba raises at decoration when neither __pycache__ nor the user-wide cache directory
        # can be written (read-only installs, no home directory).
        logger.warning("numba cache unavailable (%s); compiling in memory (NUMBA_CACHE_DIR)", exc)
        return numba.njit(cache=False, **options)(func)  # type: ignore[no-any-return]


def warmed_up(warm_up: Callable[[], None], log: logging.Logger, fallback: str) -> bool:
    """Whether compiled kernels can run here: numba usable and ``warm_up()`` (which compiles
    them, or loads them from the disk cache) raising nothing. When not, ``log`` warns once with
    the reason and ``fallback`` (what the caller does instead, e.g. "using the numpy step")."""
    reason = unusable_reason()
    if reason is not None:
        log.warning("%s: %s", reason, fallback)
        return False
    try:
        warm_up()
    except Exception as exc:
        log.warning(
            "numba kernel failed to compile (%s: %s): %s", type(exc).__name__, exc, fallback
        )
        return False
    return True


def unusable_reason() -> str | None:
    """Why compiled kernels cannot run in this process (missing, or ``NUMBA_DISABLE_JIT``), or
    None when they can (whether a kernel then compiles is for its own warm-up to find out)."""
    if numba is None:
        return f"numba is not importable ({NUMBA_IMPORT_ERROR})"
    if numba.config.DISABLE_JIT:  # type: ignore[attr-defined]
        return "NUMBA_DISABLE_JIT is set"
    return None
