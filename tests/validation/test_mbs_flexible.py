"""The flexible (Craig-Bampton) crankshaft in the coupled run: cheap interface markers, force and energy balance.

References: the virtual-node marker is checked against Exudyn's own MarkerSuperElementRigid over the ring nodes
(the RBE3 definition: weighted mean translation, least-squares rotation); the global force balance against the
closed-form Newton-Euler crank-train forces (crankehd.loads, exact slider-crank, Heywood 1988 eq. 2.5); the energy
balance is the first law over an interval (drive + gas work = film and structural dissipation + change of
kinetic, strain and gravitational energy). A coarse CMS (3 cm tets, 6 elastic modes + 18 static corrections) is
built in a temporary cache (about 50 s); coarse films and a few tens of degrees keep the CI budget.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from crankehd.config import REFERENCE_ENGINE, load_engine
from crankehd.fem.interfaces import Interface
from crankehd.mbs.flexible import add_crankshaft, interface_kinematics

pytestmark = pytest.mark.slow  # the module fixture builds and couples the FE crankshaft (~16 s)


def _toy_reduced(seed=3):
    """A small duck-typed ReducedCrankshaft: two uneven rings of nodes on a shaft, random mode shapes."""
    rng = np.random.default_rng(seed)
    nodes, interfaces = [], {}
    for name, z in (("MB1", 0.0), ("MB2", 0.09)):
        ang = np.sort(rng.uniform(0.0, 2 * np.pi, 14))
        ring = np.stack([0.03 * np.cos(ang), 0.03 * np.sin(ang), z + rng.uniform(-2e-3, 2e-3, 14)], 1)
        idx = np.arange(len(nodes), len(nodes) + 14)
        nodes.extend(ring)
        w = rng.uniform(0.5, 1.5, 14)
        w /= w.sum()
        axis = np.array([0.0, 0.0, z])
        interfaces[name] = Interface(nodes=idx, weights=w, axis_point=axis, offset=axis - w @ ring)
    nodes.extend(rng.uniform(-0.03, 0.03, (10, 3)) + [0, 0, 0.045])
    nodes = np.array(nodes)
    n3 = 3 * len(nodes)
    modes = rng.normal(size=(n3, 5)) * 1e-2
    import scipy.sparse as sp
    M = sp.diags(np.full(n3, 0.5))
    K = sp.diags(np.full(n3, 1e6))
    return SimpleNamespace(nodes=nodes, modes=modes, n_modes=5, interfaces=interfaces, M=M, K=K,
                           trigs6=np.zeros((0, 6), int), ffrf_data={}, reduced_frequencies=np.array([300.0]))


def test_virtual_markers_match_ring_markers():
    """Virtual 4-node markers = Exudyn's ring markers (position and rotation) at a deformed state, to 1e-12."""
    import exudyn as exu

    from crankehd.fem.reduced import add_to_mbs

    red = _toy_reduced()
    q = np.random.default_rng(7).normal(size=red.n_modes) * 0.5
    outputs = []
    for adder in (add_to_mbs, add_crankshaft):
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        body = adder(mbs, red, rigid_body_node_type="NodeType.RotationRxyz")
        mbs.SetNodeParameter(body.modal_node, "initialCoordinates", q.tolist())
        mbs.Assemble()
        cfg = exu.ConfigurationType.Initial
        outputs.append({n: (np.array(mbs.GetMarkerOutput(m, exu.OutputVariableType.Position, configuration=cfg)),
                            np.array(mbs.GetMarkerOutput(m, exu.OutputVariableType.RotationMatrix,
                                                         configuration=cfg)))
                        for n, m in body.markers.items()})
    for name in red.interfaces:
        (p0, R0), (p1, R1) = outputs[0][name], outputs[1][name]
        assert np.abs(p0 - red.interfaces[name].axis_point).max() > 1e-4  # the state is really deformed
        assert np.abs(R0 - np.eye(3).ravel()).max() > 1e-3
        assert np.allclose(p0, p1, atol=1e-12, rtol=0)
        assert np.allclose(R0, R1, atol=1e-12, rtol=0)


def test_interface_kinematics_of_a_rigid_motion():
    """A mode that moves the ring rigidly (translation t, rotation r) gives T = t and R = r exactly."""
    red = _toy_reduced()
    t, r = np.array([1e-3, -2e-3, 5e-4]), np.array([3e-3, 1e-3, -2e-3])
    itf = red.interfaces["MB1"]
    x = red.nodes[itf.nodes]
    u = t + np.cross(r, x - itf.weights @ x)
    modes = np.zeros_like(red.modes)
    for k, n in enumerate(itf.nodes):
        modes[3 * n:3 * n + 3, 0] = u[k]
    red.modes = modes
    T, R = interface_kinematics(red, "MB1")
    assert np.allclose(T[:, 0], t, atol=1e-15)
    assert np.allclose(R[:, 0], r, atol=1e-15)


@pytest.fixture(scope="module")
def coarse_reduced(tmp_path_factory):
    from crankehd.fem.reduced import reduced_crankshaft
    from crankehd.geometry import load_geometry
    mp = pytest.MonkeyPatch()
    mp.setenv("CRANKEHD_CACHE", str(tmp_path_factory.mktemp("cms")))
    g = load_geometry(REFERENCE_ENGINE).with_values(main_fillet_radius=0.005, pin_fillet_radius=0.005,
                                                     interface_band_width=0.008)
    r = reduced_crankshaft(None, geometry=g, mesh_size=0.03, fixed_interface_modes=2, modes=6)
    yield r
    mp.undo()


@pytest.fixture(scope="module")
def flexible_fired_run(coarse_reduced):
    """1600 rpm fired, flexible crank on coarse films: 20 deg run-in from 120 deg, then 60 deg over the firing of
    cylinder 3 (180 deg), 0.25 deg steps."""
    from crankehd.engine import engine_bearings, film_solvers
    from crankehd.loads import curve_for
    from crankehd.mbs.coupling import EHDBearings
    from crankehd.mbs.model import build_crank_train
    from crankehd.mbs.simulate import Integrator
    engine = load_engine()
    curve = curve_for(engine, 1600.0)
    bearings, oil = engine_bearings(engine, grid=(24, 3))
    # the bare crank: on this coarse test mesh (0.03 m, 2 fixed-interface vectors) a body jointed at NOSE or FLANGE
    # sets the journals oscillating at the step scale (m/s); the default mesh does not (test_mbs_flywheel.py)
    model = build_crank_train(engine, curve, 1600.0, start_angle_deg=120.0, crankshaft="flexible",
                              reduced=coarse_reduced, attachments=False)
    law = EHDBearings(film_solvers(bearings, oil))
    integ = Integrator(model, law, step_deg=0.25)
    integ.advance(20.0)
    start = len(integ.samples)
    integ.advance(60.0)
    return engine, curve, model, integ.samples[start - 1:]


def test_flexible_force_balance_on_films(flexible_fired_run, bearing_force_balance):
    """Sum of the five film loads = applied gas, inertia and gravity forces, within 1% of the peak.
    Measured 0.44% with the 38-coordinate basis of the default mesh (the rest: the crank's elastic vibration)."""
    deviation, peak = bearing_force_balance(*flexible_fired_run)
    assert peak > 5e4
    assert deviation < 0.01 * peak


def test_flexible_momentum_balance_of_the_whole_train(flexible_fired_run):
    """Newton's second law of crankshaft + rods + pistons: the recorded film loads equal gas + gravity + guide
    reactions - sum of m a_cg of all bodies (crankehd.mbs.force_balance), to the multibody Newton's 10 N
    tolerance: the film forces in the results are the ones that acted. Bound 1e-3 of the peak."""
    from crankehd.mbs.balances import force_balance
    engine, curve, model, samples = flexible_fired_run
    fb = force_balance(samples, model)
    assert fb["peak_applied_N"] > 5e4
    assert fb["relative"] < 1e-3, fb
    assert fb["relative_closed_form"] < 0.01, fb


def test_flexible_energy_balance_on_films(flexible_fired_run):
    """Drive + gas work = film + structural dissipation + change of kinetic, strain and gravitational energy,
    within 2% of the film dissipation. Measured 0.002% (default mesh, 38 coordinates)."""
    from crankehd.mbs.balances import energy_balance
    engine, curve, model, samples = flexible_fired_run
    e = energy_balance(samples, model)
    assert e["bearing_dissipation_J"] > 1.0
    assert e["structural_dissipation_J"] > 0.0
    assert abs(e["residual_J"]) < 0.02 * e["bearing_dissipation_J"], e



def test_structural_damping_ratio_comes_from_the_engine_toml(coarse_reduced):
    """The crank's stiffness-proportional damping beta = 2 zeta / omega_1 takes zeta from the engine's
    [crankshaft] structural_damping_ratio (0.02 in the reference TOML); an explicit value overrides it."""
    import dataclasses
    from crankehd.errors import InputError
    from crankehd.loads import curve_for
    from crankehd.mbs.model import build_crank_train
    engine = load_engine()
    assert engine.crankshaft.structural_damping_ratio == pytest.approx(0.02)
    curve = curve_for(engine, 1600.0)
    omega1 = 2.0 * np.pi * float(coarse_reduced.reduced_frequencies[0])
    soft = dataclasses.replace(engine, crankshaft=dataclasses.replace(engine.crankshaft,
                                                                      structural_damping_ratio=0.01))
    for eng, zeta in ((engine, 0.02), (soft, 0.01)):
        model = build_crank_train(eng, curve, 1600.0, crankshaft="flexible", reduced=coarse_reduced)
        assert model.flexible[1].stiffness_damping == pytest.approx(2.0 * zeta / omega1, rel=1e-12)
    model = build_crank_train(engine, curve, 1600.0, crankshaft="flexible", reduced=coarse_reduced,
                              modal_damping_ratio=0.03)
    assert model.flexible[1].stiffness_damping == pytest.approx(0.06 / omega1, rel=1e-12)
    with pytest.raises(InputError, match="modal_damping_ratio"):
        build_crank_train(engine, curve, 1600.0, crankshaft="flexible", reduced=coarse_reduced,
                          modal_damping_ratio=0.7)


def test_friction_torque_check_passes_petroff_and_flags_the_measured_runaway():
    """The plausibility bound of the film friction torque (crankehd.mbs.friction_check.friction_torque_bound).

    Reference: Petroff's law, the friction torque of a centred full film T = 2 pi eta omega R^3 L / c (Petroff
    1883; e.g. Hamrock, Schmid & Jacobson, Fundamentals of Fluid Film Lubrication, 2004, Petroff equation): MB1
    at 1600 rpm, 9.6 mPa s, 42.5 um gives 0.533 N m; the film solver's centred journal must agree within 2 %
    (measured 0.26 %) and pass the check. The failing state is the one measured on the flexible crank at 90x24,
    firing TDC, before the oil had a limiting shear stress (MB1: load 44.8 kN, 1.41 um, 984 MPa, friction torque
    -1548 N m, a friction coefficient of 0.86): it must be refused with the bearing named."""
    from crankehd.engine import engine_bearings, film_solvers
    from crankehd.errors import ConvergenceError
    from crankehd.mbs.friction_check import check_friction_torque, friction_torque_bound
    engine = load_engine()
    bearings, oil = engine_bearings(engine, grid=(36, 9))
    b = bearings[0]
    omega = 1600.0 * np.pi / 30.0
    radius = 0.5 * b.diameter
    petroff = 2.0 * np.pi * oil.viscosity * omega * radius**3 * b.width / b.radial_clearance
    res = film_solvers([b], oil)[0].evaluate(0.0, 0.0, 0.0, 0.0, omega, tangent=False)
    assert abs(-res.friction_torque - petroff) < 0.02 * petroff, (res.friction_torque, petroff)
    check_friction_torque("MB1", b, res)   # a plausible film passes
    assert friction_torque_bound(b, 0.0) > 100.0 * petroff
    runaway = SimpleNamespace(force=np.array([7293.0, 44211.0]), friction_torque=-1548.3,
                              min_film_thickness=1.41e-6, max_pressure=984e6)
    with pytest.raises(ConvergenceError, match=r"MB1: film friction torque -1548 N m exceeds"):
        check_friction_torque("MB1", b, runaway)
    # the same torque at ten times the load (a friction coefficient of 0.09) is plausible
    check_friction_torque("MB1", b, SimpleNamespace(force=np.array([0.0, 4.4e5]), friction_torque=-1548.3,
                                                    min_film_thickness=1.41e-6, max_pressure=984e6))


def test_edge_relief_profile_closed_form_and_in_the_film():
    """The shells' edge relief (engine TOML, declared): the cell values are the parabola
    depth ((|z| - (W/2 - L)) / L)^2 outside W/2 - L and 0 inside, on every bearing and angle; in the film the
    relief opens the gap by exactly its value: a centred journal tilted by 1 mrad (slow spin, so pressures and
    lining deformation are negligible, < 10 nm) has its thinnest film at the edge, c - tilt (W/2) cos(pi / n_circ)
    + the relief there."""
    from crankehd.engine import edge_relief_profile, engine_bearings, film_solvers
    engine = load_engine()
    mb = engine.main_bearings
    depth, length = mb.edge_relief_depth, mb.edge_relief_length
    assert 0.0 < depth < 0.5 * mb.radial_clearance and 0.0 < length < 0.5 * min(mb.widths)
    grid = (36, 12)
    flat, oil = engine_bearings(engine, grid=grid, edge_relief_depth=0.0)
    relieved, _ = engine_bearings(engine, grid=grid)
    for b, w in zip(relieved, mb.widths):
        z = b.cell_z()
        expected = np.where(np.abs(z) > w / 2 - length, depth * ((np.abs(z) - (w / 2 - length)) / length) ** 2, 0.0)
        assert np.allclose(b.profile_array(), expected[None, :], atol=1e-15, rtol=0)
        assert np.allclose(edge_relief_profile(w, grid[1], depth, length), expected, atol=1e-15, rtol=0)
    tilt = 1e-3
    h = []
    for b in (flat[4], relieved[4]):
        res = film_solvers([b], oil)[0].evaluate(0.0, 0.0, 0.0, 0.0, 1.0, tilt=(0.0, tilt))
        h.append(res.min_film_thickness)
    z_edge = relieved[4].width / 2
    c = mb.radial_clearance
    # thinnest film: on the first circumferential cell, half a cell (pi / n_circ) from the tilt plane; flat: at the
    # edge; relieved: the least of the cell centres and the edge, where the relief is the edge film's quadratic
    # extrapolation of the three edge cells' profile (the relief's slope meets the tilt 2.5 mm inside the edge)
    tilt_gap = tilt * np.cos(np.pi / grid[0])
    assert h[0] == pytest.approx(c - tilt_gap * z_edge, abs=1e-8)
    prof = relieved[4].profile_array()[0]
    z_cells = np.abs(relieved[4].cell_z())
    # the quadratic through the three edge cells' (distance x, relief) at the edge x = 0 (Lagrange)
    x = z_edge - z_cells[:3]
    weights = [x[1] * x[2] / ((x[1] - x[0]) * (x[2] - x[0])), x[0] * x[2] / ((x[0] - x[1]) * (x[2] - x[1])),
               x[0] * x[1] / ((x[0] - x[2]) * (x[1] - x[2]))]
    edge_relief = float(np.dot(weights, prof[:3]))
    candidates = np.r_[c - tilt_gap * z_cells + prof, c - tilt_gap * z_edge + edge_relief]
    assert h[1] == pytest.approx(candidates.min(), abs=1e-8)
    assert h[1] > h[0] + 0.5 * prof[0]


def test_edge_relief_bad_input_names_the_field(tmp_path):
    from crankehd.errors import InputError
    text = REFERENCE_ENGINE.read_text()
    bad = text.replace("shell_edge_relief_depth_m = { value = 5e-6", "shell_edge_relief_depth_m = { value = 30e-6")
    bad = bad.replace("range = [0.0, 15e-6]", "range = [0.0, 40e-6]")
    path = tmp_path / "engine.toml"
    path.write_text(bad)
    with pytest.raises(InputError, match="shell_edge_relief_depth_m"):
        load_engine(path)


@pytest.mark.parametrize("start_deg", [120.0, 270.0])
def test_flexible_crank_starts_at_any_crank_angle(coarse_reduced, start_deg):
    """Exudyn keeps the flexible body's start rotation as Rxyz angles in (-180, 180] deg; the drive must still
    hold the crank at the prescribed angle start + omega t (before the fix a start at 270 deg wound the drive
    spring by a full turn and the first film solve failed). Linear bearings, 2 deg."""
    from crankehd.loads import curve_for
    from crankehd.mbs.check_laws import LinearBearings
    from crankehd.mbs.model import build_crank_train
    from crankehd.mbs.simulate import Integrator
    engine = load_engine()
    model = build_crank_train(engine, curve_for(engine, 1600.0), 1600.0, start_angle_deg=start_deg,
                              crankshaft="flexible", reduced=coarse_reduced)
    integ = Integrator(model, LinearBearings(), step_deg=0.5)
    integ.advance(2.0)
    for s in integ.samples:
        assert s.crank_angle == pytest.approx(model.crank_angle(s.t), abs=1e-3)  # rad
        assert abs(s.drive_torque) < 5e3  # N m; a full turn of wind-up would be 2 pi x the drive stiffness
