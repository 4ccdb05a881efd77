"""Edges: files written from a :class:`flexilc.run.history.History` and read back."""
