"""Numerical options of the film solver (tolerances, iteration budgets, linear solver), one frozen instance per
solver.

The defaults are the tuned values: the film converges to round-off (forces smooth under 1e-9 m perturbations) and
the tangent to 1e-7 of an exact factorisation's. Measurements behind the tuned values are in
``benchmarks/RESULTS.md``; the algorithms they steer are described in ``docs/theory.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..errors import InputError

__all__ = ["SolverOptions", "LINEAR_SOLVERS", "HISTORY_SCHEMES"]

#: sparse LU of the reduced matrix: "numba" (fixed-pattern static-pivot LU, SuperLU on a bad pivot) or "superlu"
#: (SciPy's SuperLU with ordering and symbolic analysis at every factorisation)
LINEAR_SOLVERS = ("numba", "superlu")
#: time discretisation of the film's history terms (docs/theory.md, time discretisation)
HISTORY_SCHEMES = ("bdf2", "euler")


@dataclass(frozen=True)
class SolverOptions:
    """Tolerances and budgets of the film's Newton iteration and tangent (dimensionless unless noted).

    Relative step sizes are measured against the peak film pressure (pressure) and in fill fraction (theta).

    Examples
    --------
    >>> tight = SolverOptions(step_tol=1e-13, error_tol=0.0, refine_tol=1e-13)
    """

    #: a solve stops when the Newton step just applied is below this (relative), (0, 1e-3]
    step_tol: float = 1e-10
    #: ... or when the error left after a chord step, predicted from its contraction rho as step rho/(1 - rho),
    #: is below this; keep it <= chord_rate * step_tol so the stop never accepts a worse film; 0 = off, [0, 1e-3]
    error_tol: float = 1e-11
    #: Newton iterations of one solve before it counts as failed (the robust fallbacks follow), [1, 10000]
    max_newton: int = 80
    #: iterations taken as projected full steps before the backtracking line search takes over, [0, 10000]
    full_steps: int = 30
    #: a Newton step may raise the peak film pressure at most this factor ..., [1, 1e6]
    pressure_step_growth: float = 4.0
    #: ... or by this much (Pa), whichever is larger, (0, 1e12]
    pressure_step_floor: float = 1.0e9
    #: chord (frozen-Jacobian) iterations start below this relative Newton step, (0, 1]
    chord_start: float = 0.2
    #: ... and each chord step must shrink the step by this factor, else the matrix is refactorised, (0, 1)
    chord_rate: float = 0.3
    #: the unknowns' scaling speed is kept between solves while the state's own is within this factor of it, [1, 1e6]
    scale_keep: float = 2.0
    #: the tangent's adjoint on a chord factorisation is refined to this residual (relative, per column), (0, 1)
    refine_tol: float = 1e-7
    #: ... in at most this many sweeps, else the converged matrix is factorised, [1, 1000]
    refine_sweeps: int = 8
    #: ... each of which must shrink the residual by this factor, (0, 1)
    refine_rate: float = 0.3
    #: ... and it refactorises at once when more than this many further sweeps are predicted, (0, 1000]
    refine_predicted: float = 5.0
    #: ... and stops without the last residual when the residual predicted from the contraction, times this
    #: margin, is below refine_tol, [1, 1e6]
    refine_stop_margin: float = 4.0
    #: a chord factorisation whose last Newton step contracted by less than this is refreshed for the tangent, [0, 1]
    refresh_contraction: float = 0.05
    #: the contraction handed to that rule is at least this times the rms deviation of the chord's row scaling
    #: from 1, [0, 1e6]
    chord_deviation_factor: float = 3.0
    #: cells whose Fischer-Burmeister coefficients changed by more than this (relative) since the factorisation
    #: are corrected exactly by a low-rank update, (0, 1]
    smw_tol: float = 1e-6
    #: ... at most this many cells per factorisation (more: the chord step goes uncorrected), [1, 1000]
    smw_max_cells: int = 12
    #: the gap continuation (last fallback) starts with the smallest rigid gap at this many radial clearances,
    #: (0, 10]
    gap_continuation_start: float = 0.3
    #: a ModalCompliance's coupling stops when its amplitude residual is below this times the larger of the radial
    #: clearance and the largest deformation (the film's own error_tol sets the floor it can reach), (0, 1e-3]
    compliance_tol: float = 1e-11
    #: ... or below this (same scale) once a step no longer shrinks it by compliance_rate: the round-off floor of
    #: the film's solve, reached before compliance_tol on sharply peaked edge films (graded cells), [0, 1e-3]
    compliance_floor_tol: float = 1e-9
    #: ... and refreshes its k x k Jacobian when a step shrinks that residual by less than this factor, (0, 1)
    compliance_rate: float = 0.3
    #: ... whose steps move the bore by at most this many radial clearances, (0, 100]
    compliance_step_limit: float = 0.25
    #: ... and fails after this many film solves, [1, 1000]
    compliance_max_outer: int = 40
    #: sparse LU of the reduced matrix, one of LINEAR_SOLVERS
    linear_solver: str = "numba"
    #: time discretisation of the film's history terms (fill-fraction content and lining deformation rate), one
    #: of HISTORY_SCHEMES: "bdf2" (second order, variable step) or "euler" (implicit Euler, first order)
    history_scheme: str = "bdf2"

    def __post_init__(self):
        for f in fields(self):
            if f.name in ("linear_solver", "history_scheme"):
                continue
            low, high, low_open, high_open = _RANGES[f.name]
            value = getattr(self, f.name)
            if f.type == "int":
                if isinstance(value, bool) or not isinstance(value, int):
                    raise InputError(f"SolverOptions.{f.name} = {value!r} must be an integer in [{low}, {high}]")
            else:
                try:
                    value = float(value)
                except (TypeError, ValueError):
                    value = math.nan
            ok = (value > low if low_open else value >= low) and (value < high if high_open else value <= high)
            if not ok:
                raise InputError(f"SolverOptions.{f.name} = {getattr(self, f.name)!r} is outside "
                                 f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}")
            object.__setattr__(self, f.name, value)
        if self.linear_solver not in LINEAR_SOLVERS:
            raise InputError(f"SolverOptions.linear_solver = {self.linear_solver!r} must be one of {LINEAR_SOLVERS}")
        if self.history_scheme not in HISTORY_SCHEMES:
            raise InputError(f"SolverOptions.history_scheme = {self.history_scheme!r} must be one of "
                             f"{HISTORY_SCHEMES}")


# (low, high, low open, high open) of each numeric field, as in the field comments
_RANGES = {
    "step_tol": (0.0, 1e-3, True, False),
    "error_tol": (0.0, 1e-3, False, False),
    "max_newton": (1, 10000, False, False),
    "full_steps": (0, 10000, False, False),
    "pressure_step_growth": (1.0, 1e6, False, False),
    "pressure_step_floor": (0.0, 1e12, True, False),
    "chord_start": (0.0, 1.0, True, False),
    "chord_rate": (0.0, 1.0, True, True),
    "scale_keep": (1.0, 1e6, False, False),
    "refine_tol": (0.0, 1.0, True, True),
    "refine_sweeps": (1, 1000, False, False),
    "refine_rate": (0.0, 1.0, True, True),
    "refine_predicted": (0.0, 1000.0, True, False),
    "refine_stop_margin": (1.0, 1e6, False, False),
    "refresh_contraction": (0.0, 1.0, False, False),
    "chord_deviation_factor": (0.0, 1e6, False, False),
    "smw_tol": (0.0, 1.0, True, False),
    "smw_max_cells": (1, 1000, False, False),
    "gap_continuation_start": (0.0, 10.0, True, False),
    "compliance_tol": (0.0, 1e-3, True, False),
    "compliance_floor_tol": (0.0, 1e-3, False, False),
    "compliance_rate": (0.0, 1.0, True, True),
    "compliance_step_limit": (0.0, 100.0, True, False),
    "compliance_max_outer": (1, 1000, False, False),
}


_DEFAULT_OPTIONS = SolverOptions()


def resolved_options(options):
    """The SolverOptions given (None: the defaults); an InputError for anything else."""
    if options is None:
        return _DEFAULT_OPTIONS
    if not isinstance(options, SolverOptions):
        raise InputError(f"options must be a SolverOptions or None, got {type(options).__name__}")
    return options
