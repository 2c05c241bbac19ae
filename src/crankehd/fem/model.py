"""Mesh, second-order tetrahedral FE matrices (NGsolve) and mass properties of a crankshaft solid.

Degrees of freedom are ordered like Exudyn's ``FEMinterface`` (node-interleaved: x0, y0, z0, x1, ...), where
node k is point k of the second-order netgen mesh (vertices and edge midpoints). Units SI: m, kg, N/m.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from ..validate import check_positive, check_range

# netgen meshing settings used with every mesh size: the fillets (1.5-5 mm) and 4 mm interface bands would
# otherwise refine the mesh down to ~1 mm (netgen's defaults: curvaturesafety 2, segmentsperedge 1), giving
# 10x the unknowns for < 0.5% in the frequencies; second-order elements follow the curved surface anyway.
MESH_CURVATURE_SAFETY = 0.5
MESH_SEGMENTS_PER_EDGE = 0.2
MESH_GRADING = 0.5
NETGEN_TET10 = 21  # netgen's element type code of the 10-node tetrahedron (20: 4-node)


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), centre of gravity (m, 3) and inertia tensor about the centre of gravity (kg m^2, 3x3)."""
    mass: float
    centre_of_gravity: np.ndarray
    inertia_cg: np.ndarray

    def compare(self, other: "MassProperties") -> dict:
        """Relative differences: mass, cg distance over a reference length (0.1 m) and inertia (Frobenius)."""
        return {
            "mass": abs(self.mass - other.mass) / other.mass,
            "cg_m": float(np.linalg.norm(self.centre_of_gravity - other.centre_of_gravity)),
            "inertia": float(np.linalg.norm(self.inertia_cg - other.inertia_cg) / np.linalg.norm(other.inertia_cg)),
        }


@dataclass
class FEModel:
    """Full FE model: nodes (m, n x 3), surface triangles, sparse M (kg) and K (N/m), named surface node sets.

    ``ng`` keeps the NGsolve objects (mesh, matrices) used by the eigen-solver's sparse Cholesky; ``timings``
    holds wall-clock seconds of each stage.
    """
    nodes: np.ndarray
    tets: np.ndarray
    trigs6: np.ndarray
    M: sp.csr_matrix
    K: sp.csr_matrix
    node_sets: dict
    density: float
    youngs_modulus: float
    poissons_ratio: float
    mesh_size: float
    ng: dict = field(default_factory=dict, repr=False)
    timings: dict = field(default_factory=dict)

    @property
    def n_dofs(self) -> int:
        return self.M.shape[0]

    def release_ngsolve(self) -> None:
        """Drop the NGsolve objects (mesh, spaces, assembled forms; the eigen-solver's only): a static solve on the
        scipy matrices does not need them, and on a 272 k dof block they held 0.5 GB of the peak."""
        for key in ("mesh", "ngmesh", "K", "M", "fes", "perm"):
            self.ng.pop(key, None)

    def surface_trigs3(self) -> np.ndarray:
        """The 6-node surface triangles split into 4 flat 3-node triangles (for areas and drawing)."""
        t = self.trigs6  # corners 0,1,2; mid-nodes 3 (0-1), 4 (1-2), 5 (2-0)
        return np.vstack([t[:, [0, 3, 5]], t[:, [3, 1, 4]], t[:, [3, 4, 5]], t[:, [5, 4, 2]]])

    def mass_properties(self) -> MassProperties:
        """Mass properties from the consistent mass matrix (exact for the second-order geometry)."""
        return mass_properties_from_matrix(self.M, self.nodes)


def mesh_solid(solid, mesh_size: float):
    """Mesh an OCC solid with tetrahedra of size about ``mesh_size`` (m); returns a netgen mesh (first order)."""
    import netgen.occ as occ

    check_range("mesh_size", mesh_size, 0.002, 0.05, unit="m")
    return occ.OCCGeometry(solid).GenerateMesh(maxh=float(mesh_size), curvaturesafety=MESH_CURVATURE_SAFETY,
                                               segmentsperedge=MESH_SEGMENTS_PER_EDGE, grading=MESH_GRADING)


def assemble(ngmesh, density: float, youngs_modulus: float, poissons_ratio: float, mesh_size: float = 0.0,
             keep_ng: bool = True, materials=None) -> FEModel:
    """Second-order linear-elastic tetrahedra: consistent mass and stiffness (NGsolve), Exudyn dof order.

    Parameters: a netgen mesh, first order (it is made second order here, midpoints on the geometry) or
    already second order (10-node tets, e.g. an STL mesh made in a child process), density (kg/m^3), Young's
    modulus (Pa), Poisson's ratio (-). Isotropic Hooke law. ``materials``: optional mapping of the mesh's
    material (region) names to ``(density, youngs_modulus, poissons_ratio)`` for a multi-material body; every
    region must be named in it, and the scalar arguments are then only the model's nominal values.
    """
    import ngsolve as ngs

    check_positive("density", density, unit="kg/m^3")
    check_positive("youngs_modulus", youngs_modulus, unit="Pa")
    check_range("poissons_ratio", poissons_ratio, 0.0, 0.5, high_inclusive=False)
    for name, (rho_i, e_i, nu_i) in (materials or {}).items():
        check_positive(f"materials[{name}].density", rho_i, unit="kg/m^3")
        check_positive(f"materials[{name}].youngs_modulus", e_i, unit="Pa")
        check_range(f"materials[{name}].poissons_ratio", nu_i, 0.0, 0.5, high_inclusive=False)
    timings = {}
    t0 = time.perf_counter()
    if not np.all(ngmesh.Elements3D().NumPy()["type"] == NETGEN_TET10):
        ngmesh.SecondOrder()  # (a second call would add midpoints of midpoints)
    mesh = ngs.Mesh(ngmesh)
    # NodalFESpace of order 2: dof k of each component is mesh point k (as in Exudyn's ImportMeshFromNGsolve)
    fes = ngs.NodalFESpace(mesh, order=2) ** 3
    n_points = len(ngmesh.Points())
    if fes.ndof != 3 * n_points:
        raise InputError(f"FE space has {fes.ndof} dofs, expected 3 x {n_points} points (internal)")
    u, v = fes.TnT()
    mu, lam, rho = _lame(youngs_modulus, poissons_ratio) + (density,)
    if materials:
        missing = sorted(set(mesh.GetMaterials()) - set(materials))
        if missing:
            raise InputError(f"mesh regions {missing} have no material (given: {sorted(materials)})")
        per = {name: _lame(e_i, nu_i) + (rho_i,) for name, (rho_i, e_i, nu_i) in materials.items()}
        mu, lam, rho = (mesh.MaterialCF({name: vals[k] for name, vals in per.items()}) for k in range(3))
    eps_u, eps_v = ngs.Sym(ngs.Grad(u)), ngs.Sym(ngs.Grad(v))
    bfK = ngs.BilinearForm(fes, symmetric=True)
    bfK += (2.0 * mu * ngs.InnerProduct(eps_u, eps_v) + lam * ngs.Trace(eps_u) * ngs.Trace(eps_v)) * ngs.dx
    bfM = ngs.BilinearForm(fes, symmetric=True)
    bfM += rho * u * v * ngs.dx
    with ngs.TaskManager():
        bfK.Assemble()
        bfM.Assemble()
    timings["assemble_s"] = time.perf_counter() - t0
    # NGsolve order x0..xn y0..yn z0..zn -> Exudyn order x0 y0 z0 x1 ...
    perm = np.arange(3 * n_points).reshape(3, n_points).T.ravel()  # perm[exudyn index] = ngsolve index
    K = _to_scipy(bfK.mat)[perm][:, perm].tocsr()
    M = _to_scipy(bfM.mat)[perm][:, perm].tocsr()
    # NGsolve keeps the full 3x3 block pattern; the mass matrix's off-diagonal component blocks are exact
    # zeros (M = M_scalar x I3): dropping them leaves a third of its entries (smaller cache, faster M products)
    M.eliminate_zeros()
    K.eliminate_zeros()
    nodes = np.array(ngmesh.Coordinates(), dtype=float, copy=True)  # copy: a view dies with ngmesh
    tets = ngmesh.Elements3D().NumPy()["nodes"][:, :4].astype(np.int64) - 1
    e2 = ngmesh.Elements2D().NumPy()
    # netgen 6-node triangle: corners, then mid-nodes in the order (1-2), (2-0), (0-1); reorder to Exudyn's
    raw6 = e2["nodes"].astype(np.int64) - 1
    trigs6 = raw6[:, [0, 1, 2, 5, 3, 4]]
    node_sets = _boundary_node_sets(mesh, e2, raw6)
    ng = {"mesh": mesh, "ngmesh": ngmesh, "K": bfK, "M": bfM, "fes": fes, "perm": perm} if keep_ng else {}
    timings["convert_s"] = time.perf_counter() - t0 - timings["assemble_s"]
    return FEModel(nodes=nodes, tets=tets, trigs6=trigs6, M=M, K=K, node_sets=node_sets, density=density,
                   youngs_modulus=youngs_modulus, poissons_ratio=poissons_ratio, mesh_size=mesh_size, ng=ng,
                   timings=timings)


def _lame(youngs_modulus: float, poissons_ratio: float) -> tuple[float, float]:
    """Lame constants (mu, lambda) in Pa of an isotropic material."""
    mu = youngs_modulus / (2.0 * (1.0 + poissons_ratio))
    lam = youngs_modulus * poissons_ratio / ((1.0 + poissons_ratio) * (1.0 - 2.0 * poissons_ratio))
    return mu, lam


def _to_scipy(mat) -> sp.csr_matrix:
    """Full symmetric scipy CSR of an NGsolve sparse matrix (which may store only the lower triangle)."""
    vals, cols, rows = mat.CSR()
    A = sp.csr_matrix((np.array(vals), np.array(cols), np.array(rows)), shape=(mat.height, mat.width))
    row_of = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))  # O(nnz) test, no triangular copies
    if not np.any(A.indices > row_of) and np.any(A.indices < row_of):  # stored as lower triangle only
        A = A + sp.tril(A, -1).T
    return A.tocsr()


def _boundary_node_sets(mesh, e2, raw6) -> dict:
    """Nodes (0-based) of every named boundary except 'default', from the 6-node surface elements."""
    names = mesh.GetBoundaries()  # index-1 in the surface element's 'index' field
    index = e2["index"] - 1
    sets = {}
    for k, name in enumerate(names):
        if name in ("default", "") or name in sets:
            continue
        which = [i for i, nm in enumerate(names) if nm == name]
        sel = np.isin(index, which)
        sets[name] = np.unique(raw6[sel].ravel())
    return sets


def mass_properties_from_matrix(M: sp.spmatrix, nodes: np.ndarray) -> MassProperties:
    """Mass, cg and inertia about the cg from a consistent mass matrix in node-interleaved order.

    Rigid translation fields give mass and first moments; rotation fields r x e give the inertia
    (exact for polynomial geometry of the element order).
    """
    n = nodes.shape[0]
    ex = np.zeros(3 * n)
    ex[0::3] = 1.0
    mass = float(ex @ (M @ ex))
    # first moments from the quadratic form e_d^T M (x_d e_d) = integral rho x_d dV (x_d is in the FE space)
    cg = np.zeros(3)
    for d in range(3):
        ed = np.zeros(3 * n)
        ed[d::3] = 1.0
        fd = np.zeros(3 * n)
        fd[d::3] = nodes[:, d]
        cg[d] = float(ed @ (M @ fd)) / mass
    # second moments J_ab = integral rho x_a x_b dV from the quadratic form with fields x_a e and x_b e
    J = np.zeros((3, 3))
    for a in range(3):
        fa = np.zeros(3 * n)
        fa[0::3] = nodes[:, a]
        Mfa = M @ fa
        for b in range(3):
            fb = np.zeros(3 * n)
            fb[0::3] = nodes[:, b]
            J[a, b] = float(fb @ Mfa)
    J_cg = J - mass * np.outer(cg, cg)
    inertia = np.trace(J_cg) * np.eye(3) - J_cg
    return MassProperties(mass=mass, centre_of_gravity=cg, inertia_cg=inertia)
