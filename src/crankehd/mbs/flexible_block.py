"""The flexible (Craig-Bampton) engine block as the crank train's :class:`~crankehd.mbs.housing.Housing`.

The reduced block (:mod:`crankehd.fem.reduced_block`) is a linear superelement in the global frame: the block
moves by micrometres and turns by micro-radians, so its reduced mass and stiffness matrices are constant (no
floating frame; small rotations as Tait-Bryan angles, which equal the RBE3 rotation to first order). In Exudyn
it is one ``ObjectGenericODE2`` whose coordinates are carried by one ``NodeRigidBodyRxyz`` per interface (its six
coordinates are the ring's RBE3 translation and rotation, exactly the Craig-Bampton constraint coordinates) and
a ``NodeGenericODE2`` for the interior vectors. The shell marker of bearing i is a ``MarkerNodeRigid`` on bore
MBi's node: a rigid-body marker on the bore axis whose axes are the block's when undeformed, with an analytic
Jacobian (cheaper than a super-element marker of an FFRF body).

Mounts (``mount_kind``): "fixed" leaves the mount coordinates out (the block held by the RBE3 rings of its
mount pads; their reaction follows from the reduced equations, :meth:`FlexibleBlock.mount_forces`); "elastic"
ties each mount node to ground with the declared spring-damper of ``[block_mounts]``.

Loads on the block: the bearing connectors' reactions on the bores, its weight, and, with head seats in the
model (HEAD1.. interfaces, :func:`crankehd.fem.reduced_block.head_interfaces`), the gas force of each cylinder
on its head, applied upward at the head seat on the deck: the firing load then closes inside the block (piston
-> crank -> bearings -> bulkheads -> deck -> head) instead of in the mounts. The piston guides' side forces stay
on ground (the guides are ground joints), and so does the drive's torque.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import BlockMounts, block_mounts
from ..errors import InputError
from ..validate import check_range
from .housing import Housing

MOUNT_KINDS = ("fixed", "elastic")
DEFAULT_MOUNT_KIND = "fixed"
BLOCK_KINDS = ("flexible", "rigid")
#: the block ``crankehd run`` and a full-mode DoE point use: the Craig-Bampton block with the block FE's bore
#: compliance (``--block rigid`` is the shells on ground with the engine file's assumed Winkler shells)
DEFAULT_BLOCK = "flexible"
BORE_POSITION_TOLERANCE = 1e-3  # m: a bore ring's axis point must lie this close to the bearing's position


def bore_compliance_of(block: str) -> str:
    """The bore compliance that goes with a block by default: the block FE's ("computed") for the flexible block,
    the engine file's assumed housing compliance and edge relief ("winkler") for the rigid one, which has no FE."""
    if block not in BLOCK_KINDS:
        raise InputError(f"block = {block!r}: allowed {', '.join(repr(k) for k in BLOCK_KINDS)}")
    return "computed" if block == "flexible" else "winkler"


class FlexibleBlock(Housing):
    """The engine block as a flexible body on mounts (see the module docstring).

    Parameters
    ----------
    reduced : ReducedBlock
        The block's CMS model (:func:`crankehd.fem.reduced_block.reduced_block`): interfaces MB1..MBn, MOUNT1..,
        optionally HEAD1.. (one per cylinder).
    mounts : BlockMounts
        Mount stiffness and damping and the block's structural damping (:func:`crankehd.config.block_mounts`).
    mount_kind : "fixed" (default) or "elastic"
        "fixed": the mount coordinates held; "elastic": a spring-damper per mount (``mounts.stiffness`` etc.).
    gravity : float
        Gravitational acceleration (m/s^2) on the block, along -y; 0 leaves out its weight.
    head_loads : bool
        Apply each cylinder's gas force to its head seat (needs HEAD interfaces; default: when there are).
    """

    def __init__(self, reduced, mounts: BlockMounts, mount_kind: str = DEFAULT_MOUNT_KIND, gravity: float = 9.81,
                 head_loads: bool | None = None):
        if mount_kind not in MOUNT_KINDS:
            raise InputError(f"mount_kind = {mount_kind!r}: allowed {MOUNT_KINDS}")
        heads = reduced.names("HEAD")
        if head_loads and not heads:
            raise InputError("head_loads = True: the reduced block has no HEAD interfaces (cylinder-head seats)")
        self.reduced = reduced
        self.mounts = mounts
        self.mount_kind = mount_kind
        self.gravity = check_range("gravity", gravity, 0.0, 100.0, unit="m/s^2")
        self.head_loads = bool(heads) if head_loads is None else bool(head_loads)
        names = list(reduced.interfaces)
        self.node_names = [n for n in names if not (mount_kind == "fixed" and n.startswith("MOUNT"))]
        kept = [reduced.coordinates(n) for n in self.node_names]
        self.kept = np.concatenate(kept + [np.arange(6 * len(names), reduced.n_modes)])
        self.held = (np.concatenate([reduced.coordinates(n) for n in reduced.mount_names])
                     if mount_kind == "fixed" else np.zeros(0, dtype=int))
        self.stiffness_damping = self._beta()
        self.nodes, self.markers, self.mount_objects, self.shell_markers, self.head_load_numbers = {}, {}, [], [], []
        self.object_number = self.interior_node = None
        self._model = None

    def meta(self) -> dict:
        return {"block": "flexible", "block_mounts": self.mount_kind, "block_modes": int(self.kept.size),
                "block_head_loads": self.head_loads}

    def _beta(self) -> float:
        """Stiffness-proportional damping beta (s): ``structural_damping_ratio`` at the first elastic mode of the
        block as mounted (mounts held, or free-free for elastic mounts, whose own dampers damp the rigid modes)."""
        from scipy.linalg import eigh
        k = self.kept
        vals = eigh(self.reduced.K[np.ix_(k, k)], self.reduced.M[np.ix_(k, k)], eigvals_only=True)
        elastic = np.sqrt(np.clip(vals, 0.0, None))
        elastic = elastic[elastic > 2.0 * math.pi * 1.0]  # above 1 Hz: not a rigid-body mode
        return 2.0 * self.mounts.structural_damping_ratio / float(elastic[0]) if elastic.size else 0.0

    def attach(self, mbs, ground):
        import exudyn as exu
        from exudyn import itemInterface as ii

        self.ground = ground
        red, k = self.reduced, self.kept
        node_numbers = []
        for name in self.node_names:
            point = np.asarray(red.interfaces[name].axis_point, dtype=float)
            n = mbs.AddNode(ii.NodeRigidBodyRxyz(referenceCoordinates=[*point.tolist(), 0.0, 0.0, 0.0]))
            self.nodes[name] = n
            self.markers[name] = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=n))
            node_numbers.append(n)
        if red.n_interior:
            self.interior_node = mbs.AddNode(ii.NodeGenericODE2(
                referenceCoordinates=[0.0] * red.n_interior, initialCoordinates=[0.0] * red.n_interior,
                initialCoordinates_t=[0.0] * red.n_interior, numberOfODE2Coordinates=red.n_interior))
            node_numbers.append(self.interior_node)
        M, K = red.M[np.ix_(k, k)], red.K[np.ix_(k, k)]
        weight = -self.gravity * red.G[k, 1]
        self.object_number = mbs.AddObject(ii.ObjectGenericODE2(
            nodeNumbers=node_numbers, massMatrix=exu.MatrixContainer(M), stiffnessMatrix=exu.MatrixContainer(K),
            dampingMatrix=exu.MatrixContainer(self.stiffness_damping * K), forceVector=weight.tolist()))
        if self.mount_kind == "elastic":
            kt, kr = self.mounts.stiffness, self.mounts.rotational_stiffness
            c, cr = self._mount_damping()
            for name in red.mount_names:
                point = np.asarray(red.interfaces[name].axis_point, dtype=float)
                m_ground = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=ground, localPosition=point.tolist()))
                self.mount_objects.append(mbs.AddObject(ii.ObjectConnectorRigidBodySpringDamper(
                    markerNumbers=[m_ground, self.markers[name]], stiffness=np.diag([kt, kt, kt, kr, kr, kr]).tolist(),
                    damping=np.diag([c, c, c, cr, cr, cr]).tolist(), offset=[0.0] * 6)))

    def _mount_damping(self):
        """(translational N s/m, rotational N m s/rad) damper per mount: ``damping_ratio`` of the block's rigid
        translation and rotation on the mounts, ``2 zeta sqrt(k m_i)`` with the block's mass (largest moment of
        inertia about its cg) shared equally by the mounts."""
        n = len(self.reduced.mount_names)
        mp = self.reduced.mass_properties
        zeta = self.mounts.damping_ratio
        c = 2.0 * zeta * math.sqrt(self.mounts.stiffness * mp.mass / n)
        j = float(np.max(np.linalg.eigvalsh(np.asarray(mp.inertia_cg))))
        return c, 2.0 * zeta * math.sqrt(self.mounts.rotational_stiffness * j / n)

    def add_shell(self, mbs, index, z):
        name = f"MB{index + 1}"
        if name not in self.markers:
            raise InputError(f"the block has no bore interface {name} (it has {self.reduced.names('MB')})")
        axis = np.asarray(self.reduced.interfaces[name].axis_point, dtype=float)
        if abs(axis[2] - z) > BORE_POSITION_TOLERANCE or np.hypot(axis[0], axis[1]) > BORE_POSITION_TOLERANCE:
            raise InputError(f"block bore {name} is centred at {axis.tolist()} m, the bearing at (0, 0, {z}) m "
                             f"(allowed {BORE_POSITION_TOLERANCE} m): the block and the engine do not match")
        self.shell_markers.append(self.markers[name])
        return self.markers[name]

    def fixed_shell_position(self, mbs, index):
        return None

    def finish(self, model):
        """The gas force of each cylinder on its head seat (+y, the reaction of the gas force on the piston),
        when ``head_loads`` and the model has gas loads."""
        from exudyn import itemInterface as ii

        self._model = model
        if not self.head_loads or not model.gas_loads:
            return
        heads = self.reduced.names("HEAD")
        if len(heads) != model.engine.cylinders:
            raise InputError(f"the block has head seats {heads}, the engine {model.engine.cylinders} cylinders")
        for j, name in enumerate(heads):
            def head_load(mbs_, t, load, cyl=j + 1):
                return [0.0, float(model.gas_force(cyl, model.crank_angle(t))), 0.0]

            self.head_load_numbers.append(model.mbs.AddLoad(ii.LoadForceVector(
                markerNumber=self.markers[name], loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=head_load)))

    # ------------------------------------------------------------------------------------ read-outs (balances)
    def _coordinates(self, mbs, var):
        """The block's reduced coordinates (all, held ones 0) of output ``var`` (Coordinates, _t, _tt)."""
        q = np.zeros(self.reduced.n_modes)
        parts = [np.asarray(mbs.GetNodeOutput(self.nodes[n], var), dtype=float) for n in self.node_names]
        if self.interior_node is not None:
            parts.append(np.asarray(mbs.GetNodeOutput(self.interior_node, var), dtype=float))
        q[self.kept] = np.concatenate(parts)
        return q

    def mount_forces(self, mbs) -> np.ndarray:
        """(n_mounts, 3): force of each mount on the block (N, global frame) at the current state.

        Elastic mounts: minus the connector's ForceLocal (marker 0 = ground, J0 = global axes, which it acts
        on). Fixed mounts: the held rows of the reduced equations, ``r = M q_tt + D q_t + K q - f_weight``
        (the bearing and head loads act on other coordinates: the constraint modes of the mounts are zero there).
        """
        import exudyn as exu

        ovt = exu.OutputVariableType
        if self.mount_kind == "elastic":
            return np.array([-np.asarray(mbs.GetObjectOutput(o, ovt.ForceLocal), dtype=float)
                             for o in self.mount_objects])
        red = self.reduced
        q, qd, qdd = (self._coordinates(mbs, v) for v in (ovt.Coordinates, ovt.Coordinates_t, ovt.Coordinates_tt))
        h = self.held
        r = red.M[h] @ qdd + self.stiffness_damping * (red.K[h] @ qd) + red.K[h] @ q + self.gravity * red.G[h, 1]
        return r.reshape(-1, 6)[:, :3]

    def momentum_rate(self, mbs) -> np.ndarray:
        """(3,): rate of the block's linear momentum, m a_cg = G^T q_tt (N, global frame)."""
        import exudyn as exu
        return self.reduced.G.T @ self._coordinates(mbs, exu.OutputVariableType.Coordinates_tt)

    def energy(self, mbs):
        """(kinetic, strain + mount springs + gravitational, dissipated power, head-load power) of the block:
        ``q_t^T M q_t / 2``, ``q^T K q / 2 + g G_y . q`` (+ ``u^T K_m u / 2`` of each elastic mount), structural
        damping ``beta q_t^T K q_t`` (+ the mounts' dampers), the gas forces on the heads times the seats' y
        velocities (J, J, W, W)."""
        import exudyn as exu

        ovt = exu.OutputVariableType
        red = self.reduced
        q, qd = self._coordinates(mbs, ovt.Coordinates), self._coordinates(mbs, ovt.Coordinates_t)
        kinetic = 0.5 * float(qd @ red.M @ qd)
        other = 0.5 * float(q @ red.K @ q) + self.gravity * float(red.G[:, 1] @ q)
        dissipated = self.stiffness_damping * float(qd @ red.K @ qd)
        if self.mount_kind == "elastic":
            kt, kr = self.mounts.stiffness, self.mounts.rotational_stiffness
            c, cr = self._mount_damping()
            for name in red.mount_names:
                u, v = q[red.coordinates(name)], qd[red.coordinates(name)]
                other += 0.5 * (kt * float(u[:3] @ u[:3]) + kr * float(u[3:] @ u[3:]))
                dissipated += c * float(v[:3] @ v[:3]) + cr * float(v[3:] @ v[3:])
        external = 0.0
        if self.head_load_numbers:
            m = self._model
            t = mbs.systemData.GetTime()
            for j, name in enumerate(red.names("HEAD")):
                external += m.gas_force(j + 1, m.crank_angle(t)) * float(qd[red.coordinates(name)[1]])
        return kinetic, other, dissipated, external

    def head_forces(self, t) -> np.ndarray:
        """(3,): sum of the gas forces on the heads (N, global frame) at time t (s); 0 without head loads."""
        if not self.head_load_numbers:
            return np.zeros(3)
        m = self._model
        return np.array([0.0, sum(m.gas_force(j + 1, m.crank_angle(t)) for j in range(m.engine.cylinders)), 0.0])


def flexible_block(engine, mount_kind: str = DEFAULT_MOUNT_KIND, reduced=None) -> FlexibleBlock:
    """The engine's flexible block: its reduced model (default :func:`crankehd.fem.reduced_block.reduced_block`,
    cached) on the mounts of ``[block_mounts]``, with the engine's gravity and the gas forces on the heads."""
    if reduced is None:
        from ..fem.reduced_block import reduced_block
        reduced = reduced_block(engine)
    return FlexibleBlock(reduced, block_mounts(engine), mount_kind=mount_kind, gravity=engine.gravity)
