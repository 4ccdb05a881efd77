"""n-link planar arm with elastic joints: the two-link model of MODEL.md generalised.

Every joint turns about z; link i has length L_i along its x axis, its body has mass m_i with
the centre of mass at lc_i along the link and inertia I_i about it (about z). Gravity acts along
−y and q1 is measured from the horizontal, as in the paper's example. With the paper's values,
point masses at the link tips (lc = L, I = 0) and n = 2 this is the model of
:class:`flexilc.plant.TwoLinkElastic`.
"""

from __future__ import annotations

import numpy as np

from flexilc.errors import ConfigError
from flexilc.plant.chain import _per_joint, torque_limits
from flexilc.plant.planar_kernel import PlanarElasticChain


def planar_chain(n: int, m, L, g: float = 9.8, lc=None, I=0.0, J=5.0, K=1000.0, F1=0.0, Fm=0.0,  # noqa: E741
                 u_max=None) -> PlanarElasticChain:
    """An n-link planar elastic-joint arm.

    Parameters
    ----------
    n : int
        Number of links and joints (≥ 1).
    m, L : float or sequence of n float
        Link masses, kg (> 0), and lengths, m (> 0).
    g : float
        Gravity, m/s² (≥ 0), along −y.
    lc : float or sequence of n float, optional
        Distance of each centre of mass from its joint along the link, m; default L (masses at the tips).
    I : float or sequence of n float
        Inertia of each link about its centre of mass, kg·m² (≥ 0).
    J, K, F1, Fm : float or sequence of n float
        Rotor inertias (kg·m²), stiffnesses (N·m/rad), link- and motor-side friction (N·m·s/rad).
    u_max : float or sequence of n float, optional
        The drives' torque limits, N·m (None: no limit; see :class:`~flexilc.plant.chain.ElasticChain`).
    """
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError(f"plant.n must be an integer ≥ 1, got {n}")
    if not (np.isfinite(g) and g >= 0):
        raise ConfigError(f"plant.g must be a non-negative number, got {g}")
    size = f"plant.n = {n}"
    m, L = np.array(_per_joint("m", m, n, True, size)), np.array(_per_joint("L", L, n, True, size))
    lc = L if lc is None else np.array(_per_joint("lc", lc, n, False, size))
    I = np.array(_per_joint("I", I, n, False, size))  # noqa: E741
    u_max = torque_limits(u_max, n, size)
    translation = np.zeros((n, 3))
    translation[1:, 0] = L[:-1]
    com = np.zeros((n, 3))
    com[:, 0] = lc
    inertia = np.zeros((n, 3, 3))
    inertia[:, 2, 2] = I
    axis = np.tile([0.0, 0.0, 1.0], (n, 1))
    return PlanarElasticChain(rotation=np.tile(np.eye(3), (n, 1, 1)), translation=translation, axis=axis, mass=m, com=com,
                        inertia=inertia, g_world=np.array([0.0, -g, 0.0]), J=J, K=K, F1=F1, Fm=Fm, u_max=u_max,
                        name="planar_chain")
