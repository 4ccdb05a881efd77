"""flexilc's Hydra sweeper (``hydra/sweeper=flexilc``, the default of ``flexilc run -m``).

Hydra instantiates sweepers only from the ``hydra_plugins`` namespace package, so it lives here.
"""
