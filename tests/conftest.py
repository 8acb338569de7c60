"""Shared fixtures. Test support code (oracles, harnesses, paths) lives in ``tests/support``,
importable as ``support.*`` through pytest's ``pythonpath`` setting."""

from __future__ import annotations
