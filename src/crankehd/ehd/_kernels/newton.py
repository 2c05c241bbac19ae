"""The compiled full-step phase of the film's Newton-FBNS iteration (Numba kernel).

:func:`full_step_newton` runs the projected full Newton steps and chord steps of one solve in one call; the
caller (:class:`crankehd.ehd._newton.FilmNewton`) only factorises when it returns for a factorisation.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .complementarity import _recover_cell, fb_reduce, fb_residual
from .nodes import D_P, node_fields
from .lowrank import changed_columns, low_rank_correct
from .lu_numeric import _U, _lu_solve_rows1
from .reynolds import assemble, residual


# The arguments of the compiled Newton loop, grouped by lifetime. The named tuples below define each group's
# fields; the kernels get them as plain tuples (``tuple(Grid(...))``: Numba types a plain tuple on its dispatcher's
# fast path, a named tuple on a slow one, measured 4.5 against 11.6 us per call of full_step_newton) and unpack
# them in the order of these fields.

#: the grid and its 5-point CSC pattern (fixed per grid): cells per column nz, the circumferential cell size ds (m)
#: and the axial cell widths dz (nz,) (m), the boundary faces nb and pattern positions pos of
#: :func:`.nodes.build_pattern`, sealed (no axial flow)
Grid = namedtuple("Grid", ["nb", "pos", "nz", "ds", "dz", "sealed", "indptr", "indices"])
#: the surfaces and the lubricant (fixed per bearing and lubricant): lining compliance winkler (m/Pa), composite
#: roughness sigma (m) and its gamma, Greenwood-Tripp K k_gt, composite modulus e_star (Pa), the lubricant's
#: kernel parameters lub, shear-flow weight sfw, ambient and cavitation pressures p_amb, p_cav (Pa), the per-cell
#: reference state of the local film temperature cell (n, 3), or (0, 3) when uniform
Surfaces = namedtuple("Surfaces", ["winkler", "sigma", "gamma", "k_gt", "e_star", "lub", "sfw", "p_amb", "p_cav",
                                   "cell"])
#: the journal's state in one solve: rigid gap hr (m) and its rate hr_dot (m/s), lining deformation history u_old
#: (m), 1/dt (1/s), Couette and shear-flow speeds um, ud (m/s), mass history rt_old (kg/m^3), the fixed-pressure
#: cells and their pressures, the scales p0 (Pa) and r0 (kg/s) of the unknowns and residuals, the convergence
#: test's pressure floor p_crit (Pa), cavitation (False: full film)
FilmState = namedtuple("FilmState", ["hr", "hr_dot", "u_old", "inv_dt", "um", "ud", "rt_old", "fixed", "p_fix",
                                     "p0", "r0", "p_crit", "cavitation"])
#: the linearisation at the current iterate (work arrays, overwritten): node fields F, mass residual R and its
#: Jacobians J, Jt, reduced matrix A and right-hand side rhs, choice of unknown prim, FB values phi, phia, phib,
#: elimination factors E
Linearisation = namedtuple("Linearisation", ["F", "R", "J", "Jt", "A", "rhs", "prim", "phi", "phia", "phib", "E"])
#: the stopping and step rules (the SolverOptions of the same names)
NewtonRules = namedtuple("NewtonRules", ["step_tol", "error_tol", "chord_start", "chord_rate",
                                         "pressure_step_growth", "pressure_step_floor", "smw_tol",
                                         "chord_deviation_factor"])


@njit(cache=True)
def _full_linearisation(p, th, grid, surf, st, lin, info):
    """node_fields + assemble + fb_reduce at (p, th) into ``lin``; info[2] edge flow, info[3] merit. False: a
    non-positive gap."""
    nb, pos, nz, ds, dz, sealed, indptr, indices = grid
    winkler, sigma, gamma, k_gt, e_star, lub, sfw, p_amb, p_cav, cell = surf
    hr, hr_dot, u_old, inv_dt, um, ud, rt_old, fixed, p_fix, p0, r0, p_crit, cavitation = st
    F, R, J, Jt, A, rhs, prim, phi, phia, phib, E = lin
    if not node_fields(p, hr, hr_dot, u_old, inv_dt, winkler, sigma, gamma, k_gt, e_star, lub, cell, F, sfw):
        return False
    info[2] = assemble(p, th, F, D_P, True, nb, pos, nz, ds, dz, um, inv_dt, rt_old, p_amb, sealed, R, J, Jt, ud)
    info[3] = fb_reduce(p, th, R, J, Jt, indptr, indices, fixed, p_fix, p_cav, p0, r0, cavitation, A, rhs, prim, phi,
                        phia, phib, E)
    return True


@njit(cache=True)
def full_step_newton(p, th, dp, dth, y, info, it, it_max, reuse, last, linearised, need_jac, d_given, grid, surf,
                     st, lin, lu, cache, rules):
    """The film solver's Newton-FBNS loop in its full-step phase, in one compiled call (see
    :meth:`crankehd.ehd._newton.FilmNewton.solve`).

    Iterates from iteration ``it`` with the chord factorisation ``lu`` (:data:`.lowrank.ChordLU`; its values F, FT
    and linearisation J0, Jt0, ap0, at0 empty = none yet) of a reduced matrix and its cache of solved columns
    ``cache`` (:data:`.lowrank.ColumnCache`, emptied by the caller with each new factorisation).
    ``grid``, ``surf``, ``st``, ``lin``, ``rules``: see :data:`Grid`, :data:`Surfaces`, :data:`FilmState`,
    :data:`Linearisation`, :data:`NewtonRules`. p, th (n,) the iterate (updated in place), dp, dth (n,) its step,
    y (n,) work. ``reuse`` False: that LU is of the current linearisation (``linearised`` True: the arrays hold
    it). A chord iteration (``reuse``) keeps the mass-balance Jacobians frozen and evaluates the residuals and the
    FB linearisation (:func:`.reynolds.residual`, :func:`.complementarity.fb_residual`); the columns of cells whose
    FB coefficients changed by more than ``rules.smw_tol`` are corrected by :func:`.lowrank.low_rank_correct`
    (with the factorisation's cache). The step must shrink by ``rules.chord_rate`` against ``last`` or the loop
    returns for a refactorisation. Steps are projected full steps with the pressure trust region; the step size is
    relative to max(``st.p_crit``, peak pressure). ``rules.error_tol``: the predicted-error stop. ``d_given`` (n,)
    or empty: the row scaling D of the chord matrix ``D A0`` (from the last tangent on this factorisation,
    :func:`.lowrank.chord_row_scale_moved`); the contraction reported in info[5] is then at least
    ``rules.chord_deviation_factor`` times the rms of D - 1.

    Returns, with the full linearisation of the current (p, th) in ``lin`` (on convergence with ``need_jac``
    False only the fields F and the residual R): 0 converged (the step just applied was <= ``rules.step_tol``),
    1 a factorisation of A is needed, 2 non-finite step or merit, 3 iteration ``it_max`` passed (the line-search
    phase follows), 4 a non-positive smooth gap. ``info`` (out): iteration, last step size, edge flow, merit, 1.0
    if the last step was a chord one, the contraction of that last chord step (its size over the one before; 0
    after a fresh factorisation).
    """
    hr, hr_dot, u_old, inv_dt, um, ud, rt_old, fixed, p_fix, p0, r0, p_crit, cavitation = st
    winkler, sigma, gamma, k_gt, e_star, lub, sfw, p_amb, p_cav, cell = surf
    nb, pos, nz, ds, dz, sealed, indptr, indices = grid
    F, R, J, Jt, A, rhs, prim, phi, phia, phib, E = lin
    Fp, Fi, Fd, Fv, FvT, perm, J0, Jt0, ap0, at0 = lu
    slot, cached, PT, count = cache
    tol, err_tol, chord_start, chord_rate, step_growth, step_floor, smw_tol, dev_factor = rules
    n = p.shape[0]
    work = np.empty(n)
    have_lu = FvT.shape[0] > 0
    stepped = False     # a step of this call precedes: ``last`` is then a real step size for the contraction
    clipped = False     # the last step was projected onto p >= p_cav, 0 <= theta <= 1 in some cell
    grace = False       # the one non-contracting chord step after a projected one was taken
    cells = np.empty(PT.shape[0], np.int64)
    dap_w = np.empty(PT.shape[0])
    dat_w = np.empty(PT.shape[0])
    # row scaling of the chord matrix, D A0, given for the first state of a chord call
    dscale = np.ones(n)
    use_d = False
    d_dev = 0.0
    if not linearised:
        if reuse and have_lu:       # the chord rhs of the previous factorisation
            if not node_fields(p, hr, hr_dot, u_old, inv_dt, winkler, sigma, gamma, k_gt, e_star, lub, cell, F, sfw,
                               False):
                return 4
            info[2] = residual(p, th, F, nb, nz, ds, dz, um, inv_dt, rt_old, p_amb, sealed, R, ud)
            info[3] = fb_residual(p, th, R, J0, Jt0, indptr, indices, fixed, p_fix, p_cav, p0, r0, cavitation,
                                  rhs, prim, phi, phia, phib)
            if d_given.shape[0] == n:
                # the given row scaling and its rms deviation from 1
                ss = 0.0
                for kk in range(n):
                    k = _U(kk)
                    dscale[k] = d_given[k]
                    ss += (d_given[k] - 1.0) ** 2
                use_d = True
                d_dev = math.sqrt(ss / n)
        else:
            if not _full_linearisation(p, th, grid, surf, st, lin, info):
                return 4
            return 1
    status = 3
    while it <= it_max:
        info[0] = it
        info[4] = 1.0 if reuse else 0.0
        if not have_lu:
            status = 1
            break
        # the pressure scale, the solve's rhs and its row scaling in one pass
        pscale = p_crit
        scaled = use_d and reuse
        for kk in range(n):
            k = _U(kk)
            a = abs(p[k])
            if a > pscale:
                pscale = a
            y[k] = rhs[k]
            if scaled and not fixed[k]:
                # the row-scaled chord matrix D A0: its FB elimination (E phi in rhs) scales with it, so only the
                # mass residual part -R/r0 of rhs is divided by D
                y[k] -= (1.0 / dscale[k] - 1.0) * R[k] / r0
        _lu_solve_rows1(Fp, Fi, Fd, FvT, perm, y, work)
        if reuse and ap0.shape[0] > 0:
            # a chord step: the columns of cells that crossed the cavitation boundary since the factorisation are
            # corrected exactly (low rank); with more of them than the cache holds the step stays a plain chord
            # one (measured: far from the solution, where many cells change, it still contracts often enough)
            nchg = changed_columns(prim, phia, phib, fixed, cavitation, p0, r0, ap0, at0, smw_tol, cells, dap_w,
                                   dat_w)
            if nchg > 0:
                low_rank_correct(y, nchg, cells, dap_w, dat_w, indptr, indices, fixed, lu, cache, p0 / r0,
                                 1.0 / r0)
        ldp = 0.0
        ldt = 0.0
        bad = False
        for kk in range(n):     # the step recovered and its norms in one pass
            k = _U(kk)
            dp[k], dth[k] = _recover_cell(y[k], prim[k], phi[k], phia[k], phib[k], fixed[k], cavitation, p0)
            a = abs(dp[k])
            b = abs(dth[k])
            if a > ldp:
                ldp = a
            if b > ldt:
                ldt = b
            if not (a < np.inf and b < np.inf):
                bad = True
        size = np.nan if bad else max(ldp / pscale, ldt)
        if reuse and not (size <= chord_rate * last):
            # the chord stalls: refactorise at this point -- unless the step before was projected (a cell crossed
            # the cavitation boundary, whose own move shows only in this step; measured on the benchmark orbit the
            # chord then contracts at ~1e-3 again): once per call such a step is taken
            if clipped and not grace and size <= chord_start:
                grace = True
            else:
                status = 1
                break
        if not np.isfinite(size):
            status = 2
            break
        # converged: the step is below ``tol``, or (a chord step after another step of the same factorisation)
        # the error left after applying it, predicted from the observed contraction rho = size / last as
        # size rho / (1 - rho) (a contraction at least this fast continues), is below ``err_tol``
        rho = size / last
        if size <= tol or (reuse and stepped and rho <= 0.5 and size * rho <= err_tol * (1.0 - rho)):
            info[5] = rho if reuse else 0.0
            if use_d and reuse and dev_factor * d_dev > info[5]:
                # the contraction reported for the tangent's refresh rule is the plain factorisation's (its
                # adjoint solves without the scaling): at least dev_factor times the rms deviation of D from 1
                info[5] = dev_factor * d_dev
            for kk in range(n):
                k = _U(kk)
                p[k] += dp[k]
                th[k] += dth[k]
            if not need_jac:      # the outputs need only the fields and the residual at the solution
                if not node_fields(p, hr, hr_dot, u_old, inv_dt, winkler, sigma, gamma, k_gt, e_star, lub, cell, F,
                                   sfw, False):
                    return 4
                info[2] = residual(p, th, F, nb, nz, ds, dz, um, inv_dt, rt_old, p_amb, sealed, R, ud)
                return 0
            if not _full_linearisation(p, th, grid, surf, st, lin, info):
                return 4
            return 0
        chord_ok = size <= chord_start
        last = size
        info[1] = last
        stepped = True
        lam = 1.0
        step_limit = max(step_growth * pscale, step_floor)
        if ldp > step_limit:
            lam = step_limit / ldp
            chord_ok = False
        clipped = False
        for kk in range(n):
            k = _U(kk)
            pk = p[k] + lam * dp[k]
            tk = th[k] + lam * dth[k]
            if cavitation:
                tc = min(max(tk, 0.0), 1.0)
                pc = max(pk, p_cav)
                if tc != tk or pc != pk:
                    clipped = True
                tk, pk = tc, pc
            p[k] = pk
            th[k] = tk
        it += 1
        info[0] = it
        if not chord_ok:
            status = 1
            break
        if not node_fields(p, hr, hr_dot, u_old, inv_dt, winkler, sigma, gamma, k_gt, e_star, lub, cell, F, sfw,
                           False):
            return 4
        info[2] = residual(p, th, F, nb, nz, ds, dz, um, inv_dt, rt_old, p_amb, sealed, R, ud)
        info[3] = fb_residual(p, th, R, J0, Jt0, indptr, indices, fixed, p_fix, p_cav, p0, r0, cavitation, rhs, prim,
                              phi, phia, phib)
        if not np.isfinite(info[3]):
            status = 2
            break
        reuse = True
    if status == 2:
        return 2
    if not _full_linearisation(p, th, grid, surf, st, lin, info):
        return 4
    return status
