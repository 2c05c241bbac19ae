"""Time integration of the crank-train model: stepping in crank-angle chunks with step control, recording.

The model is integrated by Exudyn's generalized-alpha solver (``MainSolverImplicitSecondOrder``) in chunks of
``chunk_deg`` crank angle; each chunk's step is ``step_deg`` (deg of crank angle, converted with the drive speed),
halved (down to ``min_step_deg``) when the previous chunk's thinnest film was thin: below 4 composite roughnesses
(where Greenwood-Tripp asperity contact starts), or below ``thin_film_ratio`` times the
radial clearance when that is given (with ``halvings`` = N > 1 halved again below each of half, a quarter ... of that
film, N times at most); or when a chunk fails to converge (the chunk is then repeated from its start state with
the smaller step). After every accepted step a post-step function commits the films and records one
sample. The bearing law is driven through the :class:`crankehd.mbs.laws.BearingLaw` protocol (call sequence:
docs/coupling.md).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError, InputError
from ..validate import check_range
from .balances import flexible_energy, mechanical_energy

# Newton residual tolerance (N, N m; L2 norm over all equations): 1e-4 of the 1e5 N firing load (study: Integrator)
NEWTON_ABS_TOLERANCE = 10.0


@dataclass
class Sample:
    """One recorded step. Angles rad, forces N (journal on shell, block frame), powers W."""
    t: float
    crank_angle: float          # actual crank angle of the crankshaft (rad, unwrapped)
    omega: float                # crank speed (rad/s)
    bearing: np.ndarray         # (n, 6) force and moment of journal on shell (N, N m), z-torque = -friction
    journal: np.ndarray         # (n, 4) x, y, tilt_x, tilt_y
    journal_rate: np.ndarray    # (n, 5) vx, vy, vz, tilt rates x, y
    drive_torque: float         # torque of the drive on the flywheel (on the crankshaft without one) (N m)
    gas_force: np.ndarray       # (cylinders,) N, pushing the pistons down
    piston_velocity: np.ndarray  # (cylinders,) m/s (+y)
    bearing_power: np.ndarray   # (n,) power dissipated in each bearing (W) = -(load on journal . journal rate)
    mechanical_energy: float = float("nan")  # kinetic + gravitational (+ strain) energy of all bodies (J),
                                             # the housing's included
    structural_power: float = 0.0  # power dissipated by the flexible crankshaft's structural damping (W)
    housing_power: float = 0.0  # power dissipated in the housing (W; a flexible block's damping and mounts)
    housing_load_power: float = 0.0  # power of the external loads on the housing (W; the gas forces on the heads)
    evaluations: list | None = None
    crank_cg_acceleration: np.ndarray | None = None  # (3,) acceleration of the crankshaft's cg (m/s^2, block frame)
    rod_piston_inertia: np.ndarray | None = None  # (3,) sum of m a of the rods and pistons (N, block frame)
    attached_inertia: np.ndarray | None = None  # (3,) sum of m a of the flywheel and pulley (N, block frame)
    guide_force: np.ndarray | None = None  # (3,) sum of the pistons' guide reactions on the pistons (N, block frame)
    drive_speed: float | None = None  # speed of the driven node (flywheel, or crank) (rad/s); None: that of the crank


class Integrator:
    """Steps a :class:`crankehd.mbs.model.CrankTrain` with a bearing law and records :class:`Sample` objects.

    Newton stops when the residual (N, N m: L2 norm over all equations) falls below ``newton_abs_tolerance``
    (default :data:`NEWTON_ABS_TOLERANCE` = 10 N, 1e-4 of the firing load) or by ``newton_tolerance`` relative
    to the step's first residual (default 1e-10, so that the absolute tolerance decides: the first residual is
    that of Exudyn's predictor, of the order of the firing load). 10 N costs close to the least film solves per
    step (predictor + one update) and changes the results far below their step convergence (tolerance study in
    benchmarks/RESULTS.md).
    ``jacobian_every_step``: a Jacobian at every step (default); keeping it across steps while it contracts
    (Exudyn's modified Newton) took nearly twice the film solves per step, which costs more than the Jacobian it
    saves. ``jacobian_contractivity``: Exudyn's modified Newton refreshes its Jacobian when an iteration reduces
    the residual by less than this factor.
    ``linear_solver``: Exudyn's ``LinearSolverType`` name; "EigenDense" (default) factorises the ~160 coupled
    equations of the flexible crank train several times faster than "EXUdense".
    """

    def __init__(self, model, law, *, step_deg=0.5, min_step_deg=0.0625, chunk_deg=10.0, thin_film_ratio=None,
                 halvings=1,
                 spectral_radius=0.9, newton_tolerance=1e-10, newton_abs_tolerance=None, jacobian_contractivity=0.5,
                 jacobian_every_step=True, linear_solver="EigenDense", record_fields=False, progress=None):
        import exudyn as exu
        self.exu = exu
        self.model = model
        self.law = law
        self.step_deg = check_range("step_deg", step_deg, 1e-3, 5.0, unit="deg")
        self.min_step_deg = check_range("min_step_deg", min_step_deg, 1e-4, self.step_deg, unit="deg")
        self.chunk_deg = check_range("chunk_deg", chunk_deg, self.step_deg, 720.0, unit="deg")
        self.thin_film_ratio = (None if thin_film_ratio is None
                                else check_range("thin_film_ratio", thin_film_ratio, 0.0, 1.0))
        # the step halves once per threshold the last chunk's thinnest film fell below: the thin-film
        # threshold, then half of it, a quarter ... (``halvings`` thresholds; 1: halved below it only)
        self.halvings = int(check_range("halvings", halvings, 1, 6))
        self.samples: list[Sample] = []
        self.on_sample = None  # called with every new Sample
        self.stop_requested = False  # set by a SIGINT handler (see crankehd.mbs.cycle.run_cycles)
        self.progress = progress
        self.record_fields = record_fields
        self.time_exudyn = 0.0
        self.jacobians = 0  # Newton Jacobians Exudyn computed so far
        self.steps_accepted = 0  # accepted time steps so far (the steps of a repeated chunk not counted)
        self.last_min_film = math.inf
        law.install(model)
        mbs = model.mbs
        mbs.SetPostStepUserFunction(self._post_step)
        mbs.Assemble()
        # the law (films) at the initial state before the initial accelerations are computed: without it the
        # journals start in free fall through their films and the first film solve sees a large squeeze velocity
        law.update(0.0)
        s = exu.SimulationSettings()
        ti = s.timeIntegration
        ti.verboseMode = 0
        ti.generalizedAlpha.spectralRadius = spectral_radius
        ti.generalizedAlpha.computeInitialAccelerations = True
        ti.newton.relativeTolerance = check_range("newton_tolerance", newton_tolerance, 0.0, 1.0,
                                                  low_inclusive=False)
        ti.newton.absoluteTolerance = (NEWTON_ABS_TOLERANCE if newton_abs_tolerance is None else
                                       check_range("newton_abs_tolerance", newton_abs_tolerance, 0.0, 1e4,
                                                   low_inclusive=False, unit="N"))
        ti.newton.modifiedNewtonContractivity = jacobian_contractivity
        ti.newton.useModifiedNewton = True
        ti.newton.modifiedNewtonJacUpdatePerStep = bool(jacobian_every_step)
        ti.newton.maxIterations = 25
        if model.flexible is not None:
            # super-element markers have no Jacobian derivative: with it requested, Exudyn differentiates every
            # bearing connector numerically over all the coordinates it touches (slow); without it the connector
            # Jacobian is analytic (J^T K J, the derivative of J^T f left out)
            ti.newton.numericalDifferentiation.jacobianConnectorDerivative = False
        ti.adaptiveStep = False
        s.solution.file.write = False
        s.solution.file.writeInitialValues = False
        s.show.computationTime = False
        s.show.statistics = False
        if linear_solver not in ("EXUdense", "EigenDense", "EigenSparse"):
            raise InputError(f"linear_solver = {linear_solver!r}: allowed 'EXUdense', 'EigenDense', 'EigenSparse'")
        s.linearSolver.solverType = getattr(exu.LinearSolverType, linear_solver)
        self.settings = s
        self.solver = exu.MainSolverImplicitSecondOrder()
        self.t = 0.0
        self._first = True
        self.accelerations_known = False
        self.chunks_repeated = 0

    # ------------------------------------------------------------------------------------------------ recording
    def _post_step(self, mbs, t):
        if self.samples and t <= self.samples[-1].t + 1e-15:
            return True  # exudyn also calls it when a chunk is initialised: not a new step
        if not self.samples and t <= 0.0:
            return True
        self.law.commit(t)
        sample = self._sample(t)
        self.samples.append(sample)
        if self.on_sample is not None:
            self.on_sample(sample)
        return True

    def _sample(self, t) -> Sample:
        exu, m = self.exu, self.model
        mbs = m.mbs
        q = mbs.GetNodeOutput(m.crank_node, exu.OutputVariableType.Coordinates)
        qd = mbs.GetNodeOutput(m.crank_node, exu.OutputVariableType.Coordinates_t)
        theta, omega = float(q[5]) + m.angle_reference, float(qd[5])
        drive, drive_speed = self._drive(t)
        forces = self.law.bearing_forces()
        journal, rates, power = [], [], []
        from .laws import journal_axis_rate
        for i, (u, th, v, w) in enumerate(self.law.accepted_states()):
            tr = journal_axis_rate(th, w)
            journal.append([u[0], u[1], th[0], th[1]])
            rates.append([v[0], v[1], v[2], tr[0], tr[1]])
            f = forces[i]
            # load on the journal is -f; power into the journal: -(f . rates) incl. spin; dissipated = -that
            power.append(f[0] * v[0] + f[1] * v[1] + f[2] * v[2] + f[3] * tr[0] + f[4] * tr[1] + f[5] * w[2])
        gas = np.array([m.gas_force(j + 1, m.crank_angle(t)) for j in range(len(m.piston_nodes))])
        vp = np.array([mbs.GetNodeOutput(n, exu.OutputVariableType.Velocity)[1] for n in m.piston_nodes])
        evaluations = self.law.film_results()
        kinetic, other, housing_power, housing_load_power = m.housing.energy(mbs)
        if m.flexible is not None:  # its energy holds the kinetic energy of every body: the housing's too
            energy, structural = flexible_energy(m, self.solver)
            energy += other
        else:
            energy, structural = mechanical_energy(m) + kinetic + other, 0.0
        return Sample(t=t, crank_angle=theta, omega=omega, bearing=forces, journal=np.array(journal),
                      journal_rate=np.array(rates), drive_torque=drive, gas_force=gas, piston_velocity=vp,
                      bearing_power=np.array(power), evaluations=evaluations, drive_speed=drive_speed,
                      mechanical_energy=energy, structural_power=structural, housing_power=housing_power,
                      housing_load_power=housing_load_power,
                      crank_cg_acceleration=self._crank_cg_acceleration(),
                      rod_piston_inertia=self._rod_piston_inertia(), guide_force=self._guide_force(),
                      attached_inertia=self._attached_inertia())

    def _drive(self, t):
        """(torque N m on the driven node, its speed rad/s): the drive's spring-damper law at the flywheel (the
        crank when there is none)."""
        exu, m = self.exu, self.model
        node, reference = ((m.crank_node, m.angle_reference) if m.drive_node is None
                           else (m.drive_node, m.drive_angle_reference))
        q = m.mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates)
        qd = m.mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates_t)
        angle, speed = float(q[5]) + reference, float(qd[5])
        return -(m.drive_stiffness * (angle - m.crank_angle(t)) + m.drive_damping * (speed - m.omega)), speed

    def _rod_piston_inertia(self):
        """Sum of m a_cg of the rods and pistons (N; their nodes sit at their centres of gravity)."""
        m, acc = self.model, self.exu.OutputVariableType.Acceleration
        eng = m.engine
        total = np.zeros(3)
        for nodes, mass in ((m.rod_nodes, eng.conrod.mass), (m.piston_nodes, eng.piston_mass)):
            for n in nodes:
                total += mass * np.asarray(m.mbs.GetNodeOutput(n, acc), dtype=float)
        return total

    def _attached_inertia(self):
        """Sum of m a_cg of the bodies bolted to the crank, flywheel and pulley (N; nodes at their cg)."""
        m, acc = self.model, self.exu.OutputVariableType.Acceleration
        total = np.zeros(3)
        for a in m.attached.values():
            total += a.mass * np.asarray(m.mbs.GetNodeOutput(a.node, acc), dtype=float)
        return total

    def _guide_force(self):
        """Sum of the guides' reaction forces on the pistons (N, block frame: the guides' frames are global).
        Exudyn's ForceLocal of the joint (ground marker first) is the force on the ground side, so minus it
        (checked: with it the whole system's momentum balance closes to round-off)."""
        m, var = self.model, self.exu.OutputVariableType.ForceLocal
        total = np.zeros(3)
        for g in m.piston_guides:
            total -= np.asarray(m.mbs.GetObjectOutput(g, var), dtype=float)
        return total

    def _crank_cg_acceleration(self):
        """a_cg = a + alpha x r + w x (w x r) of the crank node's rigid motion, r = R cg (m/s^2, block frame)."""
        exu, m = self.exu, self.model
        out = lambda var: np.asarray(m.mbs.GetNodeOutput(m.crank_node, var), dtype=float)
        ovt = exu.OutputVariableType
        r = out(ovt.RotationMatrix).reshape(3, 3) @ m.crank_mass_and_cg()[1]
        w = out(ovt.AngularVelocity)
        return out(ovt.Acceleration) + np.cross(out(ovt.AngularAcceleration), r) + np.cross(w, np.cross(w, r))

    # -------------------------------------------------------------------------------------------------- stepping
    def _state(self):
        return self.model.mbs.systemData.GetSystemState()

    def _set_initial(self, state, accelerations):
        exu, mbs = self.exu, self.model.mbs
        mbs.systemData.SetSystemState(systemStateList=state, configuration=exu.ConfigurationType.Initial)
        mbs.systemData.SetODE2Coordinates_tt(coordinates=accelerations, configuration=exu.ConfigurationType.Initial)

    def advance(self, angle_deg, step_deg=None):
        """Integrate over ``angle_deg`` of crank angle (deg) in chunks with step control; ``step_deg`` (deg, in
        [step_deg, chunk_deg]) replaces the integrator's step for this call (warm-up cycles)."""
        base = self.step_deg if step_deg is None else check_range("step_deg", step_deg, self.step_deg,
                                                                  self.chunk_deg, unit="deg")
        end_t = self.t + math.radians(angle_deg) / self.model.omega
        while self.t < end_t - 1e-12:
            chunk_t = min(math.radians(self.chunk_deg) / self.model.omega, end_t - self.t)
            step = max(base / 2.0 ** self._halvings_due(), self.min_step_deg)
            self._chunk(chunk_t, step)
            if self.progress is not None:
                self.progress(self)
            if self.stop_requested:
                # Ctrl-C arrived during the chunk (inside Exudyn it cannot be raised safely): stop here
                raise KeyboardInterrupt

    def restart(self):
        """Continue from the current state as from a checkpoint: the next chunk initialises Exudyn's solver
        afresh (with the current consistent accelerations)."""
        mbs = self.model.mbs
        self._set_initial(self._state(), mbs.systemData.GetODE2Coordinates_tt())
        self.accelerations_known = True
        self._first = True

    def _clearance(self):
        return self.model.engine.main_bearings.radial_clearance

    def _halvings_due(self) -> int:
        """How often the next chunk's step is halved: once per threshold (thin film, half of it, ...,
        ``halvings`` of them) that the last chunk's thinnest film fell below."""
        thin, due = self._thin_film(), 0
        while due < self.halvings and self.last_min_film < thin:
            due, thin = due + 1, thin / 2.0
        return due

    def _thin_film(self):
        """Film thickness (m) below which the step is halved: 4 composite roughnesses (where asperity contact
        starts), or ``thin_film_ratio`` x the radial clearance. Full-film stretches need no finer step; near
        contact the halved step keeps the thinnest film and the asperity pressure converged where no halving
        (or halving only below 3 sigma, or 5 deg chunks) moved them by 1-7 % at some speed (step study in
        benchmarks/RESULTS.md, made with the films' Euler history; with BDF2, at 1600 rpm fired, no halving
        stays within 0.3 %)."""
        if self.thin_film_ratio is not None:
            return self.thin_film_ratio * self._clearance()
        return 4.0 * self.model.engine.main_bearings.composite_roughness

    def _chunk(self, duration, step_deg):
        exu, mbs = self.exu, self.model.mbs
        start_state = self._state()
        start_acc = mbs.systemData.GetODE2Coordinates_tt()
        start_samples = len(self.samples)
        snapshot = self.law.snapshot()
        while True:
            h = math.radians(step_deg) / self.model.omega
            self.law.set_step_time(h)
            n = max(1, int(round(duration / h)))
            ti = self.settings.timeIntegration
            ti.startTime = self.t
            ti.endTime = self.t + duration
            ti.numberOfSteps = n
            t0 = time.perf_counter()
            ok = True
            try:
                if self._first:
                    # the accelerations of a repeated chunk are the stored consistent ones, except at the very
                    # start: there they must be computed again (zeros made every retry of a failed first chunk
                    # fail)
                    ti.generalizedAlpha.computeInitialAccelerations = not self.accelerations_known
                    self.solver.InitializeSolver(mbs, self.settings)
                    self._first = False
                else:
                    ti.generalizedAlpha.computeInitialAccelerations = False
                    self.solver.InitializeSolverInitialConditions(mbs, self.settings)
                jacobians = self.solver.it.newtonJacobiCount
                try:
                    ok = bool(self.solver.SolveSteps(mbs, self.settings))
                finally:
                    after = self.solver.it.newtonJacobiCount
                    self.jacobians += after - jacobians if after >= jacobians else after
            except (RuntimeError, ValueError) as exc:  # exudyn raises on Newton failure; EHD on a bad state
                ok = False
                err = exc
            self.time_exudyn += time.perf_counter() - t0
            if ok:
                break
            if step_deg / 2.0 < self.min_step_deg:
                raise ConvergenceError(f"time integration did not converge at t = {self.t:.6g} s (crank angle "
                                       f"{math.degrees(self.model.crank_angle(self.t)):.2f} deg) even with a "
                                       f"{step_deg:g} deg step ({err if 'err' in locals() else 'Newton failed'})")
            step_deg /= 2.0
            self.chunks_repeated += 1
            del self.samples[start_samples:]
            self._set_initial(start_state, start_acc)
            self._first = True
            if snapshot is not None:
                self.law.restore(snapshot)
        self.t += duration
        self.steps_accepted += len(self.samples) - start_samples
        self.accelerations_known = True
        state = self._state()
        self._set_initial(state, mbs.systemData.GetODE2Coordinates_tt())
        evals = [s.evaluations for s in self.samples[start_samples:] if s.evaluations]
        if evals:
            self.last_min_film = min(e.min_film_thickness for ev in evals for e in ev)

