"""Interrupted and resumed runs: the checkpoint written after every finished cycle and the summary's
"interrupted" status.

A checkpoint (:func:`write_checkpoint`) holds what a freshly built run needs to continue exactly where the
uninterrupted one would: the Exudyn state, the integrator's own state, the bearing law's snapshot, thermal models
and counters, and the cycle bookkeeping. :func:`restore_checkpoint` puts it back; both runs restart their solvers
at a finished cycle (``Integrator.restart``, ``BearingLaw.restart``), so a resumed run continues bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError

CHECKPOINT = "checkpoint.pkl"
CHECKPOINT_VERSION = 4   # 4: the films keep two committed states (BDF2)


def checkpoint_identity(engine, speed_rpm, curve, law_name, settings):
    """What a checkpoint must have been written by to be resumed: the same settings (film processes aside: the
    results do not depend on them), speed, pressure and law."""
    import dataclasses
    fields_ = {k: v for k, v in dataclasses.asdict(settings).items() if k not in ("film_processes", "max_cycles")}
    return {"version": CHECKPOINT_VERSION, "speed_rpm": float(speed_rpm), "pressure": curve.label,
            "law": law_name, "settings": fields_, "engine": repr(engine)}


def write_checkpoint(out_dir, identity, cycle, history, result, integ, law, meta, solid_history=()):
    """``out_dir/checkpoint.pkl`` (atomically) after finished cycle ``cycle``: the Exudyn state and accelerations
    and the integrator's own state, the law's snapshot (every film's history, the coupling and connector state),
    its films' thermal models (the solid temperatures for the next cycle) and step counters, the load-change and
    solid-temperature-change histories, the cycle's result (for the next load change) and the meta counters. A
    pickle: it is read back only by this version of crankehd (:func:`read_checkpoint` checks)."""
    import pickle

    from ..io import atomic_write
    mbs = integ.model.mbs
    state = {"identity": identity, "cycle": int(cycle), "history": list(history), "result": result,
             "meta": {k: meta[k] for k in ("cycles", "ehd_calls", "steps", "warmup_change_K") if k in meta},
             "integrator": {"t": integ.t, "state": [np.array(x) for x in integ._state()],
                            "accelerations": np.array(mbs.systemData.GetODE2Coordinates_tt()),
                            "last_min_film": integ.last_min_film, "chunks_repeated": integ.chunks_repeated,
                            "last_sample": integ.samples[-1] if integ.samples else None},
             "law": {"snapshot": law.snapshot(), "counters": law.checkpoint_counters(),
                     "thermal": law.thermal_models()},
             "solid_history": list(solid_history)}

    def save(tmp):
        with open(tmp, "wb") as handle:
            pickle.dump(state, handle, protocol=pickle.HIGHEST_PROTOCOL)
    atomic_write(Path(out_dir) / CHECKPOINT, save)


def read_checkpoint(out_dir, identity):
    """The checkpoint in ``out_dir`` of a run with this ``identity``; InputError when there is none or it is of
    another run."""
    import pickle
    path = Path(out_dir) / CHECKPOINT if out_dir is not None else None
    if path is None or not path.is_file():
        raise InputError(f"resume: no {CHECKPOINT} in {out_dir} (a run writes it after every finished cycle "
                         "and removes it when it ends)")
    with open(path, "rb") as handle:
        saved = pickle.load(handle)
    if saved.get("identity") != identity:
        stored = saved.get("identity", {})
        differ = sorted(k for k in set(stored) | set(identity) if stored.get(k) != identity.get(k))
        raise InputError(f"resume: {path} is of another run (differs in {', '.join(differ)}); run without resume")
    return saved


def restore_checkpoint(saved, integ, law, meta):
    """Put a checkpoint back into a freshly built integrator and law; returns (first cycle to run, load-change
    history, last finished CycleResult, cycles written)."""
    it = saved["integrator"]
    integ.t = it["t"]
    integ._set_initial(it["state"], it["accelerations"])
    integ.accelerations_known = True  # the stored consistent accelerations, not computed again
    integ._first = True
    integ.last_min_film = it["last_min_film"]
    integ.chunks_repeated = it["chunks_repeated"]
    integ.samples[:] = [it["last_sample"]] if it["last_sample"] is not None else []
    if saved["law"]["thermal"] is not None:  # before the films' histories (set_thermal keeps the film state)
        law.set_thermal_models(saved["law"]["thermal"])
    if saved["law"]["snapshot"] is not None:
        law.restore(saved["law"]["snapshot"])
    law.restore_checkpoint_counters(saved["law"]["counters"])
    meta.update(saved["meta"])
    cycle = saved["cycle"]
    meta["resumed_after_cycle"] = cycle
    return cycle + 1, list(saved["history"]), saved["result"], cycle


def mark_interrupted(out_dir, cycles_done):
    """Set ``status`` of the summary.json in ``out_dir`` to "interrupted" (atomically), with the number of the
    cycle that did not finish; the tables stay those of the last finished cycle."""
    import json

    from ..io import atomic_write_text
    path = Path(out_dir) / "summary.json"
    summary = json.loads(path.read_text())
    summary["status"] = "interrupted"
    summary["meta"]["interrupted_in_cycle"] = int(cycles_done) + 1
    atomic_write_text(path, json.dumps(summary, indent=2) + "\n")
