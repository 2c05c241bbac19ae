"""Flexible block: FE build + bore compliance cost, memory and bore deformation under a 60 kN cosine load.

Usage: python benchmarks/block.py [--mesh-size 0.025] [--bore-mesh-size 0.008] [--harmonics N] [--legendre L]
Prints dofs, stage times, peak memory, and per bearing (MB3, MB5) the radial bore deformation relative to the
ring (max, min, at the bottom) under the cosine check load, on the 150 x 24 and 90 x 24 grids. No cache.
"""

import argparse
import resource
import time

import numpy as np

from crankehd.config import REFERENCE_ENGINE
from crankehd.fem import bore_compliance as bc
from crankehd.fem.block import DEFAULT_BLOCK_MESH_SIZE, DEFAULT_BORE_MESH_SIZE, build_block_fe
from crankehd.geometry.block import load_block


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh-size", type=float, default=DEFAULT_BLOCK_MESH_SIZE)
    ap.add_argument("--bore-mesh-size", type=float, default=DEFAULT_BORE_MESH_SIZE)
    ap.add_argument("--harmonics", type=int, default=bc.DEFAULT_N_HARMONICS)
    ap.add_argument("--legendre", type=int, default=bc.DEFAULT_LEGENDRE_DEGREE)
    a = ap.parse_args()
    g = load_block(REFERENCE_ENGINE)
    t0 = time.perf_counter()
    fe, interfaces = build_block_fe(g, a.mesh_size, a.bore_mesh_size)
    fe.release_ngsolve()
    t_build = time.perf_counter() - t0
    ops, timings = bc.bore_operators(fe, bc.held_interfaces(fe, interfaces, g), g, a.harmonics, a.legendre)
    t_total = time.perf_counter() - t0
    print(f"dofs {fe.n_dofs}, mass {fe.mass_properties().mass:.1f} kg; build {t_build:.1f} s "
          f"({ {k: round(v, 1) for k, v in fe.timings.items()} }), compliance {timings}, total {t_total:.1f} s, "
          f"peak memory {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6:.2f} GB")
    for grid in ((150, 24), (90, 24)):
        for name in ("MB3", "MB5"):
            op = ops[name]
            comp = bc.on_grid(op, grid, bc.DEFAULT_RANK)
            p = bc.check_loads(grid, op.width, op.diameter / 2)["cosine"]
            u = comp.apply(p).reshape(grid)
            print(f"{grid} {name}: cosine 60 kN: max {u.max() * 1e6:.2f} um, min {u.min() * 1e6:.2f} um, bottom "
                  f"(270 deg, mean over the width) {u[int(0.75 * grid[0])].mean() * 1e6:.2f} um; rank "
                  f"{comp.values.size}, truncation {comp.truncation_error:.4f}")


if __name__ == "__main__":
    main()
