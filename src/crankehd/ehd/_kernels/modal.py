"""The modal compliance's coupling with the film (Numba kernels): the adjoint's right-hand sides and the outputs'
partial derivatives with respect to the journal state and, per cell, the gap. The products with the modes (V a,
V^T p, comb^T V) are the caller's (:mod:`crankehd.ehd._modal`), through ``ModalCompliance.expand`` / ``project``:
BLAS calls, on the separable factors when the modes have them (at k ~ 200 modes BLAS's blocked product is 3x the
speed of a loop here). See ``docs/theory.md`` (reduced compliance).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .lu_numeric import _U
from .nodes import D_HR, D_P, F_PHI, F_RHO


@njit(cache=True)
def modal_adjoint_rhs(prim_p, phia, phib, fixed, cavitation, p0, F, nvec, V, nf, G):
    """Right-hand sides G (n, nf + k) of the adjoint of the outputs: the force directions nvec (n, 4) and the modal
    loads' directions V (n, k) through the total load d(p + p_b)/dp and the reduced unknown's pressure scale (as
    :func:`.adjoint.adjoint_rhs`); column 4 (the friction torque when nf = 5) is left to the caller."""
    n, k = V.shape
    for cc in range(n):
        c = _U(cc)
        t = p0
        if cavitation and not fixed[c] and not prim_p[c]:
            t = p0 * phib[c] / phia[c]
        t *= 1.0 + F[D_P + 4, c]
        for i in range(4):
            G[c, i] = t * nvec[c, i]
        for jj in range(k):
            j = _U(jj)
            G[c, nf + j] = t * V[c, j]


@njit(cache=True)
def modal_partials(W, Jhr, indptr, indices, fixed, F, theta, dhr_dq, nvec, loads, ghr, nf, area, inv_dt, r0, Xq,
                   comb):
    """The outputs' (columns of the adjoint W (n, m), m = nf + k: forces, [friction torque,] modal loads) partial
    derivatives at frozen amplitudes: Xq (m, 8) d/d(q, qd), and comb (n, m) d/dh per cell (the gap and, through
    1/dt, its rate), so that ``Xa = comb^T V`` (m, k) is d/da (a product left to the caller's BLAS).

    Per cell c: ``d/dh_c = direct_c - (Jhr^T Wz)_c / r0`` (Wz: W with the feed rows zeroed; direct: the outputs'
    own gap derivative, dp_b/dh_r times the direction, or ghr for the friction torque) and ``d/dhdot_c = -rate_c
    W_c / r0`` (rate = area rho theta dh_T/dh); an amplitude moves the gap by V and its rate by V / dt. ``loads``
    (n, k) are the modal loads' directions d(V^T W (p + p_b))/d(p + p_b), ``W V`` (area-weighted on graded cells)."""
    n, k = loads.shape
    m = W.shape[1]
    for ii in range(m):
        i = _U(ii)
        for b in range(8):
            Xq[i, b] = 0.0
    gap = np.empty(m)
    for cc in range(n):
        c = _U(cc)
        for ii in range(m):
            gap[_U(ii)] = 0.0
        for ee in range(indptr[c], indptr[c + 1]):
            e = _U(ee)
            r = _U(indices[e])
            if not fixed[r]:
                jv = Jhr[e]
                for ii in range(m):
                    i = _U(ii)
                    gap[i] += jv * W[r, i]
        rate = 0.0 if fixed[c] else area[c] * F[F_RHO, c] * theta[c] * F[F_PHI, c]
        dpb = F[D_HR + 4, c]
        for ii in range(m):
            i = _U(ii)
            if ii < 4:
                direct = dpb * nvec[c, i]
            elif ii < nf:
                direct = ghr[c]
            else:
                direct = dpb * loads[c, _U(ii - nf)]
            g = direct - gap[i] / r0
            sq = -rate * W[c, i] / r0
            for b in range(4):
                d = dhr_dq[c, b]
                Xq[i, b] += g * d
                Xq[i, 4 + b] += sq * d
            comb[c, i] = g + inv_dt * sq
