"""Main-bearing laws for the connectors of :mod:`crankehd.mbs.model`.

Two laws share one interface (``install(model)``, ``journal_states(t)``, ``bearing_forces()``, ``commit(t)``):

- :class:`LinearBearings`: a linear spring-damper per bearing (radial, tilt), in the connector's own C++ law.
  It checks the model (force balance against the rigid-crank loads) and is the explicit-integrator reference.
- :class:`EHDBearings`: the EHD film of :mod:`crankehd.ehd` per bearing, coupled by design B of
  ``shared/exudyn-notes.md``: before every Newton residual (``SetPreNewtonResidualUserFunction``) each film is
  solved once at the current iterate; the connector's linear law is set to the film tangent
  (``stiffness = -dF/dq``, ``damping = -dF/dv``, so the C++ Jacobian sees the film) and its ``offset`` so
  that the linear law gives exactly the EHD force and moment at that iterate; a torque load on the journal
  carries the friction torque. The numerical Jacobian then never calls Python. Accepted steps are committed to
  the films in a post-step function (``FilmSolver.commit``). With ``film_processes=1`` the films of MB2 and MB4
  are solved in a second process (:class:`FilmProcess`) at the same time as the others.

Connector quantities (marker 0 = shell on ground, so all are in the block frame): displacement u (journal centre
minus shell centre), Tait-Bryan rotation theta (theta_x, theta_y = journal tilt about x and y for small tilts;
theta_z = the crank angle, never used), velocity v and relative angular velocity w. The connector force f acts
+f on the shell and -f on the journal: f = force of the journal on the shell.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import ConvergenceError, InputError
from ..validate import check_positive, check_range

# Plausibility bound of a film's friction torque (see friction_torque_bound): traction coefficients of oils under
# limiting shear are 0.03-0.1 (Bair & Winer 1979) and boundary friction of lubricated steel/AlSn 0.05-0.15, so a
# torque above 0.5 x radius x load (plus 1 MPa of shear over the whole film) is unphysical, not a hard case
MAX_FRICTION_COEFFICIENT = 0.5
FRICTION_SHEAR_ALLOWANCE = 1.0e6  # Pa

RADIAL = (0, 1)
TILT = (3, 4)
TANGENT_IDX = [0, 1, 3, 4]  # connector entries of the film tangent: x, y, tilt x, tilt y


def journal_axis_rate(rotation, angular_velocity):
    """Tilt rates (rad/s) of the journal axis from the connector's Tait-Bryan angles and angular velocity.

    The axis a = R e_z = (sin t1, -sin t0 cos t1, cos t0 cos t1) depends only on the tilts t0, t1; its rate is
    w x a. Using w_x, w_y directly would add the spin times the tilt (omega t ~ the tilt rate itself).
    """
    # scalar arithmetic: called per bearing and Newton residual (np.cross took 65 us, this 5 us)
    t0, t1 = float(rotation[0]), float(rotation[1])
    s0, c0, s1, c1 = math.sin(t0), math.cos(t0), math.sin(t1), math.cos(t1)
    a0, a1, a2 = s1, -s0 * c1, c0 * c1
    wx, wy, wz = (float(angular_velocity[0]), float(angular_velocity[1]), float(angular_velocity[2]))
    da0 = wy * a2 - wz * a1  # (w x a)_x
    da1 = wz * a0 - wx * a2  # (w x a)_y
    rate_t1 = da0 / max(c1, 1e-12)
    rate_t0 = -(da1 + s0 * s1 * rate_t1) / max(c0 * c1, 1e-12)
    return rate_t0, rate_t1


def friction_torque_bound(bearing, load, max_friction_coefficient=MAX_FRICTION_COEFFICIENT):
    """Largest plausible friction torque (N m) of a journal bearing carrying ``load`` (N).

    ``R (mu_max |load| + tau_a 2 pi R L)``: a friction coefficient ``mu_max`` of the load plus a shear allowance
    ``tau_a`` = :data:`FRICTION_SHEAR_ALLOWANCE` over the whole film area (a lightly loaded film's Couette shear:
    eta U / h = 0.06 MPa at 9.6 mPa s, 6.7 m/s, 1 um). ``bearing``: anything with ``diameter`` and ``width`` (m).

    Why: a film whose Couette shear is the Newtonian stress ``eta(p) U / h`` with the Roelands viscosity of the
    local pressure and no limiting shear stress gives 8 GPa at 1 GPa (eta x 2e5), eight times the pressure; an
    edge-loaded journal of the flexible crank then reached a friction torque of 1.5-130 kN m (measured, 90x24,
    MB1 at firing TDC, before crankehd.ehd had the oil's limiting shear stress), which braked the journal's spin
    and made the coupled Newton diverge. Real oils shear at most at 0.03-0.1 of the pressure (limiting shear
    stress, Bair & Winer 1979, J. Lubr. Technol. 101, 258). The check keeps such a film from passing silently.
    """
    radius = 0.5 * float(bearing.diameter)
    area = math.pi * float(bearing.diameter) * float(bearing.width)
    return radius * (max_friction_coefficient * float(load) + FRICTION_SHEAR_ALLOWANCE * area)


def check_friction_torque(name, bearing, result, max_friction_coefficient=MAX_FRICTION_COEFFICIENT):
    """Raise :class:`ConvergenceError` when a film result's friction torque exceeds
    :func:`friction_torque_bound` of its load (``result``: ``friction_torque``, ``force``, ``min_film_thickness``,
    ``max_pressure``, as :class:`crankehd.ehd.EvaluationResult`)."""
    load = math.hypot(float(result.force[0]), float(result.force[1]))
    bound = friction_torque_bound(bearing, load, max_friction_coefficient)
    torque = float(result.friction_torque)
    if not abs(torque) <= bound:
        raise ConvergenceError(
            f"{name}: film friction torque {torque:.4g} N m exceeds the plausible bound {bound:.4g} N m "
            f"({max_friction_coefficient:g} x radius x load {load:.4g} N + {FRICTION_SHEAR_ALLOWANCE:.0e} Pa of "
            f"shear) at min film {result.min_film_thickness * 1e6:.3g} um, peak film pressure "
            f"{result.max_pressure / 1e6:.4g} MPa: unphysical film friction (a Newtonian film shear without the "
            f"oil's limiting shear stress gave this; see crankehd.mbs.coupling.friction_torque_bound)")


def _marker_state_plan(model):
    """[(connector, journal marker, shell position)] for reading the bearing states from the journal markers, or
    None where that would not give the connector's own quantities.

    Why: a connector output costs ~30-35 us (Exudyn evaluates both markers' data for each), a marker's position or
    velocity ~3-6 us and its rotation matrix ~5-13 us (measured on the flexible crank's super-element markers); the
    states are read five times per Newton residual. With the shell marker on the ground (fixed, not rotated) and
    identity marker rotations, the connector's displacement and velocity are the journal marker's position minus
    the shell centre and its velocity, and its rotation the Tait-Bryan (x-y-z) angles of the marker's rotation
    matrix. The angular velocity stays the connector's own output: the super-element marker's AngularVelocity
    output differs from what the connector uses (measured 0.3 rad/s in the tilt components).
    Equality with the connector outputs is tested (tests/test_mbs_ehd.py).
    """
    mbs = model.mbs
    plan = []
    for c in model.bearing_connectors:
        obj = mbs.GetObject(c)
        m0, m1 = obj["markerNumbers"]
        marker0 = mbs.GetMarker(m0)
        identity = np.eye(3)
        if (marker0.get("markerType") != "BodyRigid" or mbs.GetObject(marker0["bodyNumber"])["objectType"] != "Ground"
                or not np.array_equal(np.asarray(obj["rotationMarker0"]), identity)
                or not np.array_equal(np.asarray(obj["rotationMarker1"]), identity)
                or bool(obj.get("useIntrinsicFormulation", False))):
            return None
        ground = mbs.GetObject(marker0["bodyNumber"])
        shell = (np.asarray(ground.get("referencePosition", np.zeros(3)), dtype=float)
                 + np.asarray(marker0["localPosition"], dtype=float))
        plan.append((c, m1, shell))
    return plan


def _film_worker(fd):
    """Body of a film process (:class:`FilmProcess`), on the socket ``fd``: receives the specs of its
    solvers, builds one FilmSolver per ``(index, spec)``, then answers ``(operation, payload)`` requests in order
    until ``None`` or the end of the connection."""
    from multiprocessing.connection import Connection

    from ..ehd import FilmSolver

    conn = Connection(fd)
    solvers = {i: FilmSolver(bearing, oil, **kw) for i, (bearing, oil, kw) in conn.recv()}
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        op, payload = msg
        cpu = time.process_time()
        try:
            if op == "evaluate":
                out = [solvers[i].evaluate(*args, **kw) for i, args, kw in payload]
            elif op == "commit":
                out = [solvers[i].commit() for i in payload]
            elif op == "history":
                out = solvers[payload].history()
            elif op == "restore":
                out = solvers[payload[0]].restore(payload[1])
            elif op == "film_temperature":
                out = solvers[payload].film_temperature
            else:
                raise ValueError(f"film process: unknown operation {op!r}")
        except Exception as exc:  # returned to the parent and raised there
            conn.send((False, exc, time.process_time() - cpu))
        else:
            conn.send((True, out, time.process_time() - cpu))


class FilmProcess:
    """A second Python process that holds the film solvers of some bearings, so that their film solves run in
    parallel with the others' (the compiled film kernels hold the GIL: threads would not overlap).

    ``solvers``: {index: FilmSolver} to move there (they are rebuilt in the process from their bearing,
    lubricant and options, and their history is copied). Requests are answered in order; an exception in the
    process is raised in the caller. The process is started by ``subprocess`` (not ``multiprocessing``, whose
    spawn re-runs an unguarded main script), in its own session (Ctrl-C goes to the parent only), and ends when
    the connection closes.
    """

    def __init__(self, solvers):
        import os
        import socket
        import subprocess
        import sys
        from multiprocessing.connection import Connection
        from pathlib import Path

        specs = []
        for i, s in solvers.items():
            kw = {"thermal": s.thermal, "supply_temperature": s.supply_temperature,
                  "housing_heat_share": s.housing_heat_share, "cavitation": s.cavitation}
            specs.append((i, (s.bearing, s.base_lubricant, kw)))
        mine, theirs = socket.socketpair()
        package_root = str(Path(__file__).resolve().parents[2])  # the crankehd this process runs
        code = (f"import sys; sys.path.insert(0, {package_root!r}); "
                f"from crankehd.mbs.coupling import _film_worker; _film_worker({theirs.fileno()})")
        self.process = subprocess.Popen([sys.executable, "-c", code], pass_fds=[theirs.fileno()],
                                        start_new_session=True, stdin=subprocess.DEVNULL)
        theirs.close()
        self._conn = Connection(os.dup(mine.fileno()))
        mine.close()
        self._unanswered = 0
        self.last_cpu = 0.0
        self._conn.send(specs)
        for i, s in solvers.items():
            self.call("restore", (i, s.history()))

    @property
    def pending(self):
        """True while requests are unanswered."""
        return self._unanswered > 0

    def submit(self, op, payload):
        """Send a request; its answer is read by the next :meth:`collect`."""
        self._conn.send((op, payload))
        self._unanswered += 1

    def post(self, op, payload):
        """Send a request whose answer nobody waits for (the commit after a step): the next :meth:`collect`
        reads it first, and raises its error, if any. Saves a round trip per step; the process does that work
        while this one runs Exudyn."""
        self.submit(op, payload)

    def collect(self):
        """Read the answers of all unanswered requests; return the last one's result (raise the first error)."""
        error, out = None, None
        try:
            while self._unanswered > 0:
                ok, value, self.last_cpu = self._conn.recv()  # last_cpu: CPU s the process spent on it
                self._unanswered -= 1
                if not ok and error is None:
                    error = value
                out = value
        except EOFError:
            self._unanswered = 0
            raise ConvergenceError(f"the film process ended (exit code {self.process.poll()})") from None
        if error is not None:
            raise error
        return out

    def call(self, op, payload):
        self.submit(op, payload)
        return self.collect()

    def close(self):
        try:
            self._conn.send(None)
            self._conn.close()
        except (OSError, ValueError):
            pass
        try:
            self.process.wait(timeout=5.0)
        except Exception:
            self.process.kill()


class RemoteFilm:
    """Stand-in for a FilmSolver that lives in a :class:`FilmProcess` (same calls as used by EHDBearings:
    ``evaluate``, ``commit``, ``history``, ``restore``, ``bearing``, ``film_temperature``)."""

    def __init__(self, process, index, solver):
        self.process, self.index = process, index
        self.bearing = solver.bearing
        self.thermal = solver.thermal

    def evaluate(self, *args, **kw):
        return self.process.call("evaluate", [(self.index, args, kw)])[0]

    def commit(self):
        self.process.call("commit", [self.index])

    def history(self):
        return self.process.call("history", self.index)

    def restore(self, history):
        self.process.call("restore", (self.index, history))

    @property
    def film_temperature(self):
        if not self.thermal:  # constant (the supply temperature): asked per recorded row, no round trip
            if not hasattr(self, "_temperature"):
                self._temperature = self.process.call("film_temperature", self.index)
            return self._temperature
        return self.process.call("film_temperature", self.index)


def auto_film_processes():
    """The ``film_processes="auto"`` choice: 1 when this process may run on at least two cores and is not itself
    a worker of a parallel run (a ``multiprocessing`` child or a Dask worker, where the other cores already run
    other design points), else 0."""
    import multiprocessing
    import os
    import sys
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    if cores < 2 or multiprocessing.parent_process() is not None:
        return 0
    if "distributed" in sys.modules:
        try:
            sys.modules["distributed"].get_worker()
            return 0
        except (ValueError, AttributeError):
            pass
    return 1


def check_film_processes(film_processes):
    """``film_processes`` as 0, 1 or 2: 0, 1, 2 or "auto" (:func:`auto_film_processes`); else InputError."""
    if isinstance(film_processes, str) and film_processes.strip().lower() == "auto":
        return auto_film_processes()
    if isinstance(film_processes, str) and film_processes.strip() in ("0", "1", "2"):
        return int(film_processes)
    if not isinstance(film_processes, bool) and film_processes in (0, 1, 2):
        return int(film_processes)
    raise InputError(f"film_processes = {film_processes!r}: allowed 0, 1, 2 or 'auto'")


def film_groups(n, processes):
    """Bearing indices per film process: ``processes`` = 1: [:func:`remote_bearings`]; 2: all but MB1 in two
    groups of neighbours (MB2, MB3 and MB4, MB5 of five: from the same measurement, the best 2 + 2 + 1 split with
    MB1, the most costly film, alone here besides the glue); 0: none."""
    if processes <= 0 or n < 2:
        return []
    if processes == 1 or n < 3:
        return [remote_bearings(n)]
    rest = list(range(1, n))
    half = (len(rest) + 1) // 2
    return [rest[:half], rest[half:]]


def remote_bearings(n):
    """Indices of the bearings whose films the second film process solves (``film_processes=1``): all but the
    two outer ones (MB2-MB4 of five), so that this process solves MB1 and MB5 besides the Exudyn glue.

    Why (measured, 1600 rpm fired, flexible crank, 90x24, one full cycle, serial, load ~2.5): film time per
    cycle MB1 19.1 s, MB2 16.4, MB3 16.7, MB4 16.7, MB5 17.9 (the outer journals tilt most). Summed per Newton
    residual, max(this process's films + 0.6 ms glue, the other's films) came to 59.0 s with MB2, MB4 remote
    (the former split), 54.9 s with MB2-MB4 (the best of all 25 splits of 1-3 bearings; 54.4 s for the best
    split chosen anew every 20 residuals from the previous 20)."""
    if n < 3:
        return list(range(1, n))
    return list(range(1, n - 1))


class _BearingLaw:
    def install(self, model):
        self.model = model
        self.n = len(model.bearing_connectors)
        self._marker_states = _marker_state_plan(model)

    def states(self):
        """(u, theta, v, w) per bearing at the current configuration (block frame): the connector's
        displacement, Tait-Bryan rotation, velocity and angular velocity (see :func:`_marker_state_plan`)."""
        import exudyn as exu
        mbs = self.model.mbs
        OT = exu.OutputVariableType
        out = []
        plan = getattr(self, "_marker_states", None)
        if plan is None:
            for c in self.model.bearing_connectors:
                out.append((np.asarray(mbs.GetObjectOutput(c, OT.DisplacementLocal)),
                            np.asarray(mbs.GetObjectOutput(c, OT.Rotation)),
                            np.asarray(mbs.GetObjectOutput(c, OT.VelocityLocal)),
                            np.asarray(mbs.GetObjectOutput(c, OT.AngularVelocityLocal))))
            return out
        for c, m, p0 in plan:
            u = np.asarray(mbs.GetMarkerOutput(m, OT.Position)) - p0
            a = mbs.GetMarkerOutput(m, OT.RotationMatrix)  # row-major 3x3, block frame
            th = np.array([math.atan2(-a[5], a[8]), math.atan2(a[2], math.hypot(a[0], a[1])),
                           math.atan2(-a[1], a[0])])
            out.append((u, th, np.asarray(mbs.GetMarkerOutput(m, OT.Velocity)),
                        np.asarray(mbs.GetObjectOutput(c, OT.AngularVelocityLocal))))
        return out

    def accepted_states(self):
        """(u, theta, v, w) per bearing at the accepted state of the step just taken (the post-step function)."""
        return self.states()

    def connector_forces(self):
        """(n, 6) force and torque of each journal on its shell from the connector law (block frame)."""
        import exudyn as exu
        mbs = self.model.mbs
        rows = []
        for c in self.model.bearing_connectors:
            f = mbs.GetObjectOutput(c, exu.OutputVariableType.ForceLocal)
            m = mbs.GetObjectOutput(c, exu.OutputVariableType.TorqueLocal)
            rows.append(np.concatenate([f, m]))
        return np.array(rows)

    def commit(self, t):  # pragma: no cover - overridden where needed
        pass


class LinearBearings(_BearingLaw):
    """Linear spring-damper bearings: radial stiffness (N/m) and damping (N s/m), tilt stiffness (N m/rad) and
    damping (N m s/rad). Values > 0. The thrust entry of the model's thrust bearing is kept."""

    def __init__(self, stiffness=1e9, damping=2e4, tilt_stiffness=None, tilt_damping=None, width=0.03):
        self.stiffness = check_positive("stiffness", stiffness, unit="N/m")
        self.damping = check_positive("damping", damping, unit="N s/m")
        # a film of width L acting as a distributed radial spring: k_tilt = k L^2 / 12
        self.tilt_stiffness = (check_positive("tilt_stiffness", tilt_stiffness, unit="N m/rad")
                               if tilt_stiffness is not None else stiffness * width**2 / 12.0)
        self.tilt_damping = (check_positive("tilt_damping", tilt_damping, unit="N m s/rad")
                             if tilt_damping is not None else damping * width**2 / 12.0)

    def install(self, model):
        super().install(model)
        mbs = model.mbs
        for c in model.bearing_connectors:
            k = np.array(mbs.GetObjectParameter(c, "stiffness"))
            d = np.array(mbs.GetObjectParameter(c, "damping"))
            for i in RADIAL:
                k[i, i], d[i, i] = self.stiffness, self.damping
            for i in TILT:
                k[i, i], d[i, i] = self.tilt_stiffness, self.tilt_damping
            mbs.SetObjectParameter(c, "stiffness", k)
            mbs.SetObjectParameter(c, "damping", d)

    def bearing_forces(self):
        """(n, 6): force (x, y, z) and moment of each journal on its shell (N, N m), block frame."""
        return self.connector_forces()

    def dissipated_power(self):
        """Power dissipated in the bearing dampers (W), per bearing."""
        p = []
        for (u, th, v, w), f in zip(self.states(), self.connector_forces()):
            p.append(self.damping * (v[0] ** 2 + v[1] ** 2))
        return np.array(p)


class EHDBearings(_BearingLaw):
    """EHD film bearings (design B, see the module docstring; tangent policy: :meth:`update`).

    Parameters
    ----------
    solvers : list of FilmSolver
        One per main bearing (MB1..MBn), e.g. from ``crankehd.analysis.bearing_setup.engine_bearings``.
    tangent_every : int
        Recompute the film tangent (the connector's stiffness/damping, used only by the Jacobian) every this
        many accepted steps, and always when the previous step needed more than ``slow_newton`` residuals.
        Forces are exact at every residual whatever the tangent's age. Measured (flexible crank, 36x9, 10 N
        Newton tolerance, 200 deg): every 1 / 2 / 4 / 8 steps took 2.03 / 2.08 / 2.12 / 2.16 film solves per
        bearing and step with 1.0 / 0.53 / 0.37 / 0.32 tangents; a tangent adds ~25 % to a film solve (0.7 of
        2.6 ms at 90x24, issue 5 note),
        so 4 is kept.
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
        0 (default): all films in this process. 1: the films of the inner bearings (MB2-MB4,
        :func:`remote_bearings`) in a second process (:class:`FilmProcess`), solved at the same time as MB1 and
        MB5 here (results identical). 2: MB2-MB3 and MB4-MB5 in two more processes, MB1 here
        (:func:`film_groups`; opt-in: on the shared 2-core machine it was not faster than 1, 70.1-100.7 s against
        78.5-86.0 s per cycle at load 2.2-3.3, benchmarks/cycle.py). "auto": :func:`auto_film_processes` (1 on a
        second core, 0 in a worker of a parallel run). It pays only on a free second core: the film solves are
        ~70-80 % of the flexible 90x24 cycle. Each film process adds ~0.2-0.3 GB. :attr:`quiet_wait` sums the
        waits for them that their CPU times imply on a quiet 2-core machine (a load-independent benchmark
        measure). Call :meth:`close` (or drop the object) to end them.
    """

    def __init__(self, solvers, *, tangent_every=4, slow_newton=4, tangent_move=0.01, friction_tangent=False,
                 max_friction_coefficient=MAX_FRICTION_COEFFICIENT, film_processes=0):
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
        self.K = [np.zeros((6, 6)) for _ in self.solvers]
        self.last_args = [None] * len(self.solvers)
        self.reset_maps()
        self.D = [np.zeros((6, 6)) for _ in self.solvers]
        self.K_inv = [None] * len(self.solvers)  # inverse of K[TANGENT_IDX, TANGENT_IDX], set with the tangent
        self._idx = np.array(TANGENT_IDX)
        self.film_processes = check_film_processes(film_processes)
        self.process = None  # the first film process (of self.processes)
        self.processes = []  # [(FilmProcess, its bearing indices)]
        self.remote = []  # indices of the bearings whose films are solved in a film process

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
            for group in film_groups(len(self.solvers), self.film_processes):
                process = FilmProcess({i: self.solvers[i] for i in group})
                self.processes.append((process, group))
                for i in group:
                    self.solvers[i] = RemoteFilm(process, i, self.solvers[i])
                weakref.finalize(self, process.close)
            self.process = self.processes[0][0]
            self.remote = sorted(i for _, group in self.processes for i in group)

        def pre_newton(mbs_, t, newton_it, disc_it):
            # also at Exudyn's predictor (newton_it 0): letting the connector's linear law of the previous step
            # stand in for the film there cost more film solves than it saved (2.33 + 1 instead of 2.12
            # residuals per step, flexible crank 36x9, 10 N tolerance, measured)
            self.update(t)
            return 0  # no Jacobian request (exudyn ignores the value)

        mbs.SetPreNewtonResidualUserFunction(pre_newton)

    def close(self):
        """End the film process (if any); its films then stay unusable. Safe to call more than once."""
        for process, _ in self.processes:
            process.close()

    def update(self, t):
        """Solve every film at the current iterate and set connector tangent and loads (called per residual).

        A bearing's tangent is recomputed when :meth:`commit` asked for it (every ``tangent_every`` steps, or
        after a slow step), when its journal has moved more than ``tangent_move`` radial clearances (or its
        velocity by as much per step) since its tangent was taken, or when the step size changed: the film
        stiffness changes steeply with eccentricity and a stale tangent made Newton converge only linearly
        (contraction 0.45-0.5 per iteration, measured).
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
            ehd += time.perf_counter() - s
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
            # residual (np.linalg.solve per bearing and residual was a fifth of the glue)
            try:
                self.K_inv[i] = np.linalg.inv(self.K[i][np.ix_(idx, idx)])
            except np.linalg.LinAlgError:
                self.K_inv[i] = None
        qvec = np.array([u[0], u[1], u[2], th[0], th[1], 0.0])
        wvec = np.array([v[0], v[1], v[2], w[0], w[1], w[2]])
        # the connector law carries the film force and moment itself: offset chosen so that
        # -(K (q - offset) + D qd) = film in the radial and tilt directions. Carrying it as a load on the
        # journal instead left the change of the marker Jacobian under that load (~2x the film force) out
        # of the Newton Jacobian: on the flexible crank Newton then contracted only by 0.6 near firing.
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
        spin varies by tens of rad/s near firing): without this row Newton needed 20-25 iterations per step near
        firing TDC and failed; with it 4-7 there (measured, 36x9, 38 modal coordinates), though it still failed
        10 deg later. An analytic torque row and spin column in the film tangent would make this cheap.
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
        since the last commit changed (the film's implicit-Euler history terms scale with 1/dt; a quasi-steady
        tangent, dt = None, used on the first step with history made Newton contract only by 0.45)."""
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
        coupling = copy.deepcopy((self.t_commit, self.K, self.D, self.results, self.journal, self.last_args,
                                  self.tangent_state))
        return films, coupling, items

    def restore(self, snap):
        """Return to a :meth:`snapshot`: films, coupling state, and Exudyn's connector parameters and loads.

        Re-solving the films at the restored state instead (quasi-steadily, no time since the commit) failed at
        high squeeze rates and made every retry of a failed chunk fail (measured on the flexible crank)."""
        import copy
        films, coupling, items = snap
        for s, state in zip(self.solvers, films):
            s.restore(state)
        (self.t_commit, self.K, self.D, self.results, self.journal, self.last_args,
         self.tangent_state) = copy.deepcopy(coupling)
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

    def reset_maps(self):
        """Forget the kept pressure maps (start of a cycle)."""
        self._maps = {}
        self._map_peaks = {}
        self._map_pending = {}

    @property
    def maps(self):
        """``{bearing: [t, p, cell angles, cell z, peak pressure]}``: the film pressure map (Pa, per cell) of each
        bearing at its highest peak film pressure since :meth:`reset_maps`.

        :meth:`commit` only keeps the state of a new peak (the film history and the arguments of the step); the
        map is solved here, when asked for (once per bearing and cycle instead of at every new peak: 100-300
        extra film solves per cycle, measured on the flexible crank). The solver's own history is put back
        afterwards."""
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
        self._map_pending.clear()
        return self._maps

    def commit(self, t):
        """Accept the last evaluated film states (call after every accepted step).

        Where a bearing's peak film pressure is the highest since :meth:`reset_maps`, the state of the film
        before its commit and the step's arguments are kept: :attr:`maps` solves that state again with the
        fields (warm-started, the same solution) when the map is asked for.
        """
        for i, s in enumerate(self.solvers):
            res = self.results[i]
            if res is not None and self.max_friction_coefficient is not None:
                check_friction_torque(f"MB{i + 1} at t = {t:.6g} s", s.bearing, res, self.max_friction_coefficient)
            best = self._map_peaks.get(i + 1)
            if res is not None and (best is None or res.max_pressure > best):
                self._map_peaks[i + 1] = res.max_pressure
                self._map_pending[i + 1] = (t, self.last_args[i], s.history())
            if i not in self.remote:
                s.commit()
        for process, group in self.processes:
            process.post("commit", group)
        self.t_commit = t
        self.steps += 1
        if self.steps % max(self.tangent_every, 1) == 0 or self.residuals_this_step > self.slow_newton:
            self.need_tangent = True
        self.residuals_this_step = 0

    def accepted_states(self):
        """The states of the last Newton residual, which is the accepted one (Exudyn stops Newton on a residual
        below tolerance and accepts that iterate; the films committed are those of the same residual), so the
        post-step recording reads no connector again (5 x 4 Exudyn outputs per step). Equality with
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
            rows.append([-res.force[0], -res.force[1], thrust[2], -res.moment[0], -res.moment[1],
                         -res.friction_torque])
        return np.array(rows)


class UserFunctionBearings(_BearingLaw):
    """EHD film bearings by design A of ``shared/exudyn-notes.md``: the film solve inside the connector's
    ``springForceTorqueUserFunction``. Works with every integrator (also the explicit ones); its numerical
    Jacobian calls the film 2n+1 times per connector, so it serves here as the reference of the coupling
    cross-check (:func:`crankehd.mbs.crosscheck.coupling_cross_check`), not as the production law.

    At a stage with no time since the last commit (explicit stage 1) the committed film result is returned, so
    the squeeze term is never evaluated with dt = 0.
    """

    def __init__(self, solvers):
        self.solvers = list(solvers)
        self.results = [None] * len(self.solvers)
        self.committed = [None] * len(self.solvers)
        self.journal = [None] * len(self.solvers)
        self.t_commit = None
        self.calls = 0
        self.time_ehd = 0.0
        self.time_glue = 0.0

    def install(self, model):
        super().install(model)
        mbs = model.mbs
        self.base_k, self.base_d = [], []
        for i, c in enumerate(model.bearing_connectors):
            self.base_k.append(np.array(mbs.GetObjectParameter(c, "stiffness")))
            self.base_d.append(np.array(mbs.GetObjectParameter(c, "damping")))

            def law(mbs_, t, item, u, th, v, w, k, d, rj0, rj1, off, i=i):
                return self._force(i, t, u, th, v, w)

            mbs.SetObjectParameter(c, "springForceTorqueUserFunction", law)

    def _force(self, i, t, u, th, v, w):
        dt = None if self.t_commit is None else t - self.t_commit
        if dt is not None and dt <= 1e-12 and self.committed[i] is not None:
            res = self.committed[i]
        else:
            rates = journal_axis_rate(th, w)
            s = time.perf_counter()
            res = self.solvers[i].evaluate(u[0], u[1], v[0], v[1], w[2], dt if dt and dt > 0 else None, 0.0,
                                           (th[0], th[1]), rates, tangent=False)
            self.time_ehd += time.perf_counter() - s
            self.calls += 1
            self.results[i] = res
            self.journal[i] = (np.array(u), np.array(th), np.array(v), np.array(w))
        thrust = self.base_k[i][2, 2] * u[2] + self.base_d[i][2, 2] * v[2]
        return [-res.force[0], -res.force[1], thrust, -res.moment[0], -res.moment[1], -res.friction_torque]

    def commit(self, t):
        # the last evaluation of each film is at the end-of-step state only if the integrator evaluated there
        # last; re-solve at the accepted state so that the committed history is that of the accepted step
        for i, (s, (u, th, v, w)) in enumerate(zip(self.solvers, self.states())):
            dt = None if self.t_commit is None else t - self.t_commit
            rates = journal_axis_rate(th, w)
            res = s.evaluate(u[0], u[1], v[0], v[1], w[2], dt if dt and dt > 0 else None, 0.0, (th[0], th[1]),
                             rates, tangent=False)
            self.calls += 1
            s.commit()
            self.committed[i] = self.results[i] = res
            self.journal[i] = (u, th, v, w)
        self.t_commit = t

    def bearing_forces(self):
        rows = []
        for i, res in enumerate(self.results):
            u, th, v, w = self.journal[i]
            thrust = self.base_k[i][2, 2] * u[2] + self.base_d[i][2, 2] * v[2]
            rows.append([-res.force[0], -res.force[1], thrust, -res.moment[0], -res.moment[1],
                         -res.friction_torque])
        return np.array(rows)
