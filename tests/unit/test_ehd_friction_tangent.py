"""The analytic friction-torque row and spin column of FilmSolver.evaluate(friction_tangent=True) against central
finite differences of fully converged solves (the reference the force tangent is checked against too:
better than 1e-6 relative). Steps, chosen by their measured convergence to the analytic value (steps 10x larger,
equal, 10x smaller): positions 3e-10 m and tilts 3e-8 rad (in the rough lined bearing d Tf / d y curves so fast
that 1e-9 m, the force tangent's step, left a truncation error of 8e-7 relative), journal speed 1e-2 rad/s,
velocities 1e-7 m/s and tilt rates 1e-5 rad/s (in the piezoviscous quasi-steady state a cell near the cavitation
boundary made 1e-6 m/s leave 2e-5, 1e-7 m/s 2e-7)."""

import math

import numpy as np
import pytest

from crankehd.ehd import Bearing, FilmSolver, Groove, Lubricant
from crankehd.ehd.contact import composite_modulus, greenwood_tripp_K
from tangent_check import perturbed

D, C, L = 0.080, 42.5e-6, 0.030
OMEGA = 1600 * 2 * math.pi / 60
STEPS = {"x": 3e-10, "y": 3e-10, "tilt0": 3e-8, "tilt1": 3e-8, "vx": 1e-7, "vy": 1e-7, "rate0": 1e-5,
         "rate1": 1e-5, "omega_journal": 1e-2}


def _fd(solver, state, name):
    h = STEPS[name]
    out = []
    for sgn in (1.0, -1.0):
        r = solver.evaluate(**perturbed(state, name, sgn * h), tangent=False)
        out.append(np.r_[r.force, r.moment, r.friction_torque])
    return (out[0] - out[1]) / (2 * h)


def _case(name):
    if name == "smooth_constant_oil":
        b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), grooves=(Groove(270.0, 90.0, 0.004),),
                    supply_pressure=0.5e6)
        lub = Lubricant(viscosity=9.6e-3, density=850.0)
        state = dict(x=9e-6, y=-33e-6, vx=0.004, vy=-0.01, omega_journal=OMEGA, tilt=(1e-4, -5e-5),
                     tilt_rate=(0.01, 0.0), dt=1e-4)
    elif name == "rough_lining_limiting_shear":
        # rough (unequal: shear flow and shear stress factor phi_fs), asperity contact, lining, the limiting shear
        # stress of the reference engine oil (tau_L0 2 MPa, gamma_L 0.075), the shell turning (the state of
        # test_ehd_solver's unequal-roughness tangent test)
        k_gt = greenwood_tripp_K(0.04, 1e-3)[0]
        b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), grooves=(Groove(270.0, 90.0, 0.004),),
                    supply_pressure=0.5e6, journal_roughness=1.5e-6, shell_roughness=0.3e-6,
                    asperity_k=float(k_gt), composite_modulus=float(composite_modulus(210e9, 0.3, 70e9, 0.33)),
                    lining_thickness=0.5e-3, lining_modulus=70e9, lining_poisson=0.33)
        lub = Lubricant(viscosity=9.6e-3, density=850.0, limiting_shear_stress_0=2e6,
                        limiting_shear_pressure_coefficient=0.075)
        state = dict(x=8e-6, y=-38e-6, vx=0.01, vy=-0.004, omega_journal=OMEGA, omega_shell=-30.0,
                     tilt=(1e-4, -2e-4), tilt_rate=(0.02, 0.01), dt=1e-4)
    else:
        # piezoviscous, compressible oil, quasi-steady, with a limiting shear stress lowered to 2 kPa so that
        # the cap is active (it lowers the torque by 1.2 %; the engine oil's 2 MPa is far above these stresses)
        b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), grooves=(Groove(270.0, 90.0, 0.004),),
                    supply_pressure=0.5e6)
        lub = Lubricant(viscosity=9.6e-3, density=850.0, piezoviscous=True, compressible=True,
                        limiting_shear_stress_0=2e3, limiting_shear_pressure_coefficient=0.075)
        state = dict(x=10e-6, y=-30e-6, vx=0.001, vy=-0.002, omega_journal=OMEGA, tilt=(2e-4, 1e-4),
                     tilt_rate=(0.0, 0.01), dt=None)
    return b, lub, state


@pytest.mark.parametrize("case", ["smooth_constant_oil", "rough_lining_limiting_shear", "piezo_limiting_shear"])
def test_friction_row_and_spin_column_match_finite_differences(case):
    b, lub, state = _case(case)
    s = FilmSolver(b, lub)
    if state["dt"] is not None:
        s.evaluate(**{**state, "dt": None})
        s.commit()
    ref = s.evaluate(**state, friction_tangent=True)
    plain = s.evaluate(**perturbed(state, "x", 0.0), tangent=True)     # the cached answer, same force tangent
    assert np.array_equal(ref.stiffness, plain.stiffness)
    names = ["x", "y", "tilt0", "tilt1", "vx", "vy", "rate0", "rate1", "omega_journal"]
    fd = np.column_stack([_fd(s, state, n) for n in names])         # rows Fx, Fy, Mx, My, Tf
    an_row = np.r_[ref.friction_stiffness, ref.friction_damping]
    for cols in (slice(0, 2), slice(2, 4), slice(4, 6), slice(6, 8)):
        scale = np.abs(fd[4, cols]).max()
        assert np.abs(an_row[cols] - fd[4, cols]).max() <= 1e-6 * scale, (case, cols, an_row[cols], fd[4, cols])
    for rows in (slice(0, 2), slice(2, 4), slice(4, 5)):
        scale = np.abs(fd[rows, 8]).max()
        assert np.abs(ref.spin_derivative[rows] - fd[rows, 8]).max() <= 1e-6 * scale, (case, rows)
    assert ref.asperity_load > 0 if case == "rough_lining_limiting_shear" else True


def test_friction_tangent_only_when_asked():
    b, lub, state = _case("smooth_constant_oil")
    s = FilmSolver(b, lub)
    r = s.evaluate(**{**state, "dt": None})
    assert r.friction_stiffness is None and r.friction_damping is None and r.spin_derivative is None
    r2 = s.evaluate(**{**state, "dt": None}, friction_tangent=True)      # not taken from the cache: solved
    assert r2.spin_derivative.shape == (5,) and r2.friction_stiffness.shape == (4,) and r2.stiffness is not None
    np.testing.assert_allclose(r2.force, r.force, rtol=1e-9)
