"""Every script in examples/ runs (as ``python examples/<name>.py``, through runpy) and prints its number.

Each example's printed number is checked against a reference with a tolerance; the references are those the
baseline code printed (before the reshape of the packages) unless a published value is named, and the
tolerances are the printed rounding plus a margin for round-off (the runs are deterministic). The examples that
take more than ~10 s (modal_check, fast_cycle, cycle) are marked slow; ``examples/cycle.py`` runs with
``--quick`` (its first 360 deg instead of three cycles).
"""

import re
import runpy
import sys

import pytest

from conftest import ROOT

EXAMPLES = ROOT / "examples"


def run_example(name, args, monkeypatch, capsys):
    """Run examples/<name>.py as __main__ with command-line ``args``; return what it printed (stdout)."""
    monkeypatch.setattr(sys, "argv", [str(EXAMPLES / f"{name}.py"), *map(str, args)])
    try:
        runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__main__")
    except SystemExit as stop:
        assert stop.code in (0, None), f"examples/{name}.py exited with {stop.code}"
    return capsys.readouterr().out


def number(pattern, text):
    match = re.search(pattern, text, re.MULTILINE)
    assert match, f"pattern {pattern!r} not found in the output:\n{text[-3000:]}"
    return float(match.group(1))


def total_friction_power(text):
    """The 'total ... W' line of the summary table (print_summary)."""
    return number(r"^\s*total\s+([-\d.]+) W", text)


# name -> (command-line args (tmp_path substituted for "{tmp}"), slow?)
CASES = {
    "single_bearing": ([], False),
    "doe_study": (["{tmp}"], False),
    "modal_check": ([], True),
    "fast_cycle": (["{tmp}"], True),
    "cycle": (["{tmp}", "--quick"], True),
}


def test_every_example_is_tested():
    assert sorted(p.stem for p in EXAMPLES.glob("*.py")) == sorted(CASES)


def _args(name, tmp_path):
    return [a.replace("{tmp}", str(tmp_path)) for a in CASES[name][0]]


def test_single_bearing(monkeypatch, capsys, tmp_path):
    out = run_example("single_bearing", _args("single_bearing", tmp_path), monkeypatch, capsys)
    # baseline: 0.8346 (printed to 4 decimals); 2e-4 = the rounding + a margin for the load inverse's tolerance
    assert number(r"5 kN at 1600 rpm needs eps = ([\d.]+)", out) == pytest.approx(0.8346, abs=2e-4)


def test_doe_study(monkeypatch, capsys, tmp_path):
    out = run_example("doe_study", _args("doe_study", tmp_path), monkeypatch, capsys)
    # the model sum of squares of the study's 13 runs against the study's published ANOVA (7.57 kW^2, printed to
    # 3 digits): our fit of the same runs must give it to the printed rounding
    assert number(r"^model\s+([\d.]+)", out) == pytest.approx(7.57, abs=0.006)
    # the Petroff design's intercept (closed-form friction fitted; baseline 0.4873 kW, printed to 4 digits)
    petroff = out[out.index("Petroff"):]
    assert number(r"^Intercept\s+([-\d.]+)", petroff) == pytest.approx(0.4873, abs=2e-4)


@pytest.mark.slow
def test_modal_check(monkeypatch, capsys, tmp_path):
    out = run_example("modal_check", _args("modal_check", tmp_path), monkeypatch, capsys)
    # baseline 2.84 % (mesh 0.025 m); the modal test's own criterion is 5 %
    largest = number(r"largest error ([\d.]+)%", out)
    assert largest == pytest.approx(2.84, abs=0.02)
    assert largest < 5.0
    # every paired mode has the test's type (the table flags a mismatch); five modes are paired
    assert "(type differs)" not in out
    assert len(re.findall(r"^\s+[1-5]\s", out, flags=re.M)) == 5


@pytest.mark.slow
def test_fast_cycle(monkeypatch, capsys, tmp_path):
    out = run_example("fast_cycle", _args("fast_cycle", tmp_path), monkeypatch, capsys)
    # baseline 822.1 W (1600 rpm fired, screening grid; printed to 0.1 W); 811.9 W on uniform axial cells, before
    # the engine's films were graded toward the edges (ENGINE_AXIAL_GRADING 8; 818.6 W with 4); 818.7 W since the
    # films' history terms are BDF2 (822.1 W with implicit Euler)
    assert total_friction_power(out) == pytest.approx(818.7, abs=0.2)


@pytest.mark.slow
def test_cycle(monkeypatch, capsys, tmp_path):
    out = run_example("cycle", _args("cycle", tmp_path), monkeypatch, capsys)
    # baseline 793.4 W (--quick: the first 360 deg after a 30 deg run-in, flexible crank, 36x9, 1 deg, the
    # default's transient film energy equation, flywheel and pulley; the whole first cycle after 90 deg gave
    # 815.7 W and took 67-85 s of the suite); printed to 0.1 W. The first cycle holds the bore at the supply
    # temperature (FilmEnergy.cycle_start; 781.8 W with the bore per cell on the 95 C housing); 789.7 W since the
    # minimum film includes the edges' (793.4 before: the step rule, driven by the minimum film, halves more steps);
    # 839.5 W since the engine's films are graded toward the edges (ENGINE_AXIAL_GRADING 8; 824.3 W with 4): on 9
    # axial cells the middle one is then 1.8x as wide as a uniform one (--axial-grading 1 for uniform cells);
    # 830.9 W since the films' history terms are BDF2 (839.5 W with implicit Euler: its first-order lag of the
    # deformation rate at 1 deg steps)
    assert total_friction_power(out) == pytest.approx(830.9, abs=0.2)
    assert (tmp_path / "film.parquet").exists() and (tmp_path / "summary.json").exists()
