"""The dynamic film solver of one bearing: FilmSolver (evaluate / commit / history / restore, tangent).

Every solve is a Fischer-Burmeister-Newton-Schur iteration (``docs/theory.md``, complementarity): one sparse LU
factorisation of the reduced 5-point matrix per Newton iteration, by default the fixed-pattern Numba LU (ordering
and symbolic analysis cached per grid; SuperLU for a matrix whose static pivots fail their check). The first
o.full_steps iterations take full steps projected onto p >= p_cav, 0 <= theta <= 1 (an active-set-like
update) in one compiled loop; later ones back-track on ``|R/R0|^2 + |phi|^2``. Warm-started solves start as chord
iterations on the previous factorisation (frozen mass-balance Jacobians, fresh residuals and FB linearisation),
with the chord matrix scaled by rows (D A0, D the ratio of the reduced diagonals kept from the last tangent on the
same factorisation, moved with the rigid gap) and the columns of cells that crossed the cavitation boundary
corrected by a low-rank update; a chord that does not contract by o.chord_rate is refactorised. A solve
stops when the Newton step is below o.step_tol or when the error predicted after a chord step is below
o.error_tol: the film is converged to round-off and the force is smooth under 1e-9 m perturbations.
Every trial starts from the last evaluated film; a trial state equal to the last one is answered from it.

The tangent is the adjoint of the converged linearisation (4 transposed solves, not 8 direct ones,
``docs/theory.md``, tangent); on a chord factorisation it is refined against the exact reduced matrix from the
previous adjoint rescaled by the ratio of the diagonals, with the row-scaled chord matrix, or the matrix is
refactorised when that would take long. Fallbacks of a failed solve: cold restart, continuation in the squeeze
rate, continuation in the gap; then ConvergenceError carrying the state.

``evaluate(..., friction_tangent=True)`` adds the friction-torque row and the journal-speed column of the tangent
from the same adjoint (a fifth column), the torque's partial derivatives and the residual's speed derivative.

Sign conventions: ``force``/``moment`` act ON THE JOURNAL in the block frame; ``stiffness[i, j] = d force_i /
d q_j`` with force = (Fx, Fy, Mx, My) and q = (x, y, tilt_x, tilt_y); ``damping`` the same w.r.t. (vx, vy,
tilt_rate_x, tilt_rate_y). (A multibody spring law f = K u uses K = -stiffness.) Torques are about +z.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConvergenceError, InputError
from ..validate import check_positive, check_range
from ._kernels import nodes
from ._newton import FilmNewton
from .bearing import Bearing
from .options import resolved_options
from .energy import EnergyField, FilmSnapshot, check_film_energy, lumped_balance, side_outflow
from .results import EvaluationResult
from .thermal import FilmEnergy, resolved_thermal

__all__ = ["FilmSolver", "EvaluationResult"]

#: the largest step ratio dt / dt_previous taken with BDF2 (a step halving's inverse: 2); larger ones use Euler
BDF2_MAX_RATIO = 2.0


def _copy_result(res):
    """A copy of an EvaluationResult with its own force/moment arrays (the other arrays are copied or dropped by
    the caller): a shallow copy of the instance dict (3x faster than dataclasses.replace)."""
    out = object.__new__(EvaluationResult)
    out.__dict__.update(res.__dict__)
    out.force, out.moment = res.force.copy(), res.moment.copy()
    out.fluid_force, out.asperity_force = res.fluid_force.copy(), res.asperity_force.copy()
    return out


def _copy_friction_tangent(res, keep):
    """Own copies of the friction-tangent arrays of a result (or None when they were not asked for)."""
    for name in ("friction_stiffness", "friction_damping", "spin_derivative"):
        v = getattr(res, name)
        setattr(res, name, v.copy() if (keep and v is not None) else None)


def _finite_result(res):
    """True if the outputs a caller uses (forces, moments, torques, film thickness, flows, and the tangents present)
    are all finite: one sum of them, non-finite exactly when one of them is (inf - inf is NaN; the magnitudes,
    at most ~1e16 in any unit here, cannot overflow a sum)."""
    total = (res.force[0] + res.force[1] + res.moment[0] + res.moment[1] + res.friction_torque
             + res.friction_torque_shell + res.min_film_thickness + res.supply_flow + res.side_flow)
    for arr in (res.stiffness, res.damping, res.friction_stiffness, res.friction_damping, res.spin_derivative):
        if arr is not None:
            total += arr.sum()
    return math.isfinite(total)


def _state_floats(x, y, vx, vy, omega_journal, omega_shell, tilt, tilt_rate, dt):
    """The trial state of :meth:`FilmSolver.evaluate` as floats (x, y, tilt_x, tilt_y, vx, vy, tilt rates,
    omega_journal, omega_shell), checked: finite, dt None or > 0; an InputError naming the field otherwise.
    (The common all-finite case in one test: a multibody model calls this at every residual.)"""
    try:
        (tx, ty), (rx, ry) = tilt, tilt_rate
        vals = (float(x), float(y), float(tx), float(ty), float(vx), float(vy), float(rx), float(ry),
                float(omega_journal), float(omega_shell))
        ok = math.isfinite(sum(vals)) and (dt is None or (dt > 0.0 and math.isfinite(dt)))
    except (TypeError, ValueError):
        ok = False
    if ok:
        return vals
    vals = (check_range("x", x, unit="m"), check_range("y", y, unit="m"), *_check_state("tilt", tilt),
            check_range("vx", vx, unit="m/s"), check_range("vy", vy, unit="m/s"),
            *_check_state("tilt_rate", tilt_rate), check_range("omega_journal", omega_journal, unit="rad/s"),
            check_range("omega_shell", omega_shell, unit="rad/s"))
    if dt is not None:
        check_positive("dt", dt, unit="s")
    return vals      # (finite values whose sum overflows)


def _check_state(name, v):
    """The two components of a tilt or tilt rate as floats (rad, rad/s); an InputError unless two finite numbers."""
    try:
        a, b = v
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {v!r} must be two finite numbers") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError(f"{name} = {v!r} must be two finite numbers")
    return a, b


class FilmSolver:
    """Dynamic film solver for one bearing: warm-started evaluations and committed history.

    ``evaluate`` solves the film for a trial state using the fill-fraction history (rho theta) and lining
    deformation of the last commits (BDF2 or implicit Euler, ``SolverOptions.history_scheme``, with ``dt`` = time
    since the last commit) and warm-starts from
    the last evaluated solution; it never changes the committed history. ``commit`` accepts the last evaluated
    state. Before the first commit (or with ``dt=None``) the film is quasi-steady (no history term).

    A bearing without grooves or holes is fed, as in :func:`steady_state`, by an axial supply line at ambient
    pressure at the current maximum film thickness (it moves with the journal; give the bearing a groove or a
    hole for a dynamic model).

    Parameters
    ----------
    bearing : Bearing
    lubricant : LubricantModel
        The oil (e.g. :class:`Lubricant`) at its reference temperature.
    options : SolverOptions or None
        Tolerances, budgets and linear solver; None = the defaults. Kept as ``solver.options``.
    thermal : ThermalModel or None
        How the film temperature follows the committed states; None = :class:`Isothermal`. With
        :class:`GlobalHeatBalance` the effective temperature ``solver.film_temperature`` (K) is updated at every
        ``commit`` and the lubricant taken at it; with :class:`FilmEnergy` the temperature field
        ``solver.temperature`` ((n_circ, n_axial) K) is solved at every ``commit`` (quasi-steady) and the
        viscosity and density of each cell taken at its temperature for the next evaluations
        (``film_temperature`` is then the field's maximum). Kept as ``solver.thermal`` (FilmEnergy with its
        None temperatures filled in); :meth:`heat_balance` gives the last commit's heat balance.
    cavitation : bool
        False solves the full film (no cavitation, sub-ambient pressures allowed), e.g. for closed-form checks.
    """

    def __init__(self, bearing: Bearing, lubricant, *, options=None, thermal=None, cavitation=True):
        if not isinstance(bearing, Bearing):
            raise InputError(f"bearing must be a Bearing, got {type(bearing).__name__}")
        self.options = resolved_options(options)
        self.bearing = bearing
        self.base_lubricant = lubricant
        self._film = FilmNewton(bearing, lubricant, self.options)
        self.cavitation = bool(cavitation)
        # a plain bearing needs the supply line only when the film can cavitate (else the edges fix the level)
        self.plain = not bool(self._film.feed.any()) and self.cavitation
        n = self._film.n
        self._energy = None
        self._snapshot = None     # the last evaluated film state, for a non-constant thermal model's commit
        self._balance = None      # HeatBalance of the last commit (None: computed on request, or none yet)
        self._committed = None    # the last committed EvaluationResult
        self._temperature = None  # FilmEnergy: the field (n,) K
        self.set_thermal(thermal, _start=True)
        self._p = np.zeros(n)
        self._th = np.ones(n)
        self._rt_old = np.zeros(n)
        self._u_old = np.zeros(n)
        self._has_history = False
        self._older = None     # (rho theta, deformation, dt) of the commit before the last: BDF2's second level
        self._terms = None     # (dt, rho theta, deformation, 1/dt) history terms of the last dt evaluated
        self._last = None
        self._cached = None    # (state key, history objects, result) of the last evaluate
        self.n_cached = 0      # evaluations answered from it

    def evaluate(self, x, y, vx, vy, omega_journal, dt=None, omega_shell=0.0, tilt=(0.0, 0.0),
                 tilt_rate=(0.0, 0.0), *, tangent=True, fields=False, friction_tangent=False) -> EvaluationResult:
        """Solve the film for a trial state.

        Parameters
        ----------
        x, y : float
            Journal centre relative to the shell (m, block frame).
        vx, vy : float
            Journal centre velocity (m/s).
        omega_journal, omega_shell : float
            Angular speeds about +z (rad/s).
        dt : float or None
            Time since the last commit (s), > 0; None = quasi-steady.
        tilt, tilt_rate : (float, float)
            Journal tilt about the block's x and y axes (rad) and its rate (rad/s).
        tangent, fields : bool
            Compute the 4x4 stiffness/damping tangent; return the fields.
        friction_tangent : bool
            Also the friction-torque row and the spin column (``friction_stiffness``, ``friction_damping``,
            ``spin_derivative`` of :class:`EvaluationResult`; implies the force tangent, from the same adjoint).
            Not available with a dense ``Bearing.compliance`` (the fields stay None).

        Returns
        -------
        EvaluationResult
            Forces (N) and moments (N m) on the journal, friction torques, film thickness, pressures, flows and,
            when asked, the tangent (signs in the module docstring).

        Raises
        ------
        InputError
            For a non-finite state, dt <= 0, or a non-positive film thickness on smooth surfaces.
        ConvergenceError
            When the film does not converge (the exception carries the state).
        """
        state = _state_floats(x, y, vx, vy, omega_journal, omega_shell, tilt, tilt_rate, dt)
        q = np.array(state[0:4])
        qd = np.array(state[4:8])
        wj, ws = state[8], state[9]
        film = self._film
        inv_dt = 1.0 / dt if (dt is not None and self._has_history) else 0.0
        rt_hist, u_hist, inv_hist = self._history_terms(dt, inv_dt)
        # the same trial state again (a multibody solver re-evaluates states): the last answer, unless it lacks
        # what is asked now; the key holds the history and lubricant objects themselves (commit, restore and a
        # new lubricant replace them)
        key = (state, inv_dt)
        refs = (rt_hist, u_hist, film.lub_params, film.u_dense, self._has_history, film.cell_lub)
        hit = self._cached
        tangent = bool(tangent or friction_tangent)
        if (hit is not None and hit[0] == key and all(a is b for a, b in zip(hit[1], refs))
                and (hit[2].stiffness is not None or not tangent) and (hit[2].fields is not None or not fields)
                and (hit[2].spin_derivative is not None or not friction_tangent or film.Cd is not None)):
            res = _copy_result(hit[2])
            if tangent:
                res.stiffness, res.damping = res.stiffness.copy(), res.damping.copy()
            else:
                res.stiffness = res.damping = None
            _copy_friction_tangent(res, friction_tangent)
            if fields:
                res.fields = {k: v.copy() for k, v in res.fields.items()}
            else:
                res.fields = None
            self.n_cached += 1
            return res
        ctx = film.context(q, qd, wj, ws, inv_hist, rt_hist, u_hist, cavitation=self.cavitation,
                           supply_line=self.plain)
        ctx["need_jac"] = bool(tangent)    # without the tangent the converged state needs no Jacobian
        p_start, th_start = self._p, self._th
        p, th, lu, it, edge = film.solve_elastic(ctx, p_start, th_start)
        res = film.outputs(ctx, p, th, lu, it, edge, tangent=tangent, fields=fields,
                           friction_tangent=friction_tangent)
        if not _finite_result(res):   # never hand a NaN to the caller
            raise ConvergenceError("film outputs are not finite", state=film._state(ctx, p, th))
        self._p, self._th = p, th
        # what a commit takes over: the mass history rho theta, the lining deformation, the result (heat balance)
        self._last = (film.F[nodes.F_RHO] * th, film.F[nodes.F_H] - ctx["hr_rigid"], res, dt)
        if not self.thermal.constant:
            # the energy equation's heat storage stays implicit Euler over the step: its own old state
            self._snapshot = FilmSnapshot(film, ctx, p, th, res.friction_power, storage=(inv_dt, self._rt_old))
        kept = _copy_result(res)
        if tangent:
            kept.stiffness, kept.damping = res.stiffness.copy(), res.damping.copy()
        _copy_friction_tangent(kept, True)
        if fields:
            kept.fields = {k: v.copy() for k, v in res.fields.items()}
        # (the history objects after the solve: a compliance's coupling replaced film.u_dense)
        self._cached = (key, refs[:3] + (film.u_dense,) + refs[4:], kept)
        return res

    def commit(self):
        """Accept the last evaluated state as the new history (fill fraction, lining deformation, temperature)."""
        if self._last is None:
            raise InputError("FilmSolver.commit() called before any evaluate()")
        rt, u, res, dt = self._last
        self._older = (self._rt_old, self._u_old, dt) if (self._has_history and dt is not None) else None
        self._rt_old = rt.copy()
        self._u_old = u.copy()
        self._has_history = True
        self._terms = None
        self._committed = res
        self._balance = None
        if self.thermal.constant:
            return
        film = self._film
        if self._energy is not None:
            T, self._balance = self._energy.solve(film, self._snapshot, self.thermal, self.base_lubricant,
                                                  previous=self._temperature)
            self._set_temperature(T)
            return
        outflow, lub = side_outflow(film, self._snapshot), film.lub     # (the evaluated state's oil)
        self.film_temperature = self.thermal.updated_temperature(
            self.film_temperature, res.friction_power, outflow, lub, self.supply_temperature)
        film.set_lubricant(self.base_lubricant.with_temperature(self.film_temperature))
        self._balance = lumped_balance(self.thermal, self._snapshot, self.film_temperature, self.supply_temperature,
                                       outflow, lub)

    def heat_balance(self):
        """The :class:`HeatBalance` of the last committed state (W, K), from the thermal model (for the lumped
        models as documented there). InputError before the first commit."""
        if self._committed is None:
            raise InputError("FilmSolver.heat_balance() called before any commit()")
        if self._balance is None:     # Isothermal: from the committed friction power alone
            self._balance = lumped_balance(self.thermal, self._committed, self.supply_temperature,
                                           self.supply_temperature, 0.0, self._film.lub)
        return self._balance

    @property
    def temperature(self):
        """The film temperature field (n_circ, n_axial) K of the last commit (uniform for the lumped models)."""
        f = self._film
        if self._temperature is None:
            return np.full((f.nt, f.nz), float(self.film_temperature))
        return self._temperature.reshape(f.nt, f.nz).copy()

    def set_thermal(self, thermal, *, _start=False):
        """Replace the thermal model (e.g. between engine cycles, :meth:`ThermalModel.cycle_update`), keeping the
        current film state and, from one :class:`FilmEnergy` to another, the temperature field (the new solid
        temperatures act from the next commit). InputError when the lubricant cannot follow the model."""
        thermal = resolved_thermal(thermal)
        thermal.check_lubricant(self.base_lubricant)
        film = self._film
        if isinstance(thermal, FilmEnergy):
            thermal = check_film_energy(thermal, self.base_lubricant)
            keep = self._temperature is not None and not _start
            self.thermal = thermal
            self.supply_temperature = thermal.supply_temperature
            if self._energy is None:
                self._energy = EnergyField(film)
            self._energy.forget()  # the carried conductances belong to the old solid temperatures
            film.set_lubricant(self.base_lubricant)
            self._set_temperature(self._temperature if keep else np.full(film.n, self.supply_temperature))
            return
        self.thermal = thermal
        self._energy = None
        self._temperature = None
        self.supply_temperature = thermal.inlet_temperature(self.base_lubricant)
        if _start:     # the film starts with the lubricant as given (a lumped model moves it at the commits)
            self.film_temperature = self.supply_temperature
            return
        film.set_cell_properties(None)
        if thermal.constant:
            self.film_temperature = self.supply_temperature
            film.set_lubricant(self.base_lubricant)
        else:
            film.set_lubricant(self.base_lubricant.with_temperature(self.film_temperature))

    def _set_temperature(self, T):
        """Take the field T (n,) K: per-cell lubricant state, film_temperature = its maximum."""
        self._temperature = np.asarray(T, dtype=float)
        self.film_temperature = float(np.max(self._temperature))
        self._film.set_cell_properties(self.base_lubricant.cell_properties(self._temperature))

    def _history_terms(self, dt, inv_dt):
        """The history arrays and the 1/dt factor (1/s) of the accumulation terms for a step dt (s) after the
        last commit: implicit Euler ``(y - y_1) / dt``, or the variable-step BDF2
        ``(alpha / dt) (y - y*)`` with ``w = dt / dt_1``, ``alpha = (1 + 2 w) / (1 + w)`` and
        ``y* = ((1 + w) y_1 - w^2 / (1 + w) y_2) / alpha`` (Hairer, Norsett & Wanner, Solving Ordinary Differential
        Equations I, 2nd ed., Springer 1993, sec. III.5). BDF2 needs two commits; above ``BDF2_MAX_RATIO`` the
        step falls back to Euler (variable-step BDF2 is zero-stable for w < 1 + sqrt 2, ibid.). The history mass
        ``(rho theta)*`` is limited to >= 0: the balance of a cavitated cell then keeps theta >= 0 (positivity),
        as implicit Euler's does by itself."""
        older = self._older
        if (inv_dt == 0.0 or older is None or self.options.history_scheme == "euler"
                or dt / older[2] > BDF2_MAX_RATIO):
            return self._rt_old, self._u_old, inv_dt
        if self._terms is None or self._terms[0] != dt:
            w = dt / older[2]
            alpha = (1.0 + 2.0 * w) / (1.0 + w)
            c1, c2 = (1.0 + w) / alpha, w * w / ((1.0 + w) * alpha)
            # a history mass below 0 (a cell emptying fast, extrapolated) would ask for theta < 0, which the
            # projected Newton cannot reach: held at 0, so that theta stays >= 0 as with implicit Euler
            rt = np.maximum(c1 * self._rt_old - c2 * older[0], 0.0)
            # the same arrays for every trial of this dt: the evaluate cache compares them by identity
            self._terms = (dt, rt, c1 * self._u_old - c2 * older[1], alpha * inv_dt)
        return self._terms[1:]

    _HISTORY = ("_p", "_th", "_rt_old", "_u_old", "_has_history", "_older", "film_temperature", "_last",
                "_snapshot", "_balance", "_committed", "_temperature")

    def history(self) -> dict:
        """A copy of everything that defines the solver's future answers (committed history, warm start, film
        temperature); :meth:`restore` puts it back (e.g. when a multibody step is re-run from a snapshot)."""
        import copy
        h = {k: copy.deepcopy(getattr(self, k)) for k in self._HISTORY}
        h["u_dense"] = self._film.u_dense.copy()
        return h

    def restore(self, history: dict):
        """Restore a :meth:`history` snapshot; the solver's warm starts are dropped, so that what follows is the
        same whatever it evaluated before (a repeated chunk, a resumed run)."""
        import copy
        for k in self._HISTORY:
            setattr(self, k, copy.deepcopy(history[k]))
        self._film.u_dense = history["u_dense"].copy()
        self._film.forget_warm_start()
        self._cached = None
        self._terms = None
        if self._energy is not None:
            self._energy.forget()
        if self._energy is not None and self._temperature is not None:
            self._set_temperature(self._temperature)
        elif not self.thermal.constant:
            self._film.set_lubricant(self.base_lubricant.with_temperature(self.film_temperature))

    @property
    def oil_mass(self) -> float:
        """Oil mass held in the film at the last evaluation (kg), sum of rho theta h_T over the cells."""
        film = self._film
        return float(np.sum(film.F[nodes.F_RHO] * self._th * film.F[nodes.F_HT] * film.area))
