"""Plant models. A plant is a frozen dataclass of physical parameters with ``n_joints``, a packed
``kernel_params()`` vector, a compiled ``accel`` class attribute that the RK4 kernels are built
around (:func:`flexilc.sim.kernel.compiled_for`), ``rest_state(q0)``, ``gravity(q)``, ``mass_matrix(q)``,
``bias(q, dq)`` (= c + g, for inverse dynamics), ``energy(x)``, ``scaled(factors)`` for scenarios and
``u_max``, the drives' torque limits (N·m per joint, ``inf`` for none; :func:`~flexilc.plant.chain.torque_limits`).

A config builds one by ``_target_`` (a class or a function returning a plant, called with the
plant group's keys): the shipped ones are the options of :mod:`flexilc.config.options`.
"""

from flexilc.plant.chain import ElasticChain
from flexilc.plant.planar import planar_chain
from flexilc.plant.two_link import TwoLinkElastic
from flexilc.plant.urdf import urdf_chain

__all__ = ["ElasticChain", "TwoLinkElastic", "planar_chain", "urdf_chain"]
