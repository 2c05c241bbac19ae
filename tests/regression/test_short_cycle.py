"""Golden regression of a short coupled run: the crank train in Exudyn with five EHD main bearings.

Rigid crankshaft, film grid 36x9, 1 deg steps, 1600 rpm with the bundled fired curve, a run-in of 30 deg and a
recorded span of 200 deg from firing TDC of cylinder 1 (it holds the firings of cylinders 1 and 3); isothermal
films (``thermal="off"``: the baseline's model; the film energy equation is checked in
tests/validation/test_thermal_cycle.py). Compared with
``golden/short_cycle.json`` (made with the baseline code before the reshape): the numbers of
:func:`crankehd.analysis.cycle.summarize` (cycle-mean friction power per bearing and total, fluid and asperity
parts, minimum film thickness, peak film and asperity pressures, peak load and eccentricity, with their crank
angles) and every column of the bearings table at a few crank angles, and the drive torque there.

Tolerance: ``RTOL = 1e-8`` of each quantity's largest magnitude (over the bearings / rows). The coupled run
adds Exudyn's Newton (its own tolerance ~1e-10 relative on the residual) and the film pool to the film solver's
round-off, so a little more than the orbit's 1e-9; still far below any physical change (the friction power's
sensitivity to a 1 % viscosity change is ~1e-3). The crank angles of the extremes must be equal exactly (they
are sample angles: another angle is another result). ``film_processes=0``: all films in this process, so the
test does not depend on a second core (the film pool gives the same results to 1e-12).

:func:`short_run` is the one place that calls ``run_cycles``: adapt it to a new signature there. Regenerate only
for a stated, intended change: ``python tests/regression/make_golden.py cycle``.
"""

import numpy as np
import pytest

from golden_io import compare, read

RTOL = 1e-8
ROW_ANGLES = (1.0, 10.0, 30.0, 90.0, 180.0, 200.0)  # recorded samples are at 1..200 deg


def short_run():
    """The short coupled run: (CycleResult, info) of ``run_cycles`` (adapt to the new signature here only)."""
    from crankehd.config import load_engine
    from crankehd.loads import curve_for
    from crankehd.mbs.cycle import CycleSettings, run_cycles

    from conftest import ROOT

    engine = load_engine(ROOT / "models" / "reference_engine.toml")
    curve = curve_for(engine, 1600.0)
    # uniform axial cells, as the golden values were made (the graded grid: tests/validation/test_ehd_graded_grid.py)
    settings = CycleSettings(crankshaft="rigid", grid=(36, 9), axial_grading=1.0, step_deg=1.0, max_cycles=1,
                             cycle_deg=200.0, run_in_deg=30.0, film_processes=0, thermal="off")
    return run_cycles(engine, 1600.0, curve, settings=settings)


def short_cycle_values(result):
    """The compared numbers of a result: name -> number or array."""
    from crankehd.analysis.cycle import summarize

    s = summarize(result)
    values = {}
    for part in ("friction_power_W", "friction_power_fluid_W", "friction_power_asperity_W"):
        keys = sorted(k for k in s[part] if k != "total")
        values[f"{part}.bearings"] = [s[part][k] for k in keys]
        values[f"{part}.total"] = s[part]["total"]
    per = s["bearings"]
    numbers = sorted(per)
    for name in per[numbers[0]]:
        if name == "outside_model_range":  # spans: compared by their total crank angle
            values["bearings.h_over_sigma_below_total_deg"] = [
                per[b][name]["h_over_sigma_below"]["total_deg"] for b in numbers]
            values["bearings.pressure_above_viscosity_range_total_deg"] = [
                per[b][name]["pressure_above_viscosity_range"]["total_deg"] for b in numbers]
            continue
        values[f"bearings.{name}"] = [per[b][name] for b in numbers]
    rows = result.bearings[result.bearings["crank_angle_deg"].isin(ROW_ANGLES)]
    rows = rows.sort_values(["crank_angle_deg", "bearing"])
    for column in rows.columns:
        values[f"rows.{column}"] = rows[column].to_numpy(dtype=float)
    drive = result.drive[result.drive["crank_angle_deg"].isin(ROW_ANGLES)].sort_values("crank_angle_deg")
    values["drive.crank_angle_deg"] = drive["crank_angle_deg"].to_numpy(dtype=float)
    values["drive.drive_torque_N_m"] = drive["drive_torque_N_m"].to_numpy(dtype=float)
    values["n_rows"] = len(result.bearings)
    return values


EXACT = ("n_rows", "rows.crank_angle_deg", "rows.bearing", "drive.crank_angle_deg")


def test_short_cycle_matches_golden():
    result, _ = short_run()
    # a rigid crank has no modes (0 would read as --modes 0, the full basis); meta in the user's words
    assert result.meta["modes"] is None and "coupling" not in result.meta and "bearing_coupling" in result.meta
    golden = read("short_cycle")
    new = short_cycle_values(result)
    exact = [k for k in golden if k in EXACT or k.endswith("_angle_deg") and k.startswith("bearings.")]
    problems = compare({k: golden.pop(k) for k in exact}, {k: new.pop(k) for k in exact if k in new}, 0.0)
    problems += compare(golden, new, RTOL)
    assert problems == [], "short coupled run differs from the golden file:\n" + "\n".join(problems)
