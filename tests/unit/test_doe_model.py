"""The DoE's full mode runs the model ``crankehd run`` computes by default (CycleSettings()), and its summary says
which model the points ran; a folder with points of another model is refused. No cycle runs here: the cycle and
the design runner are stand-ins."""

import json
from pathlib import Path

import pandas as pd
import pytest

from crankehd.cli import main

ROOT = Path(__file__).resolve().parents[2]
MODEL = str(ROOT / "models" / "reference_engine.toml")
FACTORS = ["--factor", "speed=800:2400", "--factor", "viscosity=7.3e-3:11.9e-3", "--fixed", "clearance=42.5e-6",
           "--design", "full-factorial", "--levels", "2", "--model-terms", "linear", "--no-progress"]


def test_full_point_runs_the_run_default_settings(monkeypatch):
    """friction_power_point hands run_cycles CycleSettings() (flexible crank, 90x24, 0.5 deg, the run's cycles
    and run-in) in the run's flexible block with its computed bore compliance, with only the DoE factors
    changed."""
    import dataclasses

    from test_analysis_cycle import synthetic

    from crankehd.mbs import cycle, flexible_block

    seen, housings = [], []
    monkeypatch.setattr(flexible_block, "flexible_block", lambda engine, mounts: ("block", mounts))

    def fake_run_cycles(engine, speed, curve, *, settings, housing=None, **kwargs):
        seen.append(settings)
        housings.append(housing)
        result = synthetic(step=20.0, speed=speed, maps=False)
        result.meta.update(cycles=3, cycles_run=3, converged=True, wall_time_s=1.0)
        return result, {}

    monkeypatch.setattr(cycle, "run_cycles", fake_run_cycles)
    out = cycle.friction_power_point(MODEL, 1600.0, 8e-3, 40e-6)
    assert out["friction_power"] > 0.0
    (settings,) = seen
    default = cycle.CycleSettings()
    assert (settings.crankshaft, settings.grid, settings.step_deg) == ("flexible", (90, 24), 0.5)
    assert settings == dataclasses.replace(default, viscosity=8e-3, radial_clearance=40e-6,
                                           bore_compliance="computed")
    assert housings == [("block", "fixed")]
    # the run command's defaults come from the same place
    from crankehd.cli.run import DEFAULT_CRANKSHAFT, DEFAULT_GRID, DEFAULT_STEP_DEG
    assert (DEFAULT_CRANKSHAFT, DEFAULT_GRID, DEFAULT_STEP_DEG) == (default.crankshaft, default.grid,
                                                                   default.step_deg)
    cycle.friction_power_point(MODEL, 1600.0, 8e-3, 40e-6, grid=(36, 9), crankshaft="rigid", block="rigid")
    assert (seen[-1].crankshaft, seen[-1].grid, seen[-1].step_deg) == ("rigid", (36, 9), 0.5)
    assert seen[-1].bore_compliance == "winkler" and housings[-1] is None


class _FakeDesignRun:
    """Stands in for run_design: records the evaluator, returns Petroff-like numbers."""

    def __init__(self):
        self.evaluators = []

    def __call__(self, design, evaluate_point, out, **kwargs):
        self.evaluators.append(evaluate_point)
        table = design.copy()
        table["friction_power"] = 1e-3 * table["speed"] ** 2 * table["viscosity"] / 9.6e-3
        table["eval_seconds"] = 1.0
        return table


def _run_doe(monkeypatch, out, *extra):
    from crankehd.doe import runner
    fake = _FakeDesignRun()
    monkeypatch.setattr(runner, "run_design", fake)
    code = main(["doe", MODEL, *FACTORS, "--out", str(out), *extra])
    return code, fake


def test_doe_summary_says_which_model_ran(tmp_path, monkeypatch, capsys):
    out = tmp_path / "doe"
    code, fake = _run_doe(monkeypatch, out)
    assert code == 0
    (point,) = fake.evaluators
    assert point.mode == "full" and point.options == ()  # friction_power_point's defaults: CycleSettings()
    simulation = json.loads((out / "summary.json").read_text())["simulation"]
    assert simulation["mode"] == "full" and simulation["same_as_run_default"] is True
    assert (simulation["crankshaft"], simulation["grid"], simulation["step_deg"]) == ("flexible", [90, 24], 0.5)
    assert simulation["axial_grading"] == 8.0
    assert simulation["modes"] == 20
    assert (simulation["block"], simulation["bore_compliance"]) == ("flexible", "computed")
    assert "model: full: flexible crankshaft, flexible block, 90x24 films (axially graded 8), 0.5 deg steps (the " \
        "crankehd run default)" in \
        capsys.readouterr().out
    fast = tmp_path / "fast"
    assert _run_doe(monkeypatch, fast, "--fast")[0] == 0
    simulation = json.loads((fast / "summary.json").read_text())["simulation"]
    assert simulation["mode"] == "fast" and simulation["same_as_run_default"] is False
    assert simulation["grid"] == [60, 12]


def test_doe_refuses_points_of_another_model(tmp_path, monkeypatch, capsys):
    out = tmp_path / "doe"
    assert _run_doe(monkeypatch, out, "--crankshaft", "rigid", "--grid", "36x9")[0] == 0
    assert _run_doe(monkeypatch, out, "--crankshaft", "rigid", "--grid", "36x9")[0] == 0  # same model: a rerun
    code, fake = _run_doe(monkeypatch, out)
    assert code == 2 and not fake.evaluators
    err = capsys.readouterr().err
    assert "another simulation model" in err and "crankshaft 'rigid' there, 'flexible' now" in err
    assert "--crankshaft" in err or "grid [36, 9] there, [90, 24] now" in err
    # points of an older crankehd (no simulation.json): refused too
    old = tmp_path / "old"
    (old / "points").mkdir(parents=True)
    (old / "points" / "p1.json").write_text("{}")
    assert _run_doe(monkeypatch, old)[0] == 2
    assert "unrecorded simulation model" in capsys.readouterr().err


def test_crankshaft_option_only_in_full_mode(tmp_path, monkeypatch, capsys):
    assert _run_doe(monkeypatch, tmp_path / "f", "--fast", "--crankshaft", "rigid")[0] == 2
    assert "--crankshaft rigid: only for the full mode" in capsys.readouterr().err


def test_block_option_only_in_full_mode(tmp_path, monkeypatch, capsys):
    """--block reaches the full-mode points and their recorded model; the screening has no block."""
    assert _run_doe(monkeypatch, tmp_path / "f", "--fast", "--block", "rigid")[0] == 2
    assert "--block rigid: only for the full mode" in capsys.readouterr().err
    out = tmp_path / "r"
    code, fake = _run_doe(monkeypatch, out, "--block", "rigid")
    assert code == 0 and dict(fake.evaluators[0].options) == {"block": "rigid"}
    simulation = json.loads((out / "summary.json").read_text())["simulation"]
    assert (simulation["block"], simulation["bore_compliance"]) == ("rigid", "winkler")
    assert simulation["same_as_run_default"] is False
