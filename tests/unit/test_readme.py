"""The README says what is true: every CLI option it names exists with the shown required-ness, every option of
run / loads / modal is documented, and the Python snippets import what exists (the cheap one runs)."""

import argparse
import re

import pytest

from conftest import ROOT
from crankehd.cli import build_parser

README = (ROOT / "README.md").read_text()
OPTION = re.compile(r"--[a-z][a-z-]*")
# optional for argparse but refused when missing by the command itself (a design needs a factor)
REQUIRED_AT_RUN = {("doe", "--factor")}


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def _command_rows():
    """The Commands table's usage lines: command -> the usage text (markdown escapes removed)."""
    rows = {}
    for line in README.splitlines():
        m = re.match(r"^\| `crankehd (\w+) (.*?)` \|", line)
        if m:
            rows[m.group(1)] = m.group(2).replace("\\|", "|")
    return rows


def _depths(text):
    """For each character: inside how many [] and () brackets it is."""
    square = paren = 0
    out = []
    for ch in text:
        square += ch == "["
        paren += ch == "("
        out.append((square, paren))
        square -= ch == "]"
        paren -= ch == ")"
    return out


def test_every_command_of_the_cli_has_a_usage_row():
    assert set(_command_rows()) == set(_subparsers())


@pytest.mark.parametrize("command", ["run", "loads", "modal", "doe"])
def test_usage_rows_match_the_parser(command):
    parser = _subparsers()[command]
    actions = {opt: a for a in parser._actions for opt in a.option_strings}
    required_groups = [g for g in parser._mutually_exclusive_groups if g.required]
    text = _command_rows()[command]
    depth = _depths(text)
    for m in OPTION.finditer(text):
        option = m.group(0)
        assert option in actions, f"README: `crankehd {command}` has no option {option}"
        square, paren = depth[m.start()]
        action = actions[option]
        in_required_group = any(action in g._group_actions for g in required_groups)
        if square:
            assert not action.required and not in_required_group, \
                f"README shows {command} {option} as optional ([...]) but it is required"
        else:
            assert action.required or (paren and in_required_group) or (command, option) in REQUIRED_AT_RUN, \
                f"README shows {command} {option} as required but it is optional (default {action.default!r})"


@pytest.mark.parametrize("command", ["run", "loads", "modal"])
def test_every_option_is_documented(command):
    parser = _subparsers()[command]
    options = {a.option_strings[-1] for a in parser._actions if a.option_strings} - {"--help"}
    named = set(OPTION.findall(README))
    assert sorted(options - named) == [], f"`crankehd {command}` options the README does not name"


def test_every_option_the_readme_names_exists():
    """Any --option in the README is an option of some crankehd command (or of the benchmark scripts it names)."""
    known = {opt for p in _subparsers().values() for a in p._actions for opt in a.option_strings}
    known |= {"--version", "--study", "--film-processes"}  # crankehd --version; benchmarks/crankshaft.py --study
    assert sorted(set(OPTION.findall(README)) - known) == []


def _python_blocks():
    return re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_python_snippets_compile_and_their_imports_exist():
    blocks = _python_blocks()
    assert len(blocks) >= 3
    for block in blocks:
        compile(block, "README.md", "exec")
        imports = "\n".join(line for line in block.splitlines() if re.match(r"^(from \S+ )?import ", line))
        exec(compile(imports, "README.md imports", "exec"), {})


@pytest.mark.slow
def test_the_film_solver_snippet_runs(monkeypatch):
    """The EHD snippet (one steady state, one transient evaluation) runs as printed."""
    block = next(b for b in _python_blocks() if "FilmSolver(mb, oil)" in b)
    monkeypatch.chdir(ROOT)
    exec(compile(block, "README.md", "exec"), {})


def test_quoted_timings_are_dated_measurements():
    """Times quoted for the quick run and the FE build say where and when they were measured."""
    text = " ".join(README.split())
    for what in ("quick rigid-crank run", "builds and caches the FE model"):
        i = text.index(what)
        assert "2-core" in text[i:i + 300] and "2026-12-23" in text[i:i + 300], what
    assert "about a minute" not in README


def _short_cycles(monkeypatch):
    """``run_cycles`` as the README calls it, on one 10 deg cycle (no run-in, 5 deg steps, 24x5 films, in this
    process): every line of a snippet runs with its own other arguments, in seconds instead of the minutes of 3
    full cycles (the full default cycle is the regression example's job)."""
    import dataclasses

    from crankehd.mbs import cycle

    run_cycles = cycle.run_cycles

    def short(engine, speed_rpm, curve, *, settings=None, **kwargs):
        settings = dataclasses.replace(settings or cycle.CycleSettings(), cycle_deg=10.0, run_in_deg=0.0,
                                       max_cycles=1, step_deg=5.0, grid=(24, 5),
                                       film_processes=0)
        return run_cycles(engine, speed_rpm, curve, settings=settings, **kwargs)

    monkeypatch.setattr(cycle, "run_cycles", short)


@pytest.mark.slow
def test_the_python_api_snippet_runs(monkeypatch):
    """The first snippet (loads, coupled cycles of every kind it shows, the thermal model, the crankshaft's two
    bases) runs as printed, its cycles shortened (:func:`_short_cycles`); the names it shows exist."""
    block = next(b for b in _python_blocks() if "run_cycles(engine, 1600.0, curve)" in b)
    monkeypatch.chdir(ROOT)
    _short_cycles(monkeypatch)
    names = {}
    exec(compile(block, "README.md", "exec"), names)
    assert names["loads"].forces.shape[1:] == (5, 2)
    assert names["cms"].n_modes == 66 and names["small"].n_modes == 38
    for run in ("result", "quick", "iso"):
        assert len(names[run].bearings) > 0 and names[run].meta["cycle_deg"] == 10.0
    assert names["iso"].meta["thermal"] == "off" and names["quick"].meta["thermal"] == "film"


@pytest.mark.slow
def test_the_doe_snippet_runs(tmp_path, monkeypatch):
    """The DoE snippet runs as printed, its 13 fast-mode points on a 24x5 grid and 10 deg steps instead of the
    declared screening grid (minutes per point), into a temporary folder: the two substitutions are the only
    changes to its text."""
    block = next(b for b in _python_blocks() if "run_design(" in b)
    fast = 'SimulationPoint("models/reference_engine.toml", "fast")'
    assert block.count(fast) == 1 and block.count(', "out")') == 1
    block = block.replace(fast, fast[:-1] + ', options=(("grid", (24, 5)), ("step_deg", 10.0)))')
    block = block.replace(', "out")', f", {str(tmp_path / 'out')!r}, progress=False)")
    monkeypatch.chdir(ROOT)
    names = {}
    exec(compile(block, "README.md", "exec"), names)
    assert len(names["table"]) == 13 and (names["table"]["friction_power"] > 0).all()
    assert len(names["fit"].predict(names["design"])) == 13
