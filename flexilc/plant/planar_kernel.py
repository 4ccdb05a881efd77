"""The planar elastic chain's compiled accelerations: the chain's algorithms in two dimensions.

When every joint turns about z, the placements do not rotate and gravity lies in the x–y plane (the arms
of :func:`flexilc.plant.planar.planar_chain`), body i's pose is its joint's origin o_i and one angle
φ_i = q_1 + … + q_i, every angular velocity is ω_i = dq_1 + … + dq_i about z, and only the in-plane parts
of the bodies move: the spatial algebra of :func:`flexilc.plant.chain.rigid_terms` (6-vectors, 3 × 3
rotations, 10-number inertias) shrinks to 2-vectors and one inertia about z per body. Forward over the
bodies (recursive Newton–Euler with ddq = 0, gravity as a base acceleration a_0 = −g): the joint origin's
acceleration a_{i+1} = a_i − ω_i² T_i (T_i = o_{i+1} − o_i), the centre of mass's a_i − ω_i² C_i
(C_i = c_i − o_i) and the force f_i = m_i (a_i − ω_i² C_i) (no moment: no angular acceleration, and
ω × Iω has no z part). Backward: the moment about o_j of the forces beyond joint j, b_j = b_{j+1} +
T_j × F_{j+1} + C_j × f_j with F_j = Σ_{k≥j} f_k, is (c + g)_j; the composite body beyond joint j, its
mass, first moment h_j about o_j and inertia I^c_j about o_j (each moved from o_{j+1} to o_j), gives
M_jj = I^c_j and M_ij = I^c_j + (o_j − o_i)·h_j for i < j (the composite-rigid-body algorithm). Same
arithmetic contract as the chain's kernel: fused multiply-adds only, inf and NaN kept, work on the stack,
and the same LDLᵀ (:func:`flexilc.plant.chain.solve_elastic`). The results are the chain's up to rounding.

:class:`PlanarElasticChain` is an :class:`~flexilc.plant.chain.ElasticChain` whose ``accel`` is this one;
every NumPy model term (mass matrix, bias, energy, scaling) stays the chain's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import carray

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached
from flexilc.plant.chain import STACK_JOINTS, ElasticChain, _stack_doubles, solve_elastic

#: Kernel vector layout: n, gravity (x, y), then per joint the translation of its origin in the frame of body
#: i − 1 (x, y; the world for i = 0), body i's centre of mass in its frame (x, y), its MASS and its INERTIA
#: about z through the centre of mass; then J, K, F1, Fm (n each). See :meth:`PlanarElasticChain.kernel_params`.
HEAD, PER_JOINT = 3, 6
POS, COM, MASS, INERTIA = 0, 2, 4, 5
#: Columns of the per-body work array of :func:`accel`, shape (n, 9 + n), world coordinates: T_i = o_{i+1} − o_i
#: (x, y; row n − 1 unused), C_i = c_i − o_i, the origin o_i, the force f_i, then b_i = (c + g)_i and row i of M.
W_T, W_C, W_O, W_F, W_B, W_M = 0, 2, 4, 6, 8, 9


@njit_cached(error_model="numpy", fastmath={"contract"})
def accel(p, x, u, ddq, ddth):
    """Link and rotor accelerations of the planar elastic chain for one state (same contract as
    :func:`flexilc.plant.chain.accel`): x (4n,), u (n,) N·m, outputs ddq and ddth (n,) rad/s²."""
    n = int(p[0])
    if n <= STACK_JOINTS:
        W = carray(_stack_doubles(n * (W_M + n)), (n, W_M + n))
    else:  # as the chain's kernel: a longer chain's work array goes on the heap
        W = np.empty((n, W_M + n))
    ax, ay = -p[1], -p[2]  # the joint origin's acceleration with ddq = 0, gravity as the base's
    ox, oy = p[HEAD + POS], p[HEAD + POS + 1]
    phi = w = w2 = c = s = 0.0
    for i in range(n):
        k = HEAD + PER_JOINT * i
        if i > 0:  # T_{i−1}: joint i's placement turned by φ_{i−1}
            tx = c * p[k + POS] - s * p[k + POS + 1]
            ty = s * p[k + POS] + c * p[k + POS + 1]
            W[i - 1, W_T], W[i - 1, W_T + 1] = tx, ty
            ox, oy = ox + tx, oy + ty
            ax, ay = ax - w2 * tx, ay - w2 * ty
        phi += x[i]
        w += x[n + i]
        w2 = w * w
        c, s = np.cos(phi), np.sin(phi)
        cx = c * p[k + COM] - s * p[k + COM + 1]
        cy = s * p[k + COM] + c * p[k + COM + 1]
        m = p[k + MASS]
        W[i, W_C], W[i, W_C + 1], W[i, W_O], W[i, W_O + 1] = cx, cy, ox, oy
        W[i, W_F], W[i, W_F + 1] = m * (ax - w2 * cx), m * (ay - w2 * cy)
    Fx = Fy = b = mc = hx = hy = Ic = 0.0
    for j in range(n - 1, -1, -1):
        k = HEAD + PER_JOINT * j
        if j < n - 1:  # the forces and the composite body beyond joint j + 1, moved from o_{j+1} to o_j
            tx, ty = W[j, W_T], W[j, W_T + 1]
            b += tx * Fy - ty * Fx
            Ic += 2.0 * (tx * hx + ty * hy) + mc * (tx * tx + ty * ty)
            hx, hy = hx + mc * tx, hy + mc * ty
        cx, cy, fx, fy, m = W[j, W_C], W[j, W_C + 1], W[j, W_F], W[j, W_F + 1], p[k + MASS]
        b += cx * fy - cy * fx
        Fx, Fy = Fx + fx, Fy + fy
        Ic += p[k + INERTIA] + m * (cx * cx + cy * cy)
        hx, hy = hx + m * cx, hy + m * cy
        mc += m
        W[j, W_B] = b
        W[j, W_M + j] = Ic
        ojx, ojy = W[j, W_O], W[j, W_O + 1]
        for i in range(j):  # row j, column i < j: M's lower triangle
            W[j, W_M + i] = Ic + (ojx - W[i, W_O]) * hx + (ojy - W[i, W_O + 1]) * hy
    solve_elastic(p, HEAD + PER_JOINT * n, x, u, W, W_B, W_M, ddq, ddth)


@dataclass(frozen=True)
class PlanarElasticChain(ElasticChain):
    """An :class:`~flexilc.plant.chain.ElasticChain` that moves in the x–y plane, simulated by the planar kernel
    (:func:`accel`): every rotation axis is z, every placement rotation the identity and gravity has no z part.
    Parameters as the chain's; the z parts of the translations and centres of mass and the inertias' products
    with z move nothing about z and are not in the kernel.

    Raises
    ------
    ConfigError
        One line naming the plant if the chain is not planar so.
    """

    _planar: np.ndarray = field(init=False, repr=False, compare=False)

    #: Compiled accelerations, bound into the RK4 kernels by :func:`flexilc.sim.kernel.compiled_for`.
    accel = staticmethod(accel)

    def __post_init__(self):
        super().__post_init__()
        n = self.n_joints
        if (not np.array_equal(self.axis, np.tile([0.0, 0.0, 1.0], (n, 1)))
                or not np.array_equal(self.rotation, np.tile(np.eye(3), (n, 1, 1))) or self.g_world[2] != 0.0):
            raise ConfigError(f"plant {self.name}: a planar chain needs every joint axis along z, no placement "
                              "rotation and gravity in the x-y plane")
        per_joint = np.column_stack([self.translation[:, :2], self.com[:, :2], self.mass, self.inertia[:, 2, 2]])
        packed = np.concatenate([[n], self.g_world[:2], per_joint.ravel(), self.J, self.K, self.F1, self.Fm])
        object.__setattr__(self, "_planar", np.ascontiguousarray(packed, dtype=np.float64))

    def kernel_params(self) -> np.ndarray:
        """Parameters packed for :func:`accel`, shape (3 + 6 n + 4 n,) (layout: ``HEAD``, ``PER_JOINT``)."""
        return self._planar
