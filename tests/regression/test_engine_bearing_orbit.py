"""Golden regression of the film solver with every physics option of the engine's bearings.

The reference engine's MB1 as the runs build it (rough surfaces, Greenwood-Tripp contact, AlSn lining and housing
compliance, edge relief, grooved shell at 0.5 MPa, Roelands/Dowson-Higginson oil with the limiting shear stress),
on a coarse 36x9 grid, one evaluation per step on a quarter orbit whose eccentricity rises from 0.3 to 1.05 radial
clearances (mixed lubrication: h_min down to -0.6 um, asperity pressures to ~40 MPa) with the journal tilting to
(0.3, 0.6) mrad: 60 evaluations, each with the force tangent and the friction tangent. The benchmark orbit
(test_benchmark_orbit.py) has a smooth rigid shell and a constant-property oil, so this one covers the
roughness, contact, compliance, piezoviscous and limiting-shear code paths.

Tolerance and its reason as in test_benchmark_orbit.py: ``RTOL = 1e-9`` of each quantity's largest magnitude
over the 60 evaluations (round-off only), the Newton iteration counts exactly. Regenerate only for a stated,
intended change: ``python tests/regression/make_golden.py engine``.
"""

import math

import numpy as np

from golden_io import compare, read

RTOL = 1e-9
STEPS, EVALUATED = 120, 60   # a quarter of the line of centres' turn, eccentricity 0.3 -> 1.05 c
SPEED_RPM = 1600.0

SCALARS = ("friction_torque", "friction_torque_fluid", "friction_torque_asperity", "friction_torque_shell",
           "friction_torque_full_film", "friction_power", "min_film_thickness", "min_film_angle", "min_film_z",
           "max_pressure", "max_asperity_pressure", "asperity_load", "supply_flow", "side_flow")
ARRAYS = ("force", "moment", "fluid_force", "asperity_force", "stiffness", "damping", "friction_stiffness",
          "friction_damping", "spin_derivative")


def engine_film_solver():
    """A FilmSolver of the reference engine's MB1 and oil on a 36x9 grid (adapt the import here only)."""
    from crankehd.engine import engine_bearings
    from crankehd.config import load_engine
    from crankehd.ehd import FilmSolver, SolverOptions

    from conftest import ROOT

    # the uniform grid the golden values were made on (the graded grid: tests/validation/test_ehd_graded_grid.py)
    bearings, oil = engine_bearings(load_engine(ROOT / "models" / "reference_engine.toml"), grid=(36, 9),
                                    axial_grading=1.0)
    # ... and the implicit Euler history they were made with (BDF2's order: tests/validation/test_ehd_time_order.py)
    return FilmSolver(bearings[0], oil, options=SolverOptions(history_scheme="euler"))


def orbit_state(k, c):
    """Journal centre (m), velocity (m/s), tilt (rad), tilt rate (rad/s) and time step (s) of step k."""
    period = 60.0 / SPEED_RPM * 2.0
    s = k / STEPS
    e = (0.3 + 0.75 * math.sin(math.pi * s) ** 2) * c
    de = 0.75 * 2.0 * math.sin(math.pi * s) * math.cos(math.pi * s) * math.pi / period * c
    ang, da = math.pi + 0.5 * math.pi * s, 0.5 * math.pi / period
    x, y = e * math.sin(ang), -e * math.cos(ang)
    vx = de * math.sin(ang) + e * da * math.cos(ang)
    vy = -de * math.cos(ang) + e * da * math.sin(ang)
    tilt = (0.3e-3 * math.sin(math.pi * s), 0.6e-3 * math.sin(math.pi * s))
    rate = (0.3e-3 * math.pi / period * math.cos(math.pi * s), 0.6e-3 * math.pi / period * math.cos(math.pi * s))
    return x, y, vx, vy, tilt, rate, period / STEPS


def engine_orbit_values():
    """The compared quantities of the 60 evaluations: name -> array (evaluation first)."""
    solver = engine_film_solver()
    c = solver.bearing.radial_clearance
    omega = SPEED_RPM * 2.0 * math.pi / 60.0
    x, y, vx, vy, _, _, _ = orbit_state(0, c)
    solver.evaluate(x, y, vx, vy, omega)
    solver.commit()
    out = []
    for k in range(1, EVALUATED + 1):
        x, y, vx, vy, tilt, rate, dt = orbit_state(k, c)
        out.append(solver.evaluate(x, y, vx, vy, omega, dt=dt, tilt=tilt, tilt_rate=rate, tangent=True,
                                   friction_tangent=True))
        solver.commit()
    values = {name: np.array([getattr(r, name) for r in out], dtype=float) for name in SCALARS + ARRAYS}
    values["iterations"] = np.array([r.iterations for r in out], dtype=float)
    return values


def test_engine_bearing_orbit_matches_golden():
    golden = read("engine_bearing_orbit")
    new = engine_orbit_values()
    assert compare({"iterations": golden.pop("iterations")}, {"iterations": new.pop("iterations")}, 0.0) == []
    problems = compare(golden, new, RTOL)
    assert problems == [], "engine bearing orbit differs from the golden file:\n" + "\n".join(problems)
