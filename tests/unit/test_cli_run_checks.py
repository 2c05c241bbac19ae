"""``crankehd run`` and the command line: every input checked before computing, exit codes, messages.

The cycle itself is replaced by a stand-in (``crankehd.mbs.cycle.run_cycles``) that returns a synthetic cycle,
so these tests take seconds; tests/validation/test_mbs_ehd.py runs the real command.
"""

import json
import math

import pytest

from crankehd.cli import build_parser, main
from crankehd.config import REFERENCE_ENGINE
from crankehd.errors import ConvergenceError

MODEL = str(REFERENCE_ENGINE)
QUICK = ["--crankshaft", "rigid", "--block", "rigid", "--grid", "36x9", "--step-deg", "1", "--no-progress", "--no-plots"]


class FakeCycles:
    """Stands in for run_cycles: per speed, the load-change history to report (None: raise ``failure``)."""

    def __init__(self, histories, failure=None):
        self.histories = histories
        self.failure = failure
        self.calls = []

    def __call__(self, engine, speed, curve, *, law, settings, out_dir, **kwargs):
        from test_analysis_cycle import synthetic

        from crankehd.analysis.cycle import write_cycle_result
        self.calls.append(speed)
        history = self.histories[speed]
        if history is None:
            raise self.failure
        result = synthetic(step=20.0, speed=speed, maps=False)
        result.meta.update(cycles=len(history) + 1, convergence=list(history), mode="full")
        if history:
            result.meta["converged"] = history[-1] < settings.tolerance
        write_cycle_result(result, out_dir)
        return result, {"history": list(history)}


@pytest.fixture
def fake(monkeypatch):
    def install(histories, failure=None):
        stand_in = FakeCycles(histories, failure)
        monkeypatch.setattr("crankehd.mbs.cycle.run_cycles", stand_in)
        return stand_in
    return install


def _error_line(capsys):
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if "error:" in line]
    assert len(lines) == 1, err
    return lines[0]


# ---- --out checked before anything is computed

def test_out_that_is_a_file_is_refused_before_computing(tmp_path, fake, capsys):
    stand_in = fake({1600.0: [0.001]})
    target = tmp_path / "a_file"
    target.write_text("not a folder")
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--out", str(target)]) == 2
    line = _error_line(capsys)
    assert "--out" in line and "a_file" in line and "is a file" in line
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--out", str(target / "sub")]) == 2
    assert "which is a file" in _error_line(capsys)
    assert stand_in.calls == []


def test_out_that_cannot_be_written_is_refused_before_computing(tmp_path, fake, capsys):
    import os
    stand_in = fake({1600.0: [0.001]})
    # /proc refuses new files even for root (permission bits do not stop root)
    if not os.path.isdir("/proc/self"):
        pytest.skip("needs /proc")
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--out", "/proc/crankehd_out"]) == 2
    line = _error_line(capsys)
    assert "--out = '/proc/crankehd_out': cannot write in /proc" in line
    assert stand_in.calls == []


# ---- every point checked up front; a batch keeps its finished points

def test_every_speed_is_checked_before_the_first_runs(tmp_path, fake, capsys):
    stand_in = fake({800.0: [0.001], 1000.0: [0.001]})
    out = tmp_path / "batch"
    assert main(["run", MODEL, "--speeds", "800,1000", *QUICK, "--out", str(out)]) == 2
    line = _error_line(capsys)
    assert "--speeds 1000 rpm: fired curves exist only at the operating points" in line
    assert "--pressure FILE or --motored" in line
    assert stand_in.calls == [] and not out.exists()


@pytest.mark.parametrize("argv, message", [
    (["--speeds", "800,abc"], "--speeds = '800,abc': expected comma-separated numbers"),
    (["--speeds", "800,800"], "800 rpm given more than once"),
    (["--speeds", "800,30000"], "--speeds = 30000 rpm is outside the allowed range [50, 20000] rpm"),
    (["--speed", "1600", "--grid", "4x9"], "--grid (circumferential) = 4 is outside the allowed range [8, 4000]"),
    (["--speed", "1600", "--step-deg", "9"], "--step-deg = 9 deg is outside the allowed range [0.01, 5] deg"),
    (["--speed", "1600", "--axial-grading", "0.5"], "--axial-grading = 0.5 is outside the allowed range [1, 50]"),
    (["--speed", "1600", "--cycles", "0"], "--cycles = 0 is outside the allowed range [1, 50]"),
    (["--speed", "1600", "--degrees", "800"], "--degrees = 800 deg is outside the allowed range (0, 720] deg"),
    (["--speed", "1600", "--run-in-deg", "-1"], "--run-in-deg = -1 deg is outside the allowed range"),
    (["--speed", "1600", "--modes", "4"], "--modes = 4: needs --crankshaft flexible"),
    (["--speed", "1600", "--mounts", "elastic"], "--mounts = elastic: needs --block flexible"),
    (["--speed", "1600", "--pressure", "missing.csv"], "--pressure = 'missing.csv' does not exist"),
])
def test_bad_run_input_is_one_line_naming_option_value_and_range(tmp_path, fake, capsys, argv, message):
    stand_in = fake({})
    assert main(["run", MODEL, *QUICK, *argv, "--out", str(tmp_path / "o")]) == 2
    assert message in _error_line(capsys)
    assert stand_in.calls == []


def test_pressure_file_of_every_point_is_checked_up_front(tmp_path, fake, capsys):
    from crankehd.loads.pressure import bundled_curve_path, read_pressure_csv
    from crankehd.config import load_engine
    curve = read_pressure_csv(bundled_curve_path(load_engine(MODEL), "max_torque"))
    path = tmp_path / "mpa_as_pa.csv"  # MPa numbers under a Pa header
    path.write_text("crank_angle_deg,pressure_Pa\n" + "".join(
        f"{math.degrees(a)},{p / 1e6}\n" for a, p in zip(curve.crank_angle, curve.pressure)))
    stand_in = fake({800.0: [0.001], 1000.0: [0.001]})
    assert main(["run", MODEL, "--speeds", "800,1000", "--pressure", str(path), *QUICK,
                 "--out", str(tmp_path / "o")]) == 2
    line = _error_line(capsys)
    assert "plausible range [2, 300] bar" in line and "pressure_MPa" in line
    assert stand_in.calls == []


def test_a_failing_point_does_not_lose_the_others(tmp_path, fake, capsys):
    fake({800.0: [0.5, 0.004], 1600.0: None, 2400.0: [0.002]}, failure=ConvergenceError("film solve failed"))
    out = tmp_path / "batch"
    assert main(["run", MODEL, "--speeds", "800,1600,2400", *QUICK, "--out", str(out)]) == 1
    captured = capsys.readouterr()
    assert "1600 rpm" in captured.err and "FAILED" in captured.err and "film solve failed" in captured.err
    batch = json.loads((out / "batch_summary.json").read_text())
    status = {p["speed_rpm"]: p["status"] for p in batch["points"]}
    assert status == {800.0: "periodic", 1600.0: "failed", 2400.0: "periodic"}
    assert "film solve failed" in batch["points"][1]["error"]
    for speed in ("800", "2400"):
        summary = json.loads((out / f"{speed}rpm" / "summary.json").read_text())
        assert summary["status"] == "periodic"
    assert not (out / "1600rpm" / "summary.json").exists()


# ---- exit codes and the periodic-state line

def test_exit_code_is_0_when_periodic_and_3_when_not(tmp_path, fake, capsys):
    fake({1600.0: [0.3, 0.004]})
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--out", str(tmp_path / "p")]) == 0
    assert "periodic (load change 0.40% < 1%)" in capsys.readouterr().out
    assert json.loads((tmp_path / "p" / "summary.json").read_text())["status"] == "periodic"
    fake({1600.0: [0.3, 0.05]})
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--out", str(tmp_path / "n")]) == 3
    assert "NOT periodic after 3 cycles (last load change 5.00%" in capsys.readouterr().out
    assert json.loads((tmp_path / "n" / "summary.json").read_text())["status"] == "not periodic"


def test_a_single_cycle_says_periodicity_is_not_checked_not_nan(tmp_path, fake, capsys):
    fake({1600.0: []})
    assert main(["run", MODEL, "--speed", "1600", "--cycles", "1", *QUICK, "--out", str(tmp_path / "one")]) == 3
    out = capsys.readouterr().out
    assert "nan" not in out.lower()
    assert "periodic state not checked (1 cycle; it needs --cycles 2 or more" in out
    assert json.loads((tmp_path / "one" / "summary.json").read_text())["status"] == "not periodic"


def test_interrupt_exits_130(tmp_path, fake, capsys):
    fake({1600.0: None}, failure=KeyboardInterrupt())
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--out", str(tmp_path / "i")]) == 130
    assert "interrupted" in capsys.readouterr().err


def test_bad_engine_file_exits_2_with_the_closest_key(tmp_path, fake, capsys):
    text = REFERENCE_ENGINE.read_text().replace("housing_compliance_m_per_Pa", "housing_compliance_m_per_pa")
    path = tmp_path / "engine.toml"
    path.write_text(text)
    fake({})
    assert main(["run", str(path), "--speed", "1600", *QUICK, "--out", str(tmp_path / "o")]) == 2
    assert "did you mean `housing_compliance_m_per_Pa`?" in _error_line(capsys)


def test_value_error_in_the_engine_file_has_no_doubled_braces(tmp_path, fake, capsys):
    text = REFERENCE_ENGINE.read_text().replace('bore_m = { value = 0.102, source = "study: bore 102 mm" }',
                                                "bore_m = 0.102")
    path = tmp_path / "engine.toml"
    path.write_text(text)
    fake({})
    assert main(["run", str(path), "--speed", "1600", *QUICK, "--out", str(tmp_path / "o")]) == 2
    line = _error_line(capsys)
    assert "{{" not in line and "}}" not in line and "{ value = ..., assumed = true" in line


# ---- progress bar, help, version

def test_progress_bar_angle_excludes_the_run_in():
    import io
    from crankehd.mbs.cycle import ProgressBar
    bar = ProgressBar(2, io.StringIO(), run_in_deg=90.0, cycle_deg=720.0)
    assert "run-in  45.0/90 deg" in bar.text(45.0, 1.0)
    bar.cycle = 1
    assert "cycle 1/2  540.0 deg" in bar.text(630.0, 1.0)  # was "cycle 1/2 630 deg" with the run-in counted
    bar.cycle = 2
    assert "cycle 2/2  100.0 deg" in bar.text(90.0 + 720.0 + 100.0, 1.0)
    short = ProgressBar(1, io.StringIO(), run_in_deg=0.0, cycle_deg=10.0)
    assert "cycle 1/1    5.0 deg" in short.text(5.0, 1.0)
    assert "[###############" in short.text(5.0, 1.0)  # half of a 10 deg run


def test_version(capsys):
    from crankehd import __version__
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"crankehd {__version__}"


def test_top_level_help_says_what_each_command_does_and_the_exit_codes():
    text = build_parser().format_help()
    assert "register(subparsers)" not in text and "sub-command lives" not in text
    for command in ("loads", "modal", "run", "doe"):
        assert f"crankehd {command} MODEL" in text
    assert "exit status:" in text and "3 run: not periodic" in text and "130 interrupted" in text


def test_run_help_shows_the_defaults():
    parser = build_parser()
    run = parser._subparsers._group_actions[0].choices["run"]
    text = " ".join(run.format_help().split())
    for default in ("(default: 4)", "(default: 90x24)", "(default: 0.5)", "(default: flexible)",
                    "(default: 90.0)", "(default: 720.0)", "(default: auto)", "(default: ehd)"):
        assert default in text, default
    assert "(default: None)" not in text and "(default: False)" not in text


# ---- the other commands check --out first too; the DoE's empty-factor error in user terms

def test_loads_out_that_is_a_file_is_refused(tmp_path, capsys):
    target = tmp_path / "f"
    target.write_text("")
    assert main(["loads", MODEL, "--speed", "1600", "--out", str(target)]) == 2
    assert "--out" in _error_line(capsys)


def test_doe_without_factors_says_so_in_user_terms(tmp_path, capsys):
    assert main(["doe", MODEL, "--fast", "--out", str(tmp_path / "d")]) == 2
    line = _error_line(capsys)
    assert "no --factor given" in line and "--factor speed=800:2400" in line
    assert "mapping" not in line and "{}" not in line


def test_loads_refuses_mpa_values_under_a_pa_header(tmp_path, capsys):
    """Was accepted with IMEP 0.00 bar and peak 0.00 MPa."""
    from crankehd.config import load_engine
    from crankehd.loads.pressure import bundled_curve_path, read_pressure_csv
    curve = read_pressure_csv(bundled_curve_path(load_engine(MODEL), "max_torque"))
    path = tmp_path / "mpa_as_pa.csv"
    path.write_text("crank_angle_deg,pressure_Pa\n" + "".join(
        f"{math.degrees(a)},{p / 1e6}\n" for a, p in zip(curve.crank_angle, curve.pressure)))
    out = tmp_path / "o"
    assert main(["loads", MODEL, "--speed", "1600", "--pressure", str(path), "--out", str(out)]) == 2
    line = _error_line(capsys)
    assert "peak pressure 0.0001509 bar is outside the plausible range [2, 300] bar" in line
    assert "pressure_MPa" in line and not out.exists()


# ---- --bore-compliance

def test_bore_compliance_reaches_the_settings_and_guards_the_folder(tmp_path, fake, monkeypatch, capsys):
    """--bore-compliance computed reaches CycleSettings; a folder of a winkler run (or of a run before the
    option: winkler) is refused for a computed run without --overwrite, naming the entry."""
    seen = []
    stand_in = fake({1600.0: [0.3, 0.004]})
    original = stand_in.__call__

    def spy(engine, speed, curve, *, settings, **kw):
        seen.append(settings.bore_compliance)
        return original(engine, speed, curve, settings=settings, **kw)

    monkeypatch.setattr("crankehd.mbs.cycle.run_cycles", spy)
    out = str(tmp_path / "w")
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--out", out]) == 0
    assert seen == ["winkler"]
    capsys.readouterr()
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--bore-compliance", "computed", "--out", out]) == 2
    assert "bore_compliance 'winkler' there, 'computed' now" in _error_line(capsys)
    assert main(["run", MODEL, "--speed", "1600", *QUICK, "--bore-compliance", "computed", "--out", out,
                 "--overwrite"]) == 0
    assert seen == ["winkler", "computed"]


def test_the_default_block_is_flexible_with_the_computed_compliance(tmp_path):
    """Without --block the run plans the flexible block on fixed mounts with the block FE's bore compliance;
    --block rigid goes with the assumed Winkler shells; --bore-compliance overrides either (only plans here)."""
    from crankehd.cli.run import plan_run

    def planned(*extra):
        args = build_parser().parse_args(["run", MODEL, "--speed", "1600", *extra, "--out", str(tmp_path / "p")])
        plan = plan_run(args)
        config = plan.configurations[1600.0]
        assert config["bore_compliance"] == plan.settings.bore_compliance
        return config["block"], config["block_mounts"], config["bore_compliance"]

    assert planned() == ("flexible", "fixed", "computed")
    assert planned("--block", "rigid") == ("rigid", None, "winkler")
    assert planned("--block", "rigid", "--bore-compliance", "computed") == ("rigid", None, "computed")
    assert planned("--bore-compliance", "winkler") == ("flexible", "fixed", "winkler")


def test_a_grid_too_coarse_for_the_computed_compliance_is_refused_before_any_work(tmp_path, capsys):
    """The default flexible block's computed compliance needs 34x6 cells (16 harmonics, Legendre degree 5):
    --grid 24x5 is refused at once, naming the way out; with --block rigid the same grid is planned."""
    from crankehd.cli.run import plan_run
    assert main(["run", MODEL, "--speed", "1600", "--grid", "24x5", "--out", str(tmp_path / "a")]) == 2
    line = _error_line(capsys)
    assert "--grid 24x5" in line and "at least 34x6" in line and "--block rigid" in line
    assert not (tmp_path / "a").exists()
    args = build_parser().parse_args(["run", MODEL, "--speed", "1600", "--grid", "24x5", "--block", "rigid",
                                      "--out", str(tmp_path / "b")])
    assert plan_run(args).settings.grid == (24, 5)


def test_bore_compliance_settings_are_checked():
    from crankehd.engine import engine_bearings
    from crankehd.errors import InputError
    from crankehd.mbs.cycle import CycleSettings

    with pytest.raises(InputError, match="bore_compliance = 'fe': allowed 'winkler', 'computed'"):
        CycleSettings(bore_compliance="fe")
    with pytest.raises(InputError, match="bore_modes"):
        CycleSettings(bore_compliance="computed", bore_modes=0)
    with pytest.raises(InputError, match="bore_compliance = 'rigid'"):
        engine_bearings(MODEL, bore_compliance="rigid")
