"""The files a ``crankehd run`` writes into its output folder, the configuration a folder's summary.json records,
and the two checks a new run makes on a folder that holds an earlier run: the same configuration (then it is
replaced) or another one (refused unless the user asks to overwrite).

Only files crankehd writes are removed (:func:`result_files`): anything else the user keeps there stays.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError

#: The meta entries that make a run's configuration: two runs with the same ones compute the same cycle, so a
#: rerun may replace the earlier files; with another, the folder's results would be a different run's. Missing
#: entries of an older summary.json take the default on the right (None: not compared; runs before the thermal
#: option were isothermal: "off"; before the bore-compliance option: "winkler"; with films and before the axial grading:
#: uniform, 1).
CONFIGURATION_KEYS = {
    "model": None, "speed_rpm": None, "pressure": None, "crankshaft": None, "bearing_law": None, "grid": None,
    "modes": None, "step_deg": None, "run_in_deg": None, "cycle_deg": 720.0, "configuration": "full",
    "oil_temperature_C": None, "thermal": "off", "block": "rigid", "block_mounts": None,
    "bore_compliance": "winkler", "axial_grading": None,
}

#: Glob patterns of the run's files besides the tables: the maps, the summary, the plots, the batch summary, the
#: checkpoint of the last finished cycle (crankehd.mbs.checkpoint.write_checkpoint).
_PATTERNS = ("pressure_maps.npz", "temperature_maps.npz", "bore_deformation.npz", "summary.json",
             "batch_summary.json", "polar_load_MB*.png", "orbits.png", "pressure_map_*.png", "temperature_map_*.png",
             "bore_deformation_*.png", "checkpoint.pkl")


def result_files(folder) -> list[Path]:
    """The files in ``folder`` that a cycle run writes (tables of :data:`crankehd.analysis.columns.TABLES`,
    pressure maps, summaries, the plots of :mod:`crankehd.analysis.cycle_plots`), those that exist."""
    from . import columns
    from .cycle_plots import CURVES

    folder = Path(folder)
    patterns = [f"{t.name}.{fmt}" for t in columns.TABLES for fmt in t.formats]
    patterns += list(_PATTERNS) + [f"{stem}.png" for *_, stem in CURVES]
    found = {p for pattern in patterns for p in folder.glob(pattern) if p.is_file()}
    return sorted(found)


def clear_results(folder) -> list[Path]:
    """Remove the files of an earlier run from ``folder`` (:func:`result_files`); returns them."""
    files = result_files(folder)
    for path in files:
        path.unlink(missing_ok=True)
    return files


def run_configuration(meta: dict) -> dict:
    """The configuration entries of a run's meta (:data:`CONFIGURATION_KEYS`), defaults for missing ones; the
    model file as an absolute path (a rerun from another folder names it differently)."""
    out = {k: meta.get(k, default) for k, default in CONFIGURATION_KEYS.items()}
    if out["model"]:
        out["model"] = str(Path(out["model"]).resolve())
    if out["grid"] is not None:
        out["grid"] = [int(g) for g in out["grid"]]
        if out["axial_grading"] is None:     # a run with films from before the option: uniform
            out["axial_grading"] = 1.0
    for k in ("speed_rpm", "step_deg", "run_in_deg", "cycle_deg", "oil_temperature_C", "axial_grading"):
        if out[k] is not None:
            out[k] = round(float(out[k]), 9)
    return out


def stored_configuration(folder) -> dict | None:
    """The configuration recorded in ``folder/summary.json``, or None when there is none (or it is unreadable:
    not a run's summary)."""
    path = Path(folder) / "summary.json"
    if not path.is_file():
        return None
    try:
        meta = json.loads(path.read_text())["meta"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return run_configuration(meta) if isinstance(meta, dict) else None


def check_folder_configuration(option: str, folder, configuration: dict, overwrite: bool) -> bool:
    """Before a run into ``folder``: True when it holds an earlier run's results (to be replaced when the first
    cycle is written), False when it holds none. InputError naming ``option`` when those results are of another
    configuration and ``overwrite`` is False (the differing entries, stored and new)."""
    stored = stored_configuration(folder)
    if stored is None:
        return bool(result_files(folder))
    new = run_configuration(configuration)
    # None on either side is not known (an older summary.json, or the modes of the full basis before the run)
    differ = [k for k in CONFIGURATION_KEYS if stored[k] is not None and new[k] is not None and stored[k] != new[k]]
    if differ and not overwrite:
        what = "; ".join(f"{k} {stored[k]!r} there, {new[k]!r} now" for k in differ)
        raise InputError(f"{option} = {str(folder)!r} holds the results of another run configuration ({what}); "
                         "give another folder, or --overwrite to replace them")
    return True
