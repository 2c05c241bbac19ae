"""``crankehd run`` stopped by Ctrl-C or SIGTERM, and reruns into a folder that holds results.

Interrupting the run's main process or its film process ends it with one line and exit 130, no traceback;
summary.json then says ``"status": "interrupted"``. A folder with another configuration's results is refused
unless --overwrite, and an earlier run's files are replaced (only the files crankehd writes) when the first
cycle of the new run is written. The signal tests run the real command on a short rigid run (a few seconds
each); the folder checks need no cycle.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crankehd.cli import build_parser, main
from crankehd.config import REFERENCE_ENGINE
from crankehd.errors import InputError

MODEL = str(REFERENCE_ENGINE)
SHORT = ["--speed", "1600", "--crankshaft", "rigid", "--block", "rigid", "--grid", "24x5", "--step-deg", "1", "--run-in-deg", "0",
         "--no-progress", "--no-plots"]
SRC = str(Path(__file__).resolve().parents[2] / "src")


def _summary(folder):
    return json.loads((Path(folder) / "summary.json").read_text())


def _cycles_written(folder):
    """The cycles in ``folder/summary.json`` while the run writes it, None when there is none yet: the earlier
    run's files are removed before the first cycle's are written, so the file can vanish between two looks."""
    try:
        return _summary(folder)["meta"].get("cycles")
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def _other_run(folder, **meta):
    """A folder holding an earlier run's files: its summary.json (meta of another configuration unless
    ``meta`` says otherwise), a plot, and a file of the user's that no run writes."""
    folder.mkdir(parents=True, exist_ok=True)
    stored = {"model": MODEL, "speed_rpm": 2400.0, "pressure": "motored", "crankshaft": "flexible",
              "bearing_law": "ehd", "grid": [90, 24], "modes": 20, "step_deg": 0.5, "run_in_deg": 90.0}
    stored.update(meta)
    (folder / "summary.json").write_text(json.dumps({"status": "periodic", "meta": stored}))
    (folder / "orbits.png").write_bytes(b"old plot")
    (folder / "notes.txt").write_text("mine")


def _start(out, *extra):
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-m", "crankehd", "run", MODEL, *SHORT, "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _film_process(pid):
    import psutil
    children = psutil.Process(pid).children()
    assert children, "no film process started"
    return children[0].pid


_EVERY_PAIR = pytest.mark.skipif(not os.environ.get("CRANKEHD_SLOW_TESTS"),
                                 reason="8-10 s each; the other two cases cover both signals and both processes; "
                                        "set CRANKEHD_SLOW_TESTS=1 to run it")


@pytest.mark.parametrize("target, sig", [pytest.param("main", signal.SIGINT, marks=_EVERY_PAIR),
                                         ("main", signal.SIGTERM), ("film", signal.SIGINT),
                                         pytest.param("film", signal.SIGTERM, marks=_EVERY_PAIR)])
@pytest.mark.slow
def test_signal_ends_the_run_cleanly_with_status_interrupted(tmp_path, target, sig):
    """A signal to the main process (after its chunk) or to the film process (at once) during cycle 2: exit 130,
    one line naming what is kept, no traceback from either process, summary.json of cycle 1 with status
    interrupted; the earlier run's plot in the folder went when cycle 1 was written, the user's file stayed."""
    out = tmp_path / "run"
    _other_run(out)
    proc = _start(out, "--cycles", "20", "--degrees", "30", "--film-processes", "1", "--overwrite")
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and proc.poll() is None:
        if _cycles_written(out) == 1:
            break
        time.sleep(0.1)
    assert proc.poll() is None, proc.communicate()
    os.kill(proc.pid if target == "main" else _film_process(proc.pid), sig)
    stdout, stderr = proc.communicate(timeout=120.0)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "BrokenPipe" not in stderr, stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("crankehd run: interrupted; kept: cycle ") and "status interrupted" in last, stderr
    summary = _summary(out)
    assert summary["status"] == "interrupted"
    assert summary["meta"]["interrupted_in_cycle"] == summary["meta"]["cycles"] + 1
    assert not (out / "orbits.png").exists() and (out / "notes.txt").read_text() == "mine"


def test_interrupt_before_the_first_cycle_writes_nothing_and_says_so(tmp_path, capsys, monkeypatch):
    """Ctrl-C before any cycle finished: exit 130, "no results were written", and the folder's earlier run of
    the same configuration untouched (its files are replaced only when a new cycle is written)."""
    from crankehd.mbs import simulate

    out = tmp_path / "run"
    args = build_parser().parse_args(["run", MODEL, *SHORT, "--out", str(out)])
    from crankehd.cli.run import plan_run
    plan = plan_run(args)
    _other_run(out, **plan.configurations[1600.0])
    advance = simulate.Integrator.advance

    def interrupted_advance(self, angle_deg, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)  # the run's handler: stop after this chunk
        return advance(self, angle_deg, **kwargs)

    monkeypatch.setattr(simulate.Integrator, "advance", interrupted_advance)
    before = signal.getsignal(signal.SIGINT)
    code = main(["run", MODEL, *SHORT, "--out", str(out), "--film-processes", "0"])
    assert code == 130
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1] == "crankehd run: interrupted; no results were written"
    assert "kept" not in err
    assert _summary(out)["status"] == "periodic" and (out / "orbits.png").read_bytes() == b"old plot"
    assert signal.getsignal(signal.SIGINT) is before


def test_folder_of_another_configuration_is_refused_without_overwrite(tmp_path):
    from crankehd.cli.run import plan_run

    out = tmp_path / "run"
    _other_run(out)
    args = build_parser().parse_args(["run", MODEL, *SHORT, "--out", str(out)])
    with pytest.raises(InputError, match=r"--out = .*another run configuration.*speed_rpm 2400\.0 there, "
                                         r"1600\.0 now.*--overwrite"):
        plan_run(args)
    assert main(["run", MODEL, *SHORT, "--out", str(out)]) == 2
    assert (out / "orbits.png").exists()  # refused: nothing touched
    plan = plan_run(build_parser().parse_args(["run", MODEL, *SHORT, "--out", str(out), "--overwrite"]))
    assert plan.replace[1600.0]


def test_same_configuration_rerun_needs_no_overwrite(tmp_path):
    from crankehd.cli.run import plan_run

    out = tmp_path / "run"
    args = build_parser().parse_args(["run", MODEL, *SHORT, "--out", str(out)])
    assert plan_run(args).replace == {1600.0: False}  # empty folder: nothing to replace
    _other_run(out, **plan_run(args).configurations[1600.0])
    assert plan_run(args).replace == {1600.0: True}
    # an older summary.json without the newer entries: the defaults (full, 720 deg) stand in, the oil
    # temperature is not compared
    other = tmp_path / "old"
    args_old = build_parser().parse_args(["run", MODEL, *SHORT, "--out", str(other)])
    meta = dict(plan_run(args_old).configurations[1600.0])
    for key in ("configuration", "cycle_deg", "oil_temperature_C"):
        meta.pop(key)
    _other_run(other, **meta)
    assert plan_run(args_old).replace == {1600.0: True}
    args_crank = build_parser().parse_args(["run", MODEL, *SHORT, "--out", str(other), "--configuration",
                                            "crank-only"])
    with pytest.raises(InputError, match="configuration 'full' there, 'crank_only' now"):
        plan_run(args_crank)


def test_clear_results_removes_only_crankehd_files(tmp_path):
    from crankehd.analysis.outputs import clear_results, result_files

    names = ["bearing_loads.parquet", "bearing_loads.csv", "film.parquet", "drive.parquet", "pressure_maps.npz",
             "summary.json", "orbits.png", "film_thickness.png", "polar_load_MB3_1600rpm_fired.png",
             "pressure_map_1600rpm_fired.png", "batch_summary.json", "bore_deformation.npz",
             "bore_deformation_1600rpm_fired.png"]
    for name in names + ["notes.txt", "my_plot.png"]:
        (tmp_path / name).write_text("x")
    assert sorted(p.name for p in result_files(tmp_path)) == sorted(names)
    clear_results(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_plot.png", "notes.txt"]


def test_status_values_documented():
    """summary.json's status has one spelling per state, and the README lists them."""
    from crankehd.mbs.cycle import STATUS_VALUES

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert STATUS_VALUES == ("periodic", "not periodic", "interrupted")
    for value in STATUS_VALUES:
        assert f'"{value}"' in readme


def test_batch_resume_skips_finished_speeds_and_resumes_the_interrupted_one(tmp_path, monkeypatch, capsys):
    """--resume of a --speeds batch: the speed finished earlier is kept (not run again), the one with a
    checkpoint is resumed, the one never started runs from the start. The cycle is a stand-in."""
    from test_analysis_cycle import synthetic

    from crankehd.analysis.cycle import write_cycle_result
    from crankehd.cli.run import plan_run

    out = tmp_path / "batch"
    argv = ["run", MODEL, "--speeds", "800,1600,2400", *SHORT[2:], "--out", str(out)]
    plan = plan_run(build_parser().parse_args(argv))
    for speed, status in ((800.0, "periodic"), (1600.0, "interrupted")):
        result = synthetic(step=20.0, speed=speed, maps=False)
        result.meta.update(plan.configurations[speed], cycles=2, convergence=[0.001], converged=True)
        write_cycle_result(result, plan.folders[speed])
        if status == "interrupted":
            from crankehd.mbs.checkpoint import CHECKPOINT, mark_interrupted
            mark_interrupted(plan.folders[speed], 2)
            (plan.folders[speed] / CHECKPOINT).write_bytes(b"stand-in")
    calls = []

    def fake_run_cycles(engine, speed, curve, *, resume=False, out_dir=None, **kwargs):
        calls.append((speed, resume))
        result = synthetic(step=20.0, speed=speed, maps=False)
        result.meta.update(cycles=3, convergence=[0.01, 0.001], converged=True)
        write_cycle_result(result, out_dir)
        return result, {"history": [0.01, 0.001]}

    monkeypatch.setattr("crankehd.mbs.cycle.run_cycles", fake_run_cycles)
    assert main([*argv, "--resume"]) == 0
    assert calls == [(1600.0, True), (2400.0, False)]
    assert "800 rpm: finished earlier" in capsys.readouterr().out
    rows = json.loads((out / "batch_summary.json").read_text())["points"]
    assert [r["status"] for r in rows] == ["periodic"] * 3
    with pytest.raises(InputError, match="--resume and --overwrite"):
        plan_run(build_parser().parse_args([*argv, "--resume", "--overwrite"]))


def test_batch_removes_an_earlier_batchs_plots(tmp_path, monkeypatch):
    """The plots in a batch's --out are of that batch: an earlier batch's plot of another speed goes."""
    from test_analysis_cycle import synthetic

    from crankehd.analysis.cycle import write_cycle_result

    def fake_run_cycles(engine, speed, curve, *, out_dir=None, **kwargs):
        result = synthetic(step=20.0, speed=speed, maps=False)
        result.meta.update(cycles=3, convergence=[0.01, 0.001], converged=True)
        write_cycle_result(result, out_dir)
        return result, {"history": [0.01, 0.001]}

    monkeypatch.setattr("crankehd.mbs.cycle.run_cycles", fake_run_cycles)
    out = tmp_path / "batch"
    out.mkdir()
    (out / "polar_load_MB1_3000rpm_fired.png").write_bytes(b"old")
    (out / "notes.txt").write_text("mine")
    assert main(["run", MODEL, "--speeds", "800,1600", *SHORT[2:], "--out", str(out)]) == 0
    assert not (out / "polar_load_MB1_3000rpm_fired.png").exists() and (out / "notes.txt").exists()
