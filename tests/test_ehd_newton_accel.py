"""Acceleration of the warm-started film Newton (issue 3, Speed): the row-scaled chord matrix D A0
(solver.CHORD_ROW_SCALE, film.chord_row_scale) changes how the Newton gets to the discrete solution, not the
solution: checked on a dynamically loaded orbit of the benchmark kind (90x24 grooved bearing, eccentricity
0.3 -> 0.95, three trial states per step as a multibody Newton makes them, then commit) against the same solver
without them.

References: the un-accelerated solver, whose converged films are the discrete solution to its stopping
tolerance (STEP_TOL 1e-10 of the peak pressure; ERROR_TOL 1e-11): the forces must agree to 1e-9 relative, the
accuracy issue 3 asks of the speed path; and the accelerated Newton must take no more iterations in total. The
kernel: a Jacobian scaled row-wise by c gives D = c exactly.
"""

import math

import numpy as np
import pytest

from crankehd.ehd import Bearing, FilmSolver, Groove, Lubricant
from crankehd.ehd import film as K
from crankehd.ehd import solver as S

D, L, C = 0.080, 0.030, 42.5e-6
OMEGA = 1600 * 2 * math.pi / 60
STEPS = 24                      # one 4-stroke cycle at 1600 rpm in 24 steps
EVALUATED = 12                  # the steps run: eccentricity 0.3 -> 0.95 (the high-eccentricity half)


def orbit_state(k, n):
    """Journal centre, velocity and time step of the prescribed orbit (as benchmarks/ehd_solver.py)."""
    s = k / n
    period = 60 / 1600 * 2
    e = (0.3 + 0.65 * math.sin(math.pi * s) ** 2) * C
    de = 0.65 * 2 * math.sin(math.pi * s) * math.cos(math.pi * s) * math.pi / period * C
    ang, da = 2 * math.pi * s, 2 * math.pi / period
    return (e * math.sin(ang), -e * math.cos(ang), de * math.sin(ang) + e * da * math.cos(ang),
            -de * math.cos(ang) + e * da * math.sin(ang), period / n)


def run_orbit(tangent):
    b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(90, 24), grooves=(Groove(270, 90, 0.004),),
                supply_pressure=0.5e6)
    s = FilmSolver(b, Lubricant(viscosity=9.6e-3, density=850.0))
    x, y, vx, vy, _ = orbit_state(0, STEPS)
    s.evaluate(x, y, vx, vy, OMEGA)
    s.commit()
    rng = np.random.default_rng(5)
    out = []
    for k in range(1, EVALUATED + 1):
        x, y, vx, vy, dt = orbit_state(k, STEPS)
        for trial in range(3):
            d = rng.normal(size=4) * (1e-3 * C if trial < 2 else 0.0)
            out.append(s.evaluate(x + d[0], y + d[1], vx + d[2] / dt * 0.01, vy + d[3] / dt * 0.01, OMEGA, dt=dt,
                                  tangent=tangent))
        s.commit()
    return out


@pytest.mark.parametrize("name, on, off, tangent", [
    ("row scaling", {"CHORD_ROW_SCALE": True}, {"CHORD_ROW_SCALE": False}, True),
])
def test_acceleration_keeps_the_answers_and_saves_iterations(monkeypatch, name, on, off, tangent):
    runs = {}
    for label, consts in (("on", on), ("off", off)):
        for key, value in consts.items():
            monkeypatch.setattr(S, key, value)
        runs[label] = run_orbit(tangent)
    force = moment = torque = 0.0
    for a, b in zip(runs["on"], runs["off"]):
        scale = np.abs(b.force).max()
        force = max(force, np.abs(a.force - b.force).max() / scale)
        moment = max(moment, np.abs(a.moment - b.moment).max() / (scale * L))
        torque = max(torque, abs(a.friction_torque - b.friction_torque) / abs(b.friction_torque))
    assert max(r.max_pressure for r in runs["off"]) > 5e6     # the orbit reaches the high-eccentricity part
    assert force <= 1e-9 and moment <= 1e-9 and torque <= 1e-9, (name, force, moment, torque)
    it_on = sum(r.iterations for r in runs["on"])
    it_off = sum(r.iterations for r in runs["off"])
    assert it_on <= it_off, (name, it_on, it_off)


def test_row_scale_of_a_row_scaled_jacobian():
    """J = c J0 row-wise (and Jt likewise): D = c in every non-feed row, 1 in feed rows, whatever the column
    coefficients (full-film and cavitated cells); the returned deviation is the rms of D - 1."""
    nt, nz = 12, 4
    indptr, indices, nb, pos = K.build_pattern(nt, nz, False)
    n = nt * nz
    rng = np.random.default_rng(1)
    J0 = rng.uniform(0.5, 2.0, size=indices.shape[0])
    Jt0 = rng.uniform(0.5, 2.0, size=indices.shape[0])
    c = rng.uniform(0.8, 1.25, size=n)
    J, Jt = J0 * c[indices], Jt0 * c[indices]          # entry e sits in row indices[e]
    prim = np.ones(n, dtype=np.bool_)
    prim[::3] = False                                  # some cavitated cells (theta the unknown)
    phia = np.where(prim, 0.1, 0.9)
    phib = np.where(prim, 0.9, 0.1)
    fixed = np.zeros(n, dtype=np.bool_)
    fixed[5] = True
    p0, r0 = 2.0e6, 3.0e-4
    ap0, at0 = np.empty(n), np.empty(n)
    K.fb_coefficients(prim, phia, phib, fixed, True, p0, r0, ap0, at0)
    d = np.empty(n)
    dev = K.chord_row_scale(J, Jt, J0, Jt0, ap0, at0, pos, fixed, d)
    expected = np.where(fixed, 1.0, c)
    assert np.allclose(d, expected, rtol=1e-12)
    assert math.isclose(dev, math.sqrt(np.mean((expected - 1.0) ** 2)), rel_tol=1e-12)
    # a factor outside [1/4, 4] is refused (a cell the low-rank column correction is for)
    J[indices == 7] *= 10.0
    Jt[indices == 7] *= 10.0
    K.chord_row_scale(J, Jt, J0, Jt0, ap0, at0, pos, fixed, d)
    assert d[7] == 1.0
