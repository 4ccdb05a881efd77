"""Helpers shared by test modules; a test module imports them from here, never from another test module.

Pytest fixtures stay in ``tests/conftest.py``.
"""
