"""Plant models. A plant is a frozen dataclass of physical parameters with ``n_joints``, a packed
``kernel_params()`` vector, a compiled ``accel`` class attribute that the RK4 kernels are built
around (:func:`flexilc.sim.kernel.kernels_for`), ``rest_state(q0)``, ``gravity(q)``, ``energy(x)``
and ``scaled(factors)`` for scenarios.

``PLANTS`` maps ``plant.model`` to the function that builds the plant from the rest of the
plant config group: add a plant by writing one module and one entry here.
"""

from flexilc.plant.chain import ElasticChain
from flexilc.plant.planar import planar_chain
from flexilc.plant.two_link import TwoLinkElastic
from flexilc.plant.urdf import urdf_chain

PLANTS = {"two_link": TwoLinkElastic, "planar_chain": planar_chain, "urdf": urdf_chain}

__all__ = ["PLANTS", "ElasticChain", "TwoLinkElastic", "planar_chain", "urdf_chain"]
