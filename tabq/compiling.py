"""numba's ``njit`` with its on-disk cache, wherever numba finds a folder to keep it in.

numba keeps a cached function in the folder ``NUMBA_CACHE_DIR`` names, else beside its source
file (in ``__pycache__``), else in the user's cache folder (``~/.cache``). Where it can write
to none of them (tabq installed read-only, for a user without a writable home),
``njit(cache=True)`` raises as it decorates, and importing tabq would fail. :func:`cached_njit`
compiles in memory then, in every process, and warns once."""

from __future__ import annotations

import functools
import warnings

import numba

__all__ = ["cached_njit"]


def cached_njit(**options):
    """``numba.njit(cache=True, **options)``, or ``numba.njit(**options)`` with a warning where
    numba finds no folder it can write its cache to."""

    def decorate(function):
        try:
            return numba.njit(cache=True, **options)(function)
        except RuntimeError:  # "cannot cache function ...: no locator available for file ..."
            _warn_of_no_cache()
            return numba.njit(**options)(function)

    return decorate


@functools.cache  # once a process, not once a function
def _warn_of_no_cache() -> None:
    warnings.warn(
        "numba finds no folder it can write its cache to, so tabq compiles its loops again in "
        "every process; set NUMBA_CACHE_DIR to a writable folder to keep them",
        stacklevel=3,  # where tabq decorates the function
    )
