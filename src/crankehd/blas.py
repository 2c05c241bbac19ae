"""The BLAS on one thread (threadpoolctl): :func:`one_blas_thread` (a context) and :func:`on_one_blas_thread` (a
decorator).

Why: a coupled run keeps both cores busy with its own processes (the multibody model and the film process). An
OpenBLAS call with its default two threads then competes with the other process, and its threads spin after the
call: measured on a 2-core machine, the film's dense modal products were 3-4x slower beside a film process and
10-100x slower on a loaded machine (benchmarks/RESULTS.md). The products are small enough for one thread.
"""

from __future__ import annotations

import functools

_CONTROLLER = []  # the threadpoolctl controller, made on first use (it inspects the loaded libraries once)


def one_blas_thread():
    """A context in which the BLAS libraries (OpenBLAS of numpy and scipy) use one thread; restored on exit."""
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController
        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0].limit(limits=1, user_api="blas")


def on_one_blas_thread(function):
    """Decorator: ``function`` runs inside :func:`one_blas_thread`."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with one_blas_thread():
            return function(*args, **kwargs)
    return wrapper
