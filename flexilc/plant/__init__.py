"""Plant models. A plant is a frozen dataclass of physical parameters that can
pack itself for the compiled kernel (:meth:`kernel_params`) and evaluate its
model terms in NumPy for tests and analysis."""

from flexilc.plant.two_link import TwoLinkElastic

__all__ = ["TwoLinkElastic"]
