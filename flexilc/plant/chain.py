"""Serial chain of revolute joints, each elastic: the reduced model of MODEL.md for any arm.

.. math::

    M(q)\\ddot q + c(q,\\dot q) + g(q) + K(q-\\theta) + F_1\\dot q = 0, \\qquad
    J\\ddot\\theta - K(q-\\theta) + F_m\\dot\\theta = u

The rigid-body terms come from one forward and one backward pass over the chain in world
coordinates (:func:`rigid_terms`): c + g by recursive Newton–Euler with ddq = 0 and M by the
composite-rigid-body algorithm, in O(n²); M ddq = r is then solved by LDLᵀ.

Why not the O(n) articulated-body algorithm: in world coordinates the composite inertias stay
rigid-body inertias (10 numbers, summed by addition) and each M_ij is one six-term product, while
ABA carries a 6 × 6 articulated inertia per body; an ABA written the same way (world coordinates,
work on the stack) took 1.7× this kernel's time for a two-link planar chain, 1.5× for the UR5 and
still 1.3× for twelve links, and the factorisation is a small part below a dozen joints. Both
passes are compiled with fused multiply-adds (``fastmath={"contract"}`` only: no reordering, inf
and NaN kept, which the divergence check needs; 5 % faster), and :func:`rigid_terms` is inlined into
:func:`accel` (8 %; ``accel`` itself is not inlined into the RK4 kernels, whose four call sites
would take minutes to compile).

The chain is given as Pinocchio gives it (and the tests compare with ``pin.rnea`` / ``pin.aba``):
for each joint i, its placement in the frame of joint i − 1 (rotation and translation), its unit
axis in its own frame, and the mass, centre of mass and inertia about the centre of mass of the
body it moves, in that frame. :func:`flexilc.plant.planar.planar_chain` and :func:`flexilc.plant.urdf.urdf_chain`
build one; a planar arm's is a :class:`~flexilc.plant.planar_kernel.PlanarElasticChain`, the same model
simulated by the same algorithms in two dimensions (1.5–1.7× faster than this kernel for two and three
links, 2.2–2.5× and 3.1–3.3× the closed-form two-link trial, measured side by side). State layout as for every plant:
``x = (q, dq, th, dth)``, each of length n.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

import numpy as np
from numba import carray, njit, types
from numba.extending import intrinsic

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached

#: Kernel vector layout: n, gravity (3), then per joint the rotation of the frame after joint i in the
#: frame of body i − 1 as P R_a(q) = A0 + cos q A1 + sin q A2 (three 3 × 3, row-major; P the placement
#: rotation, R_a(q) the turn about the unit axis a: A0 = P a aᵀ, A1 = P − A0, A2 = P [a]×), the axis P a
#: (3) and the placement translation (3), both in the frame of body i − 1, then MASS (1), COM (3) and the
#: INERTIA about the centre of mass (6: xx, xy, xz, yy, yz, zz) of body i in its frame; then J, K, F1, Fm
#: (n each). See :meth:`ElasticChain.kernel_params`.
HEAD, PER_JOINT = 4, 43
A0, A1, A2, AXIS, POS, MASS, COM, INERTIA = 0, 9, 18, 27, 30, 33, 34, 37
#: Columns of the per-body work array of :func:`rigid_terms`, shape (n, 23 + n): the joint's motion
#: subspace S = (z, o × z), the body's spatial inertia about the world origin (mass, first moment h = m c,
#: rotational inertia, 6 as INERTIA), the force f = I a + v ×* I v of the bias pass, then the outputs:
#: b_i = (c + g)_i and row i of M.
W_S, W_MASS, W_H, W_IO, W_F, W_B, W_M = 0, 6, 7, 10, 16, 22, 23
#: Chains up to this many joints keep :func:`accel`'s work array on the stack (32 joints: 14 KB), longer ones on the heap.
STACK_JOINTS = 32


@intrinsic
def _stack_doubles(typingctx, size):
    """A pointer to ``size`` float64 on the stack of the calling compiled function, valid until it returns:
    work memory without a heap allocation (``numba.carray`` makes it an array)."""
    def codegen(context, builder, signature, args):
        return builder.alloca(context.get_value_type(types.float64), size=args[0])
    return types.CPointer(types.float64)(types.intp), codegen


@njit(inline="always")
def _mv(R, x):
    """R x for a 3 × 3 matrix R (9-tuple, row-major) and a 3-vector x (tuple)."""
    return (R[0] * x[0] + R[1] * x[1] + R[2] * x[2], R[3] * x[0] + R[4] * x[1] + R[5] * x[2],
            R[6] * x[0] + R[7] * x[1] + R[8] * x[2])


@njit(inline="always")
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(inline="always")
def _axpy(a, x, y):
    """a x + y for 3-vectors."""
    return (a * x[0] + y[0], a * x[1] + y[1], a * x[2] + y[2])


@njit(inline="always")
def _turn(p, k, c, s):
    """A0 + c A1 + s A2 of joint block k of ``p`` (9-tuple, row-major): body i's rotation in body i − 1's frame."""
    return (p[k + A0] + c * p[k + A1] + s * p[k + A2], p[k + A0 + 1] + c * p[k + A1 + 1] + s * p[k + A2 + 1],
            p[k + A0 + 2] + c * p[k + A1 + 2] + s * p[k + A2 + 2], p[k + A0 + 3] + c * p[k + A1 + 3] + s * p[k + A2 + 3],
            p[k + A0 + 4] + c * p[k + A1 + 4] + s * p[k + A2 + 4], p[k + A0 + 5] + c * p[k + A1 + 5] + s * p[k + A2 + 5],
            p[k + A0 + 6] + c * p[k + A1 + 6] + s * p[k + A2 + 6], p[k + A0 + 7] + c * p[k + A1 + 7] + s * p[k + A2 + 7],
            p[k + A0 + 8] + c * p[k + A1 + 8] + s * p[k + A2 + 8])


@njit(inline="always")
def _mm(A, B):
    """A B for 3 × 3 matrices (9-tuples, row-major)."""
    c0, c1, c2 = _mv(A, (B[0], B[3], B[6])), _mv(A, (B[1], B[4], B[7])), _mv(A, (B[2], B[5], B[8]))
    return (c0[0], c1[0], c2[0], c0[1], c1[1], c2[1], c0[2], c1[2], c2[2])


@njit(inline="always")
def _spatial_inertia(R, o, p, k, W, i):
    """Body i's spatial inertia about the world origin into row i of W: mass m, h = m c and
    I_O = R I Rᵀ + m (|c|² 1 − c cᵀ), c the world centre of mass (body frame R at origin o)."""
    m = p[k + MASS]
    cw = _mv(R, (p[k + COM], p[k + COM + 1], p[k + COM + 2]))
    c = (o[0] + cw[0], o[1] + cw[1], o[2] + cw[2])
    Ixx, Ixy, Ixz, Iyy, Iyz, Izz = (p[k + INERTIA], p[k + INERTIA + 1], p[k + INERTIA + 2], p[k + INERTIA + 3],
                                    p[k + INERTIA + 4], p[k + INERTIA + 5])
    r0, r1, r2 = (R[0], R[1], R[2]), (R[3], R[4], R[5]), (R[6], R[7], R[8])
    t0 = (Ixx * r0[0] + Ixy * r0[1] + Ixz * r0[2], Ixy * r0[0] + Iyy * r0[1] + Iyz * r0[2],
          Ixz * r0[0] + Iyz * r0[1] + Izz * r0[2])  # I times row a of R, for a = 0, 1, 2
    t1 = (Ixx * r1[0] + Ixy * r1[1] + Ixz * r1[2], Ixy * r1[0] + Iyy * r1[1] + Iyz * r1[2],
          Ixz * r1[0] + Iyz * r1[1] + Izz * r1[2])
    t2 = (Ixx * r2[0] + Ixy * r2[1] + Ixz * r2[2], Ixy * r2[0] + Iyy * r2[1] + Iyz * r2[2],
          Ixz * r2[0] + Iyz * r2[1] + Izz * r2[2])
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    W[i, W_MASS] = m
    W[i, W_H], W[i, W_H + 1], W[i, W_H + 2] = m * c[0], m * c[1], m * c[2]
    W[i, W_IO] = r0[0] * t0[0] + r0[1] * t0[1] + r0[2] * t0[2] + m * (cc - c[0] * c[0])
    W[i, W_IO + 1] = r0[0] * t1[0] + r0[1] * t1[1] + r0[2] * t1[2] - m * c[0] * c[1]
    W[i, W_IO + 2] = r0[0] * t2[0] + r0[1] * t2[1] + r0[2] * t2[2] - m * c[0] * c[2]
    W[i, W_IO + 3] = r1[0] * t1[0] + r1[1] * t1[1] + r1[2] * t1[2] + m * (cc - c[1] * c[1])
    W[i, W_IO + 4] = r1[0] * t2[0] + r1[1] * t2[1] + r1[2] * t2[2] - m * c[1] * c[2]
    W[i, W_IO + 5] = r2[0] * t2[0] + r2[1] * t2[1] + r2[2] * t2[2] + m * (cc - c[2] * c[2])


@njit(inline="always")
def _inertia_times(W, i, w, v):
    """(n, f) = I (w, v) for the spatial inertia in row i of W and the motion (w, v): the momentum about the
    world origin, n = I_O w + h × v, f = m v − h × w."""
    h = (W[i, W_H], W[i, W_H + 1], W[i, W_H + 2])
    hv, hw = _cross(h, v), _cross(h, w)
    I0, I1, I2, I3, I4, I5 = (W[i, W_IO], W[i, W_IO + 1], W[i, W_IO + 2], W[i, W_IO + 3], W[i, W_IO + 4],
                              W[i, W_IO + 5])
    m = W[i, W_MASS]
    return ((I0 * w[0] + I1 * w[1] + I2 * w[2] + hv[0], I1 * w[0] + I3 * w[1] + I4 * w[2] + hv[1],
             I2 * w[0] + I4 * w[1] + I5 * w[2] + hv[2]),
            (m * v[0] - hw[0], m * v[1] - hw[1], m * v[2] - hw[2]))


@njit_cached(inline="always", error_model="numpy", fastmath={"contract"})
def rigid_terms(p, x, W):
    """M(q) (n, n), kg·m², and b = c(q, dq) + g(q) (n,), N·m, into columns ``W_M:`` and ``W_B`` of ``W``, in O(n²).

    Spatial vectors (angular, linear) about the world origin in world coordinates, so that no
    transform is needed between bodies. Forward over the bodies: the world pose, the joint's motion
    subspace S_i = (z_i, o_i × z_i), the body's spatial inertia I_i, its velocity v_i = v_{i−1} + S_i dq_i,
    its acceleration with ddq = 0 and gravity as a base acceleration, a_i = a_{i−1} + v_i × S_i dq_i
    (a_0 = (0, −g)), and the force f_i = I_i a_i + v_i ×* I_i v_i (Newton–Euler). Backward: the forces
    summed over the bodies beyond joint j give b_j = S_jᵀ Σ_{k≥j} f_k (RNEA), the composite inertia
    I^c_j = Σ_{k≥j} I_k gives M_ij = S_iᵀ I^c_j S_j for i ≤ j (CRBA; Featherstone, Rigid Body Dynamics
    Algorithms, 2008, §5.3 and §6.2, in base coordinates). ``x`` holds (q, dq) in its first 2n entries
    (a state); ``W`` has shape (n, 23 + n), work and outputs (columns ``W_*``).
    """
    n = int(p[0])
    R = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    o = w = v = aw = (0.0, 0.0, 0.0)
    av = (-p[1], -p[2], -p[3])
    for i in range(n):
        k = HEAD + PER_JOINT * i
        pos = (p[k + POS], p[k + POS + 1], p[k + POS + 2])
        z = (p[k + AXIS], p[k + AXIS + 1], p[k + AXIS + 2])
        G = _turn(p, k, np.cos(x[i]), np.sin(x[i]))
        if i == 0:  # the base frame is the world's
            o, R = pos, G
        else:
            o, z, R = _axpy(1.0, o, _mv(R, pos)), _mv(R, z), _mm(R, G)
        _spatial_inertia(R, o, p, k, W, i)
        oz = _cross(o, z)
        W[i, W_S], W[i, W_S + 1], W[i, W_S + 2], W[i, W_S + 3], W[i, W_S + 4], W[i, W_S + 5] = (
            z[0], z[1], z[2], oz[0], oz[1], oz[2])
        dq = x[n + i]
        w, v = _axpy(dq, z, w), _axpy(dq, oz, v)
        zq, ozq = (z[0] * dq, z[1] * dq, z[2] * dq), (oz[0] * dq, oz[1] * dq, oz[2] * dq)
        aw = _axpy(1.0, aw, _cross(w, zq))  # a += v × S dq, the spatial cross product
        av = _axpy(1.0, av, _axpy(1.0, _cross(w, ozq), _cross(v, zq)))
        na, fa = _inertia_times(W, i, aw, av)
        nv, fv = _inertia_times(W, i, w, v)
        wn, vf, wf = _cross(w, nv), _cross(v, fv), _cross(w, fv)  # v ×* (nv, fv) = (w × nv + v × fv, w × fv)
        for a in range(3):
            W[i, W_F + a] = na[a] + wn[a] + vf[a]
            W[i, W_F + 3 + a] = fa[a] + wf[a]
    Fn = Ff = hc = (0.0, 0.0, 0.0)
    mc, I0, I1, I2, I3, I4, I5 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for j in range(n - 1, -1, -1):
        Fn = (Fn[0] + W[j, W_F], Fn[1] + W[j, W_F + 1], Fn[2] + W[j, W_F + 2])
        Ff = (Ff[0] + W[j, W_F + 3], Ff[1] + W[j, W_F + 4], Ff[2] + W[j, W_F + 5])
        z, oz = (W[j, W_S], W[j, W_S + 1], W[j, W_S + 2]), (W[j, W_S + 3], W[j, W_S + 4], W[j, W_S + 5])
        W[j, W_B] = z[0] * Fn[0] + z[1] * Fn[1] + z[2] * Fn[2] + oz[0] * Ff[0] + oz[1] * Ff[1] + oz[2] * Ff[2]
        mc += W[j, W_MASS]
        hc = (hc[0] + W[j, W_H], hc[1] + W[j, W_H + 1], hc[2] + W[j, W_H + 2])
        I0, I1, I2 = I0 + W[j, W_IO], I1 + W[j, W_IO + 1], I2 + W[j, W_IO + 2]
        I3, I4, I5 = I3 + W[j, W_IO + 3], I4 + W[j, W_IO + 4], I5 + W[j, W_IO + 5]
        hv, hw = _cross(hc, oz), _cross(hc, z)  # (cn, cf) = I^c_j S_j
        cn = (I0 * z[0] + I1 * z[1] + I2 * z[2] + hv[0], I1 * z[0] + I3 * z[1] + I4 * z[2] + hv[1],
              I2 * z[0] + I4 * z[1] + I5 * z[2] + hv[2])
        cf = (mc * oz[0] - hw[0], mc * oz[1] - hw[1], mc * oz[2] - hw[2])
        for i in range(j + 1):
            W[i, W_M + j] = (W[i, W_S] * cn[0] + W[i, W_S + 1] * cn[1] + W[i, W_S + 2] * cn[2]
                             + W[i, W_S + 3] * cf[0] + W[i, W_S + 4] * cf[1] + W[i, W_S + 5] * cf[2])
            W[j, W_M + i] = W[i, W_M + j]


@njit(inline="always")
def solve_elastic(p, off, x, u, W, b, m, ddq, ddth):
    """The accelerations of the elastic chain from its rigid-body terms, for every chain kernel (inlined).

    M ddq = K(θ − q) − F1 dq − b, solved by LDLᵀ in place (n divisions, no roots), and
    J ddth = u − K(θ − q) − Fm dth. ``p[off:]`` holds J, K, F1, Fm (n each, n = ``p[0]``), x the state (4n,)
    and u the torques (n,), N·m; row i of ``W`` holds b_i = (c + g)_i, N·m, in column ``b`` and M_ij, kg·m², for
    j ≤ i in columns ``m + j`` (the lower triangle; the upper one is not read). Both are overwritten: L
    below the diagonal of M's columns, 1/D in column ``b``. Outputs ddq and ddth (n,), rad/s².
    """
    n = int(p[0])
    for i in range(n):
        spring = p[off + n + i] * (x[2 * n + i] - x[i])
        ddq[i] = spring - p[off + 2 * n + i] * x[n + i] - W[i, b]
        ddth[i] = (u[i] - spring - p[off + 3 * n + i] * x[3 * n + i]) / p[off + i]
    for i in range(n):  # M = L D Lᵀ: unit lower L below the diagonal of M's columns, 1/D into column b
        for j in range(i):  # first L_ij d_j = M_ij − Σ_{k<j} L_ik d_k L_jk
            s = W[i, m + j]
            for k in range(j):
                s -= W[i, m + k] * W[j, m + k]
            W[i, m + j] = s
        d = W[i, m + i]
        for j in range(i):
            lij = W[i, m + j] * W[j, b]
            d -= lij * W[i, m + j]
            W[i, m + j] = lij
        W[i, b] = 1.0 / d
    for i in range(n):  # L y = r, then Lᵀ ddq = D⁻¹ y
        s = ddq[i]
        for k in range(i):
            s -= W[i, m + k] * ddq[k]
        ddq[i] = s
    for i in range(n - 1, -1, -1):
        s = ddq[i] * W[i, b]
        for k in range(i + 1, n):
            s -= W[k, m + i] * ddq[k]
        ddq[i] = s


@njit_cached(error_model="numpy", fastmath={"contract"})
def accel(p, x, u, ddq, ddth):
    """Link and rotor accelerations of the elastic chain for one state (same contract as
    :func:`flexilc.plant.two_link.accel`): x (4n,), u (n,) N·m, outputs ddq and ddth (n,) rad/s².

    M ddq = K(θ − q) − F1 dq − b with M and b from :func:`rigid_terms`, solved by :func:`solve_elastic`."""
    n = int(p[0])
    if n <= STACK_JOINTS:
        W = carray(_stack_doubles(n * (W_M + n)), (n, W_M + n))
    else:  # a longer chain's work array would crowd the stack (n = 1000 takes 8 MB)
        W = np.empty((n, W_M + n))
    rigid_terms(p, x, W)
    solve_elastic(p, HEAD + PER_JOINT * n, x, u, W, W_B, W_M, ddq, ddth)


@njit_cached(error_model="numpy", fastmath={"contract"})
def rigid_torques(p, q, dq, ddq, out):  # pragma: no cover - compiled
    """τ_j = M(q_j) ddq_j + b(q_j, dq_j) into ``out`` for every sample j of q (rad), dq (rad/s) and ddq (rad/s²),
    each of shape (N, n); N·m. :func:`rigid_terms` at each sample, in one compiled loop."""
    N, n = q.shape
    W = np.empty((n, W_M + n))
    x = np.empty(2 * n)
    for j in range(N):
        for i in range(n):
            x[i], x[n + i] = q[j, i], dq[j, i]
        rigid_terms(p, x, W)
        for i in range(n):
            s = 0.0
            for k in range(n):
                s += W[i, W_M + k] * ddq[j, k]
            out[j, i] = s + W[i, W_B]


def _per_joint(name: str, value, n: int, positive: bool, size: str = "", none: str = "") -> tuple:
    """``value`` as n numbers (one number is for every joint); ``size`` says where n comes from; ``none``,
    if given, lets ``inf`` through and is what it means (``no limit``)."""
    arr = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if arr.size == 1:
        arr = np.full(n, arr[0])
    if arr.size != n:
        raise ConfigError(f"plant.{name} has {arr.size} entries but {size or f'the arm has {n} joints'}: give one number "
                          f"or {n} (one per joint), got {arr.tolist()}")
    for i, v in enumerate(arr):
        if np.isnan(v) or (np.isinf(v) and not (none and v > 0)) or (v <= 0 if positive else v < 0):
            kind = "a positive" if positive else "a non-negative"
            raise ConfigError(f"plant.{name}[{i}] must be {kind} number{f' (inf: {none})' if none else ''}, got {v}")
    return tuple(arr.tolist())


def torque_limits(value, n: int, size: str = "") -> tuple:
    """The drives' torque limits u_max, N·m, as n numbers, ``inf`` where a joint has none.

    Parameters
    ----------
    value : None, float or sequence of float
        The config's ``plant.u_max``: None for no limit on any joint, one number for every joint or n;
        ``inf`` for no limit on a joint.
    n : int
        Joints of the arm.
    size : str
        Where n comes from, for the error (default: "the arm has n joints").

    Raises
    ------
    ConfigError
        One line naming the value: a count other than 1 or n, or a limit not > 0 (zero, negative, NaN).
    """
    return (np.inf,) * n if value is None else _per_joint("u_max", value, n, True, size, none="no limit")


@dataclass(frozen=True)
class ElasticChain:
    """An n-joint serial chain of revolute joints with elastic transmissions.

    Parameters
    ----------
    rotation : ndarray, shape (n, 3, 3)
        Placement rotation of joint i in the frame of joint i − 1 (the world for i = 0).
    translation : ndarray, shape (n, 3)
        Placement of joint i's origin in the frame of joint i − 1, m.
    axis : ndarray, shape (n, 3)
        Unit rotation axis of joint i in its own frame.
    mass : ndarray, shape (n,)
        Mass of the body moved by joint i, kg (≥ 0; the chain's inertia matrix must be positive definite).
    com : ndarray, shape (n, 3)
        Its centre of mass in the frame of joint i, m.
    inertia : ndarray, shape (n, 3, 3)
        Its inertia about the centre of mass in the frame of joint i, kg·m².
    g_world : ndarray, shape (3,)
        Gravity acceleration in the world frame, m/s².
    J, K : tuple of n float
        Rotor inertias, kg·m², and joint stiffnesses, N·m/rad (> 0).
    F1, Fm : tuple of n float
        Link- and motor-side viscous friction, N·m·s/rad (≥ 0).
    u_max : tuple of n float, optional
        The drives' torque limits, N·m (> 0; ``inf`` or None: no limit): the drive applies
        clip(u, −u_max, u_max) of the commanded torque u (:mod:`flexilc.sim.kernel`).
    name : str
        What the chain is (``planar_chain``, the URDF's robot name), for messages.
    """

    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    g_world: np.ndarray
    J: tuple
    K: tuple
    F1: tuple = ()
    Fm: tuple = ()
    u_max: tuple | None = None
    name: str = "chain"
    _packed: np.ndarray = field(init=False, repr=False, compare=False)

    #: Compiled accelerations, bound into the RK4 kernels by :func:`flexilc.sim.kernel.compiled_for`.
    accel = staticmethod(accel)

    def __post_init__(self):
        n = len(self.mass)
        arrays = {"rotation": (n, 3, 3), "translation": (n, 3), "axis": (n, 3), "mass": (n,), "com": (n, 3),
                  "inertia": (n, 3, 3), "g_world": (3,)}
        for key, shape in arrays.items():
            val = np.array(getattr(self, key), dtype=float)
            if val.shape != shape or not np.all(np.isfinite(val)):
                raise ConfigError(f"plant {self.name}: {key} must be finite with shape {shape}, got shape {val.shape}")
            val.setflags(write=False)
            object.__setattr__(self, key, val)
        if n < 1:
            raise ConfigError(f"plant {self.name}: a chain needs at least one joint")
        if np.any(self.mass < 0):
            raise ConfigError(f"plant {self.name}: masses must be ≥ 0 kg, got {self.mass.tolist()}")
        if not np.allclose(np.linalg.norm(self.axis, axis=1), 1.0, atol=1e-9):
            raise ConfigError(f"plant {self.name}: joint axes must be unit vectors")
        object.__setattr__(self, "J", _per_joint("J", self.J, n, True))
        object.__setattr__(self, "K", _per_joint("K", self.K, n, True))
        for name in ("F1", "Fm"):  # () by default: no friction; an array, a list or a tuple of n or one
            value = getattr(self, name)
            object.__setattr__(self, name, _per_joint(name, value if np.size(value) else 0.0, n, False))
        object.__setattr__(self, "u_max", torque_limits(self.u_max, n))
        scale = max(1.0, np.abs(self.inertia).max())
        if not np.allclose(self.inertia, self.inertia.transpose(0, 2, 1), rtol=0, atol=1e-12 * scale):
            raise ConfigError(f"plant {self.name}: inertias must be symmetric matrices")
        a, P = self.axis, self.rotation
        skew = np.zeros((n, 3, 3))
        skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -a[:, 2], a[:, 1], -a[:, 0]
        skew -= skew.transpose(0, 2, 1)
        turn0 = P @ (a[:, :, None] * a[:, None, :])
        upper = self.inertia[:, [0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]]
        per_joint = np.concatenate([turn0.reshape(n, 9), (P - turn0).reshape(n, 9), (P @ skew).reshape(n, 9),
                                    np.einsum("nij,nj->ni", P, a), self.translation, self.mass[:, None], self.com, upper],
                                   axis=1)
        packed = np.concatenate([[n], self.g_world, per_joint.ravel(), self.J, self.K, self.F1, self.Fm])
        object.__setattr__(self, "_packed", np.ascontiguousarray(packed, dtype=np.float64))
        M = self.mass_matrix(np.zeros(n))
        if not np.all(np.linalg.eigvalsh(0.5 * (M + M.T)) > 0):
            raise ConfigError(f"plant {self.name}: the inertia matrix is singular (a joint moves no mass or inertia)")

    @property
    def n_joints(self) -> int:
        return len(self.mass)

    def kernel_params(self) -> np.ndarray:
        """Parameters packed for :func:`accel`, shape (4 + 43 n + 4 n,) (layout: ``HEAD``, ``PER_JOINT``)."""
        return self._packed

    def scaled(self, factors: dict[str, float]) -> ElasticChain:
        """A copy with parameters multiplied by factors (scenarios' plant mismatch).

        Keys: ``m`` (every body) or ``m<i>`` (body i, 1-based) scale mass and inertia together,
        a heavier body of the same shape; ``J``, ``K``, ``F1``, ``Fm`` (every joint) or with an index.
        """
        values = {"m": self.mass.copy(), "J": np.array(self.J), "K": np.array(self.K),
                  "F1": np.array(self.F1), "Fm": np.array(self.Fm)}
        inertia = self.inertia.copy()
        for key, factor in factors.items():
            match = re.fullmatch(r"(m|J|K|F1|Fm)(\d*)", key)
            idx = int(match.group(2)) - 1 if match and match.group(2) else None
            if match is None or (idx is not None and not 0 <= idx < self.n_joints):
                raise ConfigError(f"scenario.plant_factors: unknown plant parameter {key!r} for a {self.n_joints}-joint "
                                  "chain (known: m, J, K, F1, Fm, each alone or with a joint number, e.g. m2)")
            sel = slice(None) if idx is None else idx
            values[match.group(1)][sel] *= factor
            if match.group(1) == "m":
                inertia[sel] *= factor
        return replace(self, mass=values["m"], inertia=inertia, J=tuple(values["J"]), K=tuple(values["K"]),
                       F1=tuple(values["F1"]), Fm=tuple(values["Fm"]))

    # ---------------------------------------------------------- model terms (NumPy callers)
    def _rigid(self, q, dq) -> np.ndarray:
        """The work array of :func:`rigid_terms` at (q, dq): M(q) in columns ``W_M:``, b in ``W_B``, h in ``W_H``."""
        n = self.n_joints
        W = np.empty((n, W_M + n))
        rigid_terms(self._packed, np.concatenate([q, dq]).astype(np.float64), W)
        return W

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), kg·m², shape (n, n)."""
        return self._rigid(q, np.zeros(self.n_joints))[:, W_M:]

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """c(q, dq) + g(q), N·m, shape (n,)."""
        return self._rigid(q, dq)[:, W_B]

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques g(q), N·m, shape (n,)."""
        return self.bias(q, np.zeros(self.n_joints))

    def rigid_torque(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """M(q) ddq + c(q, dq) + g(q) along samples (N, n) of q (rad), dq (rad/s) and ddq (rad/s²), all samples in
        one compiled loop (:func:`rigid_torques`); N·m, shape (N, n): per sample :meth:`mass_matrix` @ ddq +
        :meth:`bias` to rounding. :func:`flexilc.analysis.feasibility.link_torque` uses it."""
        q, dq, ddq = (np.ascontiguousarray(a, dtype=np.float64).reshape(-1, self.n_joints) for a in (q, dq, ddq))
        out = np.empty_like(q)
        rigid_torques(self._packed, q, dq, ddq, out)
        return out

    def rest_state(self, q0: np.ndarray) -> np.ndarray:
        """State at rest under gravity with links at ``q0``: th = q0 + K⁻¹ g(q0), shape (4n,)."""
        q0 = np.asarray(q0, dtype=float)
        n = self.n_joints
        return np.concatenate([q0, np.zeros(n), q0 + self.gravity(q0) / np.asarray(self.K), np.zeros(n)])

    def potential(self, q: np.ndarray) -> float:
        """Potential energy of the bodies, −Σ m_i g_world·c_i, J."""
        h = self._rigid(q, np.zeros(self.n_joints))[:, W_H:W_H + 3]
        return float(-np.sum(h @ self.g_world))

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Total mechanical energy, J, for states of shape (..., 4n); constant for u = 0 without friction."""
        x = np.atleast_2d(x)
        n = self.n_joints
        J, K = np.asarray(self.J), np.asarray(self.K)
        e = np.empty(len(x))
        for i, xi in enumerate(x):
            q, dq, th, dth = xi[:n], xi[n:2 * n], xi[2 * n:3 * n], xi[3 * n:]
            e[i] = (0.5 * dq @ self.mass_matrix(q) @ dq + 0.5 * np.sum(J * dth**2) + 0.5 * np.sum(K * (q - th) ** 2)
                    + self.potential(q))
        return e
