"""Edges: files written from a :class:`flexilc.history.History` and read back."""
