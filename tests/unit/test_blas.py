"""crankehd.blas: the BLAS on one thread inside the context and the decorated function, restored after."""

import numpy  # noqa: F401  (loads the OpenBLAS whose threads are limited)
import scipy.linalg  # noqa: F401
from threadpoolctl import threadpool_info

from crankehd.blas import on_one_blas_thread, one_blas_thread


def _blas_threads():
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_the_context_holds_one_thread_and_restores_the_setting():
    before = _blas_threads()
    with one_blas_thread():
        assert _blas_threads() and all(n == 1 for n in _blas_threads())
    assert _blas_threads() == before


def test_the_decorator_runs_the_function_on_one_thread_and_keeps_its_name():
    @on_one_blas_thread
    def inner(x):
        """doc"""
        return x, _blas_threads()

    before = _blas_threads()
    value, inside = inner(3)
    assert value == 3 and all(n == 1 for n in inside)
    assert inner.__name__ == "inner" and inner.__doc__ == "doc"
    assert _blas_threads() == before
