"""Outputs and force tangent of a converged film (internal): :class:`AdjointTangent`, the part of
:class:`crankehd.ehd._newton.FilmNewton` that works on a solved state (post-processing, adjoint tangent, friction
tangent, dense-compliance response).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError
from ._kernels import adjoint, complementarity, lowrank, lu_numeric, nodes, postprocess, reynolds
from ._kernels.fixed_lu import FixedPatternLU
from .results import EvaluationResult


def _lu_solve(lu, B):
    """LU solve of B (n,) or (n, m). The fixed-pattern LU solves all columns in one pass; SuperLU one column at a
    time (SciPy's multi-right-hand-side solve is much slower than single solves)."""
    if B.ndim == 1 or isinstance(lu, FixedPatternLU):
        return lu.solve(B)
    X = np.empty_like(B)
    for j in range(B.shape[1]):
        X[:, j] = lu.solve(np.ascontiguousarray(B[:, j]))
    return X


def _lu_solve_transposed(lu, B):
    """Solve A^T X = B (n, m) with an LU of A (fixed-pattern or SuperLU)."""
    if isinstance(lu, FixedPatternLU):
        return lu.solve_transposed(B)
    X = np.empty_like(B)
    for j in range(B.shape[1]):
        X[:, j] = lu.solve(np.ascontiguousarray(B[:, j]), trans="T")
    return X


class AdjointTangent:
    """Outputs and tangent of the converged film, a base of :class:`crankehd.ehd._newton.FilmNewton` (its
    methods use FilmNewton's grid, pattern, linearisation and work arrays; not used on its own).
    """

    # --- outputs ------------------------------------------------------------------------------------------------
    def outputs(self, ctx, p, th, lu, iterations, edge, tangent=True, fields=False, friction_tangent=False):
        b = self.b
        F = self.F
        uj = self.radius * ctx["omega_j"]
        us = self.radius * ctx["omega_s"]
        o = postprocess.post_process(p, th, F, self.nz, self.nt, self.ds, self.dz, self.radius, self.angle, self.zc, uj,
                                     us, b.roughness, b.boundary_friction, ctx["fixed"], b.cavitation_pressure,
                                     ctx["hr"], self.sfw, self.tau_l0, self.gamma_l, self.n_l, self.k_surf[3],
                                     self.k_surf[4], ctx["winkler"], b.ambient_pressure)
        fixed = ctx["fixed"]
        supply_mass = nodes.masked_sum(self.R, fixed)
        imin = int(o[10])
        tj = o[4] + o[5]
        ts = o[6] + o[7]
        res = EvaluationResult(
            force=o[0:2].copy(), moment=o[2:4].copy(),
            friction_torque=tj, friction_torque_fluid=o[4], friction_torque_asperity=o[5],
            friction_torque_shell=ts, friction_torque_shell_fluid=o[6], friction_torque_shell_asperity=o[7],
            friction_torque_full_film=o[8],
            friction_power=-(tj * ctx["omega_j"] + ts * ctx["omega_s"]),
            min_film_thickness=o[9], min_film_angle=float(self.angle[imin // self.nz]),
            min_film_z=float(o[18]), max_pressure=o[11], max_asperity_pressure=o[12],
            asperity_load=float(np.hypot(o[16], o[17])), fluid_force=o[14:16].copy(),
            asperity_force=o[16:18].copy(),
            supply_flow=supply_mass / self.rho0, side_flow=edge / self.rho0, iterations=iterations)
        if tangent or friction_tangent:
            res.stiffness, res.damping, extra = self.tangent(ctx, p, th, lu, friction=friction_tangent)
            if extra is not None:
                res.friction_stiffness, res.friction_damping, res.spin_derivative = extra
        if fields:
            shp = (self.nt, self.nz)
            res.fields = {"p": p.reshape(shp).copy(), "theta": th.reshape(shp).copy(),
                          "h": F[nodes.F_H].reshape(shp).copy(), "asperity_pressure": F[nodes.F_PB].reshape(shp).copy(),
                          "deformation": (F[nodes.F_H] - ctx["hr_rigid"]).reshape(shp)}
        return res

    def _reduced_solve(self, ctx, lu, B):
        """Solve the reduced system for the columns B (refined when the factorisation is a chord one)."""
        n = self.n
        if not self.lu_exact and self.linear_solver == "numba":
            # a fixed-pattern refactorisation of the converged state costs less than the refinement sweeps
            lu = self._exact_factor(ctx)
        X = _lu_solve(lu, B)
        # the factorisation may be a chord one (a slightly earlier Jacobian): refine against the exact reduced
        # matrix of the converged state so that the tangent is exact to round-off
        if not self.lu_exact:
            Aex = sp.csc_matrix((self.A, self.indices, self.indptr), shape=(n, n))
            bnorm = max(float(np.max(np.abs(B))), 1e-300)
            for _ in range(8):
                res = B - Aex @ X
                if np.max(np.abs(res)) <= 1e-10 * bnorm:
                    break
                X += _lu_solve(lu, res)
            else:   # the stale factorisation does not contract: factorise the converged state's matrix
                lu = self._exact_factor(ctx)
                X = _lu_solve(lu, B)
        DP = np.empty_like(X)
        complementarity.tangent_recover(X, self.prim, self.phia, self.phib, ctx["fixed"], ctx["cavitation"], ctx["p0"],
                                        DP)
        return DP, lu

    def _adjoint(self, ctx, lu, G):
        """W with A^T W = G for the exact reduced matrix A of the converged state (self.A).

        With a chord (stale) factorisation the solve is refined against A -- W = W + LU^-T (G - A^T W), LU^-T with
        the low-rank correction of the columns that changed (:func:`_kernels.adjoint.adjoint_refine`, compiled),
        starting from the previous evaluation's W -- until the residual is below ``options.refine_tol`` of each column's
        G; a refinement
        that does not contract falls back to factorising A. (Starting from the previous W saves the start's solve;
        ``benchmarks/RESULTS.md``.)"""
        o = self.opts
        W = None
        # a chord factorisation that contracted the Newton steps poorly is refreshed at the converged state: the
        # refinement would need many sweeps, and the next evaluations (nearby states) start from a good one
        if not self.lu_exact and self.chord_contraction <= o.refresh_contraction:
            prev = self._adjoint_prev
            if isinstance(lu, FixedPatternLU):
                W = self._adjoint_compiled(ctx, lu, G, prev)
            else:
                W = self._adjoint_python(lambda X: _lu_solve_transposed(lu, X), G, prev)
        if W is None:
            if not self.lu_exact:
                lu = self._exact_factor(ctx)
            W = _lu_solve_transposed(lu, G)
            if isinstance(lu, FixedPatternLU):
                # the factorisation is this state's (or the last Newton iterate's): its row scaling is 1
                self._keep_row_scale(ctx, lu, self._ones)
        self._adjoint_prev = W
        # this state's diagonal for the next start (stored by the start scaling if it ran)
        if self._adj_diag_prev is None:
            self._adj_diag_prev = (np.empty(self.n), np.empty(self.n, dtype=np.bool_))
        if not self._adj_diag_fresh:
            adjoint.adjoint_start_scale(W, self.A, self.pos, self.prim, *self._adj_diag_prev, False)
        self._adj_diag_fresh = False
        return W

    def _adjoint_compiled(self, ctx, lu, G, prev):
        """The refinement of :meth:`_adjoint` with the low-rank corrected chord LU in one compiled call; None when
        it gives up. The correction uses the chord steps' own columns A0^-1 [J0, Jt0][:, c] of the changed cells
        (:func:`_kernels.lowrank.chord_correction_transposed`: the Newton's chord steps have solved them already,
        where the transposed columns A0^-T e_c of :func:`_kernels.lowrank.transposed_correction` would cost new
        solves); those when the chord steps' cache is full (:func:`_kernels.adjoint.adjoint_refine`)."""
        o = self.opts
        start = prev is not None and prev.shape == G.shape
        # refined in place (no copy): on failure the caller solves afresh and replaces it
        W = prev if start else np.empty_like(G)
        if start and self._adj_diag_prev is not None:
            adjoint.adjoint_start_scale(W, self.A, self.pos, self.prim, *self._adj_diag_prev, True)
            self._adj_diag_fresh = True
        info = self._refine_info
        self._smw_reset(lu)
        if self._chord_dapdat is None:
            self._chord_dapdat = (np.empty(o.smw_max_cells), np.empty(o.smw_max_cells))
        dap, dat = self._chord_dapdat
        fb, chord_lu, cache = self._fb_state(ctx), self._chord_lu(lu), self._column_cache()
        k = lowrank.chord_correction_transposed(fb, chord_lu, self.indptr, self.indices, o.smw_tol, cache,
                                                self.q_cells, dap, dat, self.q_minv)
        if k == -1:
            return None
        if k >= 0:
            dinv = self._adjoint_row_scale(ctx, lu)
            status = adjoint.chord_adjoint_refine(W, G, start, self.indptr, self.indices, self.A, k, self.q_cells,
                                                  dap, dat, self.q_minv, cache, chord_lu, self._refine_rules, info,
                                                  dinv)
        else:
            k = self._transposed_correction(ctx, lu)
            if k < 0:
                return None
            status = adjoint.adjoint_refine(W, G, start, self.indptr, self.indices, self.A, k,
                                            self._transposed_cache(), chord_lu, self._refine_rules, info)
        self.n_refine += int(info[0])
        return W if status == 0 else None

    def _adjoint_row_scale(self, ctx, lu):
        """D^-1 (n,) of the adjoint refinement's row-scaled chord matrix ``D A1``: D the ratio of
        the converged reduced matrix's diagonal (self.J, self.Jt of the last linearisation) to the factorised one
        (:func:`_kernels.lowrank.chord_row_scale`)."""
        n = self.n
        if self._adj_dinv is None:
            self._adj_dinv = (np.ones(n), np.ones(n))
        d, dinv = self._adj_dinv
        J0, Jt0, ap0, at0 = lu.chord
        lowrank.chord_row_scale_inverse(self.J, self.Jt, J0, Jt0, ap0, at0, self.pos, ctx["fixed"], d, dinv)
        self._keep_row_scale(ctx, lu, d)
        return dinv

    def _keep_row_scale(self, ctx, lu, d):
        """Keep the row scaling d (n,) of the factorisation lu at this converged state, with the state (film
        thickness, rigid gap, choices of unknown), for the next evaluate's chord steps."""
        n = self.n
        if self._chord_d_owner is None:
            self._chord_d_state = (np.empty(n), np.empty(n), np.empty(n), np.empty(n, dtype=np.bool_))
            self._chord_d_moved = np.empty(n)
        self._chord_d_owner = lu
        for dst, src in zip(self._chord_d_state, (d, self.F[nodes.F_H], ctx["hr"], self.prim)):
            dst[:] = src

    def _adjoint_python(self, solve_t, G, prev):
        """The refinement of :meth:`_adjoint` with a SuperLU chord factorisation (solve_t: X -> LU^-T X)."""
        o = self.opts
        W = prev.copy() if prev is not None and prev.shape == G.shape else solve_t(G)
        res = np.empty_like(G)
        last = np.inf
        for sweep in range(o.refine_sweeps):
            rel = lu_numeric.transposed_residual(self.indptr, self.indices, self.A, W, G, res)
            if rel <= o.refine_tol:
                return W
            if not rel <= o.refine_rate * last:    # not contracting (or not finite)
                return None
            if sweep > 0:
                # sweeps still needed at the observed rate: beyond o.refine_predicted refactorising is cheaper
                rate = rel / last
                if rate > 0.0 and math.log(o.refine_tol / rel) / math.log(rate) > o.refine_predicted:
                    return None
            last = rel
            W += solve_t(res)
            self.n_refine += 1
        return None

    def _transposed_correction(self, ctx, lu):
        """Set up the low-rank correction of transposed solves with the chord factorisation LU0 of A0 in the
        columns whose FB coefficients changed, as in the chord steps (:func:`_kernels.lowrank.transposed_correction`,
        kept Q columns emptied with each new factorisation). Returns the number k of corrected columns, -1 when more
        than
        ``options.smw_max_cells`` columns changed or the small matrix is singular."""
        o = self.opts
        if self._q_owner is not lu:
            self.q_slot[self.q_cached[:self.q_count[0]]] = -1
            self.q_count[0] = 0
            self._q_owner = lu
        return lowrank.transposed_correction(self._fb_state(ctx), self._chord_lu(lu), self.indptr, self.indices,
                                             o.smw_tol, self._transposed_cache())

    def _fb_state(self, ctx):
        """The FB linearisation of the current state for the transposed-correction kernels."""
        return tuple(lowrank.FBState(self.prim, self.phia, self.phib, ctx["fixed"], ctx["cavitation"], ctx["p0"],
                                     ctx["r0"]))

    def _chord_lu(self, lu):
        """A fixed-pattern chord factorisation with the linearisation it was made from, for the kernels."""
        sym = self.lin.sym
        return tuple(lowrank.ChordLU(sym.Fp, sym.Fi, sym.Fd, lu.F, lu.FT, sym.perm, *lu.chord))

    def _column_cache(self):
        """The chord steps' cache of solved columns (of the current factorisation), for the kernels."""
        return self.k_cache

    def _transposed_cache(self):
        """The transposed correction's set-up and column cache, for the kernels."""
        return tuple(lowrank.TransposedCache(self.q_cells, self.q_urow, self.q_uval, self.q_minv, self.q_slot,
                                             self.q_cached, self.q_T, self.q_count))

    def _low_rank_transposed(self, ctx, lu):
        """Transposed solves with the chord factorisation LU0 of A0 corrected, as in the chord steps, in the
        columns whose FB coefficients changed (A1 = A0 + U V^T, see :func:`_kernels.lowrank.transposed_correction`): a
        function X -> A1^-T X (a new array), or None when more than ``options.smw_max_cells`` columns changed or the
        small matrix
        is singular. (The solver itself runs the whole refinement compiled, :func:`_kernels.adjoint.adjoint_refine`.)"""
        k = self._transposed_correction(ctx, lu)
        if k < 0:
            return None
        sym = self.lin.sym

        def solve(X):
            Y = np.array(X, dtype=np.float64, order="C", copy=True).reshape(self.n, -1)
            lowrank.corrected_solve_transposed(Y, k, self.q_cells, self.q_urow, self.q_uval, self.q_minv, self.q_slot,
                                         self.q_T, sym.Fp, sym.Fi, sym.Fd, lu.F, sym.perm)
            return Y.reshape(np.shape(X))
        return solve

    def tangent(self, ctx, p, th, lu, friction=False):
        """d(force, moment)/d(position, tilt) and /d(velocity, tilt rate) from the converged linearisation, and
        with ``friction`` the friction-torque row and the spin column (:meth:`_friction_tangent`; None without,
        and with a dense compliance). Returns (stiffness, damping, friction part or None).

        Without a dense compliance the force sensitivities come from the adjoint: the forces are linear in the
        pressures, ``dF/dq = G^T A^-1 B`` with G (n, 4) the force directions through the reduced unknowns and
        B (n, 8) the residual's parameter derivatives, so 4 transposed solves replace 8 direct ones.
        With a dense compliance matrix C the total-load sensitivity Y (fluid + asperity pressure per cell) solves
        ``Y = G + M C Y`` (G at frozen dense deformation, M the load response to a gap change), iterated like the
        block iteration of the solve.
        """
        if self.modal is not None:
            return self.modal_tangent(ctx, p, th, lu, friction)
        b = self.b
        F = self.F
        n = self.n
        if self._tangent_work is None:     # (assemble overwrites them: kept between calls)
            self._tangent_work = (np.zeros_like(self.J), np.zeros_like(self.J), np.zeros(n), np.empty((n, 12)))
        Jhr, dummy, Rtmp, Vwork = self._tangent_work
        area = self.area
        fixed = ctx["fixed"]
        if self.Cd is None:
            G = self._adjoint_rhs_buffer(5 if friction else 4)
            adjoint.adjoint_rhs(self.prim, self.phia, self.phib, fixed, ctx["cavitation"], ctx["p0"], F, self.nvec, G)
            if friction:
                parts = self._friction_partials(ctx, p, th)
                adjoint.reduced_rhs(parts[0], self.prim, self.phia, self.phib, fixed, ctx["cavitation"], ctx["p0"],
                              parts[1], G[:, 4])
            W = self._adjoint(ctx, lu, G)
            T = np.empty((4, 8))
            if friction:    # the friction row needs the gap Jacobian Jhr itself
                reynolds.assemble(p, th, F, nodes.D_HR, False, self.nb, self.pos, self.nz, self.ds, self.dz, ctx["um"],
                           ctx["inv_dt"], ctx["rt_old"], b.ambient_pressure, self.sealed, Rtmp, Jhr, dummy,
                           ctx["ud"])
                adjoint.adjoint_tangent(np.ascontiguousarray(W[:, :4]), Jhr, self.indptr, self.indices, fixed, F, th,
                                  self.dhr_dq, self.nvec, area, ctx["r0"], T)
                extra = self._friction_tangent(ctx, p, th, W, Jhr, parts)
            else:           # the same T without assembling Jhr
                adjoint.gap_adjoint_tangent(np.ascontiguousarray(W), p, th, F, self.nb, self.nz, self.ds, self.dz,
                                            ctx["um"], ctx["inv_dt"], ctx["rt_old"], b.ambient_pressure, self.sealed,
                                            fixed, self.dhr_dq, self.nvec, ctx["r0"], Vwork, T, ctx["ud"])
                extra = None
            return T[:, :4].copy(), T[:, 4:].copy(), extra
        reynolds.assemble(p, th, F, nodes.D_HR, False, self.nb, self.pos, self.nz, self.ds, self.dz, ctx["um"],
                   ctx["inv_dt"], ctx["rt_old"], b.ambient_pressure, self.sealed, Rtmp, Jhr, dummy, ctx["ud"])
        Mhr = sp.csc_matrix((Jhr, self.indices, self.indptr), shape=(n, n))
        dR = np.empty((n, 8))
        dR[:, :4] = Mhr @ self.dhr_dq
        dR[:, 4:] = (area * F[nodes.F_RHO] * th * F[nodes.F_PHI])[:, None] * self.dhr_dq
        dR[fixed, :] = 0.0
        dpdp = 1.0 + F[nodes.D_P + 4]
        DP, lu = self._reduced_solve(ctx, lu, np.ascontiguousarray(-dR / ctx["r0"]))
        Y = dpdp[:, None] * DP                       # d(p + p_b)/dq at frozen dense deformation
        Y[:, :4] += F[nodes.D_HR + 4][:, None] * self.dhr_dq
        if self.Cd is not None:   # (I - M C) Y = G, column by column with GMRES
            resp = self._gap_response(ctx, p, th, lu)
            op = spla.LinearOperator((n, n), matvec=lambda v: v - resp(self.Cd @ v)[:, 0], dtype=float)
            for col in range(Y.shape[1]):
                g = Y[:, col].copy()
                if not np.any(g):
                    continue
                yc, info = spla.gmres(op, g, x0=g, rtol=1e-12, atol=0.0, restart=80, maxiter=20)
                if info != 0 or not np.all(np.isfinite(yc)):
                    raise ConvergenceError("tangent with the dense compliance did not converge (GMRES)",
                                           state=None)
                Y[:, col] = yc
        # generalised force directions: d(Fx, Fy, Mx, My)/d(p + p_b)_k
        T = self.nvec.T @ Y
        return T[:, :4].copy(), T[:, 4:].copy(), None

    def _adjoint_rhs_buffer(self, m):
        """The adjoint's right-hand side G (n, m), a work array kept per column count (G is not kept by callers)."""
        bufs = self._adjoint_G
        G = bufs.get(m)
        if G is None:
            G = bufs[m] = np.empty((self.n, m))
        return G

    def _friction_partials(self, ctx, p, th):
        """The journal friction torque's partial derivatives at the converged film
        (:func:`_kernels.postprocess.friction_derivatives`): (d/dp, d/dtheta, d/dh_rigid per cell,
        d/d omega_journal)."""
        b = self.b
        gp, gth, ghr = np.empty(self.n), np.empty(self.n), np.empty(self.n)
        dw = postprocess.friction_derivatives(p, th, self.F, self.nz, self.nt, self.ds, self.dz, self.radius,
                                    self.radius * ctx["omega_j"], self.radius * ctx["omega_s"], b.roughness,
                                    b.boundary_friction, self.lub_params, self.cell_lub, self.sfw, self.tau_l0,
                                    self.gamma_l, self.n_l, gp, gth, ghr)
        return gp, gth, ghr, dw

    def _friction_tangent(self, ctx, p, th, W, Jhr, parts):
        """Friction-torque row d Tf/d(q, qd) and spin column d(F, M, Tf)/d omega_journal from the adjoint W (n, 5)
        (columns: Fx, Fy, Mx, My, Tf). The residual's spin derivative dR/d omega_journal at the fixed film is a
        central difference of _kernels.reynolds.residual in the Couette and shear-flow speeds, exact because the
        residual is linear in them for a fixed upwind direction."""
        b = self.b
        gp, gth, ghr, dw = parts
        row = np.empty(8)
        adjoint.adjoint_row(np.ascontiguousarray(W[:, 4]), Jhr, self.indptr, self.indices, ctx["fixed"], self.F, th,
                      self.dhr_dq, self.area, ctx["r0"], ghr, row)
        dom = 1e-3 * max(abs(ctx["omega_j"]), 1.0)
        dR = []
        for sgn in (1.0, -1.0):
            um = 0.5 * self.radius * (ctx["omega_j"] + sgn * dom + ctx["omega_s"])
            ud = 0.5 * self.radius * (ctx["omega_j"] + sgn * dom - ctx["omega_s"]) if self.sfw != 0.0 else 0.0
            R = np.empty(self.n)
            reynolds.residual(p, th, self.F, self.nb, self.nz, self.ds, self.dz, um, ctx["inv_dt"], ctx["rt_old"],
                       b.ambient_pressure, self.sealed, R, ud)
            dR.append(R)
        dR_dw = (dR[0] - dR[1]) / (2.0 * dom)
        dR_dw[ctx["fixed"]] = 0.0
        spin = -(W.T @ dR_dw) / ctx["r0"]
        spin[4] += dw
        return row[:4].copy(), row[4:].copy(), spin

    def _gap_response(self, ctx, p, th, lu):
        """Function du (n, m) -> d(p + p_b) (n, m): the converged film's load response to a gap change."""
        F = self.F
        n = self.n
        Jhr = np.zeros_like(self.J)
        dummy = np.zeros_like(self.J)
        reynolds.assemble(p, th, F, nodes.D_HR, False, self.nb, self.pos, self.nz, self.ds, self.dz, ctx["um"],
                   ctx["inv_dt"], ctx["rt_old"], self.b.ambient_pressure, self.sealed, np.zeros(n), Jhr, dummy,
                   ctx["ud"])
        Mhr = sp.csc_matrix((Jhr, self.indices, self.indptr), shape=(n, n))
        rate = self.area * F[nodes.F_RHO] * th * F[nodes.F_PHI] * ctx["inv_dt"]
        dpdp = 1.0 + F[nodes.D_P + 4]
        fixed = ctx["fixed"]
        state = {"lu": lu}

        def apply(du):
            du = du.reshape(n, -1)
            dRu = Mhr @ du + rate[:, None] * du
            dRu[fixed, :] = 0.0
            DPu, state["lu"] = self._reduced_solve(ctx, state["lu"], np.ascontiguousarray(-dRu / ctx["r0"]))
            return dpdp[:, None] * DPu + F[nodes.D_HR + 4][:, None] * du
        return apply
