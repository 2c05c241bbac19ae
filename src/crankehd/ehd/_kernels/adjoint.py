"""The force tangent from the adjoint of the converged film (Numba kernels).

The forces are linear in the pressures, so ``dF/dq = G^T A^-1 B`` with G the force directions through the reduced
unknowns and B the residual's parameter derivatives: 4 transposed solves ``A^T W = G`` replace 8 direct ones. On
a chord factorisation W is refined against the exact reduced matrix (with the low-rank and row-scaling corrections
of :mod:`.lowrank`). See ``docs/theory.md`` (tangent).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .nodes import D_HR, D_P, F_HD, F_HT, F_PHI, F_RHO, F_SF, F_SF_DHR
from .lowrank import chord_solve_transposed, corrected_solve_transposed
from .lu_numeric import _U, transposed_residual


#: the stopping rules of the adjoint refinement (SolverOptions.refine_tol, refine_rate, refine_sweeps,
#: refine_predicted, refine_stop_margin)
RefineRules = namedtuple("RefineRules", ["tol", "rate", "max_sweeps", "predicted", "stop_margin"])

@njit(cache=True)
def adjoint_rhs(prim_p, phia, phib, fixed, cavitation, p0, F, nvec, G):
    """Right-hand sides G (n, 4) of the tangent's adjoint: the force directions nvec (n, 4) through the total load
    d(p + p_b)/dp and the reduced unknown's pressure scale (p0, or p0 phib/phia where theta is the unknown)."""
    n = G.shape[0]
    for k in range(n):
        t = p0
        if cavitation and not fixed[k] and not prim_p[k]:
            t = p0 * phib[k] / phia[k]
        t *= 1.0 + F[D_P + 4, k]
        for c in range(4):
            G[k, c] = t * nvec[k, c]


@njit(cache=True)
def reduced_rhs(g, prim_p, phia, phib, fixed, cavitation, p0, gth, out):
    """Adjoint right-hand side of an output with partials g = d/dp (per Pa) and gth = d/dtheta per cell: its
    derivative with respect to the reduced unknowns (dp = p0 x, dtheta = phia/phib x where p is the unknown; dp =
    p0 phib/phia x, dtheta = x where theta is; feed cells x = 0)."""
    for k in range(g.shape[0]):
        if fixed[k]:
            out[k] = 0.0
        elif not cavitation:
            out[k] = p0 * g[k]
        elif prim_p[k]:
            out[k] = p0 * g[k] + gth[k] * phia[k] / phib[k]
        else:
            out[k] = p0 * g[k] * phib[k] / phia[k] + gth[k]


@njit(cache=True)
def adjoint_row(w, Jhr, indptr, indices, fixed, F, theta, dhr_dq, area, r0, direct_hr, out):
    """One output's row out (8,) of d/d(q, qd) from its adjoint w (n,), as :func:`adjoint_tangent`: ``-w^T dR /
    r0`` plus its direct dependence on the rigid gap ``direct_hr`` (per cell, per m) through dhr_dq."""
    n = w.shape[0]
    for b in range(8):
        out[b] = 0.0
    for c in range(n):
        v = 0.0
        for e in range(indptr[c], indptr[c + 1]):
            r = indices[e]
            if not fixed[r]:
                v += Jhr[e] * w[r]
        rate = 0.0 if fixed[c] else area[c] * F[F_RHO, c] * theta[c] * F[F_PHI, c]
        wa = -v / r0 + direct_hr[c]
        ra = -rate * w[c] / r0
        for b in range(4):
            d = dhr_dq[c, b]
            out[b] += wa * d
            out[4 + b] += ra * d


@njit(cache=True)
def adjoint_tangent(W, Jhr, indptr, indices, fixed, F, theta, dhr_dq, nvec, area, r0, T):
    """T (4, 8) = d(force, moment)/d(q, qd) from the adjoint W (n, 4): ``T = -W^T dR / r0`` with the residual's
    parameter derivatives dR = [Jhr dhr_dq, diag(area rho theta dh_T/dh) dhr_dq] (feed rows zero), plus the
    asperity pressure's direct dependence on the gap ``nvec^T diag(dp_b/dh_r) dhr_dq``."""
    n = W.shape[0]
    for a in range(4):
        for b in range(8):
            T[a, b] = 0.0
    v = np.zeros(4)
    for cc_ in range(n):
        c = _U(cc_)
        # (Jhr^T Wz)[c], Wz = W with the feed rows zeroed
        for a in range(4):
            v[a] = 0.0
        for ee_ in range(indptr[c], indptr[c + 1]):
            e = _U(ee_)
            r = _U(indices[e])
            if not fixed[r]:
                jv = Jhr[e]
                for a in range(4):
                    v[a] += jv * W[r, a]
        rate = 0.0 if fixed[c] else area[c] * F[F_RHO, c] * theta[c] * F[F_PHI, c]
        direct = F[D_HR + 4, c]
        for a in range(4):
            wa = -v[a] / r0
            ra = -rate * W[c, a] / r0
            da = direct * nvec[c, a]
            for b in range(4):
                d = dhr_dq[c, b]
                T[a, b] += (wa + da) * d
                T[a, 4 + b] += ra * d


@njit(cache=True)
def gap_adjoint_tangent(W, p, theta, F, nb, nz, ds, dz, um, inv_dt, rt_old, p_amb, sealed, fixed, dhr_dq, nvec, r0,
                        V, T, ud=0.0):
    """:func:`adjoint_tangent` without the matrix Jhr = dR/dh_rigid: the same T (4, 8) from the adjoint W (n, 4),
    with ``Jhr^T Wz`` (Wz = W with the feed rows zeroed) accumulated face by face from the face fluxes' gap
    derivatives of :func:`assemble` (its D_HR mode: the same terms and upwinding): a face flux f of cells k -> q
    enters R[k] and -R[q], so its derivatives df/dh_k, df/dh_q add ``(Wz[k] - Wz[q]) df/dh_k`` to row k of
    ``Jhr^T Wz`` and ``(Wz[k] - Wz[q]) df/dh_q`` to row q. Saves assembling (and zeroing) Jhr and reading it
    back. V (n, 12) is work space (overwritten)."""
    n = W.shape[0]
    inv_r0 = 1.0 / r0
    for rr_ in range(n):
        r = _U(rr_)
        for a in range(4):
            V[r, a] = 0.0
    # row k of Jhr^T Wz is summed in registers: its own faces' and the accumulation's terms, the north face of
    # the cell below carried over (c0..c3); only the east neighbour's share goes through V
    c0 = c1 = c2 = c3 = 0.0
    for kk_ in range(n):
        k = _U(kk_)
        j = kk_ % nz
        if j == 0:
            c0 = c1 = c2 = c3 = 0.0
        dzj = dz[j]
        area = ds * dzj
        cfc = dzj / ds
        wk = not fixed[k]
        w0 = W[k, 0] if wk else 0.0
        w1 = W[k, 1] if wk else 0.0
        w2 = W[k, 2] if wk else 0.0
        w3 = W[k, 3] if wk else 0.0
        dgP = F[D_HR + 1, k]
        # ---- east face (k -> q) ----
        q = _U(nb[k, 2])
        wq = not fixed[q]
        dpq = p[q] - p[k]
        dfP = -0.5 * dgP * dpq * cfc
        dfQ = -0.5 * F[D_HR + 1, q] * dpq * cfc
        hf = 0.5 * (F[F_HT, k] + F[F_HT, q])
        if ud != 0.0:
            sf = 0.5 * (F[F_SF, k] + F[F_SF, q])
            up = k if um * hf + ud * sf >= 0.0 else q
        else:
            sf = 0.0
            up = k if um >= 0.0 else q
        rt = F[F_RHO, up] * theta[up]
        dfP += um * dzj * 0.5 * F[D_HR, k] * rt
        dfQ += um * dzj * 0.5 * F[D_HR, q] * rt
        drt = um * dzj * hf * F[D_HR + 2, up] * theta[up]
        if ud != 0.0:
            dfP += ud * dzj * 0.5 * F[F_SF_DHR, k] * rt
            dfQ += ud * dzj * 0.5 * F[F_SF_DHR, q] * rt
            drt += ud * dzj * sf * F[D_HR + 2, up] * theta[up]
        if up == k:
            dfP += drt
        else:
            dfQ += drt
        d0 = w0 - (W[q, 0] if wq else 0.0)
        d1 = w1 - (W[q, 1] if wq else 0.0)
        d2 = w2 - (W[q, 2] if wq else 0.0)
        d3 = w3 - (W[q, 3] if wq else 0.0)
        V[q, 0] += dfQ * d0
        V[q, 1] += dfQ * d1
        V[q, 2] += dfQ * d2
        V[q, 3] += dfQ * d3
        a0 = V[k, 0] + c0 + dfP * d0
        a1 = V[k, 1] + c1 + dfP * d1
        a2 = V[k, 2] + c2 + dfP * d2
        a3 = V[k, 3] + c3 + dfP * d3
        dkk = 0.0     # the diagonal entry's own terms (edges, accumulation)
        if not sealed:
            # ---- north face (k -> k+1) ----
            if j < nz - 1:
                q = k + _U(1)
                cfa = 2.0 * ds / (dzj + dz[j + 1])
                wq = not fixed[q]
                dpq = p[q] - p[k]
                dfP = -0.5 * dgP * dpq * cfa
                dfQ = -0.5 * F[D_HR + 1, q] * dpq * cfa
                d0 = w0 - (W[q, 0] if wq else 0.0)
                d1 = w1 - (W[q, 1] if wq else 0.0)
                d2 = w2 - (W[q, 2] if wq else 0.0)
                d3 = w3 - (W[q, 3] if wq else 0.0)
                a0 += dfP * d0
                a1 += dfP * d1
                a2 += dfP * d2
                a3 += dfP * d3
                c0, c1, c2, c3 = dfQ * d0, dfQ * d1, dfQ * d2, dfQ * d3
            # ---- edges at ambient pressure (half-cell distance) ----
            if j == 0 or j == nz - 1:
                nfaces = 2.0 if nz == 1 else 1.0
                dkk += nfaces * dgP * (p[k] - p_amb) * (2.0 * ds / dzj)
        th = theta[k]
        rtk = F[F_RHO, k] * th
        dkk += area * (F[D_HR + 2, k] * th * F[F_HD, k] + rtk * F[D_HR + 3, k]
                       + F[D_HR, k] * (rtk - rt_old[k]) * inv_dt + F[F_HT, k] * F[D_HR + 2, k] * th * inv_dt)
        a0 += dkk * w0
        a1 += dkk * w1
        a2 += dkk * w2
        a3 += dkk * w3
        # (the cells of the first circumferential line get their west neighbours' share after this: V[k, :4]
        # stays the sum, and T = [-(Jhr^T Wz)^T / r0 + (diag(dp_b/dh_r) nvec)^T, -(diag(rate) W)^T / r0] dhr_dq
        # is formed from the columns of V (n, 12) at the end)
        V[k, 0] = a0
        V[k, 1] = a1
        V[k, 2] = a2
        V[k, 3] = a3
        rate = 0.0 if fixed[k] else area * F[F_RHO, k] * th * F[F_PHI, k]
        V[k, 4] = rate * W[k, 0]
        V[k, 5] = rate * W[k, 1]
        V[k, 6] = rate * W[k, 2]
        V[k, 7] = rate * W[k, 3]
        direct = F[D_HR + 4, k]
        V[k, 8] = direct * nvec[k, 0]
        V[k, 9] = direct * nvec[k, 1]
        V[k, 10] = direct * nvec[k, 2]
        V[k, 11] = direct * nvec[k, 3]
    M = np.dot(V.T, dhr_dq)      # (12, 4)
    for a in range(4):
        for b in range(4):
            T[a, b] = M[8 + a, b] - M[a, b] * inv_r0
            T[a, 4 + b] = -M[4 + a, b] * inv_r0


@njit(cache=True)
def _refine_verdict(rel, last, sweep, refine_tol, refine_rate, predicted):
    """The stopping rules of the adjoint refinements (residual ``rel`` after ``sweep`` sweeps, ``last`` the one
    before): 0 converged (rel <= refine_tol), 1 give up (not contracting by refine_rate, not finite, or more than
    ``predicted`` further sweeps needed at the observed rate), -1 go on."""
    if rel <= refine_tol:
        return 0
    if not rel <= refine_rate * last:       # not contracting (or not finite)
        return 1
    if sweep > 0:
        rate = rel / last
        if rate > 0.0 and math.log(refine_tol / rel) / math.log(rate) > predicted:
            return 1
    return -1


@njit(cache=True)
def adjoint_refine(W, G, start, indptr, indices, A, k, tc, lu, rules, info):
    """The tangent's adjoint A^T W = G (W, G (n, m)) for the exact reduced matrix A (CSC values) by refinement
    with the low-rank corrected chord factorisation (:func:`corrected_solve_transposed`), in one compiled call:
    W starts from its own values when ``start`` (the previous evaluation's adjoint), else from A1^-T G; each
    sweep adds A1^-T (G - A^T W) until the residual is below ``refine_tol`` of each column's G. Gives up
    (returns 1; the caller factorises A) when a sweep does not shrink the residual by ``refine_rate``, when more
    than ``predicted`` further sweeps are predicted at the observed rate, or after ``max_sweeps`` sweeps.
    Returns 0 with W refined. info[0] := the sweeps taken (the rules of SolverOptions.refine_*)."""
    cells, urow, uval, minv, qslot, qcached, QT, qcount = tc
    Fp, Fi, Fd, Fv, FvT, perm, J0, Jt0, ap0, at0 = lu
    refine_tol, refine_rate, max_sweeps, predicted, stop_margin = rules
    n, m = G.shape
    info[0] = 0.0
    if not start:
        for rr_ in range(n):
            r = _U(rr_)
            for c in range(m):
                W[r, c] = G[r, c]
        corrected_solve_transposed(W, k, cells, urow, uval, minv, qslot, QT, Fp, Fi, Fd, Fv, perm)
    res = np.empty((n, m))
    last = np.inf
    for sweep in range(max_sweeps):
        rel = transposed_residual(indptr, indices, A, W, G, res)
        verdict = _refine_verdict(rel, last, sweep, refine_tol, refine_rate, predicted)
        if verdict >= 0:
            return verdict
        last = rel
        corrected_solve_transposed(res, k, cells, urow, uval, minv, qslot, QT, Fp, Fi, Fd, Fv, perm)
        for rr_ in range(n):
            r = _U(rr_)
            for c in range(m):
                W[r, c] += res[r, c]
        info[0] += 1.0
    return 1


@njit(cache=True)
def adjoint_start_scale(W, A, pos, prim_p, diag_prev, prim_prev, scale):
    """Rescale the previous adjoint W (n, m) for the start of this one: row k by ``diag_prev[k] / A_kk`` (the
    reduced matrix's diagonal at the last tangent's state over this one's) where the choice of unknown is the same
    and the ratio is in [1/4, 4]; then store this state's diagonal and choices in diag_prev, prim_prev. Why: to
    first order the film's conductances change between nearby trial states as a scaling of each cell's row,
    A1 = D A, so A1^T W = G gives W = D^-1 W_prev; measured on the benchmark orbit the refinement's initial
    residual from the scaled W is 6.6e-3 of G (median) against 5.2e-2 unscaled. ``scale`` False: store only."""
    n, m = W.shape
    for kk in range(n):
        k = _U(kk)
        d = A[_U(pos[k, 0])]
        if scale and prim_p[k] == prim_prev[k] and d != 0.0:
            ratio = diag_prev[k] / d
            if ratio > 0.25 and ratio < 4.0:
                for c in range(m):
                    W[k, c] *= ratio
        diag_prev[k] = d
        prim_prev[k] = prim_p[k]


@njit(cache=True)
def chord_adjoint_refine(W, G, start, indptr, indices, A, k, cells, dap, dat, minv, cache, lu, rules, info, dinv):
    """:func:`adjoint_refine` with the correction of :func:`chord_correction_transposed`
    (:func:`chord_solve_transposed`): the same sweeps, stopping and give-up rules. ``dinv`` (n,): the inverse row
    scaling D^-1 of the chord matrix ``D A1`` (:func:`chord_row_scale` at the converged state; ones for the plain
    one): each correction is ``(D A1)^-T r = D^-1 A1^-T r``."""
    slot, cached, PT, count = cache
    Fp, Fi, Fd, Fv, FvT, perm, J0, Jt0, ap0, at0 = lu
    refine_tol, refine_rate, max_sweeps, predicted, stop_margin = rules
    n, m = G.shape
    info[0] = 0.0
    if not start:
        for rr_ in range(n):
            r = _U(rr_)
            for c in range(m):
                W[r, c] = G[r, c]
        chord_solve_transposed(W, k, cells, dap, dat, minv, slot, PT, Fp, Fi, Fd, Fv, perm)
        for rr_ in range(n):
            r = _U(rr_)
            for c in range(m):
                W[r, c] *= dinv[r]
    res = np.empty((n, m))
    last = np.inf
    for sweep in range(max_sweeps):
        rel = transposed_residual(indptr, indices, A, W, G, res)
        verdict = _refine_verdict(rel, last, sweep, refine_tol, refine_rate, predicted)
        if verdict >= 0:
            return verdict
        chord_solve_transposed(res, k, cells, dap, dat, minv, slot, PT, Fp, Fi, Fd, Fv, perm)
        for rr_ in range(n):
            r = _U(rr_)
            f = dinv[r]
            for c in range(m):
                W[r, c] += res[r, c] * f
        info[0] += 1.0
        # predicted stop: the residual this correction leaves is about rel times the contraction observed over
        # the last one; below refine_tol with the margin ``stop_margin`` it is not computed
        if sweep > 0 and rel * (rel / last) * stop_margin <= refine_tol:
            return 0
        last = rel
    return 1
