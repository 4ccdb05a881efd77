"""flexilc's Hydra launcher (``hydra/launcher=flexilc``): a sweep's jobs in warm worker processes.

Hydra instantiates launchers only from the ``hydra_plugins`` namespace package, so it lives here.
"""
