"""Time to the periodic answer: the default ``crankehd run`` of the bundled engine at 1600 rpm fired, from a warm
cache (the reduced crankshaft and the Numba kernels built by an earlier run), as a user waits for it.

Run: python benchmarks/time_to_answer.py [--speed 1600] [--motored] [--json FILE] [--keep DIR] [-- RUN OPTIONS]

Runs ``python -m crankehd run models/reference_engine.toml --speed RPM --no-progress --out TMP [RUN OPTIONS]`` in
a child process (the command's own defaults: thermal films, flexible crank, flexible block with the computed bore
compliance, 90x24, 0.5 deg, its cycle budget; ``-- --block rigid`` for the rigid block with the Winkler shells)
and prints, from the wall clock and the run's summary.json: the wall time of the whole command (model build,
cycles, tables and plots) and of its cycle loop, the cycles needed and whether the answer is periodic, the
accepted steps, the film solves and tangents per bearing per step, Exudyn's Jacobians per step, and the split of
the cycle loop into EHD (film solves), Exudyn, the films' thermal updates in this process (those in the film
process run beside it and are printed apart) and the glue; then the results a speed change must not move
(friction per bearing and total, MB5's minimum film, the peak film and asperity pressures). Compare two commits
alternately in one session (two worktrees): the machine drifts by 30 %. Measured numbers: benchmarks/RESULTS.md.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "reference_engine.toml"


def run(speed, motored, extra, out_dir):
    """Run the command; returns (wall time s, exit status, stdout)."""
    cmd = [sys.executable, "-m", "crankehd", "run", str(MODEL), "--speed", f"{speed:g}", "--no-progress",
           "--out", str(out_dir), "--overwrite", *(["--motored"] if motored else []), *extra]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    return time.perf_counter() - t0, done.returncode, done.stdout + done.stderr


def report(wall, rc, summary):
    meta = summary["meta"]
    n = len(summary["bearings"])
    steps = meta.get("steps_total", meta["steps"])
    loop = meta["wall_time_s"]
    parts = {"EHD (film solves)": meta["time_ehd_s"], "Exudyn": meta["time_exudyn_s"],
             "thermal (this process)": meta.get("time_thermal_s", 0.0), "glue": meta["time_glue_s"]}
    rows = [("wall time of the command (s)", f"{wall:.1f}"), ("wall time of the cycle loop (s)", f"{loop:.1f}"),
            ("exit status", f"{rc} ({summary['status']})"), ("cycles", f"{meta['cycles']}"),
            ("accepted steps", f"{steps}"),
            ("film solves per bearing per step", f"{meta['ehd_calls'] / n / steps:.2f}")]
    if "tangents" in meta:
        rows += [("tangents per bearing per step", f"{meta['tangents'] / n / steps:.3f}"),
                 ("Jacobians per step", f"{meta['jacobians'] / steps:.2f}")]
    for name, seconds in parts.items():
        rows.append((f"  {name} (s, share of the loop)", f"{seconds:.1f} ({100 * seconds / loop:.0f} %)"))
    if "time_thermal_film_processes_s" in meta:
        rows.append(("  thermal in the film process (s, beside the loop)",
                     f"{meta['time_thermal_film_processes_s']:.1f}"))
    rows.append(("peak memory of the main process (MB)", f"{meta['peak_memory_MB']:.0f}"))
    b = summary["bearings"]
    rows += [("friction total (W)", f"{summary['friction_power_W']['total']:.2f}")]
    rows += [(f"  MB{k} friction (W)", f"{v['mean_friction_power_W']:.2f}") for k, v in sorted(b.items())]
    mb5 = b[str(n)]
    rows += [(f"MB{n} minimum film (um)", f"{1e6 * mb5['min_film_thickness_m']:.4f}"),
             ("peak film pressure (MPa)", f"{max(v['max_film_pressure_Pa'] for v in b.values()) / 1e6:.2f}"),
             ("peak asperity pressure (MPa)",
              f"{max(v['max_asperity_pressure_Pa'] for v in b.values()) / 1e6:.3f}")]
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=1600.0)
    ap.add_argument("--motored", action="store_true")
    ap.add_argument("--json", default=None, help="write the summary's meta and the wall time to this file")
    ap.add_argument("--keep", default=None, help="run into this folder (kept) instead of a temporary one")
    ap.add_argument("extra", nargs="*", help="more options of crankehd run (after --)")
    args = ap.parse_args()
    print(f"commit {_commit()}, load {' '.join(f'{v:.2f}' for v in os.getloadavg())}, {time.strftime('%F %T')}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.keep) if args.keep else Path(tmp) / "run"
        wall, rc, text = run(args.speed, args.motored, args.extra, out)
        if not (out / "summary.json").exists():
            print(text)
            return 1
        summary = json.loads((out / "summary.json").read_text())
    report(wall, rc, summary)
    print(f"load after {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    if args.json:
        Path(args.json).write_text(json.dumps({"wall_time_s": wall, "exit_status": rc, "summary": summary},
                                              indent=1, default=str))
    return 0


def _commit():
    try:
        return subprocess.run(["git", "log", "-1", "--format=%h"], capture_output=True, text=True,
                              cwd=ROOT).stdout.strip()
    except OSError:
        return "?"


if __name__ == "__main__":
    sys.exit(main())
