"""Config schemas (dataclasses for Hydra's ConfigStore) and the builders that turn a
composed config into the core's objects."""
