"""Main-bearing laws for the connectors of :mod:`crankehd.mbs.model` (the :class:`crankehd.mbs.laws.BearingLaw`
protocol):

- :class:`EHDBearings`: the EHD film of :mod:`crankehd.ehd` per bearing, the production coupling
  (docs/coupling.md): before every Newton residual (``SetPreNewtonResidualUserFunction``) each film is solved
  once at the current iterate; the connector's linear law is set to the film tangent (``stiffness = -dF/dq``,
  ``damping = -dF/dv``, so the C++ Jacobian sees the film) and its ``offset`` so that the linear law gives
  exactly the EHD force and moment at that iterate; a torque load on the journal carries the friction torque.
  The numerical Jacobian then never calls Python. Accepted steps are committed to the films in a post-step
  function (``FilmSolver.commit``). With ``film_processes`` >= 1 some films are solved in other processes at
  the same time (:mod:`crankehd.mbs.film_pool`).
The check laws (linear spring-dampers, the film in a user function) are in :mod:`crankehd.mbs.check_laws`.

Connector quantities (marker 0 = the shell marker of the housing, :mod:`crankehd.mbs.housing`; all in the shell
frame, the block frame on the rigid block): displacement u (journal centre minus shell centre), Tait-Bryan
rotation theta (theta_x, theta_y = journal tilt about x and y for small tilts; theta_z = the crank angle, never
used), velocity v and relative angular velocity w. The connector force f acts +f on the shell and -f on the
journal: f = force of the journal on the shell.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import ConvergenceError, InputError
from ..validate import check_positive, check_range
from ..ehd.thermal import LumpedThermalModel
from .film_pool import FilmProcess, RemoteFilm, auto_film_processes, check_film_processes, film_groups
from .friction_check import MAX_FRICTION_COEFFICIENT, check_friction_torque
from .laws import FilmBearingLaw, journal_axis_rate

TANGENT_IDX = [0, 1, 3, 4]  # connector entries of the film tangent: x, y, tilt x, tilt y


class EHDBearings(FilmBearingLaw):
    """EHD film bearings (the production coupling: see the module docstring and docs/coupling.md; tangent
    policy: :meth:`update`).

    Parameters
    ----------
    solvers : list of FilmSolver
        One per main bearing (MB1..MBn), e.g. ``crankehd.engine.film_solvers(*engine_bearings(engine))``.
    tangent_every : int
        Recompute the film tangent (the connector's stiffness/damping, used only by the Jacobian) every this
        many accepted steps, and always when the previous step needed more than ``slow_newton`` residuals.
        Forces are exact at every residual whatever the tangent's age; a tangent costs about a quarter of a film
        solve on a rigid bore (with a 198-mode bore compliance about one whole evaluate), and older tangents cost
        a few more residuals; 4 balances the two on the rigid bore (benchmarks/RESULTS.md; with the modal bore
        most tangents come from ``tangent_move``, so 8 changed little).
    tangent_move : float
        Also recompute a bearing's tangent when its journal moved by more than this many radial clearances
        (or its velocity by as much per step) since the tangent was taken, > 0.
    friction_tangent : bool
        Add the friction-torque row and the spin column to the connector tangent: the film's analytic ones
        (``evaluate(..., friction_tangent=True)``, :meth:`_analytic_friction_tangent`), or by finite differences
        where the film has none (:meth:`_friction_tangent`; 9 more film solves per tangent).
    max_friction_coefficient : float or None
        Plausibility bound of every accepted film's friction torque (:func:`friction_torque_bound`), in (0, 10];
        None: no check. An accepted step beyond it raises :class:`ConvergenceError` naming the bearing.
    film_processes : 0, 1, 2 or "auto"
        0 (default): all films in this process. 1 or 2: that many more processes solve the films of some bearings
        (:mod:`crankehd.mbs.film_pool`, split by :func:`crankehd.mbs.film_pool.film_groups`: MB2-MB4 in one of
        five, or MB2-MB3 and MB4-MB5 in two, with the default cost) at the same time as this one solves the
        others (results identical). "auto": :func:`crankehd.mbs.film_pool.auto_film_processes` (1 on a second
        core, 0 in a worker of a parallel run). It pays only on a free second core; 2 was not faster than 1 on
        a 2-core machine. Each film process adds ~0.2-0.3 GB. :attr:`quiet_wait` sums the waits for them that
        their CPU times imply on a quiet 2-core machine (a load-independent benchmark measure). Call
        :meth:`close` (or drop the object) to end them.
    film_costs : list of float or None
        Film cost per bearing for that split (relative, or measured seconds: :meth:`measured_film_costs` of an
        earlier run); None: the declared default (:func:`crankehd.mbs.film_pool.default_film_costs`).
    """

    def __init__(self, solvers, *, tangent_every=4, slow_newton=4, tangent_move=0.01, friction_tangent=False,
                 max_friction_coefficient=MAX_FRICTION_COEFFICIENT, film_processes=0, film_costs=None):
        self.max_friction_coefficient = (None if max_friction_coefficient is None else
                                         check_range("max_friction_coefficient", max_friction_coefficient, 0.0,
                                                     10.0, low_inclusive=False))
        self.solvers = list(solvers)
        self.tangent_every = int(tangent_every)
        self.slow_newton = int(slow_newton)
        self.tangent_move = check_positive("tangent_move", tangent_move)
        self.friction_tangent = bool(friction_tangent)
        self.tangent_state = [None] * len(self.solvers)
        self.tangents = 0
        self.step_time = 0.0  # s, set by the integrator (velocity changes are compared as moves per step)
        self.results = [None] * len(self.solvers)
        self.journal = [None] * len(self.solvers)
        self.t_commit = None
        self.steps = 0
        self.residuals_this_step = 0
        self.need_tangent = True
        self.calls = 0
        self.time_ehd = 0.0
        self.time_glue = 0.0
        self.quiet_wait = 0.0  # s, estimated wait for the film processes on a quiet 2-core machine
        self.film_seconds = [0.0] * len(self.solvers)  # s, time in each local film's evaluate (per residual)
        self.commit_seconds = [0.0] * len(self.solvers)  # s, time in each local film's commit (its thermal update)
        self.K = [np.zeros((6, 6)) for _ in self.solvers]
        self.last_args = [None] * len(self.solvers)
        self.reset_maps()
        self.D = [np.zeros((6, 6)) for _ in self.solvers]
        self.K_inv = [None] * len(self.solvers)  # inverse of K[TANGENT_IDX, TANGENT_IDX], set with the tangent
        self._idx = np.array(TANGENT_IDX)
        self.film_processes = check_film_processes(film_processes)
        self.film_costs = None if film_costs is None else [float(c) for c in film_costs]
        self.process = None  # the first film process (of self.processes)
        self.processes = []  # [(FilmProcess, its bearing indices)]
        self.remote = []  # indices of the bearings whose films are solved in a film process
        self.heat_log = [{} for _ in self.solvers]  # per bearing: {commit time (s): HeatBalance of that step}
        self._posted_times = []  # per film process: the commit times whose heat balances are still on the way

    def install(self, model):
        super().install(model)
        if len(self.solvers) != self.n:
            raise InputError(f"EHDBearings: {len(self.solvers)} film solvers for {self.n} main bearings")
        import exudyn as exu
        from exudyn import itemInterface as ii
        mbs = model.mbs
        self.base_k = []
        self.base_d = []
        self.force_loads, self.torque_loads = [], []
        for c, m in zip(model.bearing_connectors, model.bearing_journal_markers):
            self.base_k.append(np.array(mbs.GetObjectParameter(c, "stiffness")))
            self.base_d.append(np.array(mbs.GetObjectParameter(c, "damping")))
            self.force_loads.append(mbs.AddLoad(ii.LoadForceVector(markerNumber=m, loadVector=[0.0, 0.0, 0.0])))
            self.torque_loads.append(mbs.AddLoad(ii.LoadTorqueVector(markerNumber=m, loadVector=[0.0, 0.0, 0.0])))
        self._exu = exu
        if self.film_processes and not self.processes and len(self.solvers) > 1:
            import weakref
            for group in film_groups(len(self.solvers), self.film_processes, self.film_costs):
                process = FilmProcess({i: self.solvers[i] for i in group})
                self.processes.append((process, group))
                self._posted_times.append([])
                for i in group:
                    self.solvers[i] = RemoteFilm(process, i, self.solvers[i])
                weakref.finalize(self, process.close)
            self.process = self.processes[0][0]
            self.remote = sorted(i for _, group in self.processes for i in group)

        def pre_newton(mbs_, t, newton_it, disc_it):
            # also at Exudyn's predictor (newton_it 0): letting the connector's linear law of the previous step
            # stand in for the film there cost more film solves than it saved (benchmarks/RESULTS.md)
            self.update(t)
            return 0  # no Jacobian request (exudyn ignores the value)

        mbs.SetPreNewtonResidualUserFunction(pre_newton)

    def measured_film_costs(self):
        """Seconds each bearing's film took in the per-residual solves so far (in this process or its film
        process): the measured cost to pass as ``film_costs`` of a later run's split. Call before :meth:`close`."""
        out = list(self.film_seconds)
        for process, group in self.processes:
            remote = process.call("film_seconds", None)
            for i in group:
                out[i] = remote[i]
        return out

    def thermal_seconds(self):
        """(local, remote): seconds of the films' commits (the thermal model's update after each step) in this
        process and in the film processes. Call before :meth:`close`."""
        remote = 0.0
        for process, group in self.processes:
            seconds = process.call("commit_seconds", None)
            remote += sum(seconds[i] for i in group)
        return sum(s for i, s in enumerate(self.commit_seconds) if i not in self.remote), remote

    def close(self):
        """End the film process (if any); its films then stay unusable. Safe to call more than once."""
        for process, _ in self.processes:
            process.close()

    def update(self, t):
        """Solve every film at the current iterate and set connector tangent and loads (called per residual).

        A bearing's tangent is recomputed when :meth:`commit` asked for it (every ``tangent_every`` steps, or
        after a slow step), when its journal has moved more than ``tangent_move`` radial clearances (or its
        velocity by as much per step) since its tangent was taken, or when the step size changed: the film
        stiffness changes steeply with eccentricity and a stale tangent made Newton converge only linearly.
        """
        t0 = time.perf_counter()
        dt = None if self.t_commit is None else t - self.t_commit
        if dt is not None and dt <= 0.0:
            dt = None
        plan = []
        for i, (u, th, v, w) in enumerate(self.states()):
            rates = journal_axis_rate(th, w)
            tangent = self.need_tangent or self._moved(i, u, v, dt)
            args = (u[0], u[1], v[0], v[1], w[2], dt, 0.0, (th[0], th[1]), rates)
            plan.append((u, th, v, w, rates, tangent, args))
        try:
            ehd = self._solve_all(t, plan, dt)
        finally:
            for process, _ in self.processes:
                if process.pending:  # a local film failed: drop the answer
                    try:
                        process.collect()
                    except Exception:
                        pass
        self.need_tangent = False
        self.residuals_this_step += 1
        self.time_ehd += ehd
        self.time_glue += time.perf_counter() - t0 - ehd

    def _solve_all(self, t, plan, dt):
        """Solve every bearing's film for its ``plan`` entry and apply the results; returns the film time (s)."""
        ehd = 0.0
        cpu0 = time.process_time()
        for process, group in self.processes:  # they solve their bearings while this one solves the others
            process.submit("evaluate", [(i, plan[i][6], self._evaluate_options(plan[i][5])) for i in group])
        for i, state in enumerate(plan):
            if i in self.remote:
                continue
            s = time.perf_counter()
            res = self.solvers[i].evaluate(*state[6], **self._evaluate_options(state[5]))
            took = time.perf_counter() - s
            ehd += took
            self.film_seconds[i] += took
            ehd += self._apply(i, t, res, state, dt)
        local_cpu = time.process_time() - cpu0
        remote_cpu = []
        for process, group in self.processes:
            s = time.perf_counter()
            remote = process.collect()  # the wait counts as film time (the solves ran meanwhile)
            ehd += time.perf_counter() - s
            remote_cpu.append(process.last_cpu)
            for i, res in zip(group, remote):
                ehd += self._apply(i, t, res, plan[i], dt)
        if remote_cpu:
            # the wait a quiet 2-core machine would see: the longest of the parallel parts, at least their CPU
            # time shared on two cores (a load-independent measure for benchmarks/cycle.py)
            parallel = max(local_cpu, max(remote_cpu), (local_cpu + sum(remote_cpu)) / 2.0)
            self.quiet_wait += parallel - local_cpu
        return ehd

    def _evaluate_options(self, tangent):
        # the film's analytic friction row and spin column come from the same adjoint as its tangent
        if tangent and self.friction_tangent:
            return {"tangent": True, "friction_tangent": True}
        return {"tangent": tangent}

    def _apply(self, i, t, res, state, dt):
        """Take bearing ``i``'s film result ``res`` at ``state`` = (u, theta, v, w, rates, tangent, args): set the
        connector's tangent (if due), offset and journal loads. Returns film time spent here (s)."""
        mbs = self.model.mbs
        c = self.model.bearing_connectors[i]
        idx = self._idx
        u, th, v, w, rates, tangent, args = state
        ehd = 0.0
        self.last_args[i] = args
        self.calls += 1
        film = np.array([res.force[0], res.force[1], 0.0, res.moment[0], res.moment[1], res.friction_torque])
        if not np.isfinite(film).all():
            raise ConvergenceError(f"EHD film of MB{i + 1} returned a non-finite force or moment at t = {t:.6g} s")
        self.results[i] = res
        self.journal[i] = (u, th, v, w, rates)
        if tangent:
            self.tangents += 1
            self.tangent_state[i] = (u[:2].copy(), v[:2].copy(), dt)
            self.K[i], self.D[i] = self._tangent(i, res, w[2])
            if self.friction_tangent and getattr(res, "spin_derivative", None) is not None:
                self._analytic_friction_tangent(i, res, w[2])
            elif self.friction_tangent:  # a film without the analytic row (dense lining compliance)
                ehd += self._friction_tangent(i, args, res)  # its film solves count as EHD time
            mbs.SetObjectParameter(c, "stiffness", self.K[i])
            mbs.SetObjectParameter(c, "damping", self.D[i])
            # inverse of the radial/tilt block, kept with the tangent: the offset below needs it at every
            # residual (a solve per bearing and residual was a sizeable part of the glue)
            try:
                self.K_inv[i] = np.linalg.inv(self.K[i][np.ix_(idx, idx)])
            except np.linalg.LinAlgError:
                self.K_inv[i] = None
        qvec = np.array([u[0], u[1], u[2], th[0], th[1], 0.0])
        wvec = np.array([v[0], v[1], v[2], w[0], w[1], w[2]])
        # the connector law carries the film force and moment itself: offset chosen so that
        # -(K (q - offset) + D qd) = film in the radial and tilt directions. Carrying it as a load on the
        # journal instead left the change of the marker Jacobian under that load out of the Newton Jacobian:
        # on the flexible crank Newton then converged only linearly near firing.
        Dw = self.D[i] @ wvec
        offset = np.zeros(6)
        if self.K_inv[i] is not None:  # singular tangent: all of the film as a load (below)
            offset[idx] = qvec[idx] + self.K_inv[i] @ (film[idx] + Dw[idx])
        mbs.SetObjectParameter(c, "offset", offset)
        f_conn = -(self.K[i] @ (qvec - offset) + Dw)
        base = -(self.base_k[i] @ qvec + self.base_d[i] @ wvec)  # thrust part stays in the connector
        extra = film + base - f_conn  # the friction torque (and round-off)
        mbs.SetLoadParameter(self.force_loads[i], "loadVector", extra[:3].tolist())
        mbs.SetLoadParameter(self.torque_loads[i], "loadVector", extra[3:].tolist())
        return ehd

    def _analytic_friction_tangent(self, i, res, spin):
        """Friction-torque row and spin column of the connector law (row/column 5) from the film's own
        derivatives (``EvaluationResult.friction_stiffness``, ``friction_damping``, ``spin_derivative``): the
        same entries as :meth:`_friction_tangent`, without its 9 extra film solves."""
        K, D = self.K[i], self.D[i]
        spin_d = np.asarray(res.spin_derivative, dtype=float)
        D[5, 5] = -spin_d[4]
        D[TANGENT_IDX, 5] = -spin_d[:4]
        K[5, TANGENT_IDX] = -np.asarray(res.friction_stiffness, dtype=float)
        D[5, TANGENT_IDX] = -np.asarray(res.friction_damping, dtype=float)
        K[5, 3] += spin * D[5, 4]  # the tilts also act through the axis rates (see _tangent)
        K[5, 4] -= spin * D[5, 3]

    def _friction_tangent(self, i, args, res):
        """Derivatives of the friction torque (row 5 of the connector law) and of the film force and moment with
        respect to the journal spin, by forward differences (9 more film solves; the film tangent has neither).

        On the flexible crank the friction torque couples the film to the torsional vibration (the journal
        spin varies by tens of rad/s near firing); without a friction row Newton converged slowly there when the
        film's friction ran away. The reference of :meth:`_analytic_friction_tangent` (tested).
        Returns the time spent in the film solver (s)."""
        solver = self.solvers[i]
        start = time.perf_counter()
        base = np.r_[res.force, res.moment, res.friction_torque]
        u0, u1, v0, v1, W, dt, ws, tilt, rates = args
        c = solver.bearing.radial_clearance

        def diff(a2, h):
            r2 = solver.evaluate(*a2, tangent=False)
            self.calls += 1
            return (np.r_[r2.force, r2.moment, r2.friction_torque] - base) / h

        hs = 1e-4 * max(abs(W), 1.0)
        d = diff((u0, u1, v0, v1, W + hs, dt, ws, tilt, rates), hs)
        self.D[i][5, 5] = -d[4]
        self.D[i][TANGENT_IDX, 5] = -d[:4]
        hq, ht, hv, hr = 1e-4 * c, 1e-7, 1e-5, 1e-4
        cols = [(0, (u0 + hq, u1, v0, v1, W, dt, ws, tilt, rates), hq, self.K),
                (1, (u0, u1 + hq, v0, v1, W, dt, ws, tilt, rates), hq, self.K),
                (3, (u0, u1, v0, v1, W, dt, ws, (tilt[0] + ht, tilt[1]), rates), ht, self.K),
                (4, (u0, u1, v0, v1, W, dt, ws, (tilt[0], tilt[1] + ht), rates), ht, self.K),
                (0, (u0, u1, v0 + hv, v1, W, dt, ws, tilt, rates), hv, self.D),
                (1, (u0, u1, v0, v1 + hv, W, dt, ws, tilt, rates), hv, self.D),
                (3, (u0, u1, v0, v1, W, dt, ws, tilt, (rates[0] + hr, rates[1])), hr, self.D),
                (4, (u0, u1, v0, v1, W, dt, ws, tilt, (rates[0], rates[1] + hr)), hr, self.D)]
        for col, a2, h, M in cols:
            M[i][5, col] = -diff(a2, h)[4]
        self.K[i][5, 3] += W * self.D[i][5, 4]  # the tilts also act through the axis rates
        self.K[i][5, 4] -= W * self.D[i][5, 3]
        solver.evaluate(*args, tangent=False)  # warm start back at this iterate
        return time.perf_counter() - start

    def _moved(self, i, u, v, dt):
        """True when journal ``i`` left the neighbourhood of its last tangent (see :meth:`update`), or the time
        since the last commit changed (the film's history terms scale with 1/dt; a quasi-steady
        tangent, dt = None, used on the first step with history made Newton converge only linearly)."""
        state = self.tangent_state[i]
        if state is None or (state[2] is None) != (dt is None):
            return True
        if dt is not None and abs(dt - state[2]) > 1e-9 * dt:
            return True
        c = self.solvers[i].bearing.radial_clearance
        limit = self.tangent_move * c
        dq = math.hypot(u[0] - state[0][0], u[1] - state[0][1])
        dv = math.hypot(v[0] - state[1][0], v[1] - state[1][1]) * self.step_time
        return dq > limit or dv > limit

    def _tangent(self, i, res, spin):
        """Connector stiffness and damping (6x6) from the film tangent (and the thrust entries of the model).

        Film force on the journal F(q, qd); connector force on the journal is -f = -(K u + D v), so
        K = -dF/dq, D = -dF/dqd. The film sees the tilt rates of the journal axis, which for a journal spinning
        at W are r0 = w_x - W t1, r1 = w_y + W t0 (:func:`journal_axis_rate`, small tilts): the tilts also enter
        through the rates, dF/dt0 += W dF/dr1 and dF/dt1 -= W dF/dr0.
        """
        K = self.base_k[i].copy()
        D = self.base_d[i].copy()
        idx = [0, 1, 3, 4]
        stiff = np.array(res.stiffness, dtype=float)
        damp = np.asarray(res.damping, dtype=float)
        stiff[:, 2] += spin * damp[:, 3]
        stiff[:, 3] -= spin * damp[:, 2]
        K[np.ix_(idx, idx)] = -stiff
        D[np.ix_(idx, idx)] = -damp
        return K, D

    def snapshot(self):
        """The committed film histories (``FilmSolver.history()``) and the coupling state, to repeat a chunk:
        also the connector parameters and journal loads that Exudyn holds (they are those of the chunk's start
        state, the last converged iterate)."""
        import copy
        films = [s.history() for s in self.solvers]
        mbs = self.model.mbs
        items = [(np.array(mbs.GetObjectParameter(c, "stiffness")), np.array(mbs.GetObjectParameter(c, "damping")),
                  np.array(mbs.GetObjectParameter(c, "offset")),
                  np.array(mbs.GetLoadParameter(fl, "loadVector")), np.array(mbs.GetLoadParameter(tl, "loadVector")))
                 for c, fl, tl in zip(self.model.bearing_connectors, self.force_loads, self.torque_loads)]
        # K_inv belongs to K: the offsets make the connector force equal the film force only with both together
        coupling = copy.deepcopy((self.t_commit, self.K, self.K_inv, self.D, self.results, self.journal,
                                  self.last_args, self.tangent_state))
        return films, coupling, items

    def restore(self, snap):
        """Return to a :meth:`snapshot`: films, coupling state, and Exudyn's connector parameters and loads.

        Re-solving the films at the restored state instead (quasi-steadily, no time since the commit) failed at
        high squeeze rates and made every retry of a failed chunk fail."""
        import copy
        films, coupling, items = snap
        self._drain_heat()
        for s, state in zip(self.solvers, films):
            s.restore(state)
        (self.t_commit, self.K, self.K_inv, self.D, self.results, self.journal, self.last_args,
         self.tangent_state) = copy.deepcopy(coupling)
        for log in self.heat_log:  # the steps after the snapshot are taken again
            for t in [t for t in log if self.t_commit is None or t > self.t_commit]:
                del log[t]
        mbs = self.model.mbs
        for (k, d, off, f, m), c, fl, tl in zip(items, self.model.bearing_connectors, self.force_loads,
                                               self.torque_loads):
            mbs.SetObjectParameter(c, "stiffness", k)
            mbs.SetObjectParameter(c, "damping", d)
            mbs.SetObjectParameter(c, "offset", off)
            mbs.SetLoadParameter(fl, "loadVector", f.tolist())
            mbs.SetLoadParameter(tl, "loadVector", m.tolist())
        self.need_tangent = True
        self.residuals_this_step = 0

    def _drain_heat(self):
        """Move the heat balances the film processes answered to their commits into :attr:`heat_log` (waiting
        for those still on the way)."""
        for (process, group), times in zip(self.processes, self._posted_times):
            if process.pending:
                process.collect()
            answers = process.take_posted()
            for t, balances in zip(times, answers):
                for i, balance in zip(group, balances):
                    self.heat_log[i][t] = balance
            del times[:len(answers)]

    def heat_balances_at(self, t):
        """The heat balance of each bearing's film at the step committed at ``t`` (s) (None where not kept)."""
        self._drain_heat()
        out = [log.get(t) for log in self.heat_log]
        return None if all(b is None for b in out) else out

    def thermal_cycle_update(self, t_start, t_end):
        """Each film's solid temperatures for the next cycle from its steps in (t_start, t_end] (s): the
        step durations are the times between commits (the first from ``t_start``), the thermal model's
        ``cycle_update`` gives the next model, set by ``set_thermal`` (in the film process too). The steps'
        balances up to ``t_end`` are then forgotten. Returns ``{bearing: {"before": {...}, "after": {...}}}``
        with the models' solid temperatures (K)."""
        self._drain_heat()
        out = {}
        for i, (s, log) in enumerate(zip(self.solvers, self.heat_log)):
            times = sorted(t for t in log if t_start < t <= t_end)
            old = s.thermal
            new = old
            if times:
                durations = np.diff(np.r_[t_start, times])
                new = old.cycle_update([log[t] for t in times], list(durations))
                if new is not old:
                    s.set_thermal(new)
            out[i + 1] = {"before": old.solid_temperatures(), "after": new.solid_temperatures()}
            for t in [t for t in log if t <= t_end]:
                del log[t]
        return out

    def reset_maps(self):
        """Forget the kept pressure maps (start of a cycle)."""
        self._maps = {}
        self._deformation_maps = {}
        self._map_peaks = {}
        self._map_pending = {}
        self._load_peaks = {}
        self._load_pending = {}

    @property
    def maps(self):
        """``{bearing: [t, p, cell angles, cell z, peak pressure]}``: the film pressure map (Pa, per cell) of each
        bearing at its highest peak film pressure since :meth:`reset_maps`.

        :meth:`commit` only keeps the state of a new peak (the film history and the arguments of the step); the
        map is solved here, when asked for (once per bearing and cycle instead of at every new peak, which cost
        hundreds of extra film solves per cycle). The solver's own history is put back afterwards."""
        for b, (t, args, state) in sorted(self._map_pending.items()):
            s = self.solvers[b - 1]
            live = s.history()
            s.restore(state)
            try:
                full = s.evaluate(*args, tangent=False, fields=True)
            finally:
                s.restore(live)
            bearing = s.bearing
            self._maps[b] = [t, full.fields["p"].copy(), bearing.cell_angles(), bearing.cell_z(),
                             full.max_pressure]
            self._deformation_maps[b] = (t, full.fields["deformation"].copy(), bearing.cell_angles(),
                                         bearing.cell_z())
        self._map_pending.clear()
        return self._maps

    @property
    def deformation_maps(self):
        """``{bearing: (t, u (n_circ, n_axial) m, cell angles, cell z)}``: the bore surface's radial displacement
        (lining and housing compliance, positive opening the film) in the state of :attr:`maps`."""
        self.maps  # solves the pending states
        return dict(self._deformation_maps)

    def temperature_maps(self):
        """``{bearing: (t, T (n_circ, n_axial) K, cell angles, cell z)}``: the film temperature field of each
        bearing at its peak load since :meth:`reset_maps`, solved when asked for as :attr:`maps` does (the state
        before that step's commit is solved and committed again, the field read, the live history put back);
        none for the lumped thermal models (one temperature per film)."""
        out = {}
        for b, (t, args, state) in sorted(self._load_pending.items()):
            s = self.solvers[b - 1]
            live = s.history()
            s.restore(state)
            try:
                s.evaluate(*args, tangent=False)
                s.commit()
                field = s.temperature
            finally:
                s.restore(live)
            out[b] = (t, field, s.bearing.cell_angles(), s.bearing.cell_z())
        return out

    def commit(self, t):
        """Accept the last evaluated film states (call after every accepted step).

        Where a bearing's peak film pressure (or its load) is the highest since :meth:`reset_maps`, the state of
        the film before its commit and the step's arguments are kept: :attr:`maps` (:meth:`temperature_maps`)
        solves that state again with the fields (warm-started, the same solution) when the map is asked for.
        """
        for i, s in enumerate(self.solvers):
            res = self.results[i]
            if res is not None and self.max_friction_coefficient is not None:
                check_friction_torque(f"MB{i + 1} at t = {t:.6g} s", s.bearing, res, self.max_friction_coefficient)
            if res is not None:
                best = self._map_peaks.get(i + 1)
                load = math.hypot(res.force[0], res.force[1])
                peak_p = best is None or res.max_pressure > best
                # the temperature map's state: only films with a temperature field (not the lumped models)
                peak_load = (load > self._load_peaks.get(i + 1, -1.0)
                             and not isinstance(s.thermal, LumpedThermalModel))
                state = (t, self.last_args[i], s.history()) if (peak_p or peak_load) else None
                if peak_p:
                    self._map_peaks[i + 1] = res.max_pressure
                    self._map_pending[i + 1] = state
                if peak_load:
                    self._load_peaks[i + 1] = load
                    self._load_pending[i + 1] = state
            if i not in self.remote:
                start = time.perf_counter()
                s.commit()
                self.commit_seconds[i] += time.perf_counter() - start
                self.heat_log[i][t] = s.heat_balance()
        for (process, group), times in zip(self.processes, self._posted_times):
            process.post("commit", group)  # answered with the group's heat balances (read by _drain_heat)
            times.append(t)
        self.t_commit = t
        self.steps += 1
        if self.steps % max(self.tangent_every, 1) == 0 or self.residuals_this_step > self.slow_newton:
            self.need_tangent = True
        self.residuals_this_step = 0

    def accepted_states(self):
        """The states of the last Newton residual, which is the accepted one (Exudyn stops Newton on a residual
        below tolerance and accepts that iterate; the films committed are those of the same residual), so the
        post-step recording reads no connector again (4 Exudyn outputs per bearing and step). Equality with
        :meth:`states` is tested."""
        if any(j is None for j in self.journal):
            return self.states()
        return [(u, th, v, w) for (u, th, v, w, _) in self.journal]

    def bearing_forces(self):
        """(n, 6): force and moment of each journal on its shell (N, N m), block frame, incl. the thrust part."""
        rows = []
        for i, res in enumerate(self.results):
            u, th, v, w, _ = self.journal[i]
            qvec = np.array([u[0], u[1], u[2], th[0], th[1], 0.0])
            wvec = np.array([v[0], v[1], v[2], w[0], w[1], w[2]])
            thrust = self.base_k[i] @ qvec + self.base_d[i] @ wvec
            rows.append(self.journal_load(res, thrust[2]))
        return np.array(rows)
