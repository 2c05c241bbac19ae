"""Crank train on EHD films (EHDBearings, docs/coupling.md): sign convention, energy balance, short end-to-end CLI run.

Coarse film grids and a few tens of degrees (CI budget); full-cycle numbers: benchmarks/RESULTS.md.
References: energy balance = first law over an interval for the whole mechanism (drive work + gas work =
film dissipation + change of kinetic and gravitational energy); global force balance against the closed-form
Newton-Euler crank-train forces (crankehd.loads, exact slider-crank, Heywood 1988 eq. 2.5).
"""

import json

import math

import numpy as np
import pytest

from crankehd.engine import engine_bearings, film_solvers
from crankehd.config import load_engine
from crankehd.loads import PressureCurve, curve_for
from crankehd.mbs.coupling import EHDBearings
from crankehd.mbs.balances import energy_balance
from crankehd.mbs.model import build_crank_train
from crankehd.mbs.simulate import Integrator

GRID = (24, 3)


@pytest.fixture(scope="module")
def engine():
    return load_engine()


def _ehd(engine, grid=GRID):
    bearings, oil = engine_bearings(engine, grid=grid)
    return EHDBearings(film_solvers(bearings, oil))


def test_static_side_load_moves_journal_toward_it(engine):
    """No gas force; 8 kN on journal 3 toward +x: the journals move toward +x and MB3 pushes its shell to +x."""
    flat = PressureCurve(np.radians(np.arange(-360.0, 360.0, 10.0)), np.full(72, engine.crankcase_pressure),
                         "no gas force")
    model = build_crank_train(engine, flat, 1600.0)
    from exudyn import itemInterface as ii
    model.mbs.AddLoad(ii.LoadForceVector(markerNumber=model.bearing_journal_markers[2],
                                         loadVector=[8000.0, 0.0, 0.0]))
    integ = Integrator(model, _ehd(engine), step_deg=1.0)
    integ.advance(40.0)
    last = integ.samples[-1]
    c = engine.main_bearings.radial_clearance
    x3, y3 = last.journal[2, :2]
    assert x3 > 0.2 * c
    assert last.bearing[2, 0] > 0.5 * np.hypot(*last.bearing[2, :2])  # MB3 load on the shell points to +x
    assert np.all(last.journal[:, 0] > 0.0)


@pytest.fixture(scope="module")
def fired_run(engine):
    """1600 rpm fired on coarse films: 30 deg run-in from 120 deg, then 60 deg over the firing of cylinder 3
    (180 deg)."""
    curve = curve_for(engine, 1600.0)
    model = build_crank_train(engine, curve, 1600.0, start_angle_deg=120.0)
    law = _ehd(engine)
    integ = Integrator(model, law, step_deg=1.0)
    integ.advance(30.0)
    start = len(integ.samples)
    integ.advance(60.0)
    return engine, curve, model, law, integ.samples[start - 1:]


def test_energy_balance_on_films(fired_run):
    """Drive + gas work = film dissipation + mechanical-energy change, within 2% of the film dissipation."""
    engine, curve, model, law, samples = fired_run
    e = energy_balance(samples, model)
    assert e["bearing_dissipation_J"] > 1.0
    assert abs(e["residual_J"]) < 0.02 * e["bearing_dissipation_J"], e


def test_force_balance_on_films(fired_run, bearing_force_balance):
    """Sum of the five film loads = applied gas, inertia and gravity forces, within 1% of the peak."""
    engine, curve, model, law, samples = fired_run
    deviation, peak = bearing_force_balance(engine, curve, model, samples)
    assert peak > 5e4
    assert deviation < 0.01 * peak


def test_film_friction_resists_rotation(fired_run):
    engine, curve, model, law, samples = fired_run
    # the journal-on-shell z-torque is minus the friction torque on the journal: > 0 when friction resists
    assert all(np.all(s.bearing[:, 5] > 0.0) for s in samples)
    assert all(np.all(s.bearing_power > -1e-6 * np.abs(s.bearing_power).max()) for s in samples[1:])


def test_cli_run_short(tmp_path, capsys):
    from crankehd.cli import main
    out = tmp_path / "run"
    # the command's default crank train (the flexible crankshaft) in the rigid block on a coarse film: 24x5 (16x3
    # failed in the first film solve of the flexible crank, centred start with the shell edge relief; 24x5 runs
    # in ~3 s). The default flexible block's computed compliance needs 34x6 cells and the block FE (about 100 s
    # cold): its coupled runs are tests/validation/test_mbs_flexible.py and test_engine_bore_compliance.py, on
    # a coarse block
    code = main(["run", "models/reference_engine.toml", "--speed", "1600", "--cycles", "1", "--degrees", "10",
                 "--block", "rigid", "--grid", "24x5", "--step-deg", "1", "--run-in-deg", "0", "--out", str(out),
                 "--no-progress", "--no-plots"])
    assert code == 3  # one cycle cannot show the periodic state
    captured = capsys.readouterr()
    assert "periodic state not checked" in captured.out and "nan" not in captured.out.lower()
    assert "preparing the flexible crankshaft" in captured.err and "crankshaft ready" in captured.err
    for name in ("bearing_loads.parquet", "bearing_loads.csv", "film.parquet", "drive.parquet", "summary.json"):
        assert (out / name).exists(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["meta"]["mode"] == "full" and summary["status"] == "not periodic"
    assert set(summary["friction_power_W"]) == {"total", "1", "2", "3", "4", "5"}


def test_cli_run_film_processes_gives_the_same_cycle(tmp_path):
    """``crankehd run --film-processes 1`` (MB2-MB4 in a second process) writes the same bearing table as the
    serial run: within 1e-6 relative, far inside the multibody Newton's 10 N tolerance (measured 4.5e-9 at 24x5:
    the two runs' film solves differ in round-off). Isothermal films: this run repeats its first chunk with a
    smaller step, after which the two runs' films differ in round-off (1e-8 relative); with the film energy
    equation that was enough for the multibody Newton to stop at another iteration (the 10 N tolerance) and the
    runs drifted apart by 0.2 % of the load over 6 deg. The film pool with the film energy equation is checked
    step by step in test_film_process_gives_the_same_films."""
    import pandas as pd

    from crankehd.cli import main
    tables = []
    for n in (0, 1):
        out = tmp_path / f"p{n}"
        code = main(["run", "models/reference_engine.toml", "--speed", "1600", "--cycles", "1", "--degrees", "6",
                     "--crankshaft", "rigid", "--block", "rigid", "--grid", "24x5", "--step-deg", "1",
                     "--run-in-deg", "0", "--film-processes", str(n), "--thermal", "off", "--out", str(out), "--no-progress",
                     "--no-plots"])
        assert code == 3  # a single cycle: not shown periodic
        tables.append(pd.read_parquet(out / "bearing_loads.parquet"))
    cols = [c for c in tables[0].columns if tables[0][c].dtype.kind == "f"]
    assert len(tables[0]) == len(tables[1]) > 0
    np.testing.assert_allclose(tables[1][cols].to_numpy(), tables[0][cols].to_numpy(), rtol=1e-6, atol=1e-6)


def test_cli_run_rejects_bad_grid(tmp_path, capsys):
    from crankehd.cli import main
    code = main(["run", "models/reference_engine.toml", "--speed", "1600", "--grid", "16by3",
                 "--out", str(tmp_path)])
    assert code == 2
    assert "--grid" in capsys.readouterr().err


def test_coupling_cross_check_against_explicit_user_function(engine):
    """The film solved before each Newton residual (implicit, the production coupling) vs the film in the
    connector user function (explicit RK44, docs/coupling.md), the same 5 us step, crank-only model from centred journals at -20 deg (the journals drop into their films and
    the compression loads them): bearing forces within 2% of the peak. Measured: 0.6% over 2 deg,
    0.37% over 10 deg; started at firing TDC (the full firing load on centred journals) 2.1%."""
    from crankehd.mbs.crosscheck import coupling_cross_check
    check = coupling_cross_check(engine, curve_for(engine, 1600.0), start_angle_deg=-20.0, angle_deg=2.0,
                                 grid=(24, 3), step=5e-6)
    assert check["peak_N"] > 1e4
    assert check["relative"] < 0.02, check


def test_interrupt_keeps_finished_cycles(engine, tmp_path):
    """Ctrl-C during cycle 2 stops after the current chunk; cycle 1's files (written atomically) stay readable."""
    import os
    import signal

    from crankehd.analysis.cycle import read_cycle_result
    from crankehd.mbs.cycle import CycleSettings, run_cycles

    def interrupt_once(result):
        if result.meta["cycles"] == 1:
            os.kill(os.getpid(), signal.SIGINT)

    before = signal.getsignal(signal.SIGINT)   # (SIG_IGN when the suite runs in a background shell)
    with pytest.raises(KeyboardInterrupt):
        settings = CycleSettings(crankshaft="rigid", grid=(16, 3), step_deg=1.0, max_cycles=3, cycle_deg=10.0,
                                 run_in_deg=0.0)
        run_cycles(engine, 1600.0, curve_for(engine, 1600.0), settings=settings, out_dir=tmp_path,
                   on_cycle=interrupt_once)
    kept = read_cycle_result(tmp_path)
    assert kept.meta["cycles"] == 1
    assert len(kept.bearings) >= 10 * 5  # at least one row per degree and bearing (the step may be halved)
    assert kept.bearings["crank_angle_deg"].max() == pytest.approx(10.0)
    assert signal.getsignal(signal.SIGINT) is before   # run_cycles puts the caller's handler back


def _friction_power_and_min_film(samples):
    """Mean friction power per bearing (W: journal-on-shell z torque x crank speed) and the smallest film
    thickness per bearing (m) over the samples."""
    power = np.mean([s.bearing[:, 5] * s.omega for s in samples], axis=0)
    h_min = np.min([[e.min_film_thickness for e in s.evaluations] for s in samples], axis=0)
    return power, h_min


def test_newton_tolerance_converged(fired_run, engine):
    """The default Newton tolerance (10 N) against a 1000x tighter one (0.01 N, Exudyn's relative 1e-7 of the
    ~1e5 N predictor residual as before) over the same 60 deg through a firing: a numerical-convergence check
    of the setting (the reference is the tighter solution). Friction power of every bearing and its minimum
    film within 0.5 %. Measured: 2e-5 and 1e-5 (flexible crank, 36x9, full cycle: the
    study in crankehd.mbs.simulate.Integrator)."""
    from crankehd.mbs.simulate import NEWTON_ABS_TOLERANCE

    _, curve, _, law, samples = fired_run
    assert NEWTON_ABS_TOLERANCE == pytest.approx(10.0)
    model = build_crank_train(engine, curve, 1600.0, start_angle_deg=120.0)
    tight = _ehd(engine)
    integ = Integrator(model, tight, step_deg=1.0, newton_abs_tolerance=0.01, newton_tolerance=1e-7)
    integ.advance(30.0)
    start = len(integ.samples)
    integ.advance(60.0)
    ref = integ.samples[start - 1:]
    assert len(ref) == len(samples)
    p, h = _friction_power_and_min_film(samples)
    p_ref, h_ref = _friction_power_and_min_film(ref)
    assert np.all(p_ref > 1.0)
    np.testing.assert_allclose(p, p_ref, rtol=5e-3)
    np.testing.assert_allclose(h, h_ref, rtol=5e-3)
    assert tight.calls > law.calls  # the tight tolerance costs film solves (else the test compares nothing)


def test_integrator_rejects_bad_solver_settings(engine):
    from crankehd.errors import InputError

    model = build_crank_train(engine, curve_for(engine, 1600.0), 1600.0)
    with pytest.raises(InputError, match="linear_solver"):
        Integrator(model, _ehd(engine), linear_solver="LU")
    model = build_crank_train(engine, curve_for(engine, 1600.0), 1600.0)
    with pytest.raises(InputError, match="newton_abs_tolerance"):
        Integrator(model, _ehd(engine), newton_abs_tolerance=-1.0)


def test_pressure_map_is_the_peak_state(fired_run):
    """The kept film pressure map of each bearing (solved when asked for, from the film history kept at its
    highest peak) reproduces that step's film: its largest cell pressure is the recorded peak film pressure,
    the largest over the firing window (the run-in before it has lower pressures). Measured: 2e-12 relative."""
    _, _, _, law, samples = fired_run
    peaks = np.max([[e.max_pressure for e in s.evaluations] for s in samples], axis=0)
    maps = law.maps
    assert sorted(maps) == [1, 2, 3, 4, 5]
    for b, (t, p, theta, z, peak) in maps.items():
        assert p.size == GRID[0] * GRID[1]
        assert peak == pytest.approx(peaks[b - 1], rel=1e-6)
        assert p.max() == pytest.approx(peak, rel=1e-6)
        assert any(s.t == t for s in samples)


def test_film_process_gives_the_same_films(engine):
    """MB2-MB4 solved in a second process (EHDBearings(film_processes=1)), or MB2-MB3 and MB4-MB5 in two more
    (film_processes=2), give the same coupled run as all films in this process: bearing forces, friction
    torques and film results of every step equal to 1e-12; with the film energy equation also every step's
    heat balance, the temperature maps and the solid temperatures of the cycle update (sent to the film
    processes)."""
    from crankehd.engine import thermal_model

    def run(processes):
        model = build_crank_train(engine, curve_for(engine, 1600.0), 1600.0, start_angle_deg=170.0)
        bearings, oil = engine_bearings(engine, grid=GRID)
        law = EHDBearings(film_solvers(bearings, oil, thermal=thermal_model(engine, "film")),
                          film_processes=processes)
        integ = Integrator(model, law, step_deg=1.0)
        try:
            integ.advance(15.0)
            maps = {b: m[1].copy() for b, m in law.maps.items()}
            maps.update({-b: m[1] for b, m in law.temperature_maps().items()})
            heat = [law.heat_balances_at(s.t) for s in integ.samples]
            law.thermal_cycle_update(integ.samples[0].t - 1e-9, integ.t)
            solids = [s.thermal.solid_temperatures() for s in law.solvers]
            integ.advance(2.0)  # the next steps with the updated solids
            heat += [law.heat_balances_at(s.t) for s in integ.samples[-2:]]
        finally:
            law.close()
        return integ.samples, maps, heat, solids

    serial, serial_maps, serial_heat, serial_solids = run(0)
    assert sorted(k for k in serial_maps if k < 0) == [-5, -4, -3, -2, -1]
    assert all(all(math.isfinite(v) for v in s.values()) for s in serial_solids)
    for processes in (1, 2):
        parallel, parallel_maps, parallel_heat, parallel_solids = run(processes)
        assert len(serial) == len(parallel) >= 15
        for a, b in zip(serial, parallel):
            np.testing.assert_allclose(b.bearing, a.bearing, rtol=1e-12, atol=1e-9)
            np.testing.assert_allclose([e.min_film_thickness for e in b.evaluations],
                                       [e.min_film_thickness for e in a.evaluations], rtol=1e-12)
        for k in serial_maps:
            np.testing.assert_allclose(parallel_maps[k], serial_maps[k], rtol=1e-12, atol=1e-6)
        for a, b in zip(serial_heat, parallel_heat):
            assert a is not None and b is not None
            for x, y in zip(a, b):
                np.testing.assert_allclose([y.heat_to_shell, y.heat_to_side_flow, y.max_temperature],
                                           [x.heat_to_shell, x.heat_to_side_flow, x.max_temperature], rtol=1e-10)
        for a, b in zip(serial_solids, parallel_solids):
            assert a.keys() == b.keys() and all(b[k] == pytest.approx(a[k], rel=1e-12) for k in a)


def test_analytic_friction_row_matches_finite_differences(engine):
    """The connector's friction-torque row and spin column from the film's analytic derivatives
    (EHDBearings._analytic_friction_tangent) against forward differences of the film (_friction_tangent,
    the reference: 9 film solves); within 0.5 % of each row's largest entry (forward-difference truncation;
    measured 5e-4)."""
    law = _ehd(engine)
    law.base_k = [np.zeros((6, 6)) for _ in law.solvers]
    law.base_d = [np.zeros((6, 6)) for _ in law.solvers]
    solver = law.solvers[1]
    c = solver.bearing.radial_clearance
    spin = 167.0
    args = (0.3 * c, -0.6 * c, 2e-3, -4e-3, spin, None, 0.0, (2e-5, -1e-5), (1e-3, 5e-4))
    res = solver.evaluate(*args, tangent=True, friction_tangent=True)
    rows = {}
    for name, fill in (("analytic", lambda: law._analytic_friction_tangent(1, res, spin)),
                       ("fd", lambda: law._friction_tangent(1, args, res))):
        law.K[1], law.D[1] = law._tangent(1, res, spin)
        fill()
        rows[name] = (law.K[1][5].copy(), law.D[1][5].copy(), law.D[1][:, 5].copy())
    for a, f in zip(rows["analytic"], rows["fd"]):
        scale = np.abs(f).max()
        assert scale > 0.0
        np.testing.assert_allclose(a, f, rtol=0.0, atol=0.005 * scale)


def test_bearing_states_equal_the_connector_outputs(engine):
    """The bearing states read from the journal markers (EHDBearings.states, the fast path) equal Exudyn's own
    connector outputs (displacement, velocity, angular velocity, and the tilts of its Tait-Bryan rotation) at
    every Newton residual, on the flexible crank's super-element markers; and the states kept from the last
    residual (accepted_states, used by the recording) equal those read again after the step. Measured: 0 and
    5e-20 rad (round-off of the angle formula)."""
    import exudyn as exu

    from crankehd.fem.reduced import reduced_crankshaft

    OT = exu.OutputVariableType
    model = build_crank_train(engine, curve_for(engine, 1600.0), 1600.0, start_angle_deg=170.0,
                              crankshaft="flexible", reduced=reduced_crankshaft(engine, modes=20))
    law = _ehd(engine, grid=(24, 5))
    integ = Integrator(model, law, step_deg=1.0)
    assert law._marker_states is not None  # the fast path is the one in use
    mbs = model.mbs
    worst = {"u": 0.0, "theta": 0.0, "v": 0.0, "w": 0.0, "accepted": 0.0}
    checks = [0, 0]
    update, commit = law.update, law.commit

    def checked_update(t):
        for c, (u, th, v, w) in zip(model.bearing_connectors, law.states()):
            ref = [np.asarray(mbs.GetObjectOutput(c, o)) for o in
                   (OT.DisplacementLocal, OT.Rotation, OT.VelocityLocal, OT.AngularVelocityLocal)]
            for key, a, b in (("u", u, ref[0]), ("theta", th[:2], ref[1][:2]), ("v", v, ref[2]), ("w", w, ref[3])):
                worst[key] = max(worst[key], float(np.abs(np.asarray(a) - b).max()))
        checks[0] += 1
        update(t)

    def checked_commit(t):
        for kept, read in zip(law.accepted_states(), law.states()):
            for a, b in zip(kept, read):
                worst["accepted"] = max(worst["accepted"], float(np.abs(np.asarray(a) - np.asarray(b)).max()))
        checks[1] += 1
        commit(t)

    law.update, law.commit = checked_update, checked_commit
    integ.advance(4.0)
    assert checks[0] >= 8 and checks[1] >= 4
    assert worst["u"] <= 1e-15 and worst["v"] <= 1e-12 and worst["w"] <= 1e-12, worst
    assert worst["theta"] <= 1e-15, worst
    assert worst["accepted"] == 0.0, worst


def test_film_processes_choice():
    """film_processes: 0, 1, 2 or "auto" (1 on a second core outside a parallel worker); anything else is an
    InputError naming the field."""
    import os

    from crankehd.errors import InputError
    from crankehd.mbs.film_pool import auto_film_processes, check_film_processes

    assert check_film_processes(0) == 0 and check_film_processes(1) == 1 and check_film_processes("1") == 1
    assert check_film_processes(2) == 2
    expected = 1 if len(os.sched_getaffinity(0)) >= 2 else 0
    assert auto_film_processes() == expected == check_film_processes("auto")
    for bad in (3, -1, "two", True, 0.5):
        with pytest.raises(InputError, match="film_processes"):
            check_film_processes(bad)


# the split of film_groups with the default cost, n = 1..7 bearings (today's engine: five)
EXPECTED_SPLITS = {
    1: {1: [], 2: []},
    2: {1: [[1]], 2: [[1]]},
    3: {1: [[1, 2]], 2: [[0], [2]]},
    4: {1: [[0, 3]], 2: [[1, 2], [3]]},
    5: {1: [[1, 2, 3]], 2: [[1, 2], [3, 4]]},
    6: {1: [[0, 4, 5]], 2: [[0, 3], [4, 5]]},
    7: {1: [[2, 3, 4, 5]], 2: [[2, 3, 4], [5, 6]]},
}


@pytest.mark.parametrize("n", range(1, 8))
@pytest.mark.parametrize("processes", (1, 2))
def test_film_groups_split(n, processes):
    """film_groups splits n bearings over this process and the film processes: every bearing exactly once, this
    process keeps at least one, each film process gets neighbours of the remaining order, and the largest load
    (this process's with the glue) is the least of all such splits (brute force here). With the default cost the
    five-bearing engine gets today's split: MB2-MB4 in one film process, MB2-MB3 and MB4-MB5 in two."""
    import itertools

    from crankehd.mbs.film_pool import GLUE_COST, default_film_costs, film_groups, remote_bearings

    groups = film_groups(n, processes)
    assert groups == EXPECTED_SPLITS[n][processes]
    assert film_groups(n, 0) == []
    remote = [i for g in groups for i in g]
    assert len(remote) == len(set(remote)) and all(0 <= i < n for i in remote)
    assert len(groups) <= processes and all(groups)
    if n >= 2:
        assert len(remote) < n  # this process keeps a film
    costs = default_film_costs(n)

    def worst(local, groups_):
        return max([GLUE_COST + sum(costs[i] for i in local)] + [sum(costs[i] for i in g) for g in groups_])

    if n >= 2:
        best = min(worst(loc, [[i for i in range(n) if i not in loc]]) if processes == 1 else
                   min(worst(loc, [rest[:k], rest[k:]]) for rest in [[i for i in range(n) if i not in loc]]
                       for k in range(len(rest) + 1))
                   for r in range(1, n) for loc in itertools.combinations(range(n), r))
        local = [i for i in range(n) if i not in remote]
        assert worst(local, groups) == pytest.approx(best, abs=1e-12)
    if n == 5:
        assert remote_bearings(5) == [1, 2, 3]


def test_film_groups_follow_declared_costs():
    """A declared (or measured) cost moves the split: a dear MB3 goes alone to the film process."""
    from crankehd.errors import InputError
    from crankehd.mbs.film_pool import film_groups

    assert film_groups(5, 1, [1.0, 1.0, 4.0, 1.0, 1.0]) == [[2]]
    assert film_groups(5, 1, [19.1, 16.4, 16.7, 16.7, 17.9], glue_cost=1.0) == [[1, 2, 3]]
    with pytest.raises(InputError, match="film costs"):
        film_groups(5, 1, [1.0, 2.0])
    big = film_groups(20, 2)  # greedy above the exact limit: still a partition
    flat = [i for g in big for i in g]
    assert len(flat) == len(set(flat)) < 20 and len(big) == 2
