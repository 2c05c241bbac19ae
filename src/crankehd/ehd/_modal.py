"""A modal bore compliance coupled with the film (internal): :class:`ModalCoupling`, the part of
:class:`crankehd.ehd._newton.FilmNewton` that solves the film with a :class:`crankehd.ehd.compliance.ModalCompliance`
and gives its tangent with the deformation adjusting.

The deformation is ``u = V a`` with the k modal amplitudes a (m) as extra unknowns: ``r(a) = s * (V^T W (p +
p_b)(a)) - a = 0`` (W the cells' area weights of a graded grid, I on a uniform one), the film's (p, theta) solved
at the gap ``h_rigid + V a`` for each a (a nonlinear Schur complement: the film is eliminated by its own Newton).
A quasi-Newton on a around it: ``a += H r`` with H the inverse of ``I - S K_aa`` (``K_aa = d(V^T (p + p_b))/da``
from the adjoint of the converged film, k transposed solves on its factorisation), kept between evaluations and
improved by Broyden's update after each step; recomputed when a step does not shrink the residual by
``options.compliance_rate`` and at every tangent. The start is the last solution
moved by the last tangent's da/d(q, qd). ``docs/theory.md`` (reduced compliance).
"""

from __future__ import annotations

import numpy as np

from ..blas import one_blas_thread
from ..errors import ConvergenceError, InputError
from ._kernels import adjoint, modal, nodes, reynolds
from ._kernels.fixed_lu import FixedPatternLU
from ._tangent import _lu_solve_transposed


def _gap(mc, a, hr_rigid, u_old_total, hr, u_old, u):
    """u = V a (m) per cell; hr = hr_rigid + u, u_old = u_old_total - u (the film's gap and history at frozen u)."""
    u[:] = mc.expand(a)
    np.add(hr_rigid, u, out=hr)
    np.subtract(u_old_total, u, out=u_old)


def _residual(mc, s, p, pb, a, r):
    """r = s * (V^T (p + p_b)) - a (m), the amplitude residual; returns max |r|."""
    r[:] = mc.project(p + pb)
    r *= s
    r -= a
    return float(np.max(np.abs(r)))


class ModalCoupling:
    """The modal-compliance coupling of :class:`crankehd.ehd._newton.FilmNewton` (a base class; it uses the
    film's grid, linearisation, solve and adjoint; not used on its own)."""

    def _modal_setup(self, bearing):
        """Keep the bearing's ModalCompliance (None: no modal coupling) and the coupling's state."""
        self.modal = mc = bearing.modal_compliance()
        self.n_modal_outer = 0       # film solves of the amplitude iteration, summed over the evaluations
        self.n_modal_jacobian = 0    # k x k matrices computed (each: an adjoint of 4 (5) + k columns)
        if mc is None:
            return
        self.mV, self.ms = mc.vectors, mc.values
        self._modal_loads = np.ascontiguousarray(mc.load_directions())   # d(V^T W (p + p_b))/d(p + p_b)
        k = mc.n_modes
        self._modal_H = None         # inverse of I - S K_aa (quasi-Newton matrix, kept between evaluations)
        self._modal_a = np.zeros(k)  # amplitudes of the last solve ...
        self._modal_u = None         # ... whose deformation V a is this array (u_dense while not restored)
        self._modal_x = None         # ... at this journal state (q, qd) and deformation history u_old
        self._modal_hist = None
        self._modal_dadx = None      # the last tangent's da/d(q, qd), and of da/d u_old: H S, W_L, rate / (r0 dt)
        self._modal_dadh = None
        self._modal_r = np.empty(k)

    def solve_modal(self, ctx, p, th):
        """Solve the film with the modal deformation (quasi-Newton on the amplitudes around :meth:`solve_robust`).

        Stops when the amplitude residual is below ``options.compliance_tol`` times the larger of the radial
        clearance and the largest deformation, or below ``options.compliance_floor_tol`` times it once a step no
        longer shrinks it (the film solve's round-off floor); ``ctx`` is left at the converged gap and ``u_dense``
        is the converged deformation. Returns what :meth:`solve_robust` returns.
        """
        o = self.opts
        mc, s = self.modal, self.ms
        n = self.n
        x = np.concatenate([ctx["q"], ctx["qd"]])
        hist = ctx["u_old_total"]
        if self.u_dense is self._modal_u:
            a = self._modal_a.copy()
            if self._modal_dadx is not None:     # first order from the last solve
                a += self._modal_dadx @ (x - self._modal_x)
                if hist is not self._modal_hist:    # a commit: the deformation's history moved too
                    HS, WL, c = self._modal_dadh
                    a += HS @ (WL.T @ (c * (hist - self._modal_hist)))
        elif self._modal_u is None and not np.any(self.u_dense):
            a = None
        else:   # a restored history: its deformation
            a = mc.project(self.u_dense)
        good = step = None
        if a is None:   # a first solve: from the local stand-in's amplitudes, halved towards 0 if the film fails
            step = self._modal_cold_start(ctx, p, th)
            good, a = np.zeros_like(step), step.copy()
        hr, u_old, u = np.empty(n), np.empty(n), np.empty(n)
        ctx["hr"], ctx["u_old"] = hr, u_old
        tol = o.compliance_tol * self.b.radial_clearance
        floor = o.compliance_floor_tol * self.b.radial_clearance
        limit = o.compliance_step_limit * self.b.radial_clearance
        r, r_prev = self._modal_r, None
        last, size, halvings = np.inf, np.inf, 0
        for _ in range(o.compliance_max_outer):
            _gap(mc, a, ctx["hr_rigid"], ctx["u_old_total"], hr, u_old, u)
            try:
                p1, th1, lu, it, edge = self.solve_robust(ctx, p, th)
            except (ConvergenceError, InputError):
                # a step into a state the film cannot solve (or, smooth, a closed gap): back towards the last
                # solved amplitudes
                if good is None or halvings >= 8:
                    raise
                halvings += 1
                step *= 0.5
                a = good + step
                continue
            p, th = p1, th1
            self.n_modal_outer += 1
            size = _residual(mc, s, p, self.F[nodes.F_PB], a, r)
            scale = max(1.0, float(np.max(np.abs(u))) / self.b.radial_clearance)
            if size <= tol * scale or (size <= floor * scale and size > o.compliance_rate * last):
                self._modal_a, self._modal_u, self._modal_x, self._modal_hist = a, u, x, hist
                self.u_dense = u
                return p, th, lu, it, edge
            if not np.isfinite(size):
                break
            if self._modal_H is None or size > o.compliance_rate * last:
                self._modal_partials(ctx, p, th, lu, friction=False)
            elif r_prev is not None and size > 100.0 * tol:
                self._broyden(step, r - r_prev)
            last = size
            step = self._modal_H @ r
            # trust region: a step moves the bore by at most ``options.compliance_step_limit`` clearances
            largest = float(np.max(np.abs(mc.expand(step))))
            if largest > limit:
                step *= limit / largest
            good, r_prev, halvings = a, r.copy(), 0
            a = a + step
        raise ConvergenceError(f"modal-compliance coupling did not converge in {o.compliance_max_outer} film "
                               f"solves (amplitude residual {size:.3e} m)", state=self._state(ctx, p, th))

    def _modal_cold_start(self, ctx, p, th):
        """Start amplitudes of a first solve: ``s * V^T (p + p_b)`` of the film solved with the compliance's mean
        diagonal as a local (Winkler) compliance added to the lining's. Why: from the rigid gap a journal pressed
        into the shell gives film pressures of 1e14 Pa, where the amplitudes' Newton has no useful slope; the
        local stand-in deforms the bore as the compliance's own diagonal would, solved cell by cell."""
        V, s = self.mV, self.ms
        local = float(np.mean(self.modal.local_compliance()))
        surf = self.k_surf
        sub = dict(ctx, hr=ctx["hr_rigid"], u_old=ctx["u_old_total"], winkler=ctx["winkler"] + local)
        self.k_surf = (surf[0] + local,) + tuple(surf[1:])
        try:
            p1, _, _, _, _ = self.solve_robust(sub, p, th)
        except ConvergenceError:
            return np.zeros(V.shape[1])
        finally:
            self.k_surf = surf
        self.last_lu = None      # (a factorisation of the stand-in's matrix)
        return s * self.modal.project(p1 + self.F[nodes.F_PB])

    def _broyden(self, da, dr):
        """Broyden's ("good") update of the inverse H of I - S K_aa from the step da and the residual change dr
        (the secant condition ``H dr = -da``)."""
        H = self._modal_H
        hdr = H @ dr
        den = float(da @ hdr)
        if den != 0.0 and np.isfinite(den):
            self._modal_H = H - np.outer(da + hdr, da @ H) / den

    def _modal_partials(self, ctx, p, th, lu, friction):
        """Sensitivities of the outputs (Fx, Fy, Mx, My, [friction torque,] the k modal loads V^T (p + p_b)) of the
        converged film at frozen amplitudes, from one adjoint with 4 (5) + k columns (exact factorisation).

        Returns (X_q (m, 8) d/d(q, qd), X_a (m, k) d/da, spin (m,) d/d omega_journal or None, the adjoint W (n, m));
        also sets the quasi-Newton matrix H to the inverse of I - S K_aa (K_aa the modal rows of X_a).
        """
        F = self.F
        n = self.n
        V, s = self.mV, self.ms
        k = V.shape[1]
        fixed = ctx["fixed"]
        nf = 5 if friction else 4
        G = np.empty((n, nf + k))
        modal.modal_adjoint_rhs(self.prim, self.phia, self.phib, fixed, ctx["cavitation"], ctx["p0"], F, self.nvec,
                                self._modal_loads, nf, G)
        ghr = np.zeros(0)
        if friction:
            parts = self._friction_partials(ctx, p, th)
            adjoint.reduced_rhs(parts[0], self.prim, self.phia, self.phib, fixed, ctx["cavitation"], ctx["p0"],
                                parts[1], G[:, 4])
            ghr = parts[2]
        # the converged state's own factorisation and direct transposed solves: with 4 + k columns that is cheaper
        # than refining on a chord factorisation (measured on the benchmark orbit, k = 30-88: 15-20 % per evaluate)
        if not self.lu_exact:
            lu = self._exact_factor(ctx)
        W = _lu_solve_transposed(lu, G)
        if isinstance(lu, FixedPatternLU):
            self._keep_row_scale(ctx, lu, self._ones)
        Jhr = np.zeros_like(self.J)
        reynolds.assemble(p, th, F, nodes.D_HR, False, self.nb, self.pos, self.nz, self.ds, self.dz, ctx["um"],
                          ctx["inv_dt"], ctx["rt_old"], self.b.ambient_pressure, self.sealed, np.zeros(n), Jhr,
                          np.zeros_like(self.J), ctx["ud"])
        Xq, comb = np.empty((nf + k, 8)), np.empty((n, nf + k))
        modal.modal_partials(np.ascontiguousarray(W), Jhr, self.indptr, self.indices, fixed, F, th, self.dhr_dq,
                             self.nvec, self._modal_loads, ghr, nf, self.area, ctx["inv_dt"], ctx["r0"], Xq, comb)
        with one_blas_thread():
            Xa = self.modal.expand_transposed(comb).T
        spin = self._friction_tangent(ctx, p, th, W, Jhr, parts)[2] if friction else None
        self._modal_H = np.linalg.inv(np.eye(k) - s[:, None] * Xa[nf:])
        self.n_modal_jacobian += 1
        return Xq, Xa, spin, W

    def modal_tangent(self, ctx, p, th, lu, friction):
        """Stiffness, damping and (with ``friction``) the friction row and spin column of the film with the
        modal deformation adjusting: ``d(out)/dx = X_x + X_a (I - S K_aa)^-1 S K_ax`` (x the journal state or
        speed, K the modal rows of X). Returns as :meth:`tangent`; keeps da/d(q, qd) for the next solve's start."""
        s = self.ms
        nf = 5 if friction else 4
        Xq, Xa, spin, W = self._modal_partials(ctx, p, th, lu, friction)
        H = self._modal_H
        HS = H * s[None, :]
        dadx = HS @ Xq[nf:]
        self._modal_dadx = dadx
        # d a / d u_old: the history enters as the gap rate's -u_old / dt
        rate = np.where(ctx["fixed"], 0.0, self.area * self.F[nodes.F_RHO] * th * self.F[nodes.F_PHI])
        self._modal_dadh = (HS, np.ascontiguousarray(W[:, nf:]), rate * (ctx["inv_dt"] / ctx["r0"]))
        T = Xq[:nf] + Xa[:nf] @ dadx
        extra = None
        if friction:
            spin_total = spin[:nf] + Xa[:nf] @ (H @ (s * spin[nf:]))
            extra = (T[4, :4].copy(), T[4, 4:].copy(), spin_total)
        return T[:4, :4].copy(), T[:4, 4:].copy(), extra
