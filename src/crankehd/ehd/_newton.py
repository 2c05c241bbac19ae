"""The Newton driver of one film (internal): :class:`FilmNewton` holds the grid, the pattern, the factorisations
and the work arrays of one bearing and solves the film for a state (compiled full-step phase, Python
line-search phase, robust fallbacks, dense-compliance coupling). See ``docs/theory.md``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError, InputError
from ._kernels import adjoint, complementarity, lowrank, newton, nodes, reynolds
from ._kernels.fixed_lu import FixedPatternLU, FixedPatternSolver
from ._modal import ModalCoupling
from ._tangent import AdjointTangent
from .bearing import Bearing
from .lubricant import N_CELL_PROPERTIES, LubricantModel
from .options import resolved_options


class FilmNewton(AdjointTangent, ModalCoupling):
    """Grid, pattern, factorisations and work arrays of one bearing's film, and its Newton solve.

    Parameters
    ----------
    bearing : Bearing
    lubricant : LubricantModel
    options : SolverOptions or None
        None = the defaults.
    sealed : bool
        One axial cell without side flow (the infinitely long bearing).
    """

    def __init__(self, bearing: Bearing, lubricant, options=None, sealed=False):
        self.opts = o = resolved_options(options)
        self.b = bearing
        self.sealed = bool(sealed)
        nt, nz = bearing.grid
        if self.sealed:
            nz = 1
        self.nt, self.nz = nt, nz
        self.n = n = nt * nz
        self.radius = bearing.radius
        self.ds = self.radius * 2 * np.pi / nt
        # axial cell widths (m, (nz,)) and centres: uniform, or graded toward the edges (Bearing.axial_grading)
        self.dz = np.full(1, bearing.width) if self.sealed else bearing.axial_widths()
        self.dz_mean = bearing.width / nz
        self.angle = (np.arange(nt) + 0.5) * (2 * np.pi / nt)
        self.zc = np.zeros(1) if self.sealed else bearing.cell_z()
        self.area = np.ascontiguousarray(np.tile(self.ds * self.dz, nt))     # cell areas (m^2), (n,)
        a = np.repeat(self.angle, nz)
        z = np.tile(self.zc, nt)
        self.sa, self.ca, self.zz = np.sin(a), np.cos(a), z
        # d h_rigid / d (x, y, tilt_x, tilt_y), per cell
        self.dhr_dq = np.ascontiguousarray(np.column_stack([self.sa, -self.ca, z * self.ca, z * self.sa]))
        # generalised force directions: d(Fx, Fy, Mx, My) / d(p + p_b)_k (N per Pa)
        self.nvec = np.ascontiguousarray(np.column_stack([self.sa, -self.ca, z * self.ca, z * self.sa])
                                         * self.area[:, None])
        self.indptr, self.indices, self.nb, self.pos = nodes.build_pattern(nt, nz, self.sealed)
        nnz = self.indices.shape[0]
        self.F = np.zeros((nodes.N_FIELDS, n))
        self.R = np.zeros(n)
        self.J = np.zeros(nnz)
        self.Jt = np.zeros(nnz)
        self.A = np.zeros(nnz)
        self.E = np.zeros(nnz)
        self.rhs = np.zeros(n)
        self.prim = np.zeros(n, dtype=np.bool_)
        self.phi = np.zeros(n)
        self.phia = np.zeros(n)
        self.phib = np.zeros(n)
        # the kernels' argument groups that live as long as the solver (fields: newton.Grid, ...; passed as plain
        # tuples, the dispatcher's fast path)
        self.k_grid = tuple(newton.Grid(self.nb, self.pos, self.nz, self.ds, self.dz, self.sealed, self.indptr,
                                        self.indices))
        self.k_lin = tuple(newton.Linearisation(self.F, self.R, self.J, self.Jt, self.A, self.rhs, self.prim, self.phi,
                                                self.phia, self.phib, self.E))
        self.k_rules = tuple(newton.NewtonRules(o.step_tol, o.error_tol, o.chord_start, o.chord_rate,
                                                o.pressure_step_growth, o.pressure_step_floor, o.smw_tol,
                                                o.chord_deviation_factor))
        self._refine_rules = tuple(adjoint.RefineRules(o.refine_tol, o.refine_rate, o.refine_sweeps, o.refine_predicted,
                                                       o.refine_stop_margin))
        self.dp = np.zeros(n)
        self.dth = np.zeros(n)
        self.n_factor = 0
        self.n_refine = 0      # refinement sweeps of the tangent's adjoint on chord factorisations
        self.linear_solver = o.linear_solver
        self.lin = FixedPatternSolver(nt, nz, self.sealed, self.indptr, self.indices)
        self.lu_exact = True
        self.last_lu = None
        self._work_y = None
        self.uref = None
        self._feed_fix = None
        self.chord_contraction = 0.0    # of the last chord step of the last solve (0: fresh factorisation)
        # low-rank correction of chord steps (_kernels.lowrank.low_rank_correct): per factorisation, the solves of the
        # cells whose columns changed; reset with every new LU
        self.smw_slot = -np.ones(n, dtype=np.int64)
        self.smw_cached = np.zeros(o.smw_max_cells, dtype=np.int64)
        self.smw_PT = np.zeros((o.smw_max_cells, 2, n))
        self.smw_count = np.zeros(1, dtype=np.int64)
        self.k_cache = tuple(lowrank.ColumnCache(self.smw_slot, self.smw_cached, self.smw_PT, self.smw_count))
        self._smw_owner = None
        # the transposed correction (_kernels.lowrank.transposed_correction): its set-up per evaluation, and Q's columns
        # A0^-T e_c kept per factorisation and cell (at most 5 x ``options.smw_max_cells``, then emptied: bounded
        # memory)
        self.q_cells = np.zeros(o.smw_max_cells, dtype=np.int64)
        self.q_urow = -np.ones((o.smw_max_cells, 5), dtype=np.int64)
        self.q_uval = np.zeros((o.smw_max_cells, 5))
        self.q_minv = np.zeros((o.smw_max_cells, o.smw_max_cells))
        self.q_slot = -np.ones(n, dtype=np.int64)
        self.q_cached = np.zeros(5 * o.smw_max_cells, dtype=np.int64)
        self.q_T = np.zeros((5 * o.smw_max_cells, n))
        self.q_count = np.zeros(1, dtype=np.int64)
        self._q_owner = None
        self._refine_info = np.zeros(1)
        self._adjoint_prev = None                  # the last tangent's adjoint: the next one starts from it
        self._chord_d_owner = None                 # the factorisation of the row scaling _chord_d_state
        self._ones = np.ones(nt * nz)
        self._ones.flags.writeable = False
        self._adj_diag_prev = None                 # ... and its state's reduced diagonal, choices of unknown
        self._adj_diag_fresh = False               # (already updated by this evaluate's start scaling)
        self._tangent_work = None                  # work arrays of tangent()
        self._adjoint_G = {}                       # the adjoint's right-hand sides, per column count
        self._adj_dinv = None                      # the adjoint refinement's row scaling and its inverse
        self._chord_dapdat = None                  # the changed columns' coefficients of the transposed correction
        prof = bearing.profile_array()
        if self.sealed:
            prof = prof.mean(axis=1, keepdims=True)
        self.base_gap = bearing.radial_clearance + prof.reshape(-1)
        feed = bearing.feed_mask()
        if self.sealed:
            feed = feed.any(axis=1, keepdims=True)
        self.feed = feed.reshape(-1).copy()
        self.Cd = bearing.compliance_array()
        if self.Cd is not None and self.sealed:
            raise InputError("a dense Bearing.compliance cannot be used with long_bearing=True")
        self._modal_setup(bearing)
        if self.modal is not None and self.sealed:
            raise InputError("a ModalCompliance Bearing.compliance cannot be used with long_bearing=True")
        self.u_dense = np.zeros(n)
        # Patir-Cheng shear flow / shear stress weight Vr_journal - Vr_shell (exactly 0 for equal roughness)
        self.sfw = float(bearing.shear_flow_weight)
        self.cell_lub = np.empty((0, N_CELL_PROPERTIES))    # uniform film temperature: no per-cell state
        self.energy_field = None     # the film energy equation's solver on this grid (steady_state makes it)
        self.set_lubricant(lubricant)

    def set_lubricant(self, lubricant):
        if not isinstance(lubricant, LubricantModel):
            raise InputError(f"lubricant must be a LubricantModel (e.g. Lubricant), got {type(lubricant).__name__}")
        self.lub = lubricant
        self.lub_params = np.ascontiguousarray(lubricant.kernel_params(), dtype=np.float64)
        self.rho0 = float(lubricant.density)
        self.eta0 = float(lubricant.viscosity)
        # limiting shear stress of the friction post-processing (0 = no limit)
        tau_l0 = lubricant.limiting_shear_stress_0
        self.tau_l0 = 0.0 if tau_l0 is None else float(tau_l0)
        self.gamma_l = float(lubricant.limiting_shear_pressure_coefficient)
        self.n_l = float(lubricant.limiting_shear_exponent)
        self._set_surfaces()

    def set_cell_properties(self, cell):
        """The per-cell reference state of the lubricant at the local film temperatures (n, 3), from
        :meth:`LubricantModel.cell_properties`; None = uniform (the lubricant's own state, bit for bit the
        isothermal arithmetic). A new array object each call (the film solver's answer cache keys on it)."""
        if cell is None:
            self.cell_lub = np.empty((0, N_CELL_PROPERTIES))
        else:
            cell = np.array(cell, dtype=np.float64, order="C", copy=True)
            if cell.shape != (self.n, N_CELL_PROPERTIES) or not np.all(np.isfinite(cell)):
                raise InputError(f"cell properties must be finite, of shape ({self.n}, {N_CELL_PROPERTIES}), got "
                                 f"{cell.shape}")
            self.cell_lub = cell
        self._set_surfaces()

    def _set_surfaces(self):
        b = self.b
        self.k_surf = tuple(newton.Surfaces(b.surface_compliance, b.roughness, b.roughness_gamma, b.asperity_k,
                                            b.composite_modulus, self.lub_params, self.sfw, b.ambient_pressure,
                                            b.cavitation_pressure, self.cell_lub))

    # --- gap ---------------------------------------------------------------------------------------------------
    def max_gap_column(self, hr):
        i = int(np.argmax(hr.reshape(self.nt, self.nz).mean(axis=1)))
        m = np.zeros(self.n, dtype=bool)
        m[i * self.nz:(i + 1) * self.nz] = True
        return m

    # --- Newton -------------------------------------------------------------------------------------------------
    def _linearise(self, ctx, p, th):
        b = self.b
        ok = nodes.node_fields(p, ctx["hr"], ctx["hr_dot"], ctx["u_old"], ctx["inv_dt"], ctx["winkler"],
                           b.roughness, b.roughness_gamma, b.asperity_k, b.composite_modulus, self.lub_params,
                               self.cell_lub, self.F, self.sfw)
        if not ok:
            raise InputError("journal position gives a film thickness <= 0 on a smooth bearing "
                             f"(min rigid gap {ctx['hr'].min():.3e} m); give Bearing.roughness > 0 for contact")
        edge = reynolds.assemble(p, th, self.F, nodes.D_P, True, self.nb, self.pos, self.nz, self.ds, self.dz,
                                 ctx["um"], ctx["inv_dt"], ctx["rt_old"], b.ambient_pressure, self.sealed, self.R,
                                 self.J, self.Jt, ctx["ud"])
        merit = complementarity.fb_reduce(p, th, self.R, self.J, self.Jt, self.indptr, self.indices, ctx["fixed"],
                                          ctx["p_fix"], b.cavitation_pressure, ctx["p0"], ctx["r0"], ctx["cavitation"],
                                          self.A, self.rhs, self.prim, self.phi, self.phia, self.phib, self.E)
        return merit, edge

    def _newton_factor(self, ctx, p, th, it):
        """:meth:`_factor` inside the Newton loop: a singular matrix becomes a ConvergenceError with the state."""
        try:
            return self._factor(ctx)
        except RuntimeError as exc:  # singular
            raise ConvergenceError(f"film Jacobian singular at Newton iteration {it}: {exc}",
                                   state=self._state(ctx, p, th)) from None

    def _exact_factor(self, ctx):
        """:meth:`_factor` of the converged state's matrix for the tangent, kept as the chord of the next evaluate."""
        lu = self._factor(ctx)
        self.last_lu = lu
        self.lu_exact = True
        return lu

    def _factor(self, ctx):
        """Factorise the reduced matrix self.A; a fixed-pattern LU also keeps the linearisation it was made from
        (``chord``: the mass-balance Jacobians J, Jt and the column coefficients a_p, a_t of
        :func:`_kernels.complementarity.fb_coefficients`) for the chord steps. Counts every successful
        factorisation in ``n_factor``."""
        if self.linear_solver == "numba":
            lu = self.lin.factorize(self.A)
            if isinstance(lu, FixedPatternLU):
                ap0, at0 = np.empty(self.n), np.empty(self.n)
                complementarity.fb_coefficients(self.prim, self.phia, self.phib, ctx["fixed"], ctx["cavitation"],
                                                ctx["p0"], ctx["r0"], ap0, at0)
                lu.chord = (self.J.copy(), self.Jt.copy(), ap0, at0)
        else:
            M = sp.csc_matrix((self.A, self.indices, self.indptr), shape=(self.n, self.n))
            lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})
        self.n_factor += 1
        return lu

    def solve(self, ctx, p, th, max_iter=None):
        """Newton-FBNS from (p, th) (copied). Returns (p, th, lu, iterations, edge mass flow).

        Chord steps: once the Newton step is below ``options.chord_start`` (relative), later iterations re-use the last
        factorisation while the cavitation pattern (choice of unknown per cell) is unchanged and the step keeps
        shrinking by at least ``options.chord_rate``; otherwise they refactorise. ``self.n_factor`` counts
        factorisations.
        """
        if max_iter is None:
            max_iter = self.opts.max_newton
        p = p.copy()
        th = th.copy()
        # start as a chord iteration on the previous solve's factorisation (successive multibody evaluations are
        # close); the stall test below refactorises when it does not contract
        lu = self.last_lu if ctx.get("reuse_lu", True) else None
        full_steps = min(self.opts.full_steps, max_iter)
        if self.linear_solver == "numba" and (lu is None or (isinstance(lu, FixedPatternLU)
                                                              and lu.chord is not None)):
            done, state = self._solve_compiled(ctx, p, th, lu, full_steps)
            if done:
                return state
            it0, lu, chord_ok, last, merit, edge = state
        else:
            merit, edge = self._linearise(ctx, p, th)
            it0, chord_ok, last = 1, lu is not None, self.opts.chord_start / self.opts.chord_rate
        return self._solve_python(ctx, p, th, it0, lu, chord_ok, last, merit, edge, max_iter)

    def _solve_compiled(self, ctx, p, th, lu, full_steps):
        """The full-step phase of :meth:`solve` in the compiled loop :func:`_kernels.newton.full_step_newton` (p, th
        updated in place); Python only factorises. Returns (True, solve's result) or (False, the state to continue from
        in the line-search phase, or after a SuperLU fallback factorisation)."""
        info = np.zeros(6)     # see _kernels.newton.full_step_newton
        info[1] = self.opts.chord_start / self.opts.chord_rate
        if self._work_y is None:
            self._work_y = np.empty(self.n)
        empty = np.empty(0)
        sym = self.lin.sym
        it, reuse, linearised = 1, lu is not None, False
        state = tuple(newton.FilmState(ctx["hr"], ctx["hr_dot"], ctx["u_old"], ctx["inv_dt"], ctx["um"], ctx["ud"],
                                       ctx["rt_old"], ctx["fixed"], ctx["p_fix"], ctx["p0"], ctx["r0"], ctx["p_crit"],
                                       ctx["cavitation"]))
        need_jac = ctx.get("need_jac", True) or self.Cd is not None or self.modal is not None
        d_moved = empty     # the chord's row scaling moved from the last tangent on this factorisation
        if lu is not None and lu is self._chord_d_owner:
            d_moved = self._chord_d_moved
            lowrank.chord_row_scale_moved(*self._chord_d_state, ctx["hr"], ctx["fixed"], d_moved)
        while True:
            if lu is not None:
                chord_lu = self._chord_lu(lu)
                self._smw_reset(lu)
            else:
                chord_lu = tuple(lowrank.ChordLU(sym.Fp, sym.Fi, sym.Fd, empty, empty, sym.perm, empty, empty, empty,
                                                 empty))
            status = newton.full_step_newton(p, th, self.dp, self.dth, self._work_y, info, it, full_steps, reuse,
                                             info[1], linearised, need_jac, d_moved, self.k_grid, self.k_surf,
                                             state, self.k_lin, chord_lu, self.k_cache, self.k_rules)
            linearised = True
            d_moved = empty     # (a refactorisation follows: the scaling belonged to the old one)
            it = int(info[0])
            if status == 0:
                self.lu_exact = info[4] == 0.0
                self.chord_contraction = info[5]
                self.last_lu = lu
                return True, (p, th, lu, it, info[2])
            if status == 1:
                lu = self._newton_factor(ctx, p, th, it)
                reuse = False
                if not isinstance(lu, FixedPatternLU):     # a SuperLU fallback: the Python loop uses it
                    return False, (it, None, False, info[1], info[3], info[2])
                continue
            if status == 2:
                raise ConvergenceError(f"film Newton did not converge in {it} iterations "
                                       f"(merit {info[3]:.3e})", state=self._state(ctx, p, th))
            if status == 4:
                raise InputError("journal position gives a film thickness <= 0 on a smooth bearing "
                                 f"(min rigid gap {ctx['hr'].min():.3e} m); give Bearing.roughness > 0 for "
                                 "contact")
            return False, (it, lu, True, info[1], info[3], info[2])

    def forget_warm_start(self):
        """Drop what the next solves would start from (the last factorisation and the unknowns' scaling kept
        with it, the tangent's last adjoint and row scalings, the low-rank caches they own): the next answer then
        depends only on the state and the history, as in a freshly built solver (a restored history, a resumed
        run)."""
        self.last_lu = None
        self.lu_exact = True
        self.chord_contraction = 0.0
        self.uref = None   # the kept scaling of the unknowns (it belongs to the factorisation)
        self._smw_reset(None)
        self._q_owner = None
        self._chord_d_owner = None
        self._adjoint_prev = None
        self._adj_diag_prev = None
        self._adj_diag_fresh = False

    def _smw_reset(self, lu):
        """Empty the low-rank correction's cache when the factorisation it belongs to is replaced."""
        if lu is not self._smw_owner:
            self.smw_slot[self.smw_cached[:self.smw_count[0]]] = -1
            self.smw_count[0] = 0
            self._smw_owner = lu

    def _solve_python(self, ctx, p, th, it0, lu, chord_ok, last, merit, edge, max_iter):
        """The Newton loop of :meth:`solve` from iteration it0 at the linearised state (p, th)."""
        o = self.opts
        p0 = ctx["p0"]
        lu_prim = None
        for it in range(it0, max_iter + 1):
            pscale = max(ctx["p_crit"], float(np.max(np.abs(p))))
            # a changed cavitation pattern makes the chord step wrong in those cells: the stall test catches it
            reuse = chord_ok and lu is not None
            self.lu_exact = not reuse
            for attempt in range(2):
                if not reuse:
                    lu = self._newton_factor(ctx, p, th, it)
                    lu_prim = self.prim.copy()
                x = lu.solve(self.rhs)
                complementarity.recover_step(x, self.prim, self.phi, self.phia, self.phib, ctx["fixed"],
                                             ctx["cavitation"], p0, self.dp, self.dth)
                size = max(float(np.max(np.abs(self.dp))) / pscale, float(np.max(np.abs(self.dth))))
                if reuse and not (size <= o.chord_rate * last):
                    reuse = False      # the chord stalls: refactorise at this point
                    self.lu_exact = True
                    continue
                break
            if not math.isfinite(size):
                break
            if size <= o.step_tol or (reuse and it > it0 and size <= 0.5 * last
                                    and size * size <= o.error_tol * (last - size)):
                self.chord_contraction = size / last if reuse else 0.0
                p += self.dp
                th += self.dth
                merit, edge = self._linearise(ctx, p, th)
                self.last_lu = lu
                return p, th, lu, it, edge
            chord_ok = size <= o.chord_start
            last = size
            lam = 1.0
            # trust region on the pressure: a journal pushed deep into its shell made the first full step jump
            # to ~1e13 Pa, where the piezoviscous law overflows; normal steps (< 1 GPa or < 4x the current peak)
            # are untouched
            step_limit = max(o.pressure_step_growth * pscale, o.pressure_step_floor)
            largest_dp = float(np.max(np.abs(self.dp)))
            if largest_dp > step_limit:
                lam = step_limit / largest_dp
                chord_ok = False
            dp = self.dp.copy()
            dth = self.dth.copy()
            while True:
                pt = p + lam * dp
                tt = th + lam * dth
                if ctx["cavitation"]:
                    # projection onto the admissible set (the solution lies in it, so the final
                    # quadratic convergence is kept)
                    np.clip(tt, 0.0, 1.0, out=tt)
                    np.maximum(pt, self.b.cavitation_pressure, out=pt)
                mt, et = self._linearise(ctx, pt, tt)
                if (mt <= (1.0 - 1e-4 * lam) * merit or lam < 1.0 / 256.0
                        or it <= self.opts.full_steps):
                    break
                lam *= 0.5
                chord_ok = False
            p, th, merit, edge = pt, tt, mt, et
            if not math.isfinite(merit):
                break
        raise ConvergenceError(f"film Newton did not converge in {max_iter} iterations "
                               f"(merit {merit:.3e})", state=self._state(ctx, p, th))

    def solve_robust(self, ctx, p, th):
        """:meth:`solve` from the warm start, then from the full film, then by continuation in the squeeze rate
        (film rate scaled from 0 to 1 in adaptive steps, each warm-started from the previous one), then by
        continuation in the gap (:meth:`_gap_continuation`)."""
        try:
            return self.solve(ctx, p, th)
        except ConvergenceError:
            pass
        n = self.n
        try:
            return self.solve(ctx, np.zeros(n), np.ones(n))
        except ConvergenceError as exc:
            last = exc
        hr_dot = ctx["hr_dot"]
        done, lam, exc = self._continuation(ctx, "hr_dot", lambda s: s * hr_dot, np.zeros(n), np.ones(n), 0)
        if done is not None:
            return done
        last = exc or last
        try:
            return self._gap_continuation(ctx)
        except ConvergenceError as exc:
            raise ConvergenceError(f"film solve failed, also by continuation in the squeeze rate (reached "
                                   f"{lam:.3f} of it) and in the gap ({exc}): {last}",
                                   state=self._state(ctx, p, th)) from None

    def _continuation(self, ctx, name, value_at, pk, tk, total_it):
        """Continuation of ``ctx[name] = value_at(s)`` from s = 0 (film (pk, tk) there, or the cold start) to
        s = 1 in adaptive steps (first 0.25, halved after a failed solve, doubled after a converged one, given up
        below 1e-3), each warm-started from the last converged one. Returns (solve result at s = 1 with the
        iterations summed onto ``total_it``, or None; the s reached; the last ConvergenceError or None)."""
        sub = dict(ctx)
        lam, step, last = 0.0, 0.25, None
        while step > 1e-3:
            trial = min(1.0, lam + step)
            sub[name] = value_at(trial)
            try:
                pk2, tk2, lu, it, edge = self.solve(sub, pk, tk, max_iter=40)
            except ConvergenceError as exc:
                last = exc
                step *= 0.5
                continue
            total_it += it
            lam, pk, tk = trial, pk2, tk2
            if lam >= 1.0:
                return (pk, tk, lu, total_it, edge), lam, last
            step = min(2 * step, 1.0)
        return None, lam, last

    def _gap_continuation(self, ctx):
        """Last fallback of :meth:`solve_robust` for a journal deep in its shell: solve with the rigid gap raised
        everywhere by ``lift`` (so that its smallest value is ``options.gap_continuation_start`` radial clearances),
        then lower it back by :meth:`_continuation`; the last solve is at the true gap.
        Why: a cold Newton from a full film needs 50-75 of its 80 iterations at 1.2-2 c penetration (measured,
        36x9 engine bearing), so a round-off-level change could push it over the budget."""
        o = self.opts
        c = self.b.radial_clearance
        hr = ctx["hr"]
        lift = o.gap_continuation_start * c - float(np.min(hr))
        if not lift > 0.0:
            raise ConvergenceError("no gap to continue in (the smallest gap is already large)")
        n = self.n
        lifted = dict(ctx, hr=hr + lift)
        try:
            pk, tk, _, it, _ = self.solve(lifted, np.zeros(n), np.ones(n), max_iter=40)
        except ConvergenceError:
            raise ConvergenceError("the lifted start did not converge") from None
        done, lam, _ = self._continuation(ctx, "hr", lambda s: hr + (1.0 - s) * lift, pk, tk, it)
        if done is None:
            raise ConvergenceError(f"reached {lam:.3f} of the way down")
        return done

    def _state(self, ctx, p, th):
        return {"p": p.copy(), "theta": th.copy(), "hr": ctx["hr"].copy(), "hr_dot": ctx["hr_dot"].copy(),
                "um": ctx["um"], "inv_dt": ctx["inv_dt"]}

    def context(self, q, qd, omega_j, omega_s, inv_dt, rt_old, u_old, cavitation=True, supply_line=False):
        o = self.opts
        b = self.b
        hr, hr_dot, rate_max = nodes.rigid_gap_state(self.base_gap, self.dhr_dq, q, qd)
        um = 0.5 * self.radius * (omega_j + omega_s)
        # shear-flow speed (U1 - U2)/2, journal = surface 1; 0 when the surfaces are equally rough (no term at all)
        ud = 0.5 * self.radius * (omega_j - omega_s) if self.sfw != 0.0 else 0.0
        uref = max(abs(um), self.radius * rate_max / b.radial_clearance, 1e-6)
        # the convergence test's pressure scale is this state's; the scaling of the unknowns and residuals keeps
        # the last reference speed while it is within a factor ``options.scale_keep``: the cavitated columns of the
        # reduced matrix scale with 1/uref, so a new uref at each state would spoil the chord factorisation
        p_crit = max(6.0 * self.eta0 * uref * self.radius / b.radial_clearance ** 2, 1.0)
        if self.uref is not None and 1.0 / o.scale_keep <= uref / self.uref <= o.scale_keep:
            uref = self.uref
        self.uref = uref
        p0 = max(6.0 * self.eta0 * uref * self.radius / b.radial_clearance ** 2, 1.0)
        r0 = self.rho0 * uref * b.radial_clearance * self.dz_mean
        if not supply_line:     # the feed cells only: the same (read-only) arrays at every call
            if self._feed_fix is None:
                fixed = self.feed.copy()
                p_fix = np.full(self.n, float(b.supply_pressure))
                fixed.flags.writeable = p_fix.flags.writeable = False
                self._feed_fix = (fixed, p_fix)
            fixed, p_fix = self._feed_fix
        else:
            fixed = self.feed.copy()
            p_fix = np.full(self.n, float(b.supply_pressure))
            line = self.max_gap_column(hr)
            p_fix[line & ~fixed] = b.ambient_pressure
            fixed |= line
        if self.Cd is not None or self.modal is not None:   # the last solve's deformation (the coupling's start)
            hr_ctx, u_old_ctx = hr + self.u_dense, u_old - self.u_dense
        else:
            hr_ctx, u_old_ctx = hr, u_old
        return {"hr": hr_ctx, "hr_rigid": hr, "u_old_total": u_old, "hr_dot": hr_dot, "um": um, "ud": ud, "p0": p0,
                "p_crit": p_crit, "r0": r0, "inv_dt": float(inv_dt), "rt_old": rt_old, "u_old": u_old_ctx,
                "winkler": b.surface_compliance, "fixed": fixed, "p_fix": p_fix,
                "cavitation": bool(cavitation), "omega_j": omega_j, "omega_s": omega_s, "q": q, "qd": qd}

    def solve_elastic(self, ctx, p, th):
        """:meth:`solve_robust`, coupled with the compliance if there is one (a ModalCompliance: :meth:`solve_modal`).

        Outer Newton on the dense deformation ``u = C (p + p_b)(u)``: each outer step solves the film with u frozen
        (full FBNS Newton), then ``(I - C M) du = C (p + p_b) - u`` by GMRES, M the film's load response to a gap
        change (one LU solve per GMRES iteration, re-using the film's factorisation). Stops when u changes by less
        than 1e-12 of the clearance; ``ctx`` is left at the converged gap.
        """
        if self.modal is not None:
            return self.solve_modal(ctx, p, th)
        if self.Cd is None:
            return self.solve_robust(ctx, p, th)
        hr_rigid = ctx["hr_rigid"]
        u_old_total = ctx["u_old_total"]
        u = self.u_dense.copy()
        n = self.n
        tol = 1e-12 * self.b.radial_clearance
        for outer in range(40):
            ctx["hr"] = hr_rigid + u
            ctx["u_old"] = u_old_total - u
            p, th, lu, it, edge = self.solve_robust(ctx, p, th)
            res = self.Cd @ (p + self.F[nodes.F_PB]) - u
            if float(np.max(np.abs(res))) <= tol:
                self.u_dense = u
                return p, th, lu, it, edge
            resp = self._gap_response(ctx, p, th, lu)
            op = spla.LinearOperator((n, n), matvec=lambda v: v - self.Cd @ resp(v)[:, 0], dtype=float)
            du, info = spla.gmres(op, res, rtol=1e-10, atol=0.1 * tol, restart=60, maxiter=20)
            if info < 0 or not np.all(np.isfinite(du)):
                break
            u = u + du
        raise ConvergenceError("dense-compliance coupling did not converge", state=self._state(ctx, p, th))
