"""Bore compliance of the main bearings: radial bore deformation per unit film pressure, relative to the ring.

Conventions (shared with the film solver, which this module does not import): a bearing's film grid has
``n_circ x n_axial`` cells, centres at ``theta_i = (i + 0.5) 2 pi / n_circ`` (from +x towards +y about +z, the
block's axes) and ``z_j = -L/2 + (j + 0.5) L / n_axial`` from the bearing's centre plane; flattened with the
axial index fastest (``k = i n_axial + j``). The compliance maps cell pressures (Pa, pushing the bore outward)
to the radial displacement at the cell centres (m, + = outward, opens the gap), relative to the bore ring's
rigid motion.

Method (docs/block.md):

* The block is held as its Craig-Bampton body is: every interface (the five bore rings, the mounts and the
  cylinder-head seats, RBE3) fixed, so that nothing the multibody body moves is counted again here. ``G = K_s^-1 - X S^-1 X^T`` with ``X = K_s^-1 C^T``, ``S = C X`` (C: the RBE3 rows,
  :func:`~crankehd.fem.interfaces.rbe3_constraints`; ``K_s = K - sigma M``, a tiny negative shift that makes the
  free-free K definite and changes static results by (f_shift / f_1)^2 < 1e-5) is the static inverse on
  ``C u = 0``. A film load thus moves its ring only through the ring coordinates the multibody model carries,
  and what ``G`` returns is the deformation relative to the ring (the ring's RBE3 motion is zero). ``G`` is
  symmetric positive semi-definite, so is the compliance.
* Load patterns: orthonormal smooth functions of the bore surface, circumferential Fourier (``1, sqrt2 cos n
  theta, sqrt2 sin n theta``, n <= ``n_harmonics``) times axial Legendre polynomials (``sqrt(2l+1) P_l(2z/L)``,
  l <= ``legendre_degree``), orthonormal in the mean over the bore. Each pattern's consistent nodal forces
  ``b_q`` (quadrature on the curved 6-node bore triangles, traction ``f_q R / r_b`` on the steel back's face at
  ``r_b``, so the force is the one on the film's radius R) give the Galerkin operator
  ``H_qr = b_q^T G b_r / (2 pi R L)`` (m/Pa): symmetric, independent of the film grid.
* On a grid, ``C = F H F^T / n`` (F: patterns at the cell centres, n cells) = ``Q (R H R^T) Q^T`` with
  ``F / sqrt(n) = Q R``; its eigenvectors ``Q V`` (orthonormal on the plain cell vector) and eigenvalues
  (m/Pa) are the modal compliance. The cell area is inside the values: the operator acts on the plain vector of
  cell pressures.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.polynomial import legendre

from ..blas import one_blas_thread
from ..errors import InputError
from ..validate import check_range
from .interfaces import rbe3_constraints
from .sparse_solver import SPDSolver

# load-pattern basis: 33 x 6 = 198 patterns per bearing; against 61 x 12 patterns on MB3 (docs/block.md) the
# response to the cosine check load is within 0.5 %, to the sharply peaked edge load within 2.4 %
DEFAULT_N_HARMONICS = 16  # circumferential harmonics of the load patterns
DEFAULT_LEGENDRE_DEGREE = 5  # axial Legendre degree of the load patterns
STATIC_SHIFT = -(2.0 * math.pi * 1.0) ** 2  # (rad/s)^2, see module docstring
SUBDIVISIONS = 4  # each bore triangle is split into 4^2 parts with a 3-point rule for the load quadrature


@dataclass(frozen=True)
class BoreCompliance:
    """Modal bore compliance of one main bearing on a film grid (SI).

    ``vectors`` (n, k): orthonormal columns on the cell vector (n = n_circ n_axial, axial index fastest);
    ``values`` (k,) m/Pa >= 0, descending: ``u = vectors @ (values * (vectors.T @ p))`` (p: cell pressures Pa,
    u: radial displacement m, + opens the gap, relative to the bore ring; the cell area is inside the values).
    ``truncation_error``: largest relative error of the rank-k response against the full pattern basis for a
    cosine load over the lower 120 deg and a sharply peaked load at the axial edge. ``n_patterns``: size of the
    load-pattern basis it came from. ``factors``: (circumferential (n_circ, m_c), axial (n_axial, m_a), rotation
    (m_c m_a, k)), orthonormal columns with ``vectors = kron(circumferential, axial) @ rotation`` (the patterns'
    product structure on the tensor grid; ``crankehd.ehd.ModalCompliance.separable`` takes them).
    ``axial_weights``: the axial cells' widths over their mean on a graded grid (None: uniform); then
    ``u = vectors @ (values * (vectors.T @ (weights * p)))`` and the columns are orthonormal in that weighting.
    """
    name: str
    vectors: np.ndarray
    values: np.ndarray
    grid: tuple
    width: float
    diameter: float
    truncation_error: float
    n_patterns: int
    factors: tuple | None = None
    axial_weights: np.ndarray | None = None

    @property
    def weights(self) -> np.ndarray | None:
        """The cells' areas over their mean (n,), None on a uniform grid."""
        return None if self.axial_weights is None else np.tile(self.axial_weights, self.grid[0])

    def apply(self, p: np.ndarray) -> np.ndarray:
        """Radial displacement (m) of the cells for cell pressures ``p`` (Pa), flattened axial-fastest."""
        p = np.asarray(p, float)
        w = self.weights
        return self.vectors @ (self.values * (self.vectors.T @ (p if w is None else w * p)))

    def dense(self) -> np.ndarray:
        """The (n, n) compliance matrix (m/Pa)."""
        w = self.weights
        return (self.vectors * self.values) @ (self.vectors if w is None else w[:, None] * self.vectors).T


@dataclass(frozen=True)
class BoreOperator:
    """Galerkin operator of one bore on the load patterns: ``H`` (m x m, m/Pa) with its basis sizes and bore.

    ``H`` is as computed (symmetric to solver precision by reciprocity, not symmetrised); :func:`on_grid` uses
    its symmetric part."""
    name: str
    H: np.ndarray
    n_harmonics: int
    legendre_degree: int
    width: float
    diameter: float


def circumferential_values(theta: np.ndarray, n_harmonics: int) -> np.ndarray:
    """The patterns' circumferential factors at angles ``theta`` (rad): (n_points, 2 n_harmonics + 1), columns 1,
    sqrt2 cos theta, sqrt2 sin theta, sqrt2 cos 2 theta, ... (orthonormal in the mean over the circle)."""
    theta = np.asarray(theta, float)
    circ = [np.ones_like(theta)]
    for n in range(1, n_harmonics + 1):
        circ += [math.sqrt(2.0) * np.cos(n * theta), math.sqrt(2.0) * np.sin(n * theta)]
    return np.column_stack(circ)


def axial_values(zeta: np.ndarray, legendre_degree: int) -> np.ndarray:
    """The patterns' axial factors at ``zeta = 2 z / L`` in [-1, 1]: (n_points, legendre_degree + 1), columns
    sqrt(2l + 1) P_l(zeta) (orthonormal in the mean over the width)."""
    zeta = np.asarray(zeta, float)
    return np.column_stack([math.sqrt(2 * l + 1) * legendre.legval(zeta, np.eye(legendre_degree + 1)[l])
                            for l in range(legendre_degree + 1)])


def pattern_values(theta: np.ndarray, zeta: np.ndarray, n_harmonics: int, legendre_degree: int) -> np.ndarray:
    """Load patterns at points: (n_points, (2 n_harmonics + 1)(legendre_degree + 1)), orthonormal in the mean.

    Columns: circumferential index outer (1, cos theta, sin theta, cos 2 theta, ...), Legendre degree inner.
    ``theta`` rad, ``zeta = 2 z / L`` in [-1, 1].
    """
    circ = circumferential_values(theta, n_harmonics)
    axial = axial_values(zeta, legendre_degree)
    return (circ[:, :, None] * axial[:, None, :]).reshape(circ.shape[0], -1)


def _subdivided_rule(s: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (barycentric L1, L2) and weights (sum 1/2, reference area) of a 3-point rule on s^2 sub-triangles."""
    base = np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]])
    pts = []
    for i in range(s):
        for j in range(s - i):
            for corners in (((i, j), (i + 1, j), (i, j + 1)), ((i + 1, j), (i + 1, j + 1), (i, j + 1))):
                if corners[1] == (i + 1, j + 1) and i + j + 2 > s:
                    continue
                c = np.array(corners, float) / s
                pts.append(c[0] + base @ (c[1:] - c[0]))
    pts = np.vstack(pts)
    return pts, np.full(pts.shape[0], 0.5 / pts.shape[0])


def _quad6(l1: np.ndarray, l2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """6-node triangle shape functions and derivatives (Exudyn order: corners 0, 1, 2; mids 01, 12, 20)."""
    l0 = 1.0 - l1 - l2
    N = np.column_stack([l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1), 4 * l0 * l1, 4 * l1 * l2, 4 * l2 * l0])
    d1 = np.column_stack([-(4 * l0 - 1), 4 * l1 - 1, 0 * l1, 4 * (l0 - l1), 4 * l2, -4 * l2])
    d2 = np.column_stack([-(4 * l0 - 1), 0 * l1, 4 * l2 - 1, -4 * l1, 4 * l1, 4 * (l0 - l2)])
    return N, d1, d2


@dataclass(frozen=True)
class BoreQuadrature:
    """Quadrature of a bore surface: ``forces`` (3 n_nodes x n_points sparse) maps a pressure value at each
    point (Pa) to consistent nodal forces (N) on the film's radius; ``theta`` (rad) and ``zeta`` (2 z / L) of
    the points."""
    forces: sp.csr_matrix
    theta: np.ndarray
    zeta: np.ndarray


def bore_quadrature(nodes: np.ndarray, trigs6: np.ndarray, face_nodes: np.ndarray, axis_z: float, width: float,
                    film_radius: float) -> BoreQuadrature:
    """Quadrature points and nodal-force map of the bore face whose 6-node triangles lie in ``face_nodes``.

    Parameters: mesh nodes (n, 3) m; surface triangles (t, 6) in Exudyn order; node indices of the face;
    the bearing's centre plane ``axis_z`` (m) on the z axis; its width (m); the film's (journal) radius (m).
    The traction ``p R / r`` along the outward radius is integrated over the curved triangles (r: the
    point's radius), so the force per unit angle and length is ``p R``, as on the film.
    """
    inside = np.zeros(nodes.shape[0], bool)
    inside[face_nodes] = True
    tri = trigs6[np.all(inside[trigs6], axis=1)]
    if tri.shape[0] == 0:
        raise InputError("bore face has no surface triangles (internal)")
    pts, w = _subdivided_rule(SUBDIVISIONS)
    N, d1, d2 = _quad6(pts[:, 0], pts[:, 1])
    X = nodes[tri]  # (t, 6, 3)
    x = np.einsum("qa,tad->tqd", N, X)
    j1 = np.einsum("qa,tad->tqd", d1, X)
    j2 = np.einsum("qa,tad->tqd", d2, X)
    dA = np.linalg.norm(np.cross(j1, j2), axis=2) * w[None, :]  # (t, q)
    r = np.hypot(x[..., 0], x[..., 1])
    er = np.stack([x[..., 0] / r, x[..., 1] / r, np.zeros_like(r)], axis=-1)
    scale = dA * film_radius / r  # (t, q)
    n_t, n_q = dA.shape
    col = np.arange(n_t * n_q).reshape(n_t, n_q)
    rows = (3 * tri[:, None, :, None] + np.arange(3)[None, None, None, :])  # (t, 1, 6, 3)
    vals = N[None, :, :, None] * (scale[:, :, None, None] * er[:, :, None, :])  # (t, q, 6, 3)
    rows = np.broadcast_to(rows, vals.shape)
    cols = np.broadcast_to(col[:, :, None, None], vals.shape)
    forces = sp.csr_matrix((vals.ravel(), (rows.ravel(), cols.ravel())), shape=(nodes.size, n_t * n_q))
    theta = np.mod(np.arctan2(x[..., 1], x[..., 0]), 2 * math.pi).ravel()
    zeta = np.clip(2.0 * (x[..., 2].ravel() - axis_z) / width, -1.0, 1.0)
    return BoreQuadrature(forces=forces, theta=theta, zeta=zeta)


def rigid_fields(nodes: np.ndarray) -> np.ndarray:
    """(3 n_nodes, 6) rigid-body fields: unit translations x, y, z and rotations about x, y, z through the origin."""
    n = nodes.shape[0]
    R = np.zeros((3 * n, 6))
    for d in range(3):
        R[d::3, d] = 1.0
    x, y, z = nodes.T
    R[1::3, 3], R[2::3, 3] = -z, y
    R[0::3, 4], R[2::3, 4] = z, -x
    R[0::3, 5], R[1::3, 5] = -y, x
    return R


class HeldStatics:
    """Static inverse of an FE body with RBE3 interfaces held, ``G = K_s^-1 - X S^-1 X^T`` (module docstring).

    ``apply(B)`` returns ``G B`` for the columns of B (3 n_nodes x m, Exudyn dof order). Each load is first
    made self-equilibrated by subtracting its resultant as RBE3 forces on the first interface
    (``b - C_1^T (R^T C_1^T)^-1 R^T b``, R the rigid fields), which G does not see (``G C^T = 0``): without it
    the response holds a rigid motion ``F / (|sigma| m)`` about 1e5-1e6 times the deformation, and the
    subtraction of the ring's motion cancelled most digits (measured: 7e-4 asymmetry of a bore operator).
    """

    def __init__(self, fe, interfaces, shift: float = STATIC_SHIFT):
        t0 = time.perf_counter()
        self.solver = SPDSolver(fe.K - shift * fe.M)
        self.timings = {"factor_s": time.perf_counter() - t0}
        interfaces = list(interfaces)
        C = rbe3_constraints(fe.nodes, interfaces)
        self.C = C
        self.R = rigid_fields(fe.nodes)
        C1t = C[:6].T.tocsc()
        self._C1t = C1t
        self._T_inv = np.linalg.inv(self.R.T @ C1t.toarray())
        self.equilibration_rows = np.unique(C1t.nonzero()[0])
        self.X = self.solver.solve(C.T.toarray())
        S = C @ self.X
        self.S_inv = np.linalg.inv(0.5 * (S + S.T))
        self.timings["constraints_s"] = time.perf_counter() - t0 - self.timings["factor_s"]

    def equilibrate(self, B: np.ndarray) -> np.ndarray:
        """The loads (columns of B) less their resultants, applied as RBE3 forces on the first interface."""
        return B - self._C1t @ (self._T_inv @ (self.R.T @ B))

    def apply(self, B: np.ndarray) -> np.ndarray:
        Y = self.solver.solve(self.equilibrate(B))
        return Y - self.X @ (self.S_inv @ (self.C @ Y))


def bore_operator(statics: HeldStatics, fe, interface_name: str, axis_z: float, width: float, diameter: float,
                  n_harmonics: int = DEFAULT_N_HARMONICS, legendre_degree: int = DEFAULT_LEGENDRE_DEGREE,
                  block: int = 128) -> BoreOperator:
    """The Galerkin operator ``H`` (m/Pa) of one bore on the load patterns (module docstring).

    ``H = B^T G B / (2 pi R L)`` (:func:`held_energy_matrix`), B the patterns' nodal forces.
    """
    check_range("n_harmonics", n_harmonics, 1, 200)
    check_range("legendre_degree", legendre_degree, 0, 40)
    radius = diameter / 2.0
    q = bore_quadrature(fe.nodes, fe.trigs6, fe.node_sets[interface_name], axis_z, width, radius)
    bore_rows = np.unique(q.forces.nonzero()[0])
    B_bore = np.asarray(q.forces[bore_rows] @ pattern_values(q.theta, q.zeta, n_harmonics, legendre_degree))
    H = held_energy_matrix(statics, fe.n_dofs, bore_rows, B_bore, block) / (2.0 * math.pi * radius * width)
    return BoreOperator(name=interface_name, H=H, n_harmonics=n_harmonics,
                        legendre_degree=legendre_degree, width=width, diameter=diameter)


def held_energy_matrix(statics: HeldStatics, n_dofs: int, bore_rows: np.ndarray, B_bore: np.ndarray,
                       block: int = 128) -> np.ndarray:
    """``B^T G B`` (m x m) for loads B given on the dof rows ``bore_rows`` only (``B_bore``, len(rows) x m).

    ``B^T G B = B'^T Y - (C Y)^T S^-1 (C Y)`` with the equilibrated loads ``B'`` (:class:`HeldStatics`) and
    ``Y = K_s^-1 B'``: only the rows of Y where B' is non-zero are kept, the right-hand sides are solved
    ``block`` columns at a time (bounded memory). Not symmetrised.
    """
    rows = np.union1d(bore_rows, statics.equilibration_rows)  # where the equilibrated loads are non-zero
    m = B_bore.shape[1]
    B_rows = np.empty((rows.size, m))
    Y_rows = np.empty((rows.size, m))
    CY = np.empty((statics.C.shape[0], m))
    for k in range(0, m, block):
        rhs = np.zeros((n_dofs, min(block, m - k)))
        rhs[bore_rows] = B_bore[:, k:k + block]
        rhs = statics.equilibrate(rhs)
        Y = statics.solver.solve(rhs)
        B_rows[:, k:k + block] = rhs[rows]
        Y_rows[:, k:k + block] = Y[rows]
        CY[:, k:k + block] = statics.C @ Y
    return B_rows.T @ Y_rows - CY.T @ (statics.S_inv @ CY)


def cell_centres(grid: tuple, width: float, axial_weights=None) -> tuple[np.ndarray, np.ndarray]:
    """(theta rad, zeta = 2 z / L) of the cell centres, flattened axial-fastest; ``axial_weights`` (n_axial,):
    the axial cells' widths over their mean (None: uniform), each centre midway between its cell's faces."""
    n_circ, n_axial = (int(v) for v in grid)
    theta = (np.arange(n_circ) + 0.5) * 2.0 * math.pi / n_circ
    if axial_weights is None:
        z = -width / 2.0 + (np.arange(n_axial) + 0.5) * width / n_axial
    else:
        w = np.asarray(axial_weights, float) * (width / n_axial)
        z = -width / 2.0 + np.cumsum(w) - 0.5 * w
    return np.repeat(theta, n_axial), np.tile(2.0 * z / width, n_circ)


def _axial_weights(axial_weights, n_axial: int):
    """The axial cells' widths over their mean as a checked array (n_axial,), or None for a uniform grid."""
    if axial_weights is None:
        return None
    w = np.asarray(axial_weights, float)
    if w.shape != (n_axial,) or not np.all(np.isfinite(w)) or w.min() <= 0.0 or abs(w.mean() - 1.0) > 1e-9:
        raise InputError(f"axial_weights has shape {w.shape}, mean {float(np.mean(w)) if w.size else 0.0:.12g}; "
                         f"allowed ({n_axial},) positive values of mean 1 (the axial cells' widths over their mean)")
    return w


def check_loads(grid: tuple, width: float, radius: float, force: float = 60e3, axial_weights=None) -> dict:
    """Cell pressures (Pa) of the two check loads of a bore, flattened axial-fastest.

    ``cosine``: ``p0 cos(1.5 phi)`` over the lower 120 deg (``phi`` from -y), uniform axially, with resultant
    ``force`` (N): ``p0 = force / (1.2 R L)``. ``edge``: a peak at the rear axial edge under -y, Gaussian of
    two cells' width (circumferential) and one uniform cell (axial), peak ``p0``; ``axial_weights`` as for
    :func:`cell_centres`.
    """
    theta, zeta = cell_centres(grid, width, axial_weights)
    n_circ, n_axial = grid
    phi = np.angle(np.exp(1j * (theta - 1.5 * math.pi)))
    p0 = force / (1.2 * radius * width)
    cosine = np.where(np.abs(phi) <= math.pi / 3.0, p0 * np.cos(1.5 * phi), 0.0)
    dtheta, dzeta = 2 * math.pi / n_circ, 2.0 / n_axial
    edge = p0 * np.exp(-(phi / (2 * dtheta)) ** 2 - ((zeta - 1.0) / dzeta) ** 2)
    return {"cosine": cosine, "edge": edge}


def smallest_grid(n_harmonics: int = DEFAULT_N_HARMONICS,
                  legendre_degree: int = DEFAULT_LEGENDRE_DEGREE) -> tuple[int, int]:
    """The coarsest film grid (n_circ, n_axial) that resolves the load patterns: the patterns must stay
    independent on the cells (2 n_harmonics + 1 circumferential functions and a margin, legendre_degree + 1
    axial ones)."""
    return 2 * n_harmonics + 2, legendre_degree + 1


def on_grid(op: BoreOperator, grid: tuple, rank: int | None = None, check_force: float = 60e3,
            axial_weights=None) -> BoreCompliance:
    """The modal compliance of a bore operator on a film grid, truncated to ``rank`` (default: all > 0).

    ``axial_weights`` (n_axial,): the axial cells' widths over their mean (None: a uniform grid). On a graded grid
    a cell's pressure loads the patterns in proportion to its area: the pattern loads are the area-weighted sums
    ``Phi^T W p`` (a midpoint quadrature of the patterns' work), so the operator is ``C = Phi H Phi^T W`` with Phi
    the patterns at the centres, and its modes are W-orthonormal (``vectors.T @ (weights * vectors) = I``)."""
    n_circ, n_axial = (int(v) for v in grid)
    need = smallest_grid(op.n_harmonics, op.legendre_degree)
    if n_circ < need[0] or n_axial < need[1]:
        raise InputError(f"grid {grid} is too coarse for {op.n_harmonics} harmonics and Legendre degree "
                         f"{op.legendre_degree}: needs n_circ >= {need[0]}, n_axial >= {need[1]}")
    wa = _axial_weights(axial_weights, n_axial)
    theta, zeta = cell_centres(grid, op.width, wa)
    # on the tensor grid the patterns are products, F = kron(F_circ, F_axial): so are the QR's factors (of
    # W^(1/2) F on a graded grid; the axial factor is then W^(-1/2) Q, W-orthonormal)
    circ, circ_r = np.linalg.qr(circumferential_values(theta[::n_axial], op.n_harmonics) / math.sqrt(n_circ))
    root = np.ones(n_axial) if wa is None else np.sqrt(wa)
    axial, axial_r = np.linalg.qr(root[:, None] * axial_values(zeta[:n_axial], op.legendre_degree)
                                  / math.sqrt(n_axial))
    if wa is not None:
        axial = axial / root[:, None]
    R = np.kron(circ_r, axial_r)
    vals, V = np.linalg.eigh(R @ (0.5 * (op.H + op.H.T)) @ R.T)
    order = np.argsort(vals)[::-1]
    vals, V = np.clip(vals[order], 0.0, None), V[:, order]
    full = np.kron(circ, axial) @ V
    k = int(np.count_nonzero(vals > 1e-12 * vals[0])) if rank is None else int(check_range("rank", rank, 1, vals.size))
    loads = check_loads((n_circ, n_axial), op.width, op.diameter / 2.0, check_force, wa)
    weights = None if wa is None else np.tile(wa, n_circ)
    err = 0.0
    for p in loads.values():
        c = full.T @ (p if weights is None else weights * p)
        u_all = full @ (vals * c)
        u_k = full[:, :k] @ (vals[:k] * c[:k])
        err = max(err, float(np.linalg.norm(u_k - u_all) / np.linalg.norm(u_all)))
    return BoreCompliance(name=op.name, vectors=np.ascontiguousarray(full[:, :k]), values=vals[:k].copy(),
                          grid=(n_circ, n_axial), width=op.width, diameter=op.diameter, truncation_error=err,
                          n_patterns=vals.size, factors=(circ, axial, np.ascontiguousarray(V[:, :k])),
                          axial_weights=wa)


# ------------------------------------------------------------------------------------------ the engine's block
CACHE_VERSION = 2  # bump when the method, the quadrature or the mesh settings change
# modal vectors kept per bearing: all (198): a peaked edge load needs them (rank 70: 14 % error, docs/block.md),
# and applying 198 vectors on 150 x 24 cells costs about 0.7 Mflop
DEFAULT_RANK = None


def bore_operators(fe, interfaces: dict, geometry, n_harmonics: int = DEFAULT_N_HARMONICS,
                   legendre_degree: int = DEFAULT_LEGENDRE_DEGREE) -> tuple[dict, dict]:
    """Galerkin bore operators of all main bearings of a block FE model (all interfaces held).

    Parameters: the block's FE model and interfaces (:func:`~crankehd.fem.block.build_block_fe`), its
    :class:`~crankehd.geometry.block.BlockGeometry` and the load-pattern basis. Returns (name -> BoreOperator,
    timings in s).
    """
    t0 = time.perf_counter()
    statics = HeldStatics(fe, interfaces.values())
    timings = dict(statics.timings)
    ops = {}
    for i in range(1, geometry.n_main + 1):
        name = f"MB{i}"
        ops[name] = bore_operator(statics, fe, name, geometry.main_bearing_z(i), geometry.bearing_widths[i - 1],
                                  geometry.bearing_diameter, n_harmonics, legendre_degree)
    statics.solver.free()
    timings["operators_s"] = time.perf_counter() - t0 - sum(timings.values())
    timings["right_hand_sides"] = statics.solver.n_solves
    return ops, timings


def held_interfaces(fe, interfaces: dict, geometry) -> dict:
    """The interfaces of the block's Craig-Bampton body (:func:`crankehd.fem.reduced_block.reduced_block`): the
    FE builder's bore rings and mounts and the cylinder-head seats, as RBE3 interfaces."""
    from .reduced_block import _as_interfaces, head_interfaces

    return _as_interfaces(fe, dict(interfaces, **head_interfaces(fe, geometry)))


def _cache_path(geometry, mesh_size: float, bore_mesh_size: float, n_harmonics: int, legendre_degree: int):
    import hashlib
    import json

    from . import model as _model
    from .reduced import cache_dir

    data = {"geometry": geometry.fingerprint(), "mesh": [round(mesh_size, 9), round(bore_mesh_size, 9)],
            "basis": [n_harmonics, legendre_degree], "shift": STATIC_SHIFT, "subdivisions": SUBDIVISIONS,
            "mesh_settings": [_model.MESH_CURVATURE_SAFETY, _model.MESH_SEGMENTS_PER_EDGE, _model.MESH_GRADING],
            "version": CACHE_VERSION}
    key = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:20]
    return cache_dir() / f"block-bore-{key}.npz"


def block_bore_operators(engine, mesh_size: float | None = None, bore_mesh_size: float | None = None,
                         n_harmonics: int = DEFAULT_N_HARMONICS, legendre_degree: int = DEFAULT_LEGENDRE_DEGREE,
                         cache: bool = True) -> dict:
    """Bore operators of the engine's block (name -> :class:`BoreOperator`), from the disk cache when it exists.

    ``engine``: an engine TOML path, a ``crankehd.config.Engine`` or a BlockGeometry; mesh sizes (m) default to
    :data:`~crankehd.fem.block.DEFAULT_BLOCK_MESH_SIZE` / ``DEFAULT_BORE_MESH_SIZE``. Cached in
    ``cache_dir()/block-bore-<hash>.npz`` keyed by geometry, mesh and basis (independent of the film grid).
    """
    from ..geometry.block import load_block
    from ..io import atomic_write
    from .block import DEFAULT_BLOCK_MESH_SIZE, DEFAULT_BORE_MESH_SIZE, build_block_fe

    g = load_block(engine)
    mesh_size = DEFAULT_BLOCK_MESH_SIZE if mesh_size is None else float(mesh_size)
    bore_mesh_size = DEFAULT_BORE_MESH_SIZE if bore_mesh_size is None else float(bore_mesh_size)
    path = _cache_path(g, mesh_size, bore_mesh_size, n_harmonics, legendre_degree)
    names = [f"MB{i}" for i in range(1, g.n_main + 1)]
    if cache and path.is_file():
        try:
            with np.load(path, allow_pickle=False) as z:
                return {n: BoreOperator(name=n, H=z[n], n_harmonics=n_harmonics, legendre_degree=legendre_degree,
                                        width=g.bearing_widths[i], diameter=g.bearing_diameter)
                        for i, n in enumerate(names)}
        except (OSError, KeyError, ValueError):
            pass  # a damaged cache file is rebuilt
    fe, interfaces = build_block_fe(g, mesh_size, bore_mesh_size)
    fe.release_ngsolve()
    ops, _ = bore_operators(fe, held_interfaces(fe, interfaces, g), g, n_harmonics, legendre_degree)
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)

        def writer(tmp):
            with open(tmp, "wb") as fh:
                np.savez(fh, **{n: op.H for n, op in ops.items()})

        atomic_write(path, writer)
    return ops


def block_bore_compliance(engine, grid: tuple, rank: int | None = DEFAULT_RANK, axial_weights=None,
                          **options) -> dict:
    """Modal bore compliance of every main bearing on the film grid (name -> :class:`BoreCompliance`).

    ``grid``: (n_circ, n_axial) of the films; ``rank``: modal vectors kept (None: all); ``axial_weights``: the
    axial cells' widths over their mean (None: uniform; :func:`on_grid`); ``options`` go to
    :func:`block_bore_operators` (mesh sizes, basis, cache).
    """
    ops = block_bore_operators(engine, **options)
    with one_blas_thread():  # measured on the loaded 2-core machine: 13.5 s with OpenBLAS's threads, 0.5 s without
        return {name: on_grid(op, grid, rank, axial_weights=axial_weights) for name, op in ops.items()}
