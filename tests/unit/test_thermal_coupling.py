"""The thermal plumbing outside the film solver: the engine file's thermal data, the run's thermal switch, the
per-step heat balances and the once-per-cycle solid update of the bearing law, the summary's cycle heat balance.

The film solvers are stand-ins here (no film is solved): what is checked is what the coupling passes on (step
durations, the balances of the committed steps only, the models set back) and the arithmetic of the summary
against hand-computed integrals. The coupled physics is checked in tests/validation/test_thermal_cycle.py.
"""

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from crankehd.errors import InputError


# ---- the engine file's thermal data and the models built from it

def test_engine_file_declares_the_thermal_data(engine):
    """Every thermal value is read, in SI, with its declared provenance (the strict loader's rules)."""
    from crankehd.config import REFERENCE_ENGINE, read_toml

    raw = read_toml(REFERENCE_ENGINE)
    data = engine.bearing_thermal
    assert engine.oil.thermal_conductivity == raw["oil"]["thermal_conductivity_W_m_K"]["value"] == 0.135
    assert data.lining_thermal_conductivity == 170.0 and data.steel_back_thickness == 2.2e-3
    assert data.steel_back_thermal_conductivity == 50.0 and data.housing_temperature == 368.15
    assert data.journal_adiabatic is True and data.groove_mixing_coefficient == 0.7
    for key, item in list(raw["bearing_thermal"].items()) + [("k", raw["oil"]["thermal_conductivity_W_m_K"])]:
        assert item.get("assumed") and len(item["range"]) == 2 and item["reason"] and item["source"], key


def test_thermal_models_of_the_engine_file(engine):
    """global: the file's heat share (0.3, not the class default 0.2) and supply temperature; off: isothermal;
    film: the shell build-up, housing, mixing and journal data of the file."""
    from crankehd.ehd import FilmEnergy, GlobalHeatBalance, Isothermal
    from crankehd.engine import thermal_model

    g = thermal_model(engine, "global")
    assert isinstance(g, GlobalHeatBalance) and g.heat_share_to_housing == 0.3 == engine.oil.heat_share_to_housing
    assert g.supply_temperature == engine.main_bearings.supply_temperature
    assert isinstance(thermal_model(engine, "off"), Isothermal)
    f = thermal_model(engine, "film")
    assert isinstance(f, FilmEnergy)
    assert (f.lining_thickness, f.lining_conductivity) == (engine.main_bearings.lining_thickness, 170.0)
    assert (f.back_thickness, f.back_conductivity) == (2.2e-3, 50.0)
    assert f.housing_temperature == 368.15 and f.mixing_coefficient == 0.7
    assert f.supply_temperature == f.journal_temperature == 373.15
    with pytest.raises(InputError, match="thermal = 'hot'"):
        thermal_model(engine, "hot")


def test_a_cycle_run_starts_with_the_bore_held_at_the_journal_temperature(engine):
    """The cycle's films start from FilmEnergy.cycle_start: the bore held uniform (as every cycle update holds it)
    at the journal's start temperature, unless given; the lumped models start as they are."""
    from crankehd.ehd import FilmEnergy, GlobalHeatBalance, Isothermal
    from crankehd.engine import engine_lubricant, thermal_model
    from crankehd.mbs.cycle import CycleSettings, ehd_law

    oil = engine_lubricant(engine)
    start = thermal_model(engine, "film").cycle_start(oil)
    assert start.shell_temperature == start.journal_temperature == 373.15 and start.housing_temperature == 368.15
    assert FilmEnergy(shell_temperature=380.0).cycle_start(oil).shell_temperature == 380.0
    assert FilmEnergy(journal_temperature=390.0).cycle_start(oil).shell_temperature == 390.0
    for lumped in (Isothermal(), GlobalHeatBalance()):
        assert lumped.cycle_start(oil) is lumped
    law = ehd_law(engine, CycleSettings(grid=(24, 5), film_processes=0))
    try:
        assert all(s.thermal.shell_temperature == 373.15 for s in law.solvers)
    finally:
        law.close()


def test_film_model_needs_the_thermal_table(engine):
    from crankehd.engine import thermal_model

    bare = dataclasses.replace(engine, bearing_thermal=None)
    with pytest.raises(InputError, match=r"\[bearing_thermal\]"):
        thermal_model(bare, "film")
    thermal_model(bare, "global")  # the lumped models need none of it


def test_engine_oil_carries_its_thermal_conductivity(engine):
    from crankehd.engine import engine_lubricant

    assert engine_lubricant(engine).thermal_conductivity == 0.135


def test_cycle_settings_thermal_switch():
    from crankehd.mbs.cycle import THERMAL_MODELS, CycleSettings

    assert CycleSettings().thermal == "film" and CycleSettings().thermal_tolerance == 0.5
    assert THERMAL_MODELS == ("film", "global", "off")
    with pytest.raises(InputError, match="thermal = True"):
        CycleSettings(thermal=True)
    with pytest.raises(InputError, match="thermal_tolerance"):
        CycleSettings(thermal_tolerance=0.0)


# ---- the bearing law's heat log and cycle update (stand-in films)

@dataclasses.dataclass(frozen=True)
class _Model:
    """A thermal model stand-in: its next journal temperature is the time-weighted mean of the steps' value."""

    journal: float = 373.15
    constant = False

    def cycle_update(self, balances, durations):
        t = float(np.dot([b.journal_temperature for b in balances], durations) / np.sum(durations))
        return dataclasses.replace(self, journal=t)

    def solid_temperatures(self):
        return {"journal_temperature_K": self.journal}


class _Film:
    """A film solver stand-in: each commit's heat balance carries the number of the commit."""

    def __init__(self):
        self.thermal = _Model()
        self.commits = 0
        self.bearing = SimpleNamespace(radial_clearance=40e-6, diameter=0.08, width=0.03)

    def commit(self):
        self.commits += 1

    def heat_balance(self):
        return SimpleNamespace(journal_temperature=373.15 + self.commits, friction_power=100.0)

    def history(self):
        return {"commits": self.commits}

    def restore(self, h):
        self.commits = h["commits"]

    def set_thermal(self, model):
        self.thermal = model


def _law():
    from crankehd.mbs.coupling import EHDBearings

    law = EHDBearings([_Film(), _Film()], max_friction_coefficient=None)
    law.model = SimpleNamespace(mbs=None, bearing_connectors=[])
    law.force_loads = law.torque_loads = []
    return law


def test_heat_log_keeps_the_committed_steps_and_forgets_repeated_ones():
    law = _law()
    for t in (0.01, 0.02):
        law.commit(t)
    snap = law.snapshot()
    law.commit(0.03)                                # a step of a chunk that is repeated
    law.restore(snap)
    assert law.heat_balances_at(0.03) is None       # its balance is gone with it
    law.commit(0.025)                               # the repeated chunk's smaller step
    assert [b.journal_temperature for b in law.heat_balances_at(0.025)] == [376.15, 376.15]
    assert law.heat_balances_at(0.02)[0].journal_temperature == 375.15


def test_cycle_update_passes_the_step_durations_and_sets_the_new_models():
    """Steps at 0.01, 0.02, 0.05 s of a cycle from 0: durations 0.01, 0.01, 0.03 s; the stand-in's update is
    the duration-weighted mean of the steps' values (1, 2, 3 K above 373.15): (0.01 + 0.02 + 0.09) / 0.05."""
    law = _law()
    law.commit(-0.01)  # before the cycle (the run-in): not part of it
    for t in (0.01, 0.02, 0.05):
        law.commit(t)
    solids = law.thermal_cycle_update(0.0, 0.05)
    expected = 373.15 + (0.01 * 2 + 0.01 * 3 + 0.03 * 4) / 0.05
    assert solids[1]["before"] == {"journal_temperature_K": 373.15}
    assert solids[2]["after"]["journal_temperature_K"] == pytest.approx(expected, rel=1e-14)
    assert all(s.thermal.journal == pytest.approx(expected, rel=1e-14) for s in law.solvers)
    assert all(not log for log in law.heat_log)   # the cycle's balances are used up


def test_solid_change_is_the_largest_and_not_settled_at_a_first_value():
    from crankehd.mbs.cycle import solid_change

    nan = float("nan")
    assert solid_change({}) == 0.0
    assert solid_change({1: {"before": {"a": 380.0, "b": nan}, "after": {"a": 380.3, "b": nan}},
                         2: {"before": {"a": 381.0, "b": 390.0}, "after": {"a": 380.0, "b": 390.2}}}) == \
        pytest.approx(1.0)
    assert solid_change({1: {"before": {"shell_temperature_K": nan}, "after": {"shell_temperature_K": 385.0}}}) \
        == math.inf


# ---- the summary's cycle heat balance (synthetic table)

def test_cycle_heat_balance_of_the_summary_against_hand_integrals():
    """Friction P(a) = 200 + 50 sin(a) W over a 720 deg cycle at 1500 rpm (0.08 s): energy 16 J (the sine
    integrates to zero); with 3 W of pressure work the heat flows 100, 30, 50 and 19 W (sum 199 W: 15.92 J) leave
    4 W, 2 % of the mean friction, unbalanced. The outflow temperature is weighted by the side flow: T = 390 K where the flow is 3e-6, 400 K where
    it is 1e-6 (half the cycle each) gives (3 x 390 + 400) / 4 = 392.5 K; a step where oil is drawn in at the
    edges (no outflow, its temperature NaN) has no weight in it. The solid temperatures come from the run's meta."""
    from crankehd.analysis.cycle import CycleRecorder, summarize

    rec = CycleRecorder(speed_rpm=1500.0)
    omega = 1500.0 * math.pi / 30.0
    for a in np.arange(0.0, 720.0, 1.0):
        power = 200.0 + 50.0 * math.sin(math.radians(a))
        first = a < 360.0
        ev = SimpleNamespace(force=np.array([1e3, 0.0]), friction_torque=-power / omega,
                             friction_torque_fluid=-power / omega, friction_torque_asperity=0.0,
                             min_film_thickness=2e-6, min_film_angle=0.0, max_pressure=5e7,
                             max_asperity_pressure=0.0, asperity_load=0.0, supply_flow=2e-6,
                             side_flow=(3e-6 if first else 1e-6) if a != 500.0 else -1e-7, fields=None)
        heat = SimpleNamespace(max_temperature=400.0 + (5.0 if a == 100.0 else 0.0),
                               outflow_temperature=(390.0 if first else 400.0) if a != 500.0 else math.nan,
                               heat_to_side_flow=100.0,
                               heat_to_supply=30.0, heat_to_shell=50.0, heat_to_journal=19.0, pressure_work=3.0,
                               heat_to_storage=2.0)
        rec.add(a, 1, ev, 0.0, 0.0, omega_journal=omega, radial_clearance=4e-5, heat=heat)
        rec.add_drive(a, 0.0)
    meta = {"thermal_solids": {"bearings": {"1": {"during_cycle": {"journal_temperature_K": 395.0,
                                                                    "shell_temperature_K": 385.0}}}}}
    per = summarize(rec.result(meta))["bearings"]["1"]
    assert per["friction_energy_J"] == pytest.approx(16.0, rel=1e-12)
    assert per["heat_to_side_flow_J"] == pytest.approx(8.0, rel=1e-12)
    assert per["heat_to_journal_J"] == pytest.approx(1.52, rel=1e-12)
    assert per["pressure_work_J"] == pytest.approx(0.24, rel=1e-12)
    assert per["heat_to_storage_J"] == pytest.approx(0.16, rel=1e-12)
    assert per["heat_balance_error"] == pytest.approx(0.01, rel=1e-9)   # (200 + 3 - 199 - 2) / 200
    # 360 steps at 3e-6 and 390 K, 359 at 1e-6 and 400 K
    assert per["mean_outflow_temperature_K"] == pytest.approx((360 * 3 * 390 + 359 * 400) / (360 * 3 + 359),
                                                              rel=1e-12)
    assert (per["max_film_temperature_K"], per["max_film_temperature_crank_angle_deg"]) == (405.0, 100.0)
    assert (per["journal_temperature_K"], per["shell_temperature_K"]) == (395.0, 385.0)


# ---- crankehd run --thermal

def test_run_option_thermal_reaches_the_settings_and_the_folder_guard(tmp_path):
    """--thermal (default film) sets CycleSettings.thermal and is part of the configuration: a folder of another
    thermal model is refused, and a summary from before the option counts as isothermal (off)."""
    import json

    from crankehd.cli import build_parser
    from crankehd.cli.run import plan_run
    from crankehd.config import REFERENCE_ENGINE

    base = ["run", str(REFERENCE_ENGINE), "--speed", "1600", "--crankshaft", "rigid", "--block", "rigid", "--no-progress"]
    plan = plan_run(build_parser().parse_args([*base, "--out", str(tmp_path / "a")]))
    assert plan.settings.thermal == "film" and plan.configurations[1600.0]["thermal"] == "film"
    plan = plan_run(build_parser().parse_args([*base, "--thermal", "global", "--out", str(tmp_path / "a")]))
    assert plan.settings.thermal == "global"
    old = tmp_path / "old"
    old.mkdir()
    meta = dict(plan.configurations[1600.0])
    del meta["thermal"]  # a run from before the option
    (old / "summary.json").write_text(json.dumps({"status": "periodic", "meta": meta}))
    with pytest.raises(InputError, match="thermal 'off' there, 'film' now"):
        plan_run(build_parser().parse_args([*base, "--out", str(old)]))
    assert plan_run(build_parser().parse_args([*base, "--thermal", "off", "--out", str(old)])).replace[1600.0]
    with pytest.raises(SystemExit):
        build_parser().parse_args([*base, "--thermal", "hot", "--out", str(old)])
