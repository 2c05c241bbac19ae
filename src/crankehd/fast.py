"""The fast cycle: rigid-crank bearing loads driving each main journal in its EHD film (no multibody model).

Method (the mobility idea of Booker 1965, with our full EHD film instead of a mobility map)
------------------------------------------------------------------------------------------
Each main bearing is treated on its own. The rigid crankshaft's statically determinate bearing loads
(:func:`crankehd.loads.rigid_bearing_loads`, force of the journal on the shell ``F_load(t)``) are applied to the
journal; the journal's mass is neglected (quasi-static equilibrium of the journal, as in Booker's mobility method),
so at every instant the film force on the journal balances the load::

    F_film(x, v) + F_load(t) = 0

The journal's move is discretised by implicit (backward) Euler in crank angle: at step n+1, ``x = x_n + dt v``;
the film's history terms are those of its solver's ``history_scheme`` against the committed steps
(``FilmSolver.evaluate(..., dt)``, then ``commit``). The 2 unknowns ``v``
are found by Newton's method with the solver's tangent ``J = dt d(force)/d(x) + d(force)/d(v)`` (the 2x2
translational blocks of ``stiffness`` and ``damping``), damped so that the eccentricity stays below 0.995; it
stops when ``|F_film + F_load|`` is below ``force_tol`` times the larger of the load and 1 % of the cycle's peak
load. No tilt (a rigid crank has none in a statically determinate split). Cycles are repeated until the orbit is
periodic: the cycle-to-cycle change of every bearing's cycle-mean friction power and of its minimum film thickness
is below ``tol`` (1 %).

Friction power of a bearing = minus the friction torque on the journal times the relative angular speed
(journal - shell, the shell fixed), split into the fluid and the asperity parts (see
:class:`crankehd.analysis.cycle.CycleRecorder`). Drive torque = minus the rigid-crank engine torque.

Valid for: a stiff crankshaft and block (no elastic load sharing, no journal tilt, no misalignment); journal
inertia small against the film forces (true for main journals: m_j e omega^2 ~ 10 N against kN loads).

References
----------
Booker, J. F. (1965) Dynamically loaded journal bearings: mobility method of solution. J. Basic Eng. 87(3),
537-546.
"""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path

import numpy as np

from .config import Engine, load_engine
from .errors import ConvergenceError, InputError
from .loads import curve_for, rigid_bearing_loads
from .validate import check_positive, check_range
from .engine import engine_bearings, film_solvers, heat_balance
from .analysis.cycle import CycleRecorder, CycleResult, point_responses, summarize, write_cycle_result

MAX_ECCENTRICITY = 0.995
MAX_NEWTON = 30
#: grid and step of the DoE's --fast evaluator (declared: coarse for screening). Measured at 1600 rpm fired, reference
#: engine, total friction power: 60x12 @ 2 deg 782.4 W, 60x12 @ 1 deg 784.5 W (+0.3 %), 90x24 @ 2 deg 787.0 W
#: (+0.6 %), 48x10 @ 4 deg 775.7 W (-0.9 %).
SCREENING_GRID = (60, 12)
SCREENING_STEP_DEG = 2.0


def jac_of(out, dt):
    """d(film force)/d(v) along the implicit Euler step x = x_n + dt v: dt K + D (2x2 translational blocks)."""
    return dt * out.stiffness[:2, :2] + out.damping[:2, :2]


class _Journal:
    """One journal in its film: position, velocity, the film solver, Newton for the step's velocity."""

    def __init__(self, bearing, lubricant, omega, thermal, supply_temperature, heat_share):
        self.bearing = bearing
        self.solver = film_solvers([bearing], lubricant,
                                   thermal=heat_balance(thermal, supply_temperature, heat_share))[0]
        self.omega = omega
        self.c = bearing.radial_clearance
        self.x = np.zeros(2)
        self.v = np.zeros(2)
        self.newton_iterations = 0
        self._last = None

    def start(self, load):
        """Start at 0.5 c on the load line (toward where the journal presses the shell)."""
        f = np.hypot(*load)
        self.x = 0.5 * self.c * (np.asarray(load) / f if f > 0 else np.array([0.0, -1.0]))
        self.v = np.zeros(2)

    def step(self, load, dt, first, force_floor, force_tol, fields):
        """Solve F_film(x_n + dt v, v) = -load for v; commit; return (evaluation, position)."""
        target = -np.asarray(load, dtype=float)
        scale = max(float(np.hypot(*load)), force_floor)
        history_dt = None if first else dt
        v_base, dv = self._predict(target, dt), np.zeros(2)
        for it in range(MAX_NEWTON):
            v, out = self._try(v_base, dv, dt, history_dt, fields)
            x = self._limited(self.x + dt * v)
            residual = out.force - target
            if np.hypot(*residual) <= force_tol * scale:
                self.newton_iterations += it + 1
                self.solver.commit()
                self.x, self.v = x, (x - self.x) / dt
                self._last = (out.force.copy(), out.stiffness[:2, :2].copy(), out.damping[:2, :2].copy())
                return out, x
            jac = jac_of(out, dt)
            try:
                dv = -np.linalg.solve(jac, residual)
            except np.linalg.LinAlgError:
                raise ConvergenceError("singular film tangent in the fast cycle",
                                       state={"x": x.tolist(), "v": v.tolist(), "load": list(load)}) from None
            # the film is very nonlinear near contact: move the journal by at most 0.1 c per Newton iteration
            move = np.hypot(*(dt * dv)) / (0.1 * self.c)
            if move > 1.0:
                dv /= move
            v_base = v
        raise ConvergenceError(f"journal Newton did not balance the load within {MAX_NEWTON} iterations "
                               f"(residual {np.hypot(*residual):.3g} N of {scale:.3g} N)",
                               state={"x": x.tolist(), "v": v.tolist(), "load": list(load)})

    def _predict(self, target, dt):
        """Velocity of the next step from the last accepted step's force and tangent (a Newton step for free):
        F(x_n + dt v, v) ~ F_n + dt K v + D (v - v_n) = target; the move limited to 0.1 c as in Newton."""
        if self._last is None:
            return self.v.copy()
        force, stiffness, damping = self._last
        try:
            v = np.linalg.solve(dt * stiffness + damping, target - force + damping @ self.v)
        except np.linalg.LinAlgError:
            return self.v.copy()
        move = np.hypot(*(dt * v)) / (0.1 * self.c)
        return v / move if move > 1.0 else v

    def _try(self, v_base, dv, dt, history_dt, fields):
        """Evaluate at v_base + dv, halving dv when the film solve fails (a trial state too far away)."""
        for _ in range(6):
            v = v_base + dv
            x = self._limited(self.x + dt * v)
            try:
                return v, self.solver.evaluate(x[0], x[1], v[0], v[1], self.omega, dt=history_dt, fields=fields)
            except ConvergenceError:
                if not np.any(dv):
                    raise
                dv = 0.5 * dv
        v = v_base
        x = self._limited(self.x + dt * v)
        return v, self.solver.evaluate(x[0], x[1], v[0], v[1], self.omega, dt=history_dt, fields=fields)

    def _limited(self, x):
        e = np.hypot(*x) / self.c
        return x if e <= MAX_ECCENTRICITY else x * (MAX_ECCENTRICITY / e)


def fast_cycle(engine, speed_rpm, curve, *, viscosity=None, radial_clearance=None, grid=None, step_deg=1.0,
               cycles=8, tol=0.01, force_tol=1e-3, thermal=False, warmup_step_deg=10.0, out_dir=None,
               progress=False) -> CycleResult:
    """The fast EHD-only cycle of an engine (see the module docstring for the method); returns the last cycle.

    Parameters
    ----------
    engine : Engine or str or Path
        Engine parameter set or its TOML file.
    speed_rpm : float
        Crank speed (rpm), [50, 20000].
    curve : crankehd.loads.PressureCurve
        Cylinder pressure (e.g. ``crankehd.loads.curve_for(engine, speed_rpm, motored)``).
    viscosity, radial_clearance : float, optional
        Overrides of the oil viscosity at supply temperature (Pa s) and the radial clearance (m); see
        :func:`crankehd.engine.engine_bearings`.
    grid : (int, int), optional
        Film grid of every bearing, default the solver's default.
    step_deg : float
        Crank-angle step (deg), (0, 10]; 720 / step_deg must be an integer.
    cycles : int
        Maximum number of cycles, [2, 50]. If the orbit is not periodic within ``tol`` by then, the last cycle is
        returned with ``meta["converged"] = False`` and a warning.
    tol : float
        Periodicity tolerance on the cycle-to-cycle change of friction power and min film thickness, (0, 0.5].
    force_tol : float
        Relative force-balance tolerance of each step's Newton iteration, (0, 0.01].
    thermal : bool
        Effective film temperature per bearing from the solver's heat balance (else isothermal at the supply
        temperature).
    warmup_step_deg : float or None
        Step (deg) of one coarse warm-up cycle before the recorded cycles (see :func:`_warm_up`), None = none;
        720 must be a multiple of it, [step_deg, 20].
    out_dir : path, optional
        If given, :func:`write_cycle_result` is called after every finished cycle.
    progress : bool
        Show a tqdm progress bar.
    """
    t_start = time.perf_counter()
    if isinstance(engine, (str, Path)):
        engine = load_engine(engine)
    if not isinstance(engine, Engine):
        raise InputError(f"engine must be an Engine or a TOML path, got {type(engine).__name__}")
    speed = check_range("speed_rpm", speed_rpm, 50.0, 20000.0, unit="rpm")
    step = check_range("step_deg", step_deg, 0.0, 10.0, unit="deg", low_inclusive=False)
    n_steps = int(round(720.0 / step))
    if abs(n_steps * step - 720.0) > 1e-9:
        raise InputError(f"step_deg = {step:g} deg: 720 deg must be a whole number of steps")
    max_cycles = int(check_range("cycles", cycles, 2, 50))
    tol = check_range("tol", tol, 0.0, 0.5, low_inclusive=False)
    force_tol = check_range("force_tol", force_tol, 0.0, 0.01, low_inclusive=False)
    if warmup_step_deg is not None:
        warmup_step_deg = check_range("warmup_step_deg", warmup_step_deg, step, 20.0, unit="deg")
        if abs(round(720.0 / warmup_step_deg) * warmup_step_deg - 720.0) > 1e-9:
            raise InputError(f"warmup_step_deg = {warmup_step_deg:g} deg: 720 deg must be a whole number of steps")

    bearings, oil = engine_bearings(engine, viscosity=viscosity, radial_clearance=radial_clearance, grid=grid)
    angles_deg = np.arange(1, n_steps + 1) * step  # step n ends at angle n * step; the last one is 720 = 0
    loads = rigid_bearing_loads(engine, speed, curve, crank_angle=np.radians(angles_deg % 720.0))
    omega = speed * math.pi / 30.0
    dt = math.radians(step) / omega
    peak = float(np.max(np.hypot(loads.forces[..., 0], loads.forces[..., 1])))
    force_floor = max(0.01 * peak, 10.0)
    journals = [_Journal(b, oil, omega, thermal, engine.main_bearings.supply_temperature,
                         engine.oil.heat_share_to_housing) for b in bearings]
    # start where the loads are smallest (a journal started at rest under the firing load has a violent first step)
    start = int(np.argmin(np.max(np.hypot(loads.forces[..., 0], loads.forces[..., 1]), axis=1)))
    order = [(start + k) % n_steps for k in range(n_steps)]
    start_angle = (angles_deg[start] - step) % 720.0  # the state before the first step of a cycle
    _warm_up(engine, speed, curve, journals, start_angle, warmup_step_deg, force_floor, force_tol, omega)
    angles_cell = [(b.cell_angles(), b.cell_z()) for b in bearings]
    from .analysis.validity import validity_limits
    meta = {"mode": "fast", "model": str(engine.source_path), "speed_rpm": speed, "pressure": curve.label,
            "grid": list(bearings[0].grid), "modes": None, "step_deg": step,
            "start_crank_angle_deg": float(angles_deg[start] % 720.0),
            "warmup_step_deg": warmup_step_deg, "viscosity_Pa_s": oil.viscosity,
            "radial_clearance_m": bearings[0].radial_clearance, "thermal": bool(thermal),
            "method": "quasi-static journal mobility (Booker 1965) with the full EHD film, implicit Euler journal step",
            "model_limits": validity_limits(engine)}
    history, previous, result, converged = [], None, None, False
    bar = _progress(progress, n_steps)
    try:
        for cycle in range(1, max_cycles + 1):
            recorder = CycleRecorder(speed)
            if bar is not None:
                bar.reset(total=n_steps)
                bar.set_description(f"fast cycle {cycle} (of at most {max_cycles}), {speed:g} rpm")
            for n in order:
                for j, journal in enumerate(journals):
                    out, x = journal.step(loads.forces[n, j], dt, False, force_floor, force_tol, fields=True)
                    recorder.add(angles_deg[n] % 720.0, j + 1, out, x[0], x[1], omega_journal=omega,
                                 radial_clearance=journal.c, temperature_K=journal.solver.film_temperature,
                                 theta=angles_cell[j][0], z=angles_cell[j][1])
                recorder.add_drive(angles_deg[n] % 720.0, -loads.engine_torque[n])
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"{angles_deg[n] % 720.0:.0f} deg")
            meta.update(cycles_run=cycle, wall_time_s=time.perf_counter() - t_start,
                        newton_iterations_per_step=sum(jr.newton_iterations for jr in journals)
                        / (cycle * n_steps * len(journals)))
            result = recorder.result(dict(meta, history=list(history)))
            current = _cycle_measures(result)
            if previous is not None:
                change = _relative_change(previous, current)
                history.append(change)
                converged = change["max"] < tol
            previous = current
            result.meta.update(history=list(history), converged=converged, cycles=cycle,
                               convergence=[h["max"] for h in history])
            if out_dir is not None:
                write_cycle_result(result, out_dir)
            if converged:
                break
    finally:
        if bar is not None:
            bar.close()
    if not converged:
        warnings.warn(f"fast cycle at {speed:g} rpm not periodic within {tol:g} after {max_cycles} cycles "
                      f"(last change {history[-1]['max']:.3g})", RuntimeWarning, stacklevel=2)
    return result


def _warm_up(engine, speed, curve, journals, start_angle, warmup_step_deg, force_floor, force_tol, omega):
    """Start every journal at 0.5 c on its load line at ``start_angle`` and march one cycle in coarse steps of
    ``warmup_step_deg`` (implicit Euler is stable at any step) back to ``start_angle``, so the fine cycles start near
    the periodic orbit (saves about one fine cycle). ``warmup_step_deg=None``: only the start (one quasi-steady
    step at ``start_angle``)."""
    if warmup_step_deg is None:
        angles = np.array([start_angle])
    else:
        n = int(round(720.0 / warmup_step_deg))
        angles = start_angle + warmup_step_deg * np.arange(0, n + 1)
    loads = rigid_bearing_loads(engine, speed, curve, crank_angle=np.radians(angles % 720.0))
    dt = math.radians(warmup_step_deg or 1.0) / omega
    for j, journal in enumerate(journals):
        journal.start(loads.forces[0, j])
        for k in range(len(angles)):
            journal.step(loads.forces[k, j], dt, k == 0, force_floor, force_tol, fields=False)


def _progress(enabled, total):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="step", desc="fast cycle")  # reset every cycle: time left is for this cycle


def _cycle_measures(result: CycleResult) -> dict:
    s = summarize(result)
    return {b: (d["mean_friction_power_W"], d["min_film_thickness_m"]) for b, d in s["bearings"].items()}


def _relative_change(previous: dict, current: dict) -> dict:
    power = max(abs(current[b][0] - previous[b][0]) / max(abs(current[b][0]), 1e-12) for b in current)
    film = max(abs(current[b][1] - previous[b][1]) / max(abs(current[b][1]), 1e-15) for b in current)
    return {"friction_power": power, "min_film_thickness": film, "max": max(power, film)}


def friction_power_point(engine_path, speed_rpm, viscosity_Pa_s, radial_clearance_m, motored=False, *,
                         grid=SCREENING_GRID, step_deg=SCREENING_STEP_DEG, cycles=8, tol=0.01) -> dict:
    """The DoE's ``--fast`` point function: one fast cycle, its responses as a flat dict of numbers (SI).

    Uses the bundled fired curve at ``speed_rpm`` (an operating point of the engine) or the motored curve, the
    declared screening grid :data:`SCREENING_GRID` and step :data:`SCREENING_STEP_DEG`.

    Returns
    -------
    dict
        ``friction_power`` (W, cycle mean, all main bearings), ``friction_power_kW``, ``friction_power_fluid``,
        ``friction_power_asperity`` (W), ``friction_power_MB<b>`` (W), ``min_film_thickness`` (m, over bearings
        and cycle) and ``min_film_thickness_MB<b>``, ``max_film_pressure`` (Pa), ``max_asperity_pressure`` (Pa),
        ``cycles_run``, ``converged`` (1.0 / 0.0), ``wall_time_s``.
    """
    engine = load_engine(engine_path)
    check_positive("speed_rpm", speed_rpm, unit="rpm")
    curve = curve_for(engine, speed_rpm, motored=motored)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = fast_cycle(engine, speed_rpm, curve, viscosity=viscosity_Pa_s, radial_clearance=radial_clearance_m,
                            grid=grid, step_deg=step_deg, cycles=cycles, tol=tol)
    return point_responses(result)
