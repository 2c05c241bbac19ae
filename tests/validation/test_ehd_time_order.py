"""Order of accuracy in time of the film's history terms: implicit Euler (first order) and BDF2 (second order).

Reference: the orders of the backward differentiation formulas (Hairer, Norsett & Wanner, Solving Ordinary
Differential Equations I, 2nd ed., Springer 1993, sec. III.1 and III.5): halving the step divides the error of
BDF1 (implicit Euler) by 2 and of BDF2 by 4. The film is driven along a prescribed journal orbit (that of
``tests/benchmark_orbit.py``: eccentricity 0.3 -> 0.9 -> 0.3 with the line of centres turning once per cycle at
1600 rpm), so the only time discretisation is the film's own: on a compliant lining (Winkler, 1e-13 m/Pa: a few
um of deformation at the peak) the deformation rate of the gap. The error of a run is the largest deviation of
the film force at 16 instants from a run with 8x finer steps; both schemes must also agree on the limit.
"""

import math

import numpy as np
import pytest

from benchmark_orbit import C, D, L, OMEGA, orbit_state
from crankehd.ehd import Bearing, FilmSolver, Groove, Lubricant, SolverOptions

SWING = 0.6   # eccentricity 0.3 -> 0.9 c


def orbit(k, n):
    """Journal centre (m), velocity (m/s) and step (s) at step k of n per cycle."""
    return orbit_state(k, n, SWING)


def forces(n, scheme, cavitation):
    """Film force (N) at 16 equally spaced instants of a cycle run in n steps with the history ``scheme``."""
    bearing = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), grooves=(Groove(270, 90, 0.004),),
                      supply_pressure=0.5e6, housing_compliance=1e-13)
    solver = FilmSolver(bearing, Lubricant(viscosity=9.6e-3, density=850.0),
                        options=SolverOptions(history_scheme=scheme), cavitation=cavitation)
    x, y, vx, vy, _ = orbit(0, n)
    solver.evaluate(x, y, vx, vy, OMEGA)
    solver.commit()
    out = []
    for k in range(1, n + 1):
        x, y, vx, vy, dt = orbit(k, n)
        r = solver.evaluate(x, y, vx, vy, OMEGA, dt=dt, tangent=False)
        solver.commit()
        if k % (n // 16) == 0:
            out.append(np.array(r.force[:2]))
    return np.array(out)


def error(a, ref):
    return float(np.max(np.abs(a - ref)) / np.max(np.abs(ref)))


def test_orders_on_a_compliant_full_film():
    ref = forces(1280, "bdf2", cavitation=False)
    e = {s: [error(forces(n, s, False), ref) for n in (80, 160)] for s in ("euler", "bdf2")}
    order = {s: math.log2(v[0] / v[1]) for s, v in e.items()}
    assert order["euler"] == pytest.approx(1.0, abs=0.2), e
    assert order["bdf2"] == pytest.approx(2.0, abs=0.3), e
    # the same limit: implicit Euler at 640 steps is within its own first-order error of BDF2's reference
    assert error(forces(640, "euler", False), ref) < 0.5 * e["euler"][1], e


def test_bdf2_more_accurate_with_cavitation():
    """With cavitation the moving film-rupture boundary (cell by cell) limits the observed order, but BDF2's error
    at 160 steps per cycle is still a fraction of implicit Euler's."""
    ref = forces(1280, "bdf2", cavitation=True)
    euler, bdf2 = (error(forces(160, s, True), ref) for s in ("euler", "bdf2"))
    assert bdf2 < 0.2 * euler, (euler, bdf2)
