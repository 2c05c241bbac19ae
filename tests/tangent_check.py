"""Central differences of converged film solves, the reference the film's tangents are checked against; and the
comparison of two film results that must agree (forces, film, tangents)."""

import numpy as np


def perturbed(state, name, h):
    """``state`` (FilmSolver.evaluate keywords) with ``name`` moved by h: x, y, vx, vy, omega_journal, tilt0/1,
    rate0/1 (the tilt and its rate, rad and rad/s)."""
    s = dict(state)
    tilt, rate = list(s["tilt"]), list(s["tilt_rate"])
    if name.startswith("tilt"):
        tilt[int(name[-1])] += h
    elif name.startswith("rate"):
        rate[int(name[-1])] += h
    else:
        s[name] += h
    s["tilt"], s["tilt_rate"] = tuple(tilt), tuple(rate)
    return s


def central_differences(solver, state, steps):
    """d(Fx, Fy, Mx, My, friction torque)/d(each of ``steps``' names) (5, len(steps)) by central differences."""
    columns = []
    for name, h in steps.items():
        out = [solver.evaluate(**perturbed(state, name, sgn * h), tangent=False) for sgn in (1, -1)]
        a, b = (np.r_[o.force, o.moment, o.friction_torque] for o in out)
        columns.append((a - b) / (2 * h))
    return np.column_stack(columns)


def assert_tangent_matches(result, fd, rel):
    """The analytic stiffness, damping, friction row and spin column of ``result`` against ``fd`` (the columns x,
    y, tilt0, tilt1, vx, vy, rate0, rate1, omega_journal), block by block within ``rel`` of each block's largest."""
    an = np.vstack([np.hstack([result.stiffness, result.damping]),
                    np.r_[result.friction_stiffness, result.friction_damping]])
    an = np.hstack([an, result.spin_derivative[:, None]])
    for rows in (slice(0, 2), slice(2, 4), slice(4, 5)):
        for cols in (slice(0, 2), slice(2, 4), slice(4, 6), slice(6, 8), slice(8, 9)):
            scale = np.abs(fd[rows, cols]).max()
            assert np.abs(an[rows, cols] - fd[rows, cols]).max() <= rel * scale, (rows, cols)


TANGENTS = ("stiffness", "damping", "friction_stiffness", "friction_damping", "spin_derivative")


def assert_same_film(result, reference, clearance):
    """Forces and moments within 1e-9 (relative, and of the largest force), the gap field within 1e-9 of the
    radial clearance (m) and every tangent block within 1e-6 of its largest entry: ``result`` against
    ``reference`` (both evaluated with ``fields=True, friction_tangent=True``)."""
    np.testing.assert_allclose(np.r_[result.force, result.moment], np.r_[reference.force, reference.moment],
                               rtol=1e-9, atol=1e-9 * np.abs(reference.force).max())
    np.testing.assert_allclose(result.fields["h"], reference.fields["h"], rtol=0, atol=1e-9 * clearance)
    for name in TANGENTS:
        an, ref = getattr(result, name), getattr(reference, name)
        np.testing.assert_allclose(an, ref, rtol=0, atol=1e-6 * np.abs(ref).max(), err_msg=name)
