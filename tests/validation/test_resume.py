"""A run stopped after a finished cycle and resumed from its checkpoint gives the uninterrupted run's cycle.

Short runs (24x5 films, 1 deg steps, 20 deg cycles): the resumed run's tables equal the uninterrupted one's bit
for bit. Both runs restart at every finished cycle (``Integrator.restart``, ``BearingLaw.restart``: Exudyn's
solver initialised afresh, the films' warm starts dropped), so a resumed run, whose solvers are new, continues
from the same state with the same solver state.
"""

import os
import signal

import pandas as pd
import pytest

from crankehd.loads import curve_for

def _same_table(a, b):
    """Equal bit for bit (NaN where the other is NaN)."""
    assert len(a) == len(b) > 0 and list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


@pytest.mark.slow
@pytest.mark.parametrize("crankshaft, film_processes", [
    ("rigid", 0), ("rigid", 1),
    pytest.param("flexible", 0, marks=pytest.mark.skipif(
        not os.environ.get("CRANKEHD_SLOW_TESTS"),
        reason="17 s; the rigid cases check the same checkpoint path; set CRANKEHD_SLOW_TESTS=1 to run it"))])
def test_resumed_run_equals_the_uninterrupted_run(engine, tmp_path, crankshaft, film_processes):
    from crankehd.mbs.cycle import CHECKPOINT, CycleSettings, run_cycles

    curve = curve_for(engine, 1600.0)
    # 21 steps per cycle: the checkpoint falls between two film tangents (one every 4 steps), so the coupling
    # state kept from the last tangent must come back with it
    settings = CycleSettings(crankshaft=crankshaft, grid=(24, 5), step_deg=1.0, max_cycles=3, cycle_deg=21.0,
                             run_in_deg=20.0, tolerance=1e-9, film_processes=film_processes)
    ref, _ = run_cycles(engine, 1600.0, curve, settings=settings, out_dir=tmp_path / "ref")

    def stop_after_two(result):
        if result.meta["cycles"] == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_cycles(engine, 1600.0, curve, settings=settings, out_dir=tmp_path / "b", checkpoint=True,
                   on_cycle=stop_after_two)
    assert (tmp_path / "b" / CHECKPOINT).is_file()
    res, _ = run_cycles(engine, 1600.0, curve, settings=settings, out_dir=tmp_path / "b", checkpoint=True,
                        resume=True)
    assert not (tmp_path / "b" / CHECKPOINT).exists()  # finished: no checkpoint left
    assert res.meta["cycles"] == ref.meta["cycles"] == 3 and res.meta["resumed_after_cycle"] == 2
    assert res.meta["convergence"] == ref.meta["convergence"]
    # the films' solid temperatures (updated after every cycle) came back with the checkpoint
    assert res.meta["thermal"] == "film" and len(res.meta["thermal_solids"]["change_K"]) == 3
    for b, solids in ref.meta["thermal_solids"]["bearings"].items():
        for when in ("during_cycle", "next_cycle"):
            got = res.meta["thermal_solids"]["bearings"][b][when]
            assert got.keys() == solids[when].keys()
            assert list(got.values()) == list(solids[when].values())
    _same_table(ref.bearings, res.bearings)
    _same_table(ref.drive, res.drive)


def test_resume_of_other_settings_is_refused(engine, tmp_path):
    import dataclasses

    from crankehd.errors import InputError
    from crankehd.mbs.cycle import CycleSettings, run_cycles

    curve = curve_for(engine, 1600.0)
    settings = CycleSettings(crankshaft="rigid", grid=(24, 5), step_deg=1.0, max_cycles=2, cycle_deg=10.0,
                             run_in_deg=0.0, film_processes=0)
    with pytest.raises(InputError, match="no checkpoint.pkl"):
        run_cycles(engine, 1600.0, curve, settings=settings, out_dir=tmp_path, resume=True)

    def stop(result):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_cycles(engine, 1600.0, curve, settings=settings, out_dir=tmp_path, checkpoint=True, on_cycle=stop)
    with pytest.raises(InputError, match="another run.*settings"):
        run_cycles(engine, 1600.0, curve, settings=dataclasses.replace(settings, step_deg=0.5), out_dir=tmp_path,
                   resume=True)


@pytest.mark.slow
def test_cli_resume_after_ctrl_c(tmp_path, monkeypatch, capsys):
    """Ctrl-C in cycle 2 of ``crankehd run``, then ``--resume``: the same files as the uninterrupted run."""
    from crankehd.cli import main
    from crankehd.config import REFERENCE_ENGINE
    from crankehd.mbs import simulate

    argv = ["run", str(REFERENCE_ENGINE), "--speed", "1600", "--crankshaft", "rigid", "--block", "rigid",
            "--grid", "24x5",
            "--step-deg", "1", "--degrees", "20", "--run-in-deg", "20", "--cycles", "3", "--film-processes", "0",
            "--no-progress", "--no-plots"]
    ref_code = main([*argv, "--out", str(tmp_path / "ref")])
    assert main([*argv, "--out", str(tmp_path / "b"), "--resume"]) == 2  # nothing to resume yet
    assert "--resume" in capsys.readouterr().err
    advance, calls = simulate.Integrator.advance, []

    def advance_then_ctrl_c(self, angle_deg, **kwargs):
        calls.append(angle_deg)
        if len(calls) == 3:  # run-in, cycle 1, then Ctrl-C in cycle 2 (a short check: no warm-up cycle)
            os.kill(os.getpid(), signal.SIGINT)
        return advance(self, angle_deg, **kwargs)

    monkeypatch.setattr(simulate.Integrator, "advance", advance_then_ctrl_c)
    assert main([*argv, "--out", str(tmp_path / "b")]) == 130
    assert "(--resume continues it)" in capsys.readouterr().err
    monkeypatch.setattr(simulate.Integrator, "advance", advance)
    assert main([*argv, "--out", str(tmp_path / "b"), "--resume"]) == ref_code
    assert "resuming after its last finished cycle" in capsys.readouterr().err
    for name in ("bearing_loads.parquet", "drive.parquet", "film.parquet"):
        _same_table(pd.read_parquet(tmp_path / "ref" / name), pd.read_parquet(tmp_path / "b" / name))
    assert not (tmp_path / "b" / "checkpoint.pkl").exists()
