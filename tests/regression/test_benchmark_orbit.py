"""Golden regression of the film solver on the benchmark orbit (``tests/benchmark_orbit.py``).

The first 20 steps of the orbit in 40 steps per cycle (eccentricity 0.3 -> 0.95, the line of centres turning by
half a turn), 3 trial states per step as a multibody Newton makes them, each with the adjoint tangent: 60
evaluations. Every evaluation's force, moment, friction torques, minimum film, peak pressures, flows, stiffness
and damping are compared with ``golden/benchmark_orbit.json``, made with the baseline code before the reshape.

Tolerance: ``RTOL = 1e-9`` of each quantity's largest magnitude over the 60 evaluations. A reshape that moves
code but keeps the arithmetic gives identical numbers; the margin allows round-off only (a reordered sum, a
different BLAS path: ~1e-15 per operation, amplified by the Newton iterations and the condition of the tangent
solves to well below 1e-10). Newton's own tolerance would be ~1e-8 and is *not* allowed: a change that stops
Newton at another iterate is a change of results and must be stated. Scaling by the array's maximum keeps the
round-off components that are near zero (the moment of the aligned journal, ~1e-15 N m) from failing on their
own relative error.

Regenerate only for a stated, intended change of physics or numerics: ``python tests/regression/make_golden.py
orbit``.
"""

import numpy as np

from golden_io import compare, read

RTOL = 1e-9
STEPS, EVALUATED = 40, 20

SCALARS = ("friction_torque", "friction_torque_fluid", "friction_torque_asperity", "friction_torque_shell",
           "friction_torque_full_film", "friction_power", "min_film_thickness", "min_film_angle", "max_pressure",
           "max_asperity_pressure", "asperity_load", "supply_flow", "side_flow")
ARRAYS = ("force", "moment", "fluid_force", "asperity_force", "stiffness", "damping")


def orbit_values():
    """The compared quantities of the orbit's 60 evaluations: name -> array (evaluation first)."""
    from benchmark_orbit import run_orbit
    from crankehd.ehd import SolverOptions

    # the implicit Euler history the golden values were made with (BDF2's order: test_ehd_time_order.py)
    out, _ = run_orbit(STEPS, evaluated=EVALUATED, tangent=True, options=SolverOptions(history_scheme="euler"))
    values = {name: np.array([getattr(r, name) for r in out], dtype=float) for name in SCALARS + ARRAYS}
    values["iterations"] = np.array([r.iterations for r in out], dtype=float)
    return values


def test_benchmark_orbit_matches_golden():
    golden = read("benchmark_orbit")
    new = orbit_values()
    # Newton iteration counts must be the same exactly (rtol 0): another count is another iterate
    assert compare({"iterations": golden["iterations"]}, {"iterations": new.pop("iterations")}, 0.0) == []
    golden.pop("iterations")
    problems = compare(golden, new, RTOL)
    assert problems == [], "benchmark orbit differs from the golden file:\n" + "\n".join(problems)
