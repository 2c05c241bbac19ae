"""The engine block's FE model: mesh of the parametric crankcase, multi-material second-order tets, interfaces.

``build_block_fe(engine)`` returns the full FE model (:class:`~crankehd.fem.model.FEModel`, Exudyn dof order,
SI) and its RBE3 interfaces: "MB1".."MB5" on the bore surfaces (the steel backs' inner faces, centred on the
bore axis at each bearing's centre plane) and "MOUNT1".."MOUNT4" on the mount pads' outer faces. Frame: the
crankshaft's (block at rest: bore axes on the z axis at the bearing positions). Materials: grey cast iron
block, caps and steel shell backs (regions "block", "cap", "shell_back"); the lining is the film's. When the
engine file's ``[block]`` names a ``stl_file``, the user's STL is meshed instead (:mod:`crankehd.fem.block_stl`:
one material, no shell backs, interfaces found by position).
"""

from __future__ import annotations

import time

import numpy as np

from ..errors import InputError
from ..geometry.block import MOUNT_NAMES, BlockGeometry, build_block_solid, build_housing_solid, load_block
from ..validate import check_range
from . import model as _model
from .interfaces import make_interface
from .model import FEModel, assemble

DEFAULT_BLOCK_MESH_SIZE = 0.025  # m, tets in the walls, deck and barrels
DEFAULT_BORE_MESH_SIZE = 0.006  # m, tets in the caps and shell backs (the bore surfaces)


def block_axis_points(g: BlockGeometry) -> dict:
    """Axis point (m) of every interface: bore centres for MB1..MBn, pad face centres for the mounts."""
    pts = {f"MB{i}": np.array([0.0, 0.0, g.main_bearing_z(i)]) for i in range(1, g.n_main + 1)}
    pts.update({name: np.array(p, float) for name, p in g.mount_points().items()})
    return pts


def mesh_block(g: BlockGeometry, mesh_size: float = DEFAULT_BLOCK_MESH_SIZE,
               bore_mesh_size: float = DEFAULT_BORE_MESH_SIZE, shell_backs: bool = True):
    """First-order netgen mesh of the block: ``mesh_size`` (m) overall, ``bore_mesh_size`` (m) in caps and backs.

    ``shell_backs`` False: the housing alone (:func:`~crankehd.geometry.block.build_housing_solid`)."""
    import netgen.occ as occ

    # above 25 mm netgen's surface mesher failed on the thin walls (measured at 30 and 40 mm)
    check_range("mesh_size", mesh_size, 0.004, 0.025, unit="m")
    check_range("bore_mesh_size", bore_mesh_size, 0.002, mesh_size, unit="m")
    shape = build_block_solid(g, bore_mesh_size) if shell_backs else build_housing_solid(g, bore_mesh_size)
    try:
        return occ.OCCGeometry(shape).GenerateMesh(maxh=float(mesh_size),
                                                   curvaturesafety=_model.MESH_CURVATURE_SAFETY,
                                                   segmentsperedge=_model.MESH_SEGMENTS_PER_EDGE,
                                                   grading=_model.MESH_GRADING)
    except Exception as exc:  # netgen raises its own NgException
        raise InputError(f"{g.source}: netgen could not mesh the block with mesh_size = {mesh_size:g} m, "
                         f"bore_mesh_size = {bore_mesh_size:g} m ({exc}); try a smaller mesh_size") from None


def build_block_fe(engine_or_params, mesh_size: float = DEFAULT_BLOCK_MESH_SIZE,
                   bore_mesh_size: float = DEFAULT_BORE_MESH_SIZE, shell_backs: bool = True) -> tuple[FEModel, dict]:
    """Mesh and assemble the engine block (parametric, or the user's STL named by ``[block] stl_file``); its RBE3
    interfaces.

    Parameters
    ----------
    engine_or_params : path of an engine TOML, a ``crankehd.config.Engine`` (its ``[block]``, ``[main_bearings]``,
        ``[crankshaft]`` and ``[cylinder]`` tables) or a :class:`~crankehd.geometry.block.BlockGeometry`.
    mesh_size : maximum tetrahedron size (m) in the walls, 0.004-0.025.
    bore_mesh_size : maximum tetrahedron size (m) in the caps and shell backs, 0.002-``mesh_size``.
    shell_backs : parametric block only: False leaves the steel backs out (bores on the housing bore, as an STL's).

    A geometry with ``stl`` set (``[block] stl_file``) goes to :func:`crankehd.fem.block_stl.build_block_stl_fe`:
    the STL is the whole housing, caps included, in the block's grey iron; the shell backs are left out (the
    film pressure acts on the housing bore); interfaces are found by position. ``shell_backs`` is then ignored.

    Returns
    -------
    fe : FEModel
        Second-order tets, Exudyn dof order; ``density``, ``youngs_modulus``, ``poissons_ratio`` are the block's
        grey iron (caps and backs have their own, :meth:`BlockGeometry.materials`); ``node_sets`` has the
        named faces; ``timings`` the geometry, mesh and assembly seconds; ``ng["geometry"]`` the
        :class:`BlockGeometry`.
    interfaces : dict
        name -> :class:`~crankehd.fem.interfaces.Interface` (area-weighted RBE3 rings) for "MB1".."MB5" and
        "MOUNT1".."MOUNT4".
    """
    g = load_block(engine_or_params)
    if g.stl:
        from .block_stl import build_block_stl_fe

        return build_block_stl_fe(g, mesh_size, bore_mesh_size)
    t0 = time.perf_counter()
    ngmesh = mesh_block(g, mesh_size, bore_mesh_size, shell_backs)
    t_mesh = time.perf_counter() - t0
    rho, e_mod, nu = g.materials()["block"]
    materials = g.materials() if shell_backs else {k: v for k, v in g.materials().items() if k != "shell_back"}
    fe = assemble(ngmesh, rho, e_mod, nu, mesh_size, materials=materials)
    fe.timings["mesh_s"] = t_mesh
    fe.ng["geometry"] = g
    fe.ng["bore_mesh_size"] = bore_mesh_size
    names = [f"MB{i}" for i in range(1, g.n_main + 1)] + list(MOUNT_NAMES)
    missing = [n for n in names if n not in fe.node_sets]
    if missing:
        raise InputError(f"{g.source}: block mesh has no nodes on faces {missing} (internal)")
    trigs3 = fe.surface_trigs3()
    interfaces = {name: make_interface(fe.nodes, trigs3, fe.node_sets[name], pt)
                  for name, pt in block_axis_points(g).items()}
    return fe, interfaces


def mount_dofs(fe: FEModel) -> np.ndarray:
    """Sorted dof indices (Exudyn order) of all nodes on the mount faces (to clamp the block there)."""
    nodes = np.unique(np.concatenate([fe.node_sets[name] for name in MOUNT_NAMES]))
    return np.sort((3 * nodes[:, None] + np.arange(3)[None, :]).ravel())
